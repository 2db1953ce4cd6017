"""Fixtures of the sweep tests: the pipeline's stages without figures, and the CLI with the sweep commands.

A cache miss of the real analytic stage costs 1-5 s on this shared machine, almost all of it in
rendering its figures (PNG + SVG); a 20-point sweep would then take minutes. The sweep code does
not touch stage figures (the runner renders them), so the tests of this package replace every
registered stage by the same stage without figures (`fast_stage`): the same numerics, tables and
metrics, a different code hash (so its cache entries never mix with real ones). Tests marked
`real_stage` get the real registry back.

The double also injects a failure: a point whose actuator.cam.k_c equals FAIL_K_C raises
NumericsError inside the analytic stage, as a solver failure would, to test that a failed point is
recorded and does not stop the others (the analytic closed forms never fail for valid specs)."""

from __future__ import annotations

import dataclasses

import pytest

from pnsa_cli.errors import NumericsError
from pnsa_cli.pipeline import graph

FAIL_K_C = 12345.0  # N/m; the fast stage fails on this value (injected failure)


def no_figures(output, spec):
    return {}


def _fast(stage):
    """The stage without figures; the analytic stage also fails on purpose at k_c == FAIL_K_C."""
    real_run = stage.run

    def run(spec, inputs, progress):
        if stage.name == "analytic" and spec.actuator is not None and spec.actuator.cam.k_c == FAIL_K_C:
            raise NumericsError(f"injected test failure at actuator.cam.k_c = {FAIL_K_C:g} N/m")
        return real_run(spec, inputs, progress)

    return dataclasses.replace(stage, run=run, figures=no_figures)


_REAL = (list(graph.STAGES), dict(graph.BY_NAME))  # the registry as imported, before any swap


def install_fast_stage() -> None:
    """Replace every stage in the registry by its figure-free double (process-wide)."""
    fast = [_fast(s) for s in _REAL[0]]
    _swap(fast, {s.name: s for s in fast})


def _swap(new_stages: list, new_by_name: dict) -> None:
    graph.STAGES[:] = new_stages
    graph.BY_NAME.clear()
    graph.BY_NAME.update(new_by_name)
    graph.code_hash.cache_clear()


@pytest.fixture(scope="package", autouse=True)
def fast_stage():
    """The figure-free stage for every test of this package (package scope: module fixtures see it too)."""
    saved = (list(graph.STAGES), dict(graph.BY_NAME))
    install_fast_stage()
    yield
    _swap(*saved)


@pytest.fixture(autouse=True)
def real_stage(request, fast_stage):
    """Tests marked real_stage get the registry's real stages back for their duration."""
    if not request.node.get_closest_marker("real_stage"):
        yield
        return
    fast = (list(graph.STAGES), dict(graph.BY_NAME))
    _swap(_REAL[0], _REAL[1])
    yield
    _swap(*fast)


def pytest_configure(config):
    config.addinivalue_line("markers", "real_stage: run the real analytic stage (with its figures)")


@pytest.fixture
def sweep_cli():
    """run_main with the sweep commands registered in the app (what cli.py will do)."""
    from pnsa_cli import cli
    from pnsa_cli import sweep_cli as sc
    from tests.conftest import run_main

    sc.register(cli.app, cli.load_spec)
    return run_main
