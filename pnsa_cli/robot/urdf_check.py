"""What a URDF must say for its robot to be physically possible, checked before any parser sees it.

Schmit & Okada 2012, eq. (1) needs a mass matrix A(q) that is positive definite; a URDF gives it
link by link, and urdfdom (the C++ parser Pinocchio uses) accepts much that no body can have: a
mass it cannot parse becomes 0 with a line on the C++ stderr, a negative mass or an inertia that is
not positive semi-definite loads silently. These are the rules checked here, each problem named by
its element and attribute, in pnsa's words:

- every ``<inertial>``: ``<mass value>`` a finite number >= 0 [kg]; ``<inertia>`` six finite numbers
  [kg m^2] forming a positive semi-definite tensor whose principal moments obey the triangle inequality
  I_a <= I_b + I_c (a rigid body's moments do: I_a + I_b - I_c = 2 int r_c^2 dm >= 0, r_c the
  distance along the third axis);
- every ``<origin>``: xyz and rpy three finite numbers each [m, rad];
- every movable joint (revolute, continuous, prismatic): an ``<axis xyz>`` of three finite numbers that
  is not zero (default 1 0 0);
- revolute and prismatic joints: a ``<limit>`` with ``effort`` and ``velocity`` (the URDF standard
  requires both), finite lower <= upper [rad or m], effort and velocity >= 0;
- ``<parent link>`` and ``<child link>`` name links that exist, each link has at most one parent joint,
  names are unique, and the joint types are URDF's (floating and planar bases and ``<mimic>`` joints are
  refused: pnsa models fixed-base serial robots whose every joint has its own actuator).

The result is a list of one-line problems; an empty list means the parser can be trusted with the text.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

_MOVABLE = ("revolute", "continuous", "prismatic")
_TYPES = _MOVABLE + ("fixed", "floating", "planar")
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
# Relative slack of the inertia tests: URDF files print 6-8 significant digits, and a tensor rounded
# to them may miss semi-definiteness or the triangle inequality by about 1e-7 of its largest moment.
_INERTIA_RTOL = 1e-6


def _number(text: str | None) -> float | None:
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        return None


def _vector(text: str | None, n: int = 3) -> list[float] | None:
    """The n numbers of a URDF vector attribute ("0 0 1"), or None if it does not hold n numbers."""
    if text is None:
        return None
    parts = text.split()
    if len(parts) != n:
        return None
    values = [_number(p) for p in parts]
    return None if any(v is None for v in values) else values  # type: ignore[return-value]


def _origin_problems(element: ET.Element, where: str) -> list[str]:
    origin = element.find("origin")
    if origin is None:
        return []
    out = []
    for attr, unit in (("xyz", "m"), ("rpy", "rad")):
        text = origin.get(attr)
        if text is None:
            continue
        v = _vector(text)
        if v is None or not all(math.isfinite(x) for x in v):
            out.append(f"{where} <origin {attr}=\"{text}\">: needs three finite numbers [{unit}]")
    return out


def _inertial_problems(link: ET.Element, name: str) -> list[str]:
    """What is impossible about a link's <inertial>, as one line (one link, one problem to fix)."""
    inertial = link.find("inertial")
    if inertial is None:
        return []
    where = f"link '{name}' <inertial>"
    out = _inertial_details(inertial, where)
    if len(out) <= 1:
        return out
    return [f"{where}: " + "; ".join(o[len(where):].lstrip(": ") if o.startswith(where) else o for o in out)]


def _inertial_details(inertial: ET.Element, where: str) -> list[str]:
    out = _origin_problems(inertial, where)
    mass = inertial.find("mass")
    if mass is None:
        out.append(f"{where}: has no <mass value=...> [kg]")
    else:
        text = mass.get("value")
        m = _number(text)
        if m is None or not math.isfinite(m):
            out.append(f"{where} <mass value=\"{text}\">: must be a finite number [kg]")
        elif m < 0:
            out.append(f"{where} <mass value=\"{text}\">: a mass cannot be negative [kg]")
    inertia = inertial.find("inertia")
    if inertia is None:
        out.append(f"{where}: has no <inertia ixx ixy ixz iyy iyz izz> [kg m^2]")
        return out
    values = {}
    for key in _INERTIA_KEYS:
        text = inertia.get(key)
        v = _number(text)
        if v is None or not math.isfinite(v):
            out.append(f"{where} <inertia {key}=\"{text}\">: must be a finite number [kg m^2]" if text is not None
                       else f"{where} <inertia>: {key} is missing [kg m^2]")  # fmt: skip
        else:
            values[key] = v
    if len(values) < len(_INERTIA_KEYS):
        return out
    I = np.array([
        [values["ixx"], values["ixy"], values["ixz"]],
        [values["ixy"], values["iyy"], values["iyz"]],
        [values["ixz"], values["iyz"], values["izz"]],
    ])  # fmt: skip
    moments = np.linalg.eigvalsh(I)
    scale = max(float(np.max(np.abs(moments))), 1e-300)
    tol = _INERTIA_RTOL * scale
    where_t = (f"{where} <inertia ixx=\"{values['ixx']:g}\" iyy=\"{values['iyy']:g}\" izz=\"{values['izz']:g}\" "
               f"ixy=\"{values['ixy']:g}\" ixz=\"{values['ixz']:g}\" iyz=\"{values['iyz']:g}\">")  # fmt: skip
    if moments[0] < -tol:
        out.append(f"{where_t}: not positive semi-definite (principal moments {', '.join(f'{x:.4g}' for x in moments)} kg m^2); "
                   "no body has a negative moment of inertia")  # fmt: skip
    elif moments[2] > moments[0] + moments[1] + tol:
        out.append(f"{where_t}: principal moments {', '.join(f'{x:.4g}' for x in moments)} kg m^2 break the triangle inequality "
                   f"({moments[2]:.4g} > {moments[0]:.4g} + {moments[1]:.4g}); no rigid body has them")  # fmt: skip
    return out


