"""Where sweep points run: in this process, on a local process pool, or on a Dask distributed cluster.

Every executor runs the same function, `run_point`, and gets back a picklable `PointResult`. By default
a point is computed in memory (`pipeline.runner.evaluate_spec`: its metrics, checks and verdict, nothing
written), so a sweep pays for numerics; with `PointTask.run_folder` (`pnsa sweep --runs`, or per-point
figures) it is one ordinary `run_spec` run (its own run folder, manifest and cache use) with no console.
A point that fails (NumericsError, any exception in a stage) comes back as a failed result with its
error; it never stops the other points. Executors yield results as points finish, so the parent process owns
the one progress bar and the sweep folder.

Process-pool workers are forked once the parent has imported pnsa (so a worker starts in
milliseconds) and ignore SIGINT: Ctrl-C is handled by the parent, which cancels queued points and
terminates the workers. A point killed mid-run leaves only a hidden ``.tmp-*`` folder, never a run.
`run(tasks)` submits every task at once (a sweep knows its points); `run(tasks, window=W)` keeps at most W
in flight and takes the next task from the iterable only after the result before it was handed back, so
a study (pnsa_cli/sweep/study.py) can ask its sampler for the next trial once it has told it the last.
The Dask executor uses `distributed` as it is (a scheduler address, or a LocalCluster); points with
run folders must see the same runs folder, so on a real cluster ``--out`` has to be a shared file system
(points without run folders only read the cache there, if it is there).
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import itertools
import multiprocessing as mp
import os
import signal
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pnsa_cli.tolerances import SWEEP_DASK_CONNECT_TIMEOUT_S, SWEEP_WORKER_BLAS_THREADS


@dataclass(frozen=True)
class PointTask:
    """One point to run: its index, the spec data with the point's values set, and where runs go."""

    index: int
    data: dict[str, Any]
    out: str
    name: str
    spec_source: str = ""
    cache_dir: str | None = None
    force: bool = False
    figures: bool = False  # sweep points skip their figures unless asked (`pnsa report RUN` draws them later)
    # an ordinary run (folder, manifest, report, cache entries) or, by default, only the point's row:
    # computed in memory (pipeline.runner.evaluate_spec), nothing written
    run_folder: bool = False
    registry: str = "pnsa_cli.pipeline.graph:STAGES"
    overrides: tuple[str, ...] = ()  # path=value items that make the point from the spec file (--set, its values)
    sweep_id: str = ""
    # the run's kind in its manifest: a point ("sweep-point", which `pnsa runs` hides) or, for the design
    # `--best` picks and runs once more, an ordinary run ("run": listed, and counted by `latest`)
    kind: str = "sweep-point"


