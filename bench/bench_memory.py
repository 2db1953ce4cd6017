"""Issue 16, target 4: peak memory (RSS) of both paper runs and of a 64-point sweep, and whether a sweep's grows.

Every command runs in a child process of this script, on a fresh temp runs folder: a fresh interpreter that runs
pnsa's CLI in-process (pnsa_cli.cli.main, what the `pnsa` console script calls) with the command's arguments
and then prints resource.getrusage:
  RUSAGE_SELF.ru_maxrss      the pnsa process's own peak RSS: a run; a sweep's parent (at one worker the points
                             run in it too)
  RUSAGE_CHILDREN.ru_maxrss  the largest peak among the processes it started that have ended and been waited
                             for: a 2-worker sweep's pool workers (joined when the pool shuts down). The only
                             other children are the two `git` calls per run (runs.environment), whose figure
                             is that of the process they were forked from (the kernel keeps the high-water mark
                             across the exec): for a run or a 1-worker sweep the pnsa process's RSS at that
                             moment, for a 2-worker sweep a worker's. So the figure means something only for
                             the 2-worker sweeps: the workers' peak.
This script takes os.wait4's ru_maxrss of the child as well (the largest of the child and its descendants, over
the child's whole life) as a cross-check: it is the larger of the two above plus what the interpreter's shutdown
adds after the child printed them (a few MiB at most). getrusage, not /usr/bin/time -v (which reports the same
kernel figure, for the whole command only). Linux gives ru_maxrss in KiB; the JSON has MiB. RSS counts shared
pages: a worker forked from the sweep's parent counts the parent's heap from the start (copy-on-write) and the
libraries' file pages as it touches them.

Measured:
  pnsa run specs/paper/braun2018-pnsa.yaml --out <fresh> --quiet        (the default: with figures)
  pnsa run specs/paper/schmit2012-arm.yaml --out <fresh> --quiet
  pnsa sweep specs/sweeps/pnsa-analytic.yaml --grid actuator.cam.k_c=16000:30000:N --workers W --out <fresh>
      --quiet, for N = 8 and 64 points and W = 1 and 2 workers (this tree's defaults: no per-point figures)
Target (issue 16): "nothing holds more than one point's tables in memory at a time", so a sweep's peaks do not
grow with its points: reported as peak(64) - peak(8), in total and per extra point, for the parent and the
workers.

`--quick` (a check that the script works, not a measurement): sweeps of 2 and 4 points; the paper runs as they
are. The JSON then says "quick": true.

Writes bench/results/memory.json.  Run: .venv/bin/python bench/bench_memory.py [--quick]
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bench" / "results" / "memory.json"
QUICK = "--quick" in sys.argv[1:]
SWEEP_SPEC = "specs/sweeps/pnsa-analytic.yaml"
POINTS = (2, 4) if QUICK else (8, 64)  # the small and the large sweep
WORKERS = (1, 2)
TIMEOUT_S = 3600.0
GROWTH_TOLERANCE_MIB = 20.0  # a larger peak for the large sweep than this counts as growth (allocator noise is less)

# The child: pnsa's CLI in-process with ARGS, then its own and its children's peak RSS as one JSON line.
CHILD = r"""
import json, resource, sys, time
t0 = time.perf_counter()
sys.argv = ["pnsa", *ARGS]
import pnsa_cli.cli
pnsa_cli.cli.main()
print(json.dumps({
    "seconds": time.perf_counter() - t0,
    "self_maxrss_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
    "children_maxrss_kib": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss,
}))
"""


def mib(kib: int) -> float:
    return round(kib / 1024, 1)


def measure(args: list[str]) -> dict:
    """Run `pnsa ARGS --out <fresh temp folder> --quiet` in a child process; its peak RSS figures."""
    with tempfile.TemporaryDirectory() as tmp, tempfile.TemporaryFile("w+") as log:
        full = [*args, "--out", tmp, "--quiet"]
        code = f"ARGS = {full!r}\n" + CHILD
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
        proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
        try:
            # wait4, not proc.wait(): it also returns the child's resource usage
            _, status, usage = os.wait4(proc.pid, 0)
        except BaseException:
            proc.kill()
            proc.wait()
            raise
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait for it again
        log.seek(0)
        text = log.read()
        if proc.returncode != 0:
            raise RuntimeError(f"pnsa {' '.join(args)} exited {proc.returncode}:\n{text[-4000:]}")
        got = json.loads(text.strip().splitlines()[-1])
    return {
        "command": "pnsa " + " ".join([*args, "--out", "<fresh>", "--quiet"]),
        "seconds": round(got["seconds"], 2),
        "peak_rss_mib": mib(got["self_maxrss_kib"]),  # the pnsa process itself (a sweep's parent)
        "children_peak_rss_mib": mib(got["children_maxrss_kib"]),  # its largest child: a 2-worker sweep's worker
        "wait4_peak_rss_mib": mib(usage.ru_maxrss),  # cross-check: max of the two above
    }


def sweep_args(points: int, workers: int) -> list[str]:
    return ["sweep", SWEEP_SPEC, "--grid", f"actuator.cam.k_c=16000:30000:{points}", "--workers", str(workers)]


def main() -> None:
    t0 = time.perf_counter()
    result: dict = {
        "quick": QUICK,
        **({"note": "--quick: sweeps of 2 and 4 points: a check that the script runs, not a measurement"} if QUICK else {}),
        "method": "resource.getrusage in the child process that runs pnsa's CLI (RUSAGE_SELF: pnsa's process, a sweep's "
        "parent; RUSAGE_CHILDREN: its largest waited-for child, meaningful for the 2-worker sweeps only: the pool "
        "workers; elsewhere it is git, whose figure is the RSS of the process that forked it) and os.wait4 of the "
        "child from the bench (cross-check, includes the child's interpreter shutdown); ru_maxrss, KiB -> MiB. "
        "RSS counts shared pages: a forked worker's counts the parent's heap from the start, the libraries' pages as "
        "it touches them.",
        "cpu_count": os.cpu_count(),
        "runs": {},
        "sweeps": {},
    }
    for spec in ("specs/paper/braun2018-pnsa.yaml", "specs/paper/schmit2012-arm.yaml"):
        r = result["runs"][spec] = measure(["run", spec])
        print(f"  pnsa run {spec}: peak RSS {r['peak_rss_mib']:.0f} MiB ({r['seconds']:.1f} s)", flush=True)
    for workers in WORKERS:
        for points in POINTS:
            r = result["sweeps"][f"{points}_points_{workers}_workers"] = {"points": points, "workers": workers, **measure(sweep_args(points, workers))}
            worker_text = f", workers {r['children_peak_rss_mib']:.0f} MiB" if workers > 1 else ""
            print(f"  sweep, {points} points, {workers} worker(s): parent peak RSS {r['peak_rss_mib']:.0f} MiB{worker_text} "
                  f"({r['seconds']:.1f} s)", flush=True)
    small, large = POINTS
    growth = {}
    for workers in WORKERS:
        a, b = result["sweeps"][f"{small}_points_{workers}_workers"], result["sweeps"][f"{large}_points_{workers}_workers"]
        row = {"parent_mib": round(b["peak_rss_mib"] - a["peak_rss_mib"], 1)}
        if workers > 1:
            row["workers_mib"] = round(b["children_peak_rss_mib"] - a["children_peak_rss_mib"], 1)
        row.update({f"{k}_per_extra_point": round(v / (large - small), 3) for k, v in list(row.items())})
        row["grows"] = any(v > GROWTH_TOLERANCE_MIB for k, v in row.items() if not k.endswith("_per_extra_point"))
        growth[f"{workers}_workers"] = row
    result["sweep_growth"] = {
        "note": f"peak RSS of the {large}-point sweep minus that of the {small}-point one (MiB), at each worker count; "
        f"'grows' when a difference exceeds {GROWTH_TOLERANCE_MIB} MiB. Target (issue 16): no point holds another's "
        "tables, so no growth with the number of points.",
        "small_points": small,
        "large_points": large,
        **growth,
        "meets_target": not any(g["grows"] for g in growth.values()),
    }
    result["seconds"] = round(time.perf_counter() - t0, 1)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    g = result["sweep_growth"]
    print(
        f"peak RSS: braun2018 run {result['runs']['specs/paper/braun2018-pnsa.yaml']['peak_rss_mib']:.0f} MiB, schmit2012 run "
        f"{result['runs']['specs/paper/schmit2012-arm.yaml']['peak_rss_mib']:.0f} MiB; sweep {small} -> {large} points: "
        f"parent {g['1_workers']['parent_mib']:+.1f} MiB at 1 worker, parent {g['2_workers']['parent_mib']:+.1f} / workers "
        f"{g['2_workers']['workers_mib']:+.1f} MiB at 2 ({'grows' if not g['meets_target'] else 'no growth'}) "
        f"-> {OUT.relative_to(ROOT)}{' (--quick)' if QUICK else ''}"
    )


if __name__ == "__main__":
    main()
