"""Hypothesis strategies of valid pnsa designs (issue 22): any serial robot, any task, any valid spec combination.

A design is drawn in two layers. `robots()` draws a serial URDF: 1-7 movable joints (revolute, continuous,
prismatic) about any axis, fixed joints and brackets sprinkled in, and an `end_effector` frame on the last link.
`designs()` draws, on such a robot, a task, the springs, the codesign section and optionally the spool and
emulation sections and the limits, and returns a `Design` whose `write(folder)` puts spec.yaml and robot.urdf there.

Everything is valid by construction, so pnsa must run every design to exit 0:
- every link's inertia is a uniform solid box's about its centre of mass, turned by a random rotation
  (positive definite, each principal moment below the sum of the other two);
- every Cartesian or pose target is the forward kinematics of a configuration inside the joint limits (on the
  generator's own Pinocchio model of the URDF text, `PinModel`), so it is reachable; pose targets only on
  robots whose end effector can take any orientation (6 x n frame Jacobian of rank 6);
- window edges are node times k T / N_t, with at least one interval between two windows;
- every URDF (and spec) velocity limit is at least 1.5 times what the largest move between two consecutive
  windows needs under pnsa's own feasibility rule (move / (gap - 2 dt / 3), stages/codesign._speed_needed), for
  any solution the inverse kinematics may pick within the joint (spring) range;
- a spring range narrower than the joint limits is drawn only when every waypoint is given in joint space (its
  joint values are known), a continuous joint's range spans every angle the nearest-turn IK rule can reach.

The numbers are kept small so one design runs in about a second (N_t 4-8, N 2-4, 2-3 Gauss points, 15-40 SQP
iterations, reduced spool and emulation grids).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml
from hypothesis import strategies as st

KINDS = ("revolute", "continuous", "prismatic")
EE = "end_effector"
# The paper PNSA (specs/examples/pnsa-programmable-spring.yaml, Braun 2018 Figs. 5-6 with the calibrated a, e).
PAPER_ACTUATOR = {
    "leaf": {"L0": 0.077, "E": 200.0e9, "I": 11.6e-12},
    "extension_spring": {"k_e": 1360.0, "F_e0": 70.0},
    "cam": {"R": 0.016, "r": 0.006, "k_c": 21900.0},
    "a": 0.0873,
    "e": 0.425,
}


def fmt(x: float) -> str:
    """The shortest text that reads back as the same double (nan, inf as urdfdom's stream reads them)."""
    return repr(float(x))


def vec(v) -> str:
    return " ".join(fmt(x) for x in v)


def rpy_matrix(rpy) -> np.ndarray:
    return np.array(pin.rpy.rpyToMatrix(*map(float, rpy)))


# ----------------------------------------------------------------------------------------------- the URDF


@dataclass(frozen=True)
class Body:
    """A link. mass 0 writes no <inertial> (a massless frame). The inertia is a solid box of side lengths
    `box` about its centre of mass `com`, with principal axes turned by `rpy`: written either as the diagonal
    in a turned <origin rpy> (rotated False) or as the full tensor R D R^T in the link's axes (rotated True).
    `inertia` replaces the six numbers written (mutations only)."""

    name: str
    mass: float = 0.0
    com: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    box: tuple = (0.1, 0.1, 0.1)
    rotated: bool = False
    inertia: tuple | None = None  # ixx, ixy, ixz, iyy, iyz, izz as written

    def principal(self) -> np.ndarray:
        a, b, c = self.box
        m = self.mass
        return np.array([m * (b * b + c * c), m * (a * a + c * c), m * (a * a + b * b)]) / 12.0

    def written(self) -> tuple[tuple, tuple]:
        """(origin rpy, (ixx, ixy, ixz, iyy, iyz, izz)) as the URDF has them."""
        if self.inertia is not None:
            return (self.rpy if not self.rotated else (0.0, 0.0, 0.0)), self.inertia
        D = np.diag(self.principal())
        if self.rotated:
            R = rpy_matrix(self.rpy)
            I = R @ D @ R.T
            return (0.0, 0.0, 0.0), (I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2])
        return self.rpy, (D[0, 0], 0.0, 0.0, D[1, 1], 0.0, D[2, 2])

    def xml(self) -> str:
        if self.mass == 0.0 and self.inertia is None:
            return f'  <link name="{self.name}"/>\n'
        rpy, (ixx, ixy, ixz, iyy, iyz, izz) = self.written()
        return (
            f'  <link name="{self.name}">\n    <inertial>\n'
            f'      <origin xyz="{vec(self.com)}" rpy="{vec(rpy)}"/>\n      <mass value="{fmt(self.mass)}"/>\n'
            f'      <inertia ixx="{fmt(ixx)}" ixy="{fmt(ixy)}" ixz="{fmt(ixz)}" iyy="{fmt(iyy)}" iyz="{fmt(iyz)}" izz="{fmt(izz)}"/>\n'
            "    </inertial>\n  </link>\n"
        )