@dataclass(frozen=True)
class PointResult:
    """How one point went.

    status      -- "complete" or "failed"
    run_id/run_dir -- the point's run (a failed run folder too, when the runner published one)
    cached      -- every stage was a cache hit (nothing was recomputed)
    stage_cache -- stage name -> "hit" | "miss"
    metrics     -- (stage, metric, value, unit) of every stage that completed (a failed point keeps those
                   before the failure)
    checks      -- (stage, check, status, message) of the same stages
    check_values -- (stage, check, value, limit) of those checks, NaN where a check has no number (how far a
                   design is from feasible: what a study's constraint grades)
    verdict     -- feasible | warnings | infeasible, or None without any check
    reused      -- an earlier run of this very point (same stage keys) stands for it; nothing ran
    seconds     -- wall time of the point in its worker [s]
    keys        -- stage -> cache key the point ran with (a point without a run folder is reused by them)
    stage_seconds -- stage -> seconds in its stage function (points without a run folder)
    """

    index: int
    status: str
    run_id: str | None = None
    run_dir: str | None = None
    error: str | None = None
    error_type: str | None = None
    cached: bool = False
    stage_cache: dict[str, str] = field(default_factory=dict)
    metrics: tuple[tuple[str, str, float, str], ...] = ()
    checks: tuple[tuple[str, str, str, str], ...] = ()
    check_values: tuple[tuple[str, str, float, float], ...] = ()
    verdict: str | None = None
    reused: bool = False
    seconds: float = 0.0
    keys: dict[str, str] = field(default_factory=dict)
    stage_seconds: dict[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        # shallow: the fields are plain values, tuples of plain values and flat dicts (asdict's deep copy
        # is most of the sweep parent's work per point)
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> PointResult:
        """The inverse of to_json (tuples restored); unknown keys are ignored (a log of a later version)."""
        known = {f.name for f in dataclasses.fields(cls)}
        kw = {k: v for k, v in data.items() if k in known}
        kw["metrics"] = tuple((str(a), str(b), float(c), str(d)) for a, b, c, d in kw.get("metrics", ()))
        kw["checks"] = tuple((str(a), str(b), str(c), str(d)) for a, b, c, d in kw.get("checks", ()))
        kw["check_values"] = tuple((str(a), str(b), _float(c), _float(d)) for a, b, c, d in kw.get("check_values", ()))
        return cls(**kw)


def _float(value: Any) -> float:
    """A logged number: JSON has no NaN in strict readers, so a missing one may come back as None."""
    return float("nan") if value is None else float(value)


def _error_fields(exc: BaseException) -> dict[str, str]:
    from pnsa_cli.errors import PnsaError

    message = str(exc) or type(exc).__name__
    if not isinstance(exc, PnsaError):
        message = f"{type(exc).__name__}: {message}"
    return {"error": message, "error_type": type(exc).__name__}


def run_point(task: PointTask) -> PointResult:
    """Run one point (an ordinary run with task.run_folder or per-point figures, else in memory); every
    failure becomes a failed PointResult."""
    if task.run_folder or task.figures:
        return _run_point_folder(task)
    from pnsa_cli.pipeline import graph
    from pnsa_cli.pipeline.runner import Evaluation, default_cache, evaluate_spec
    from pnsa_cli.spec import parse

    t0 = time.perf_counter()
    ev = Evaluation()
    status, error = "complete", {}
    try:
        spec = parse(task.data)  # validated with the stages' checks in `prepare`; the pure parse suffices here
        cache_dir = Path(task.cache_dir) if task.cache_dir else default_cache(Path(task.out))
        evaluate_spec(spec, stages=graph.resolve_registry(task.registry), cache_dir=cache_dir, force=task.force, record=ev)
    except Exception as exc:  # noqa: BLE001 - a failed point is recorded, never raised
        status, error = "failed", _error_fields(exc)  # ev.keys ends with the key of the stage that failed
    verdict = ev.verdict()
    done = dict(ev.stage_cache)
    return PointResult(
        task.index,
        status,
        cached=status == "complete" and bool(done) and all(v == "hit" for v in done.values()),
        stage_cache=done,
        metrics=tuple(ev.metrics),
        checks=tuple(ev.checks),
        check_values=tuple(ev.check_values),
        verdict=verdict["status"] if verdict else None,
        seconds=time.perf_counter() - t0,
        keys=dict(ev.keys),
        stage_seconds={n: round(v, 6) for n, v in ev.stage_seconds.items()},
        **error,
    )


def _run_point_folder(task: PointTask) -> PointResult:
    """Run one point as an ordinary run (its own folder, manifest, report and cache entries)."""
    from pnsa_cli.pipeline import graph
    from pnsa_cli.pipeline.runner import run_spec
    from pnsa_cli.spec import parse

    t0 = time.perf_counter()
    try:
        spec = parse(task.data)  # validated with the stages' checks in `prepare`; the pure parse suffices here
        summary = run_spec(
            spec,
            Path(task.out),
            cache_dir=Path(task.cache_dir) if task.cache_dir else None,
            force=task.force,
            name=task.name,
            console=None,
            spec_source=task.spec_source,
            stages=graph.resolve_registry(task.registry),
            figures=task.figures,
            kind=task.kind,
            overrides=list(task.overrides),
            sweep={"id": task.sweep_id, "point": task.index} if task.sweep_id else None,
        )
    except Exception as exc:  # noqa: BLE001 - a failed point is recorded, never raised
        run_dir = None
        for note in getattr(exc, "__notes__", []):
            if note.startswith("run folder (status failed): "):
                run_dir = note.split(": ", 1)[1]
        error = _error_fields(exc)
        if run_dir is None:  # failed before the runner had a folder (or could not publish it)
            return PointResult(task.index, "failed", seconds=time.perf_counter() - t0, **error)
        return point_result(task.index, Path(run_dir), "failed", time.perf_counter() - t0, **error)
    return point_result(task.index, summary.run_dir, "complete", time.perf_counter() - t0)


def point_result(index: int, run_dir: Path, status: str, seconds: float, reused: bool = False, **error: Any) -> PointResult:
    """A point's result read from its run folder: metrics, checks and verdict of every stage that completed."""
    from pnsa_cli.errors import StoreError
    from pnsa_cli.tracking import runs

    try:
        manifest = runs.load_manifest(run_dir)
    except StoreError:
        return PointResult(index, status, run_id=run_dir.name, run_dir=str(run_dir), seconds=seconds, **error)
    stage_cache = {n: s["cache"] for n, s in manifest.get("stages", {}).items() if s.get("status") == "complete"}
    checks = runs.stage_checks(run_dir, manifest)
    verdict = runs.run_verdict(run_dir, manifest)
    return PointResult(
        index,
        status,
        run_id=run_dir.name,
        run_dir=str(run_dir),
        cached=status == "complete" and bool(stage_cache) and all(v == "hit" for v in stage_cache.values()),
        stage_cache=stage_cache,
        metrics=tuple(runs.stage_metrics(run_dir, manifest)),
        checks=tuple((c["stage"], c["check"], c["status"], c["message"]) for c in checks),
        check_values=tuple((c["stage"], c["check"], _float(c.get("value")), _float(c.get("limit"))) for c in checks),
        verdict=verdict["status"] if verdict else None,
        reused=reused,
        seconds=seconds,
        **error,
    )


def _lost(task: PointTask, exc: BaseException) -> PointResult:
    """A point whose worker died or was lost: failed, with the reason."""
    return PointResult(
        task.index, "failed", error=f"worker lost: {type(exc).__name__}: {exc}", error_type=type(exc).__name__
    )


class InProcessExecutor:
    """Points one after another in this process (one worker; the simplest to debug)."""

    kind = "in-process"

    def __init__(self) -> None:
        self.workers = 1

    def __enter__(self) -> InProcessExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def describe(self) -> dict[str, Any]:
        return {"kind": self.kind, "workers": 1}

    def run(self, tasks: Iterable[PointTask], window: int | None = None) -> Iterator[PointResult]:
        for task in tasks:  # one at a time: the next task is taken after the last result was handed back
            yield run_point(task)


_BLAS_SET_THREADS = (
    "openblas_set_num_threads",
    "openblas_set_num_threads64_",
    "scipy_openblas_set_num_threads",
    "scipy_openblas_set_num_threads64_",
)


def limit_blas_threads(n: int) -> list[str]:
    """Set the thread count of every OpenBLAS loaded in this process; return the libraries set.

    A forked worker has numpy and scipy loaded already, so OPENBLAS_NUM_THREADS would come too late;
    this calls each loaded OpenBLAS's own setter (what threadpoolctl does). Linux only (it reads the
    process's memory map); elsewhere it sets nothing and the BLAS default stays.
    """
    import ctypes

    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:  # a process's own memory map, not a project file
            paths = {line.split()[-1] for line in fh if "openblas" in line.lower() and line.rstrip().endswith(".so")}
    except OSError:
        return []
    done = []
    for path in sorted(paths):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for symbol in _BLAS_SET_THREADS:
            setter = getattr(lib, symbol, None)
            if setter is not None:
                setter(ctypes.c_int(n))
                done.append(os.path.basename(path))
                break
    return done


def _worker_init() -> None:
    # Ctrl-C reaches the whole process group: only the parent acts on it. SIGTERM (how the parent
    # stops workers) must simply end the worker, not raise the CLI's KeyboardInterrupt handler it
    # inherited by fork, which would print a traceback from an idle worker.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    limit_blas_threads(SWEEP_WORKER_BLAS_THREADS)


class ProcessPoolExecutor:
    """Points on a local pool of worker processes (concurrent.futures)."""

    kind = "process-pool"

    def __init__(self, workers: int):
        if workers < 1:
            raise ValueError(f"workers must be >= 1 (got {workers})")
        self.workers = workers
        methods = mp.get_all_start_methods()
        # fork: workers inherit the imported pipeline and start at once; created before the
        # progress bar's thread exists (see __enter__).
        self._context = mp.get_context("fork" if "fork" in methods else "spawn")
        self._pool: cf.ProcessPoolExecutor | None = None

    def describe(self) -> dict[str, Any]:
        return {"kind": self.kind, "workers": self.workers, "start_method": self._context.get_start_method()}

    def __enter__(self) -> ProcessPoolExecutor:
        import pnsa_cli.pipeline.runner  # noqa: F401 - imported before forking, so workers have it

        self._pool = cf.ProcessPoolExecutor(self.workers, mp_context=self._context, initializer=_worker_init)
        # Start every worker now (fork starts them all on the first submit), before any thread.
        for f in [self._pool.submit(os.getpid) for _ in range(self.workers)]:
            f.result()
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if self._pool is None:
            return
        if exc_type is None:
            self._pool.shutdown(wait=True)
        else:
            self.terminate()
        self._pool = None

    def terminate(self) -> None:
        """Cancel queued points and stop the workers now (Ctrl-C, error in the parent)."""
        pool = self._pool
        if pool is None:
            return
        pool.shutdown(wait=False, cancel_futures=True)
        # concurrent.futures has no public way to stop a running task; its processes are in _processes.
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            if proc.is_alive():
                proc.terminate()
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            proc.join(timeout=5)

    def run(self, tasks: Iterable[PointTask], window: int | None = None) -> Iterator[PointResult]:
        if self._pool is None:
            raise RuntimeError("use the executor as a context manager")
        pool = self._pool

        def result(fut: cf.Future) -> PointResult:
            try:
                return fut.result()
            except cf.process.BrokenProcessPool as exc:
                return _lost(futures[fut], exc)

        if window is None:
            futures = {pool.submit(run_point, t): t for t in tasks}
            for fut in cf.as_completed(futures):
                yield result(fut)
            return
        source = iter(tasks)
        futures = {}
        for task in itertools.islice(source, window):
            futures[pool.submit(run_point, task)] = task
        while futures:
            done, _ = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                yield result(fut)
                del futures[fut]
                for task in itertools.islice(source, 1):  # asked for only now, after the result was handed back
                    futures[pool.submit(run_point, task)] = task


class DaskExecutor:
    """Points on a Dask distributed cluster: an existing scheduler, or a LocalCluster started here.

    address   -- scheduler address such as tcp://host:8786; None starts a LocalCluster
    workers   -- LocalCluster workers (one thread each)
    processes -- LocalCluster workers as processes (True) or threads of this process (False)
    """

    kind = "dask"

    def __init__(self, address: str | None = None, workers: int = 2, processes: bool = True):
        if workers < 1:
            raise ValueError(f"workers must be >= 1 (got {workers})")
        self.address = address
        self.workers = workers
        self.processes = processes
        self._cluster: Any = None
        self._client: Any = None
        self._futures: list[Any] = []

    def describe(self) -> dict[str, Any]:
        if self.address:
            return {"kind": self.kind, "scheduler": self.address}
        return {"kind": self.kind, "scheduler": "local", "workers": self.workers, "processes": self.processes}

    def __enter__(self) -> DaskExecutor:
        import logging

        from distributed import Client, LocalCluster

        from pnsa_cli.errors import PnsaError

        try:
            if self.address:
                self._client = Client(self.address, timeout=f"{SWEEP_DASK_CONNECT_TIMEOUT_S}s")
            else:
                self._cluster = LocalCluster(
                    n_workers=self.workers,
                    threads_per_worker=1,
                    processes=self.processes,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                )
                self._client = Client(self._cluster, timeout=f"{SWEEP_DASK_CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError) as exc:
            self.__exit__(None)
            where = self.address or "a local cluster"
            raise PnsaError(f"cannot connect to the Dask scheduler at {where}: {exc}") from None
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if self._client is not None:
            if exc_type is not None and self._futures:
                self._client.cancel(self._futures)
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def run(self, tasks: Iterable[PointTask], window: int | None = None) -> Iterator[PointResult]:
        from distributed import as_completed

        if self._client is None:
            raise RuntimeError("use the executor as a context manager")
        client = self._client

        def key(t: PointTask) -> str:
            return f"pnsa-point-{t.index}-{os.getpid()}-{time.time_ns()}"

        if window is None:
            tasks = list(tasks)
            self._futures = client.map(run_point, tasks, pure=False, key=[key(t) for t in tasks])
        else:
            source = iter(tasks)
            tasks = list(itertools.islice(source, window))
            self._futures = [client.submit(run_point, t, pure=False, key=key(t)) for t in tasks]
        by_key = {f.key: t for f, t in zip(self._futures, tasks, strict=True)}
        running = as_completed(self._futures)
        for fut in running:
            try:
                yield fut.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker, lost connection: that point failed
                yield _lost(by_key[fut.key], exc)
            if window is not None:
                for task in itertools.islice(source, 1):  # asked for only now, after the result was handed back
                    new = client.submit(run_point, task, pure=False, key=key(task))
                    by_key[new.key] = task
                    self._futures.append(new)
                    running.add(new)


def make_executor(workers: int, scheduler: str | None = None, dask_processes: bool = True):
    """In-process for 1 worker, a process pool for more, Dask when a scheduler ("local" or an address) is given."""
    if scheduler is not None:
        return DaskExecutor(None if scheduler == "local" else scheduler, workers=workers, processes=dask_processes)
    if workers <= 1:
        return InProcessExecutor()
    return ProcessPoolExecutor(workers)
