"""Generated designs (issue 22): every valid design runs to exit 0 with a verdict, and its tables agree with an
independent recomputation.

The designs come from tests/generated/strategies.py (any serial robot, any task, any valid combination of spec
sections). Each is written to a folder and run by the real command line (`pnsa run`, in this process; a few
through a fresh interpreter), then its run folder is read back with pyarrow and judged against what the generator
knows and what its own Pinocchio model of the URDF text computes. Tolerances, and where they come from:

- u0 = pin.rnea(q, qd, qdd) on the table's own samples, to 1e-9 of the joint's largest |u0| (+1e-12 N m or N for
  a joint that carries nothing): both are the same recursive Newton-Euler in double precision on the same inputs
  (pnsa's continuous joints rebuilt with an angle coordinate, ours with Pinocchio's (cos, sin)), so they agree to
  ~1e-15; 1e-9 is far above rounding and far below any modelling difference (a 1 % mass change moves u0 by 1e-2).
- forward kinematics at the stops: within ROBOT_NIK_ACCEPT_POS [m] and ROBOT_NIK_ACCEPT_ANG [rad] of the target
  (pnsa_cli/tolerances.py: what the inverse kinematics promises), +1e-12 for the rounding of FK itself; joint-space
  waypoints held to 1e-12 (the window's nodes are fixed to the given values, the cubic between equal nodes with
  zero slopes is constant up to rounding); a joint at rest in a stop window has |qd| <= 1e-9 (rounding is ~1e-14).
- w = 0 exactly on unsprung joints (pnsa writes zeros); u = u0 - w to 4 eps of |u0| + |w| (one subtraction).
- metrics (mean |u_i|, C of (11)) against the weighted sums of the table's samples, to 1e-9 relative: the same
  samples and weights, summed in another order (~1e-15).
- copied values (limits.parquet: types, efforts, speeds, ranges, ratios) exactly as the URDF and the spec give them.
- a limit check may not pass while the table beside it shows the violation beyond the check's own tolerance
  (the tolerance each check states in its stage module: 1e-9 rad of joint range, 1e-6 of a velocity limit, ...).
- units by joint type: `assert_joint_units`, the one place that states the contract.

Two tiers. The fast tier (make test-fast) runs FAST_EXAMPLES small designs (<= 2 joints, codesign and spool) without
shrinking, so it stops at its first failure and prints that design (spec and URDF; the folder it keeps is named in
the message); make test adds two with the emulation and three through a fresh interpreter (marked slow). With PNSA_FUZZ_EXAMPLES=N (make
fuzz) the `fuzz`-marked tests run N designs of up to 7 joints through every stage combination and N/10 with
figures; they run every example, and fail with a table of the distinct failures and a kept design of each
(PNSA_FUZZ_SHRINK=1: hypothesis' own run instead, which stops at the first failure and shrinks it).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import shutil
import time
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
import yaml
from hypothesis import HealthCheck, Phase, assume, given, settings

from pnsa_cli import tolerances as tol
from tests.conftest import run_main, run_subprocess
from tests.generated.strategies import EE, Body, Design, Joint, PinModel, RobotDraw, designs

HERE = Path(__file__).resolve().parent
REGRESSIONS = HERE / "regressions"
FAST_EXAMPLES = 10  # ~2 s each (pnsa's co-design of 6 designs ~1.8 s, the recomputation ~0.4 s): ~20 s
FUZZ_EXAMPLES = int(os.environ.get("PNSA_FUZZ_EXAMPLES", "0") or 0)
# What the fuzz tier ran, for the summary line `make fuzz` prints (tests/generated/conftest.py).
TALLY: dict[str, list[float]] = {}

EPS = np.finfo(float).eps
RNEA_RTOL = 1e-9
RNEA_ATOL = 1e-12
JOINT_HOLD_ATOL = 1e-12
REST_SPEED_ATOL = 1e-9
FK_POS_TOL = tol.ROBOT_NIK_ACCEPT_POS + 1e-12
FK_ANG_TOL = tol.ROBOT_NIK_ACCEPT_ANG + 1e-12
METRIC_RTOL = 1e-9

common = dict(deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck), print_blob=False)
FAST = settings(max_examples=FAST_EXAMPLES, phases=(Phase.explicit, Phase.generate), **common)
fuzz = pytest.mark.fuzz


# ----------------------------------------------------------------------------------------------- running a design


@dataclass
class Outcome:
    code: int
    stdout: str
    stderr: str
    run_dirs: list[Path]
    runtime_warnings: list[str]


def run_cli(spec: Path, out: Path, *, figures: bool = False, fresh_process: bool = False) -> Outcome:
    """`pnsa run SPEC --out OUT -q [--no-figures]`: in this process (the real `main`), or in a fresh interpreter.
    RuntimeWarnings (NaN or inf arithmetic) raised while it runs in this process are collected, not shown."""
    args = ["run", spec, "--out", out, "-q", *([] if figures else ["--no-figures"])]
    caught: list[str] = []
    if fresh_process:
        r = run_subprocess(*args, timeout=600)
        caught = [line for line in r.stderr.splitlines() if "Warning:" in line]
    else:
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            r = run_main(*args)
        caught = [f"{w.category.__name__}: {w.message} ({Path(w.filename).name}:{w.lineno})" for w in seen
                  if issubclass(w.category, RuntimeWarning)]  # fmt: skip
    runs = sorted(p for p in out.glob("*") if p.is_dir() and not p.name.startswith("."))
    return Outcome(r.code, r.stdout, r.stderr, runs, caught)


class PnsaRunFailed(AssertionError):
    """A valid generated design did not end with exit 0."""


_KINDS: dict[str, type] = {}


def run_failed(outcome: Outcome) -> PnsaRunFailed:
    """The failure as an exception whose class names pnsa's message with its numbers and names left out, so
    hypothesis reports each distinct pnsa error as a distinct bug (it tells failures apart by exception type)."""
    lines = [line for line in outcome.stderr.splitlines() if line.strip() and "Warning" not in line and not line.startswith("  ")]
    first = lines[0] if lines else "(no message)"
    key = re.sub(r"'[^'\s]*'", "'…'", first)
    key = re.sub(r"[-+]?\d[\d.]*(e[-+]?\d+)?", "#", key)[:120]
    name = f"exit {outcome.code}: {key}"
    cls = _KINDS.setdefault(name, type(name, (PnsaRunFailed,), {}))
    return cls(f"pnsa run exited {outcome.code}:\n{outcome.stderr}")


# ----------------------------------------------------------------------------------------------- the URDF, read again


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    kind: str
    lower: float
    upper: float
    effort: float
    velocity: float


def chain_joints(urdf: str) -> list[UrdfJoint]:
    """The movable joints of a serial URDF from the root link to the tip (ElementTree only, nothing of pnsa)."""
    root = ET.fromstring(urdf)
    joints = root.findall("joint")
    by_parent = {j.find("parent").get("link"): j for j in joints}
    children = {j.find("child").get("link") for j in joints}
    link = next(lk.get("name") for lk in root.findall("link") if lk.get("name") not in children)
    out = []
    while link in by_parent:
        j = by_parent[link]
        if j.get("type") != "fixed":
            lim = j.find("limit")
            a = lim.attrib if lim is not None else {}
            lo, hi = (float(a.get("lower", "nan")), float(a.get("upper", "nan"))) if j.get("type") != "continuous" else (-math.inf, math.inf)
            out.append(UrdfJoint(j.get("name"), j.get("type"), lo, hi, float(a.get("effort", "inf")), float(a.get("velocity", "inf"))))
        link = j.find("child").get("link")
    return out


def per_joint_value(value, names: list[str], default: list[float]) -> np.ndarray:
    """A spec's per-joint field (a list in chain order or name -> value, the others default) as an array."""
    if isinstance(value, dict):
        return np.array([float(value.get(k, d)) for k, d in zip(names, default, strict=True)])
    return np.array(value, float)


