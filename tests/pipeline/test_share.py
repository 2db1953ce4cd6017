"""A stage's run sees its share of the spec only (issue 23): `reads` is correct by construction."""

from __future__ import annotations

import pytest

from pnsa_cli.pipeline import graph
from pnsa_cli.spec.share import SpecShare, UndeclaredRead, share
from tests.pipeline.test_runner import _only_run, _run_with


class _Ns:
    def __init__(self, **kw):
        self.__dict__.update(kw)


SPEC = _Ns(limits=_Ns(slider_force=120.0, slider_speed=0.2), codesign=_Ns(time_intervals=40, lam=1e-3), robot=None, task=_Ns(period=2.0))


def test_a_share_hands_out_what_reads_names_and_refuses_the_rest():
    s = share(SPEC, ("codesign", "limits.slider_force", "robot"), "toy")
    assert s.codesign is SPEC.codesign and s.codesign.lam == 1e-3  # a whole section: the object itself
    assert isinstance(s.limits, SpecShare) and s.limits.slider_force == 120.0
    assert s.robot is None  # an absent section reads as absent
    with pytest.raises(UndeclaredRead, match=r"toy stage read spec value 'limits.slider_speed'"):
        s.limits.slider_speed  # noqa: B018
    with pytest.raises(UndeclaredRead, match=r"'task'"):
        s.task  # noqa: B018
    with pytest.raises(TypeError):
        s.codesign = None


def test_a_path_inside_a_whole_section_keeps_the_section_whole():
    s = share(SPEC, ("limits", "limits.slider_force"), "toy")
    assert s.limits is SPEC.limits


@pytest.mark.parametrize("stage", graph.STAGES, ids=lambda s: s.name)
def test_every_stage_reads_the_whole_of_its_own_section_or_fields_of_it(stage):
    """A stage's own section (which selects it) is in its reads, whole or in part: a stage that reads nothing of its
    own section would not change when its section does."""
    assert any(r == stage.section or r.startswith(stage.section + ".") for r in stage.reads), stage.reads


def test_a_stage_that_reads_past_its_reads_is_a_bug_in_pnsa(tmp_path, monkeypatch):
    monkeypatch.delenv("PNSA_DEBUG", raising=False)
    out = tmp_path / "runs"
    r = _run_with("UNDECLARED_READ", out)
    assert r.code == 1 and "Traceback" not in r.stderr
    run_dir = _only_run(out)
    assert r.err_lines[0].startswith("internal error (a bug in pnsa): UndeclaredRead: the analytic stage read spec value "
                                     "'calibration'"), r.err_lines  # fmt: skip
    assert (run_dir / "error.txt").is_file()