@dataclass(frozen=True)
class Joint:
    """A URDF joint. lower/upper None: no range in <limit> (continuous). limit False: no <limit> at all
    (mutations); mimic: the name of the joint it mimics (mutations)."""

    name: str
    kind: str  # revolute | continuous | prismatic | fixed (| floating, planar in mutations)
    parent: str
    child: str
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 1.0)
    lower: float | None = None
    upper: float | None = None
    effort: float = 100.0
    velocity: float = 10.0
    limit: bool = True
    mimic: str | None = None

    @property
    def movable(self) -> bool:
        return self.kind in KINDS

    def xml(self) -> str:
        out = [f'  <joint name="{self.name}" type="{self.kind}">\n', f'    <parent link="{self.parent}"/>\n',
               f'    <child link="{self.child}"/>\n', f'    <origin xyz="{vec(self.xyz)}" rpy="{vec(self.rpy)}"/>\n']  # fmt: skip
        if self.kind != "fixed":
            out.append(f'    <axis xyz="{vec(self.axis)}"/>\n')
            if self.mimic is not None:
                out.append(f'    <mimic joint="{self.mimic}"/>\n')
            if self.limit:
                rng = "" if self.lower is None else f'lower="{fmt(self.lower)}" upper="{fmt(self.upper)}" '
                out.append(f'    <limit {rng}effort="{fmt(self.effort)}" velocity="{fmt(self.velocity)}"/>\n')
        out.append("  </joint>\n")
        return "".join(out)


@dataclass(frozen=True)
class RobotDraw:
    """A serial robot as the generator knows it: bodies, joints in chain order (fixed ones included), and the
    order the links are written in (any order is a valid URDF: the tree comes from the joints)."""

    bodies: tuple[Body, ...]
    joints: tuple[Joint, ...]
    link_order: tuple[int, ...]
    name: str = "generated"

    @property
    def movable(self) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if j.movable)

    @property
    def names(self) -> list[str]:
        return [j.name for j in self.movable]

    @property
    def kinds(self) -> list[str]:
        return [j.kind for j in self.movable]

    def body(self, name: str) -> Body:
        return next(b for b in self.bodies if b.name == name)

    def urdf(self) -> str:
        out = ['<?xml version="1.0"?>\n', f'<robot name="{self.name}">\n']
        out += [self.bodies[i].xml() for i in self.link_order]
        out += [j.xml() for j in self.joints]
        out.append("</robot>\n")
        return "".join(out)

    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        """URDF joint ranges (n,) [rad or m]; -inf/inf for continuous joints."""
        lo = np.array([-np.inf if j.lower is None else j.lower for j in self.movable])
        hi = np.array([np.inf if j.upper is None else j.upper for j in self.movable])
        return lo, hi

    def with_joint(self, name: str, **changes) -> RobotDraw:
        return replace(self, joints=tuple(replace(j, **changes) if j.name == name else j for j in self.joints))

    def with_body(self, name: str, **changes) -> RobotDraw:
        return replace(self, bodies=tuple(replace(b, **changes) if b.name == name else b for b in self.bodies))