def _joint_problems(joint: ET.Element, name: str, links: set[str]) -> list[str]:
    kind = joint.get("type")
    where = f"joint '{name}'"
    if kind not in _TYPES:
        return [f"{where} type=\"{kind}\": not a URDF joint type (revolute, continuous, prismatic, fixed, floating, planar)"]
    out = []
    if kind in ("floating", "planar"):
        out.append(f"{where} type=\"{kind}\": pnsa models fixed-base robots; attach the base link with a fixed joint "
                   "(or leave it as the URDF's root link)")  # fmt: skip
    if joint.find("mimic") is not None:
        out.append(f"{where} <mimic joint=\"{joint.find('mimic').get('joint', '?')}\">: coupled joints are not modelled (each "
                   "joint needs its own actuator and spring); make it an independent joint or a fixed one")  # fmt: skip
    for tag in ("parent", "child"):
        el = joint.find(tag)
        ref = None if el is None else el.get("link")
        if ref is None:
            out.append(f"{where}: has no <{tag} link=...>")
        elif ref not in links:
            out.append(f"{where} <{tag} link=\"{ref}\">: no link of that name")
    out += _origin_problems(joint, where)
    if kind in _MOVABLE:
        axis = joint.find("axis")
        text = None if axis is None else axis.get("xyz")
        if axis is not None:
            v = _vector(text)
            if v is None or not all(math.isfinite(x) for x in v):
                out.append(f"{where} <axis xyz=\"{text}\">: needs three finite numbers")
            elif math.sqrt(sum(x * x for x in v)) < 1e-12:
                out.append(f"{where} <axis xyz=\"{text}\">: a joint axis cannot be zero")
    if kind in ("revolute", "prismatic"):
        unit = "rad" if kind == "revolute" else "m"
        limit = joint.find("limit")
        if limit is None:
            out.append(f"{where} (type {kind}): has no <limit lower upper effort velocity>; the URDF standard requires one "
                       f"for a {kind} joint (its range [{unit}], effort and speed), or make it continuous")  # fmt: skip
            return out
        got, bad = {}, False
        for attr, required, u in (("lower", False, unit), ("upper", False, unit), ("effort", True, "N m" if kind == "revolute" else "N"),
                                  ("velocity", True, f"{unit}/s")):  # fmt: skip
            text = limit.get(attr)
            if text is None:
                if required:
                    out.append(f"{where} <limit>: {attr} is missing (the URDF standard requires it) [{u}]")
                continue
            v = _number(text)
            if v is None or not math.isfinite(v):
                out.append(f"{where} <limit {attr}=\"{text}\">: must be a finite number [{u}]")
                bad = bad or attr in ("lower", "upper")
            elif attr in ("effort", "velocity") and v < 0:
                out.append(f"{where} <limit {attr}=\"{text}\">: cannot be negative [{u}]")
            else:
                got[attr] = v
        lo, hi = got.get("lower", 0.0), got.get("upper", 0.0)  # the URDF standard's defaults
        if not bad and lo > hi:
            out.append(f"{where} <limit lower=\"{lo:g}\" upper=\"{hi:g}\">: lower is above upper [{unit}]")
        elif not bad and lo == hi:
            out.append(f"{where} <limit lower=\"{lo:g}\" upper=\"{hi:g}\">: the range is empty, the joint cannot move; give "
                       f"lower < upper [{unit}] (or make the joint fixed)")  # fmt: skip
    return out


def urdf_problems(xml: str) -> list[str]:
    """One line per physically impossible or malformed element of a URDF text (empty: it may be parsed)."""
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        return [f"not well-formed XML ({exc})"]
    if root.tag != "robot":
        return [f"the root element is <{root.tag}>, a URDF needs <robot>"]
    out: list[str] = []
    link_names: list[str] = []
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            out.append("a <link> has no name")
            continue
        if name in link_names:
            out.append(f"link '{name}': the name is used twice")
        link_names.append(name)
        out += _inertial_problems(link, name)
    links = set(link_names)
    joint_names: list[str] = []
    children: dict[str, str] = {}
    for joint in root.findall("joint"):
        name = joint.get("name")
        if not name:
            out.append("a <joint> has no name")
            continue
        if name in joint_names:
            out.append(f"joint '{name}': the name is used twice")
        joint_names.append(name)
        out += _joint_problems(joint, name, links)
        child = joint.find("child")
        ref = None if child is None else child.get("link")
        if ref in links:
            if ref in children:
                out.append(f"joint '{name}' <child link=\"{ref}\">: link '{ref}' already hangs on joint '{children[ref]}'; a link has one parent")
            else:
                children[ref] = name
    if not out and links:
        roots = [n for n in link_names if n not in children]
        if len(roots) != 1:
            out.append(f"the links form {'no tree (a loop of joints)' if not roots else f'{len(roots)} separate trees'}"
                       f"{'' if not roots else ' (roots: ' + ', '.join(repr(r) for r in roots) + ')'}; a robot has one root link")  # fmt: skip
    return out