# ----------------------------------------------------------------------------------------------- units: the one contract

UNIT_BY_TYPE = {
    "position": {"revolute": "rad", "continuous": "rad", "prismatic": "m"},
    "velocity": {"revolute": "rad/s", "continuous": "rad/s", "prismatic": "m/s"},
    "acceleration": {"revolute": "rad/s^2", "continuous": "rad/s^2", "prismatic": "m/s^2"},
    "effort": {"revolute": "Nm", "continuous": "Nm", "prismatic": "N"},
    "stiffness": {"revolute": "Nm/rad", "continuous": "Nm/rad", "prismatic": "N/m"},
}
# (stage, table) -> (how a row names its joint: a column, or "spec:<what>" for a one-joint table, {column: quantity})
JOINT_COLUMNS = {
    ("codesign", "trajectory"): ("joint", {"q": "position", "qd": "velocity", "qdd": "acceleration", "u0": "effort", "w": "effort", "u": "effort"}),
    ("codesign", "springs"): ("joint", {"q": "position", "w": "effort", "stiffness": "stiffness"}),
    ("codesign", "table2"): ("joint", {"mean_abs_u": "effort", "peak_speed": "velocity", "peak_abs_u": "effort"}),
    ("codesign", "limits"): ("joint", {"q_min": "position", "q_max": "position", "v_max": "velocity", "effort_max": "effort"}),
    ("codesign", "lambda_sweep"): ("joint", {"q": "position", "w": "effort", "stiffness": "stiffness"}),
    ("codesign", "constrained_spring"): ("spec:stiffness_constraint", {"q": "position", "w": "effort", "stiffness": "stiffness", "w_unconstrained": "effort"}),
    ("codesign", "stiffness_points"): ("spec:stiffness_constraint", {"q": "position", "k_min": "stiffness", "stiffness": "stiffness",
                                                                     "stiffness_unconstrained": "stiffness", "w": "effort"}),
    ("spool", "validation"): ("joint", {"q": "position", "target_torque": "effort", "realised_torque": "effort", "energy_torque": "effort"}),
    ("emulation", "schedule"): ("spec:emulation", {"q_joint": "position", "u0": "effort", "target_torque": "effort", "realised_torque": "effort",
                                                   "residual": "effort", "actuator_torque": "effort"}),
}  # fmt: skip