class PinModel:
    """The generator's own Pinocchio model of a URDF text (pin.buildModelFromXML, nothing of pnsa), on pnsa's
    joint values: one coordinate per joint, a continuous joint's angle converted to Pinocchio's (cos, sin)."""

    def __init__(self, urdf: str, ee: str = EE):
        self.model = pin.buildModelFromXML(urdf)
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(ee)
        self.n = self.model.nv
        self.two = [self.model.joints[j].nq == 2 for j in range(1, self.model.njoints)]

    def config(self, q) -> np.ndarray:
        out: list[float] = []
        for two, x in zip(self.two, np.asarray(q, float), strict=True):
            out += [math.cos(x), math.sin(x)] if two else [x]
        return np.array(out)

    def rnea(self, q, qd, qdd) -> np.ndarray:
        return np.array(pin.rnea(self.model, self.data, self.config(q), np.asarray(qd, float), np.asarray(qdd, float)))

    def pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        pin.framesForwardKinematics(self.model, self.data, self.config(q))
        M = self.data.oMf[self.frame]
        return np.array(M.translation), np.array(M.rotation)

    def orientation_rank(self, qs) -> int:
        """Largest rank of the 6 x n end-effector Jacobian over the configurations (relative tolerance 1e-9)."""
        best = 0
        for q in qs:
            x = self.config(q)
            pin.computeJointJacobians(self.model, self.data, x)
            pin.updateFramePlacements(self.model, self.data)
            J = pin.getFrameJacobian(self.model, self.data, self.frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            s = np.linalg.svd(np.array(J).reshape(6, self.n), compute_uv=False)
            best = max(best, int(np.sum(s > 1e-9 * s[0])))
        return best


def floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)


def triples(lo: float, hi: float) -> st.SearchStrategy[tuple]:
    return st.tuples(floats(lo, hi), floats(lo, hi), floats(lo, hi))


@st.composite
def unit_vectors(draw) -> tuple:
    """±x, ±y, ±z or any direction (a normalised vector of norm >= 0.2 before normalising)."""
    if draw(st.booleans()):
        i, s = draw(st.integers(0, 2)), draw(st.sampled_from((1.0, -1.0)))
        v = [0.0, 0.0, 0.0]
        v[i] = s
        return tuple(v)
    v = np.array(draw(triples(-1.0, 1.0).filter(lambda v: float(np.linalg.norm(v)) >= 0.2)))
    return tuple(float(x) for x in v / np.linalg.norm(v))


@st.composite
def bodies(draw, name: str, light: bool = False, massless: bool = False) -> Body:
    """A link with a solid-box inertia (or none when massless); light: a tool of 1-50 g and 1-3 cm."""
    if massless:
        return Body(name)
    if light:
        mass, box = draw(floats(0.001, 0.05)), draw(triples(0.01, 0.03))
    else:
        mass, box = draw(floats(0.05, 5.0)), draw(triples(0.02, 0.6))
    return Body(name, mass, draw(triples(-0.3, 0.3)), draw(triples(-math.pi, math.pi)), box, draw(st.booleans()))


@st.composite
def movable_joints(draw, name: str, kind: str, parent: str, child: str) -> Joint:
    xyz, rpy, axis = draw(triples(-0.4, 0.4)), draw(triples(-math.pi, math.pi)), draw(unit_vectors())
    lower = upper = None
    if kind == "revolute":
        lower = draw(floats(-math.pi, math.pi - 0.5))
        upper = draw(floats(lower + 0.5, math.pi))
        effort = draw(floats(1.0, 500.0))
    elif kind == "prismatic":
        span = draw(floats(0.05, 0.5))
        lower = draw(floats(-0.5, 0.3))
        upper = lower + span
        effort = draw(floats(10.0, 5000.0))
    else:
        effort = draw(floats(1.0, 500.0))
    return Joint(name, kind, parent, child, xyz, rpy, axis, lower, upper, effort, draw(floats(0.5, 20.0)))


@st.composite
def robots(draw, min_joints: int = 1, max_joints: int = 7, kinds: tuple[str, ...] = KINDS) -> RobotDraw:
    """A serial robot of min..max movable joints of the given kinds, fixed brackets between some of them, an
    optional fixed world link under the base, and the end-effector frame on a fixed tool joint at the tip."""
    n = draw(st.integers(min_joints, max_joints))
    chosen = [draw(st.sampled_from(kinds)) for _ in range(n)]
    bs: list[Body] = []
    js: list[Joint] = []
    if draw(st.booleans()):
        bs.append(Body("world"))
        js.append(Joint("world_mount", "fixed", "world", "base_link", draw(triples(-0.5, 0.5)), draw(triples(-math.pi, math.pi))))
    bs.append(draw(bodies("base_link", massless=draw(st.booleans()))))
    parent = "base_link"
    for i, kind in enumerate(chosen):
        if draw(st.integers(0, 3)) == 3:  # a fixed bracket (Pinocchio merges its inertia into the link before it)
            bracket = draw(bodies(f"bracket{i + 1}", massless=draw(st.booleans())))
            bs.append(bracket)
            js.append(Joint(f"bracket{i + 1}_mount", "fixed", parent, bracket.name, draw(triples(-0.3, 0.3)), draw(triples(-math.pi, math.pi))))
            parent = bracket.name
        link = draw(bodies(f"link{i + 1}"))
        bs.append(link)
        js.append(draw(movable_joints(f"{kind}{i + 1}", kind, parent, link.name)))
        parent = link.name
    bs.append(draw(bodies(EE, light=True, massless=draw(st.booleans()))))
    js.append(Joint("tool", "fixed", parent, EE, draw(triples(-0.2, 0.2)), draw(triples(-math.pi, math.pi))))
    order = tuple(draw(st.permutations(range(len(bs)))))
    return RobotDraw(tuple(bs), tuple(js), order)


