"""The unit of every joint quantity by joint type: a revolute joint moves in rad and takes N m, a prismatic one
moves in m and takes N (Schmit & Okada 2012, (1): q, u and w are generalised coordinates and forces).

Tables, metrics, checks, notes and figures ask here, so a prismatic joint is never reported in rad or Nm.
A quantity is named by what it is (``position``, ``effort``, ...); ``unit(quantity, joint_type)`` gives its
unit, ``column_unit`` the unit of a table column over several joints (one unit where they share a kind,
else a pointer to the per-joint units, ``per_joint``, kept in the Parquet schema metadata), and ``display``
the unit a figure shows (degrees for an angle, millimetres for a length: what readers expect).
The spelling of the rotary units ("Nm", "Nm/rad") is the one the paper tables of pnsa have always used.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

ROTARY, LINEAR = "rotary", "linear"
_KIND = {"revolute": ROTARY, "continuous": ROTARY, "prismatic": LINEAR}

# quantity -> (rotary unit, linear unit)
_UNITS: dict[str, tuple[str, str]] = {
    "position": ("rad", "m"),
    "velocity": ("rad/s", "m/s"),
    "acceleration": ("rad/s^2", "m/s^2"),
    "effort": ("Nm", "N"),
    "effort_motor": ("Nm at the motor", "N at the motor"),
    "stiffness": ("Nm/rad", "N/m"),
    "effort_node": ("Nm", "N"),  # a spring node Y (25) is a value of w
    "trajectory_node": ("rad, rad (v dt)", "m, m (v dt)"),  # X (32): q and qd dt at the nodes
    "cost": ("N^2 m^2 s", "N^2 s"),  # (11): 1/2 int u^2 dt
    "curvature_weight": ("s rad^4", "s m^4"),  # lambda of (48): lambda int (w'')^2 dq has the unit of (11)
    "curvature": ("N^2 m^2 rad^-4", "N^2 m^-4"),  # mean (w'')^2 of (47)
    "multiplier": ("N m s rad", "N s m"),
    "ratio": ("1", "1"),  # motor/joint ratios: the motor is of the joint's kind
    "spool_ratio": ("1", "rad/m"),  # spool angle per joint coordinate (phi = n q)
    "energy": ("J", "J"),
    "power": ("W", "W"),
}


def kind(joint_type: str) -> str:
    """'rotary' (revolute, continuous) or 'linear' (prismatic)."""
    try:
        return _KIND[joint_type]
    except KeyError:
        raise ValueError(f"unknown joint type {joint_type!r}; expected one of {sorted(_KIND)}") from None


def unit(quantity: str, joint_type: str) -> str:
    """The SI unit of ``quantity`` on a joint of ``joint_type`` (revolute, continuous, prismatic)."""
    rotary, linear = _UNITS[quantity]
    return rotary if kind(joint_type) == ROTARY else linear


def column_unit(quantity: str, joint_types: Sequence[str]) -> str:
    """The unit of a column holding ``quantity`` for the given joints: their common unit, or (mixed joint
    types) both units and where the per-joint one is written (the table's ``pnsa.joint_units`` metadata)."""
    units = list(dict.fromkeys(unit(quantity, t) for t in joint_types))
    if len(units) == 1:
        return units[0]
    rotary, linear = _UNITS[quantity]
    return f"{rotary} or {linear} by joint type (per joint: pnsa.joint_units)"


def mixed(joint_types: Sequence[str]) -> bool:
    return len({kind(t) for t in joint_types}) > 1


def per_joint(quantities: dict[str, str], joint_types: Sequence[str], labels: Sequence[object] | None = None) -> dict[str, dict[str, str]]:
    """{column: {joint label: unit}} for the columns of a long table whose rows carry a ``joint`` label
    (1-based numbers by default); empty where the joints share one kind (the column unit says it all)."""
    if not mixed(joint_types):
        return {}
    labels = list(range(1, len(joint_types) + 1)) if labels is None else list(labels)
    return {col: {str(j): unit(q, t) for j, t in zip(labels, joint_types, strict=True)} for col, q in quantities.items()}


def cost_unit(joint_types: Sequence[str]) -> str:
    """The unit of C (11) summed over the given joints; a mixed robot's sum has terms of both units."""
    units = list(dict.fromkeys(unit("cost", t) for t in joint_types))
    return units[0] if len(units) == 1 else "N^2 m^2 s (revolute terms) + N^2 s (prismatic terms)"


def display(joint_type: str) -> tuple[float, str]:
    """(scale, unit) a figure shows a joint coordinate in: degrees for an angle, mm for a length."""
    return (180.0 / math.pi, "deg") if kind(joint_type) == ROTARY else (1e3, "mm")


def fmt(value: float, quantity: str, joint_type: str, digits: int = 4) -> str:
    """A value with its unit for notes and check messages, e.g. '0.35 rad', '12 N'."""
    u = unit(quantity, joint_type)
    return f"{value:.{digits}g}" if u == "1" else f"{value:.{digits}g} {u}"


def listing(values: Sequence[str], units: Sequence[str]) -> str:
    """Values for a note, e.g. '[0, 1], [0, 2] rad' where they share a unit, else each with its own: '[0, 1] rad, [0, 0.2] m'."""
    if len(set(units)) <= 1:
        return ", ".join(values) + (f" {units[0]}" if units else "")
    return ", ".join(f"{v} {u}" for v, u in zip(values, units, strict=True))