def assert_joint_units(path: Path, joint_of_row: pd.Series, types: dict, columns: dict[str, str]) -> None:
    """The unit contract of per-joint columns (issue 22, item 3), in one place.

    A column whose rows' joints all share one type carries that type's unit (UNIT_BY_TYPE) in its Parquet field
    metadata `unit` and in the schema metadata `pnsa.units`; in a table that mixes joint types, the schema
    metadata key `pnsa.joint_units` holds JSON {column: {joint: unit}} with every joint of the table.
    joint_of_row: the joint (number or name, as the table names it) of each row; types: joint -> URDF type.
    """
    schema = pq.read_schema(path)
    meta = schema.metadata or {}
    table_units = json.loads(meta.get(b"pnsa.units", b"{}"))
    joints = sorted(set(joint_of_row.tolist()), key=str)
    kinds = {UNIT_BY_TYPE["position"][types[j]] for j in joints}
    problems = []
    for col, quantity in columns.items():
        if col not in schema.names:
            continue
        want = {j: UNIT_BY_TYPE[quantity][types[j]] for j in joints}
        if len(kinds) == 1:
            unit = next(iter(want.values()))
            field = (schema.field(col).metadata or {}).get(b"unit", b"").decode()
            if field != unit or table_units.get(col) != unit:
                problems.append(f"{col}: field unit {field!r}, pnsa.units {table_units.get(col)!r}, want {unit!r} (joints {joints}: {types[joints[0]]})")
        else:
            per = json.loads(meta.get(b"pnsa.joint_units", b"{}")).get(col, {})
            got = {j: per.get(str(j)) for j in joints}
            if got != want:
                problems.append(f"{col}: pnsa.joint_units {got}, want {want}")
    assert not problems, f"{path.relative_to(path.parents[1])}: " + "; ".join(problems)


def assert_metric_units(metrics: pd.DataFrame, types_by_number: dict[int, str]) -> None:
    """metrics.parquet's unit of each per-joint metric (mean |u_i| of every design) is its joint's effort unit."""
    bad = []
    for row in metrics.itertuples():
        m = re.fullmatch(r"mean_abs_u(\d+)_.*", row.metric)
        if m:
            want = UNIT_BY_TYPE["effort"][types_by_number[int(m.group(1))]]
            if row.unit != want:
                bad.append(f"{row.metric} [{row.unit}], want [{want}]")
    kinds = set(types_by_number.values())
    if len(kinds) == 1:  # metrics over every joint carry the one type's unit
        want = UNIT_BY_TYPE["velocity"][kinds.pop()]
        bad += [f"{r.metric} [{r.unit}], want [{want}]" for r in metrics.itertuples() if r.metric.startswith("peak_speed_") and r.unit != want]
    assert not bad, "metrics.parquet: " + "; ".join(bad)


# ----------------------------------------------------------------------------------------------- the property


def _read(run_dir: Path, stage: str, table: str) -> pd.DataFrame:
    return pd.read_parquet(run_dir / stage / f"{table}.parquet")


def _rot_angle(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """The angle of Ra^T Rb [rad] as atan2(sin, cos): acos of the cosine alone resolves no angle below ~1.5e-8 rad
    (rounding of 1 - theta^2 / 2), which failed poses the IK meets to 1e-14 rad against FK_ANG_TOL."""
    E = Ra.T @ Rb
    s = 0.5 * math.hypot(E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1])
    return float(math.atan2(s, (np.trace(E) - 1.0) / 2.0))


def _target_rotation(pose: dict) -> np.ndarray:
    import pinocchio as pin

    if pose.get("rpy") is not None:
        return np.array(pin.rpy.rpyToMatrix(*map(float, pose["rpy"])))
    x, y, z, w = map(float, pose["quaternion"])
    return np.array(pin.Quaternion(w, x, y, z).normalized().toRotationMatrix())


def _joint_values(w: dict, names: list[str]) -> np.ndarray | None:
    j = w.get("joints")
    if j is None:
        return None
    return np.array([float(j[k]) for k in names]) if isinstance(j, dict) else np.array(j, float)


def _groups(tr: pd.DataFrame, n: int):
    """(design, trajectory, t (S,), {column: (S, n)}) of the trajectory table, samples in time order."""
    for (d, trj), g in tr.groupby(["design", "trajectory"], sort=False):
        g = g.sort_values(["joint", "t"], kind="stable")
        t = g[g.joint == 1].t.to_numpy()
        cols = {c: g[c].to_numpy().reshape(n, -1).T for c in ("q", "qd", "qdd", "u0", "w", "u", "u_motor", "w_motor", "weight")}
        yield d, trj, t, cols


def check_run(spec: dict, urdf: str, run_dir: Path) -> None:
    """Every property of a complete run of a valid design (module docstring): the numbers, then the units."""
    check_numbers(spec, urdf, run_dir)
    check_units(spec, urdf, run_dir)