# ----------------------------------------------------------------------------------------------- the design


@dataclass
class Design:
    """A generated design: the robot, the spec (robot.urdf relative to the spec file) and what the generator
    knows that the property checks against: the waypoints' kinds and targets, the robot's kinds and URDF limits."""

    robot: RobotDraw
    spec: dict[str, Any]
    targets: list[dict[str, Any]] = field(default_factory=list)  # per waypoint: kind, q (joints), p, R (pose)

    @property
    def urdf(self) -> str:
        return self.robot.urdf()

    def write(self, folder: Path, spec_name: str = "spec.yaml") -> Path:
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "robot.urdf").write_text(self.urdf)
        path = folder / spec_name
        path.write_text(yaml.safe_dump(self.spec, sort_keys=False))
        return path

    def __repr__(self) -> str:
        """What hypothesis prints for a falsifying design: the spec and the URDF, enough to write both back."""
        return f"Design({self.summary()})\n--- spec.yaml\n{yaml.safe_dump(self.spec, sort_keys=False)}--- robot.urdf\n{self.urdf}"

    def summary(self) -> str:
        sc = self.spec
        kinds = ",".join(k[:3] for k in self.robot.kinds)
        wps = ",".join(w.get("position") and "pos" or w.get("pose") and "pose" or "q" for w in sc["task"]["waypoints"])
        return f"{len(self.robot.kinds)} joints ({kinds}); waypoints {wps}; stages {stage_names(sc)}"


def stage_names(spec: dict) -> list[str]:
    return spec.get("stages") or [s for s in ("codesign", "spool", "emulation") if s in spec]


def _layout(draw, n_t: int, count: int, free: bool = False) -> list[tuple[int, int]]:
    """count windows [a, b] of node indices: a_0 = 0, b_last = n_t, 0-2 intervals long, >= 1 interval apart
    (free: >= 2 intervals apart somewhere, so that a node between two windows is left free)."""
    budget = n_t - (count - 1) - free
    lengths = []
    for _ in range(count):
        ell = draw(st.integers(0, min(2, budget)))
        lengths.append(ell)
        budget -= ell
    extras = []
    for _ in range(count - 2):
        e = draw(st.integers(0, budget))
        extras.append(e)
        budget -= e
    extras.append(budget + free)
    out, a = [], 0
    for k, ell in enumerate(lengths):
        out.append((a, a + ell))
        if k < count - 1:
            a = a + ell + 1 + extras[k]
    assert out[-1][1] == n_t, out
    return out


def _subset(draw, items: list, min_size: int = 1) -> list:
    chosen = draw(st.lists(st.sampled_from(items), min_size=min_size, max_size=len(items), unique=True))
    return [x for x in items if x in chosen] if draw(st.booleans()) else chosen


def _per_joint(draw, names: list[str], values: list[float]) -> list[float] | dict[str, float]:
    """One value per joint as a list in chain order, or a name -> value mapping in any order."""
    if draw(st.booleans()):
        return [float(v) for v in values]
    order = draw(st.permutations(names))
    return {k: float(values[names.index(k)]) for k in order}