def check_numbers(spec: dict, urdf: str, run_dir: Path) -> None:
    """The verdict, the copied limits, u0 against RNEA, the springs, the stops, the metrics and the limit checks."""
    manifest = json.loads((run_dir / "manifest.json").read_text())
    assert manifest["status"] == "complete", manifest.get("error")
    verdict = manifest["verdict"]
    assert verdict["status"] in ("feasible", "warnings", "infeasible"), verdict
    joints = chain_joints(urdf)
    names = [j.name for j in joints]
    n = len(joints)
    types_by_number = {i + 1: j.kind for i, j in enumerate(joints)}
    model = PinModel(urdf, spec["robot"].get("end_effector", "end_effector"))
    rb, cd, task = spec["robot"], spec["codesign"], spec["task"]
    springs = rb.get("springs", "all")
    sprung = np.array([springs == "all" or k in springs for k in names])

    # ---- the verdict is the checks' (every stage's checks.parquet)
    statuses = []
    for stage in manifest["stages"]:
        statuses += _read(run_dir, stage, "checks").status.tolist()
    want = "infeasible" if "fail" in statuses else "warnings" if "warn" in statuses else "feasible"
    assert verdict["status"] == want, f"manifest verdict {verdict['status']} but the checks say {want}"

    # ---- limits.parquet: what the URDF and the spec give, copied
    lim = _read(run_dir, "codesign", "limits").sort_values("joint")
    assert lim.joint.tolist() == list(range(1, n + 1)) and lim.name.tolist() == names
    assert lim.type.tolist() == [j.kind for j in joints]
    assert lim.sprung.tolist() == sprung.tolist()
    effort = [j.effort for j in joints]
    if rb.get("effort_limit", "urdf") != "urdf":
        effort = per_joint_value(rb["effort_limit"], names, effort)
    np.testing.assert_array_equal(lim.effort_max.to_numpy(), np.asarray(effort, float), "effort_max")
    v = rb.get("velocity_limit", "urdf")
    v_max = (np.array([j.velocity for j in joints]) if v == "urdf" else np.full(n, np.inf) if v == "none"
             else per_joint_value(v, names, [j.velocity for j in joints]))  # fmt: skip
    np.testing.assert_array_equal(lim.v_max.to_numpy(), v_max, "v_max")
    rng = cd.get("spring_range", "joint_limits")
    q_lo, q_hi = (np.array([j.lower for j in joints]), np.array([j.upper for j in joints])) if rng == "joint_limits" else np.array(rng, float).T
    np.testing.assert_array_equal(lim.q_min.to_numpy(), q_lo, "q_min")
    np.testing.assert_array_equal(lim.q_max.to_numpy(), q_hi, "q_max")
    ratio = per_joint_value(rb["transmission"], names, [1.0] * n) if rb.get("transmission") is not None else np.ones(n)
    np.testing.assert_array_equal(lim.transmission.to_numpy(), ratio, "transmission")

    # ---- trajectory.parquet: u0 is RNEA of its own q, qd, qdd; w = 0 unsprung; u = u0 - w; the stops held
    tr = _read(run_dir, "codesign", "trajectory")
    nodes = _read(run_dir, "codesign", "nodes")
    n_t, period = int(cd.get("time_intervals", tol.TRAJ_DEFAULT_NT)), float(task["period"])
    dt = period / n_t
    assert not tr[["t", "q", "qd", "qdd", "u0", "w", "u", "weight"]].isna().any().any(), "NaN in trajectory.parquet"
    metrics = pd.read_parquet(run_dir / "metrics.parquet")
    mvalue = {(r.stage, r.metric): r.value for r in metrics.itertuples()}
    held: dict[str, np.ndarray] = {}
    for d, trj, t, c in _groups(tr, n):
        ref = np.array([model.rnea(c["q"][s], c["qd"][s], c["qdd"][s]) for s in range(t.size)])
        err = np.abs(c["u0"] - ref)
        bound = RNEA_RTOL * np.max(np.abs(ref), axis=0) + RNEA_ATOL
        worst = int(np.argmax(np.max(err / bound, axis=0)))
        assert np.all(err <= bound), (f"{d}/{trj}: u0 differs from pin.rnea of the table's q, qd, qdd on joint {worst + 1} "
                                      f"({types_by_number[worst + 1]}) by {err[:, worst].max():.3g} (bound {bound[worst]:.3g})")  # fmt: skip
        unsprung = ~sprung if d != "none" else np.ones(n, bool)
        assert np.all(c["w"][:, unsprung] == 0.0), f"{d}/{trj}: w != 0 on unsprung joint(s) {np.flatnonzero(unsprung & np.any(c['w'] != 0, axis=0)) + 1}"
        assert np.all(np.abs(c["u"] - (c["u0"] - c["w"])) <= 4 * EPS * (np.abs(c["u0"]) + np.abs(c["w"]))), f"{d}/{trj}: u != u0 - w"
        np.testing.assert_allclose(c["u_motor"], c["u"] / ratio, rtol=4 * EPS, atol=0, err_msg=f"{d}/{trj}: u_motor != u / ratio")
        # metrics: mean |u_i| and C (11) are the table's weighted sums
        for i in range(n):
            got = mvalue.get(("codesign", f"mean_abs_u{i + 1}_{d}_{trj}"))
            if got is not None:
                assert got == pytest.approx(float(c["weight"][:, i] @ np.abs(c["u"][:, i])) / period, rel=METRIC_RTOL, abs=1e-300)
        got = mvalue.get(("codesign", f"cost_{d}_{trj}"))
        if got is not None:
            assert got == pytest.approx(0.5 * float(c["weight"][:, 0] @ np.sum(c["u"] ** 2, axis=1)), rel=METRIC_RTOL)
        # the stop windows: samples inside them, and the window's nodes from nodes.parquet
        X = nodes[(nodes.design == d) & (nodes.trajectory == trj) & (nodes.vector == "X")].sort_values(["joint", "index"])
        X = X.value.to_numpy().reshape(n, -1)
        if task.get("periodic", True):  # (2): the node at T is the node at 0, in value and slope
            assert np.all(np.abs(X[:, -2:] - X[:, :2]) <= JOINT_HOLD_ATOL * (1 + np.abs(X[:, :2]))), f"{d}/{trj}: not periodic"
        for w in task["waypoints"]:
            t1, t2 = map(float, w["t"])
            k1, k2 = round(t1 / dt), round(t2 / dt)
            qs = [X[:, 2 * k] for k in range(k1, k2 + 1)]
            inside = (t >= t1) & (t <= t2)
            qs += list(c["q"][inside])
            if w.get("stop", True):
                assert all(abs(X[i, 2 * k + 1]) <= REST_SPEED_ATOL for i in range(n) for k in range(k1, k2 + 1)), f"{d}/{trj}: moves at {w['name']}"
                assert np.all(np.abs(c["qd"][inside]) <= REST_SPEED_ATOL), f"{d}/{trj}: qd != 0 in the stop window {w['name']}"
            q_bar = held.setdefault(w["name"], qs[0])
            for q in qs:
                assert np.all(np.abs(q - q_bar) <= JOINT_HOLD_ATOL * (1 + np.abs(q_bar))), f"{d}/{trj}: {w['name']} not held ({q} vs {q_bar})"
            given_q = _joint_values(w, names)
            if given_q is not None:
                assert np.all(np.abs(q_bar - given_q) <= JOINT_HOLD_ATOL * (1 + np.abs(given_q))), f"{w['name']}: q {q_bar} != {given_q}"
            p, R = model.pose(q_bar)
            target = w.get("position") or (w.get("pose") or {}).get("position")
            if target is not None:
                dist = float(np.linalg.norm(p - np.array(target, float)))
                assert dist <= FK_POS_TOL, f"{d}/{trj}: FK at {w['name']} is {dist:.3g} m from its target"
            if w.get("pose"):
                ang = _rot_angle(R, _target_rotation(w["pose"]))
                assert ang <= FK_ANG_TOL, f"{d}/{trj}: FK at {w['name']} is {ang:.3g} rad from its target orientation"

    # ---- codesign checks re-derived from the tables beside them
    checks = {r.check: r for r in _read(run_dir, "codesign", "checks").itertuples()}
    opt = next(c for d, trj, _, c in _groups(tr, n) if (d, trj) == ("nonlinear", "optimal"))
    eff = lim.effort_max.to_numpy()
    use = np.where(np.isfinite(eff) & (eff > 0), np.max(np.abs(opt["u"]), axis=0) / np.where(eff > 0, eff, 1.0), 0.0)
    _judge(checks["effort_limit"], float(use.max()) > 1.0 + 4 * EPS, f"peak |u| / effort_max up to {use.max():.6g}")
    if np.isfinite(v_max).all():
        speed = np.max(np.abs(opt["qd"]), axis=0) / v_max
        assert "velocity_limit" in checks, "velocity limits given but no velocity_limit check"
        _judge(checks["velocity_limit"], float(speed.max()) > 1.0 + 1e-6, f"sampled peak |qd| / v_max up to {speed.max():.6g}")
    urdf_lo, urdf_hi = np.array([j.lower for j in joints]), np.array([j.upper for j in joints])
    beyond = np.max(np.maximum(opt["q"] - urdf_hi, urdf_lo - opt["q"]), axis=0)
    _judge(checks["joint_range"], float(beyond.max()) > 1e-9, f"q beyond the URDF range by up to {beyond.max():.3g}")
    if "stiffness_constraint" in cd:
        pts = _read(run_dir, "codesign", "stiffness_points")
        for kind, name in (("fixed", "stiffness_bounds"), ("co-optimised", "stiffness_bounds_cooptimised")):
            rows = pts[pts.trajectory == kind]
            if len(rows):
                margin = float(np.min(rows.stiffness - rows.k_min))
                _judge(checks[name], margin < -1e-9, f"stiffness - k_min down to {margin:.3g} in stiffness_points.parquet")

    if "spool" in manifest["stages"]:
        _check_spool(spec, run_dir, names, sprung)
    if "emulation" in manifest["stages"]:
        _check_emulation(spec, run_dir)
    springs_t = _read(run_dir, "codesign", "springs")
    assert set(springs_t.joint) <= set(np.flatnonzero(sprung) + 1), "springs.parquet has an unsprung joint"
    nan = springs_t[springs_t[["q", "w", "stiffness"]].isna().any(axis=1)]
    assert not len(nan), f"NaN in springs.parquet: {len(nan)} rows of design(s) {sorted(set(nan.design))}, joint(s) {sorted(set(nan.joint))}"


def check_units(spec: dict, urdf: str, run_dir: Path) -> None:
    """Units by joint type in every per-joint table and metric (today: rad and Nm for prismatic joints too, and
    limits.parquet's 'rad (m if prismatic)' on any robot; issue 22, item 3)."""
    joints = chain_joints(urdf)
    types_by_number = {i + 1: j.kind for i, j in enumerate(joints)}
    types_by_name = {j.name: j.kind for j in joints}
    cd = spec["codesign"]
    metrics = pd.read_parquet(run_dir / "metrics.parquet")
    for (stage, table), (key, columns) in JOINT_COLUMNS.items():
        path = run_dir / stage / f"{table}.parquet"
        if not path.is_file():
            continue
        frame = pd.read_parquet(path)
        if not len(frame):
            continue
        if key == "joint":
            by = types_by_number if stage == "codesign" else types_by_name
            joint_of_row = frame.joint
        elif key == "spec:stiffness_constraint":
            by, joint_of_row = types_by_number, pd.Series([int(cd["stiffness_constraint"]["joint"])] * len(frame))
        else:
            by, joint_of_row = types_by_name, pd.Series([spec["emulation"]["joint"]] * len(frame))
        assert_joint_units(path, joint_of_row, by, columns)
    assert_metric_units(metrics[metrics.stage == "codesign"], types_by_number)