@st.composite
def designs(
    draw,
    min_joints: int = 1,
    max_joints: int = 7,
    kinds: tuple[str, ...] = KINDS,
    stage_sets: tuple[tuple[str, ...], ...] = (("codesign",), ("codesign", "spool"), ("codesign", "emulation"),
                                               ("codesign", "spool", "emulation")),
    max_waypoints: int = 5,
    co_optimise: bool = True,
    pose_any_rank: bool = False,
    avoid: frozenset[str] = frozenset(),
) -> Design:  # fmt: skip
    """A valid design (module docstring). pose_any_rank: pose waypoints on any robot (issue 22, item 7), not only
    where the end effector can take any orientation. avoid: triggers of failures already reported, to explore past
    them by hand (the tests use none): "nonperiodic" (periodic tasks only), "still" (every joint moves between the
    waypoints), "all_fixed" (some node left free), "auto_offset" (emulation offsets given), "partial_constraint"
    (the stiffness constraint only when every joint is sprung)."""
    robot = draw(robots(min_joints, max_joints, kinds))
    model = PinModel(robot.urdf())
    names, types = robot.names, robot.kinds
    n = len(names)
    lo, hi = robot.limits()
    cont = np.array([k == "continuous" for k in types])
    span_urdf = np.where(cont, 0.0, hi - lo)
    inner_lo = np.where(cont, -math.pi, lo + 0.1 * span_urdf)
    inner_hi = np.where(cont, math.pi, hi - 0.1 * span_urdf)

    # ---- task: window layout on the node grid, configurations inside the limits, targets by forward kinematics
    n_t = draw(st.integers(4, 8))
    period = draw(floats(0.5, 4.0))
    periodic = True if "nonperiodic" in avoid else draw(st.booleans())
    # a periodic task repeats its first waypoint last: 3 waypoints at least, so that it moves
    count = draw(st.integers(3 if periodic else 2, max(3 if periodic else 2, min(max_waypoints, n_t + 1 - ("all_fixed" in avoid)))))
    windows = _layout(draw, n_t, count, free="all_fixed" in avoid)
    centre = np.array([draw(floats(a, b)) for a, b in zip(inner_lo, inner_hi, strict=True)])
    spread = draw(floats(0.2 if "still" in avoid else 0.05, 1.0))
    distinct = count - 1 if periodic else count
    configs = []
    for _ in range(distinct):
        u = np.array([draw(floats(-0.5, 0.5)) for _ in range(n)])
        configs.append(np.clip(centre + spread * u * (inner_hi - inner_lo), inner_lo, inner_hi))
    if "still" in avoid:  # every joint a quarter of its range apart between the first two waypoints
        configs[1] = np.where(np.abs(configs[1] - configs[0]) < 0.25 * (inner_hi - inner_lo),
                              np.where(configs[0] < 0.5 * (inner_lo + inner_hi), configs[0] + 0.25 * (inner_hi - inner_lo),
                                       configs[0] - 0.25 * (inner_hi - inner_lo)), configs[1])  # fmt: skip
    rank = model.orientation_rank(configs + [centre])
    kinds_allowed = ["joints", "position"] + (["pose"] if rank == 6 or pose_any_rank else [])
    waypoints, targets = [], []
    for k, (a, b) in enumerate(windows):
        t1 = 0.0 if a == 0 else (period if a == n_t else a * period / n_t)
        t2 = period if b == n_t else b * period / n_t
        w: dict[str, Any] = {"name": f"p{k + 1}", "t": [t1, t2]}
        if periodic and k == count - 1:
            first = waypoints[0]
            w.update({key: copy.deepcopy(first[key]) for key in ("position", "pose", "joints") if key in first})
            targets.append(dict(targets[0]))
        else:
            q = configs[k]
            kind = draw(st.sampled_from(kinds_allowed))
            p, R = model.pose(q)
            if kind == "joints":
                w["joints"] = _per_joint(draw, names, list(q))
            elif kind == "position":
                w["position"] = [float(x) for x in p]
            elif draw(st.booleans()):
                w["pose"] = {"position": [float(x) for x in p], "rpy": [float(x) for x in pin.rpy.matrixToRpy(R)]}
            else:
                w["pose"] = {"position": [float(x) for x in p], "quaternion": [float(x) for x in pin.Quaternion(R).coeffs()]}
            targets.append({"kind": kind, "q": q, "p": p, "R": R})
        if a == b and draw(st.booleans()):
            w["stop"] = False
        waypoints.append(w)
    cartesian = any(t["kind"] != "joints" for t in targets)
    task: dict[str, Any] = {"period": period, "periodic": periodic, "waypoints": waypoints}
    if cartesian and draw(st.booleans()):
        task["initial_guess"] = _per_joint(draw, names, list(configs[0]))

    # ---- spring (and trajectory) ranges
    every_q = np.array([t["q"] for t in targets])
    ranges = []
    explicit = bool(cont.any()) or draw(st.booleans())
    for i in range(n):
        if cont[i] and not cartesian:
            m = draw(floats(0.1, 1.0))
            ranges.append([float(every_q[:, i].min() - m), float(every_q[:, i].max() + m)])
        elif cont[i]:
            # nearest-turn IK: each Cartesian waypoint's angle lies within pi of the previous one's, from a start within pi
            reach = math.pi * (count + 1) + 0.1
            ranges.append([-reach, reach])
        else:
            style = draw(st.sampled_from(("urdf", "wider", "narrower") if not cartesian else ("urdf", "wider")))
            span = hi[i] - lo[i]
            if style == "urdf":
                ranges.append([float(lo[i]), float(hi[i])])
            elif style == "wider":
                ranges.append([float(lo[i] - draw(floats(0.0, 0.2)) * span), float(hi[i] + draw(floats(0.0, 0.2)) * span)])
            else:
                m = draw(floats(0.01, 0.1)) * span
                ranges.append([float(max(lo[i], every_q[:, i].min() - m)), float(min(hi[i], every_q[:, i].max() + m))])
    # the trajectory's range (3) is the spring range: the explicit pairs, or the URDF limits
    spans = np.array([b - a for a, b in ranges]) if explicit else hi - lo

    # ---- velocity limits: 1.5 x the need of the largest move within the range over the tightest gap
    dt = period / n_t
    reach_t = min((windows[k + 1][0] - windows[k][1]) * dt - 2.0 * dt / 3.0 for k in range(count - 1))
    need = spans / reach_t
    velocity = {}
    for j in robot.movable:
        i = names.index(j.name)
        velocity[j.name] = max(j.velocity, 1.5 * float(need[i]))
    for name, v in velocity.items():
        robot = robot.with_joint(name, velocity=v)

    # ---- robot section
    sprung = _subset(draw, names)
    robot_sec: dict[str, Any] = {"urdf": "robot.urdf", "end_effector": EE}
    robot_sec["springs"] = "all" if len(sprung) == n and draw(st.booleans()) else sprung
    choice = draw(st.sampled_from(("urdf", "list", "dict", "absent")))
    if choice != "absent":
        robot_sec["effort_limit"] = "urdf" if choice == "urdf" else _per_joint(draw, names, [draw(floats(1.0, 1000.0)) for _ in names])
        if isinstance(robot_sec["effort_limit"], dict):
            some = _subset(draw, names)
            robot_sec["effort_limit"] = {k: v for k, v in robot_sec["effort_limit"].items() if k in some}
    choice = draw(st.sampled_from(("urdf", "none", "list", "dict", "absent")))
    if choice in ("urdf", "none"):
        robot_sec["velocity_limit"] = choice
    elif choice != "absent":
        values = [1.5 * float(need[i]) + draw(floats(0.0, 20.0)) for i in range(n)]
        v = _per_joint(draw, names, values)
        if isinstance(v, dict):
            some = _subset(draw, names)
            v = {k: x for k, x in v.items() if k in some}
        robot_sec["velocity_limit"] = v
    if draw(st.booleans()):
        robot_sec["transmission"] = _per_joint(draw, names, [draw(floats(0.1, 100.0)) for _ in names])
    if cartesian and draw(st.booleans()):
        robot_sec["ik"] = "numeric"

    # ---- codesign section
    sprung_numbers = [names.index(s) + 1 for s in sprung]
    cd: dict[str, Any] = {
        "time_intervals": n_t,
        "gauss_points": draw(st.integers(2, 3)),
        "spring_intervals": draw(st.integers(2, 4)),
        "max_iterations": draw(st.integers(15, 40)),
        "lambda_nonlinear": draw(floats(0.01, 2.0)),
        "spring_range": ranges if explicit else "joint_limits",
        "lambda_sweep": draw(st.lists(floats(0.01, 5.0), min_size=0, max_size=2)),
        "sweep_joint": draw(st.sampled_from(sprung_numbers)),
    }
    if draw(st.booleans()) and not ("partial_constraint" in avoid and len(sprung) < n):
        cd["stiffness_constraint"] = {
            "joint": draw(st.sampled_from(sprung_numbers)),
            "k_min": draw(floats(-2.0, 5.0)),
            "at_waypoints": _subset(draw, [w["name"] for w in waypoints]),
            "co_optimise": co_optimise and draw(st.integers(0, 3)) == 0,
        }
    spec: dict[str, Any] = {"name": "generated", "robot": robot_sec, "task": task, "codesign": cd}

    # ---- stages: spool, emulation, limits
    chosen = draw(st.sampled_from(stage_sets))
    if "spool" in chosen:
        joints = []
        for _ in sprung:
            anchor = draw(floats(0.05, 0.3))
            joints.append({
                "reduction_ratio": draw(floats(0.5, 3.0)), "anchor_distance": anchor,
                "max_radius": anchor * draw(floats(0.2, 0.8)), "pre_extension": draw(floats(0.02, 0.3)),
                "sized": draw(st.sampled_from(("variable", "pair"))), "shift_margin": draw(floats(0.5, 4.0)),
            })  # fmt: skip
        spec["spool"] = {
            "design": draw(st.sampled_from(("nonlinear", "linear"))), "trajectory": draw(st.sampled_from(("optimal", "initial"))),
            "range": draw(st.sampled_from(("trajectory", "spring"))), "points": draw(st.integers(31, 61)),
            "outline_points": draw(st.integers(91, 181)), "check_points": draw(st.integers(31, 101)), "joints": joints,
        }  # fmt: skip
    if "emulation" in chosen:
        if draw(st.booleans()):
            spec["actuator"] = copy.deepcopy(PAPER_ACTUATOR)
        else:  # a PNSA around the paper's geometry, every value within the spec's ranges
            def near(x):
                return float(x * draw(floats(0.8, 1.25)))

            spec["actuator"] = {
                "leaf": {k: near(v) for k, v in PAPER_ACTUATOR["leaf"].items()},
                "extension_spring": {k: near(v) for k, v in PAPER_ACTUATOR["extension_spring"].items()},
                "cam": {k: near(v) for k, v in PAPER_ACTUATOR["cam"].items()},
                "a": near(PAPER_ACTUATOR["a"]), "e": near(PAPER_ACTUATOR["e"]),
            }  # fmt: skip
        q_m_max = draw(st.sampled_from((0.9, 0.95)))
        spec["mechanism"] = {"q_m_max": q_m_max}
        emu: dict[str, Any] = {
            "joint": draw(st.sampled_from(sprung)),
            "design": draw(st.sampled_from(("nonlinear", "linear"))),
            "trajectory": draw(st.sampled_from(("optimal", "initial"))),
            "transmission": {
                "ratio": draw(floats(0.3, 2.0)) * draw(st.sampled_from((1.0, -1.0))),
                "joint_offset": "auto" if "auto_offset" not in avoid and draw(st.booleans()) else draw(floats(-1.0, 1.0)),
                "preload": draw(floats(-5.0, 5.0)),
            },
            "map_q_points": draw(st.integers(21, 41)), "map_q_m_points": draw(st.integers(4, 6)),
            "schedule_points": draw(st.integers(9, 17)), "program_intervals": draw(st.integers(4, 8)),
            "slider_energy_weight": draw(st.sampled_from((0.0, 4.5))),
        }  # fmt: skip
        if draw(st.booleans()):
            a = draw(floats(0.0, 0.5))
            emu["slider_range"] = [a, float(min(q_m_max, a + draw(floats(0.1, 0.5))))]
        if co_optimise and draw(st.integers(0, 3)) == 0:
            emu["co_optimise"], emu["co_optimise_iterations"] = True, draw(st.integers(3, 10))
        spec["emulation"] = emu
        # the mechanism section is required by the emulation; name the stages, or the mechanism stage runs too
        spec["stages"] = draw(st.sampled_from((["emulation"], list(chosen))))
    elif draw(st.booleans()):
        spec["stages"] = list(chosen)
    limits = {}
    for key, lo_, hi_ in (("slider_force", 1.0, 500.0), ("drive_power", 1.0, 500.0), ("slider_speed", 0.01, 2.0),
                          ("cable_bend_radius", 1e-4, 5e-3), ("spool_torque_error", 1e-3, 0.1)):  # fmt: skip
        if draw(st.booleans()):
            limits[key] = draw(floats(lo_, hi_))
    if limits:
        spec["limits"] = limits
    spec["description"] = f"generated: {len(names)} joints ({', '.join(types)}), {count} waypoints, stages {', '.join(chosen)}"
    return Design(robot, spec, targets)