def _judge(check, violated: bool, what: str) -> None:
    """A check may not pass while the table beside it shows the violation."""
    if violated:
        assert check.status != "pass", f"check {check.check} passes, but the table shows {what}: {check.message}"


def _check_spool(spec: dict, run_dir: Path, names: list[str], sprung: np.ndarray) -> None:
    checks = {r.check: r for r in _read(run_dir, "spool", "checks").itertuples()}
    prof, val = _read(run_dir, "spool", "profiles"), _read(run_dir, "spool", "validation")
    sprung_names = [k for k, s in zip(names, sprung, strict=True) if s]
    # one pair per sprung joint, but for a joint whose pair cannot be made (spool_realisable fails and names it): that
    # joint has no row in any spool table, as nothing of its spools exists, and the others' rows are complete
    made = sorted(set(prof.joint))
    missing = [k for k in sprung_names if k not in made]
    assert set(made) <= set(sprung_names), f"spool/profiles.parquet: joints {sorted(set(made) - set(sprung_names))} are not sprung"
    if missing:
        c = checks.get("spool_realisable")
        assert c is not None and c.status == "fail", f"spool/profiles.parquet: no pair for {missing}, yet no spool_realisable check fails"
        assert c.value == len(missing) and all(f"{k} (" in c.message for k in missing), f"spool_realisable does not name {missing}: {c.message}"
    else:
        assert "spool_realisable" not in checks, checks.get("spool_realisable")
    for table in ("outlines", "validation", "friction"):
        path = run_dir / "spool" / f"{table}.parquet"
        if path.is_file():
            joints = sorted(set(pd.read_parquet(path).joint))
            assert joints == made, f"spool/{table}.parquet has joints {joints}, profiles.parquet {made}"
    settings = dict(zip(sprung_names, spec["spool"]["joints"], strict=True))
    if not made:  # no pair to judge: no check may judge one
        assert not set(checks) - {"spool_realisable"}, f"spool checks without a pair: {sorted(checks)}"
        return
    worst = 0.0
    for k in made:
        r = prof[prof.joint == k]
        worst = max(worst, float(np.max(np.hypot(r.x, r.y))) / float(settings[k]["max_radius"]))
    _judge(checks["max_radius"], worst > 1.0 + 1e-9, f"a spool contact curve at {worst:.4g} x its max_radius in profiles.parquet")
    errors = []
    for k in made:
        r = val[val.joint == k]
        errors.append(float(np.max(np.abs(r.realised_torque - r.target_torque)) / np.max(np.abs(r.target_torque))))
    limit = float(spec.get("limits", {}).get("spool_torque_error", 0.01))
    _judge(checks["torque_error"], max(errors) > limit, f"forward-check torque error {max(errors):.4g} of the peak in validation.parquet")


def _check_emulation(spec: dict, run_dir: Path) -> None:
    checks = {r.check: r for r in _read(run_dir, "emulation", "checks").itertuples()}
    sched = _read(run_dir, "emulation", "schedule")
    if "emulation_realisable" in checks:  # the co-designed spring rules the emulation out: no table may look complete
        assert checks["emulation_realisable"].status == "fail", checks["emulation_realisable"]
        assert set(checks) == {"emulation_realisable"}, f"checks of an emulation that does not exist: {sorted(checks)}"
        rows = {t: len(_read(run_dir, "emulation", t)) for t in ("schedule", "nodes", "comparison")}
        assert not any(rows.values()), f"emulation tables with rows though it is not realisable: {rows}"
        return
    limits = spec.get("limits", {})
    rtol = tol.EMU_LIMIT_RTOL
    for name, key, column in (("slider_force_limit", "slider_force", "slider_force"), ("slider_speed_limit", "slider_speed", "slider_speed"),
                              ("drive_power_limit", "drive_power", "slider_power_electrical")):  # fmt: skip
        if key not in limits:
            continue
        peak = float(np.max(sched[column] if column == "slider_power_electrical" else np.abs(sched[column])))
        _judge(checks[name], peak > float(limits[key]) * (1 + rtol), f"peak |{column}| {peak:.4g} against {limits[key]:.4g} in schedule.parquet")
    emu = sched[sched.schedule == "emulation"]
    res = float(np.max(np.abs(emu.residual)))
    tolerance = float(spec["emulation"].get("tolerance", 0.01))
    _judge(checks["emulation_residual"], res > tolerance, f"|residual| up to {res:.4g} Nm against {tolerance:g} in schedule.parquet")


# ----------------------------------------------------------------------------------------------- the tests


def _one(design, tmp: Path, *, figures: bool = False, fresh_process: bool = False, tally: str | None = None) -> None:
    if tmp.exists():
        shutil.rmtree(tmp)
    spec_path = design.write(tmp / "design")
    t0 = time.perf_counter()
    outcome = run_cli(spec_path, tmp / "runs", figures=figures, fresh_process=fresh_process)
    if tally is not None:
        TALLY.setdefault(tally, []).append(time.perf_counter() - t0)
    try:
        if outcome.code != 0:
            raise run_failed(outcome)
        assert len(outcome.run_dirs) == 1, outcome.run_dirs
        try:
            check_run(design.spec, design.urdf, outcome.run_dirs[0])
        except AssertionError:
            raise
        except Exception as exc:  # a table or check the property needs is missing or malformed
            raise AssertionError(f"reading the run back raised {type(exc).__name__}: {exc}") from exc
        assert not outcome.runtime_warnings, "NaN or inf arithmetic while running: " + "; ".join(sorted(set(outcome.runtime_warnings)))
    except AssertionError as exc:  # keep the design (spec.yaml, robot.urdf) where the message says
        kept = tmp.parent / "failed" / f"{len(list((tmp.parent / 'failed').glob('*'))) if (tmp.parent / 'failed').exists() else 0:03d}"
        shutil.copytree(tmp / "design", kept)
        exc.add_note(f"design kept in {kept}")
        raise


@contextlib.contextmanager
def _scratch(tmp_path_factory, name: str):
    folder = tmp_path_factory.mktemp(name)
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def test_generated_designs(tmp_path_factory):
    """The fast tier: FAST_EXAMPLES small designs (1-2 joints, 2-4 waypoints), codesign alone or with the spool."""
    with _scratch(tmp_path_factory, "designs") as root:

        @FAST
        @given(designs(max_joints=2, max_waypoints=4, stage_sets=(("codesign",), ("codesign", "spool")), co_optimise=False))
        def prop(design):
            _one(design, root / "d", tally="fast")

        prop()


@pytest.mark.slow
def test_generated_emulation_designs(tmp_path_factory):
    """The fast tier's emulation: two small designs with the paper PNSA or one around it (2-5 s each)."""
    with _scratch(tmp_path_factory, "emulation") as root:

        @settings(max_examples=2, phases=(Phase.generate,), **common)
        @given(designs(max_joints=2, max_waypoints=3, stage_sets=(("codesign", "emulation"),), co_optimise=False))
        def prop(design):
            _one(design, root / "d", tally="fast")

        prop()


@pytest.mark.slow
def test_generated_designs_through_a_fresh_interpreter(tmp_path_factory):
    """The real entry point (python -m pnsa_cli.cli) and its exit code, on a few codesign-only designs."""
    with _scratch(tmp_path_factory, "cli") as root:

        @settings(max_examples=3, phases=(Phase.generate,), **common)
        @given(designs(max_joints=2, max_waypoints=3, stage_sets=(("codesign",),), co_optimise=False))
        def prop(design):
            _one(design, root / "d", fresh_process=True)

        prop()


def test_pose_targets_on_robots_that_cannot_orient_freely(tmp_path_factory):
    """Issue 22, item 7: a pose that a robot of fewer than 6 motions reaches (the forward kinematics of a configuration
    within its limits) is a valid waypoint; today pnsa refuses any pose on such a robot ("give a position target")."""
    with _scratch(tmp_path_factory, "pose") as root:

        @settings(max_examples=4, phases=(Phase.generate,), **common)
        @given(designs(max_joints=4, max_waypoints=3, stage_sets=(("codesign",),), co_optimise=False, pose_any_rank=True))
        def prop(design):
            assume(any("pose" in w for w in design.spec["task"]["waypoints"]))
            _one(design, root / "d")

        prop()


def _survey(strategy, examples: int, root: Path, tally: str, figures: bool = False) -> None:
    """make fuzz: run every example (never stop at the first failure), tell the failures apart (pnsa's message, or
    the property that failed, numbers left out), keep the first design of each kind, and fail with the table of kinds.
    PNSA_FUZZ_SHRINK=1 instead lets hypothesis stop at the first failure and shrink it to a minimal design."""
    if os.environ.get("PNSA_FUZZ_SHRINK"):
        @settings(max_examples=examples, **common)
        @given(strategy)
        def shrunk(design):
            _one(design, root / "d", tally=tally, figures=figures)

        shrunk()
        return
    kinds: dict[str, list] = {}

    @settings(max_examples=examples, phases=(Phase.generate,), **common)
    @given(strategy)
    def prop(design):
        try:
            _one(design, root / "d", tally=tally, figures=figures)
        except AssertionError as exc:
            if isinstance(exc, PnsaRunFailed):
                kind = type(exc).__name__
            else:
                kind = "property: " + re.sub(r"[-+]?\d[\d.]*(e[-+]?\d+)?", "#", str(exc).splitlines()[0])[:110]
            kept = next((n for n in getattr(exc, "__notes__", []) if n.startswith("design kept in")), "")
            kinds.setdefault(kind, [0, kept, design.summary()])[0] += 1

    prop()
    assert not kinds, f"{sum(k[0] for k in kinds.values())} of {len(TALLY.get(tally, []))} designs failed, {len(kinds)} kinds:\n" + "\n".join(
        f"{n:4d} x {kind}\n       first: {summary}; {kept}" for kind, (n, kept, summary) in sorted(kinds.items(), key=lambda kv: -kv[1][0]))


@fuzz
@pytest.mark.timeout(0)
def test_fuzz_generated_designs(tmp_path_factory):
    """make fuzz: PNSA_FUZZ_EXAMPLES designs of up to 7 joints and 5 waypoints, every stage combination."""
    _survey(designs(), FUZZ_EXAMPLES, tmp_path_factory.mktemp("fuzz"), "fuzz")


@fuzz
@pytest.mark.timeout(0)
def test_fuzz_generated_designs_with_figures(tmp_path_factory):
    """make fuzz: a tenth as many designs again, with every figure drawn (a figure module may not fail on any robot)."""
    _survey(designs(max_joints=5, co_optimise=False), max(FUZZ_EXAMPLES // 10, 1), tmp_path_factory.mktemp("figures"), "figures", figures=True)


# ----------------------------------------------------------------------------------------------- shrunk failures

VALID_REGRESSIONS = sorted(p.parent.name for p in REGRESSIONS.glob("*/spec.yaml") if not p.parent.name.startswith("invalid-"))


@pytest.mark.parametrize("name", VALID_REGRESSIONS)
def test_regression(name, tmp_path):
    """Each shrunk failure of a valid design (tests/generated/regressions/<name>/README.md says what it was)."""
    folder = REGRESSIONS / name
    spec = yaml.safe_load((folder / "spec.yaml").read_text())
    urdf = (folder / "robot.urdf").read_text()
    shutil.copytree(folder, tmp_path / "design")
    outcome = run_cli(tmp_path / "design" / "spec.yaml", tmp_path / "runs")
    assert outcome.code == 0, outcome.stderr
    assert len(outcome.run_dirs) == 1
    check_run(spec, urdf, outcome.run_dirs[0])
    assert not outcome.runtime_warnings, outcome.runtime_warnings


def known_design() -> Design:
    """A two-link pitch-pitch arm (0.4 m and 0.3 m box links) through a joint-space rest, a Cartesian stop and back,
    springs on the shoulder only: a design the property must pass on today's pnsa."""
    bodies = (Body("base_link"), Body("link1", 1.0, (0.2, 0.0, 0.0), (0.0, 0.0, 0.0), (0.4, 0.05, 0.05)),
              Body("link2", 0.5, (0.15, 0.0, 0.0), (0.3, 0.1, 0.2), (0.3, 0.04, 0.04), True), Body(EE))
    joints = (Joint("shoulder", "revolute", "base_link", "link1", axis=(0.0, 1.0, 0.0), lower=-1.5, upper=1.5, effort=50.0, velocity=10.0),
              Joint("elbow", "revolute", "link1", "link2", xyz=(0.4, 0.0, 0.0), axis=(0.0, 1.0, 0.0), lower=-2.0, upper=2.0, effort=20.0, velocity=10.0),
              Joint("tool", "fixed", "link2", EE, xyz=(0.3, 0.0, 0.0)))  # fmt: skip
    robot = RobotDraw(bodies, joints, (0, 1, 2, 3))
    p, _ = PinModel(robot.urdf()).pose([0.8, -0.3])
    spec = {
        "name": "known", "robot": {"urdf": "robot.urdf", "end_effector": EE, "springs": ["shoulder"]},
        "task": {"period": 2.0, "periodic": True, "waypoints": [
            {"name": "p1", "t": [0.0, 0.5], "joints": [0.2, 0.5]},
            {"name": "p2", "t": [1.0, 1.5], "position": [float(x) for x in p]},
            {"name": "p3", "t": [2.0, 2.0], "joints": [0.2, 0.5]}]},
        "codesign": {"time_intervals": 8, "gauss_points": 2, "spring_intervals": 3, "max_iterations": 20, "lambda_sweep": [0.2]},
    }  # fmt: skip
    return Design(robot, spec)


def test_a_known_design_passes_and_the_property_can_fail(tmp_path):
    """The property passes on a design pnsa handles today, and is not vacuous: the same run judged against a URDF whose
    forearm is 1 % heavier fails on u0, against a Cartesian target moved by 1 mm fails at the stop, against a joint
    waypoint moved by 1 mrad fails at the stop, and against an effort limit below the peak torque fails the check."""
    design = known_design()
    outcome = run_cli(design.write(tmp_path / "design"), tmp_path / "runs")
    assert outcome.code == 0, outcome.stderr
    run_dir = outcome.run_dirs[0]
    check_numbers(design.spec, design.urdf, run_dir)  # its units: test_generated_designs (limits.parquet fails them today)
    heavier = design.robot.with_body("link2", mass=0.505)
    with pytest.raises(AssertionError, match="u0 differs from pin.rnea"):
        check_numbers(design.spec, heavier.urdf(), run_dir)
    moved = json.loads(json.dumps(design.spec))
    moved["task"]["waypoints"][1]["position"][0] += 1e-3
    with pytest.raises(AssertionError, match="m from its target"):
        check_numbers(moved, design.urdf, run_dir)
    moved = json.loads(json.dumps(design.spec))
    moved["task"]["waypoints"][0]["joints"][1] += 1e-3
    with pytest.raises(AssertionError, match="p1: q .* != "):
        check_numbers(moved, design.urdf, run_dir)
    checks = _read(run_dir, "codesign", "checks")
    assert checks.set_index("check").status["effort_limit"] == "pass"
    with pytest.raises(AssertionError, match="check effort_limit passes, but the table shows"):
        _judge(next(checks[checks.check == "effort_limit"].itertuples()), True, "a violation")
