"""Drawing of a spool outline for manufacture: an in-memory DXF document and an SVG string.

The outline is the closed convex polygon of ``SpoolDesign.outline_x/_y`` (Schmit & Okada 2012,
Section 6 spools), in the spool body frame with the rotation axis O at the origin. Nothing here writes
a file; the project's store module saves ``doc`` (``doc.saveas``) or the SVG text.
"""

from __future__ import annotations

import io

import ezdxf
import numpy as np
from ezdxf.document import Drawing

# DXF $INSUNITS codes and the factor from metres to the drawing unit
_UNITS = {"m": (6, 1.0), "mm": (4, 1000.0)}
OUTLINE_LAYER = "SPOOL_OUTLINE"
CENTER_LAYER = "SPOOL_CENTER"


def _points(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape or x.size < 3:
        raise ValueError("outline must be two 1-D arrays of one length >= 3")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("outline points must be finite")
    return x, y


def _unit(units: str) -> tuple[int, float]:
    if units not in _UNITS:
        raise ValueError(f"units must be one of {sorted(_UNITS)}, got {units!r}")
    return _UNITS[units]


def _mark_size(x: np.ndarray, y: np.ndarray) -> float:
    # centre mark arms: a tenth of the largest radius, so the mark stays inside the hub
    return 0.1 * float(np.max(np.hypot(x, y)))


def spool_dxf(x: np.ndarray, y: np.ndarray, *, units: str = "mm") -> Drawing:
    """DXF document with the outline as one closed LWPOLYLINE and a centre cross at O.

    Parameters
    ----------
    x, y : outline points [m] in the spool body frame, first point not repeated.
    units : drawing unit, "mm" or "m", written to the header $INSUNITS (4 or 6).
    """
    x, y = _points(x, y)
    code, scale = _unit(units)
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = code
    doc.header["$MEASUREMENT"] = 1  # metric
    doc.layers.add(OUTLINE_LAYER, color=7)
    doc.layers.add(CENTER_LAYER, color=1)
    msp = doc.modelspace()
    msp.add_lwpolyline(np.column_stack([x, y]) * scale, format="xy", close=True,
                       dxfattribs={"layer": OUTLINE_LAYER})
    a = _mark_size(x, y) * scale
    msp.add_line((-a, 0.0), (a, 0.0), dxfattribs={"layer": CENTER_LAYER})
    msp.add_line((0.0, -a), (0.0, a), dxfattribs={"layer": CENTER_LAYER})
    return doc


def dxf_text(doc: Drawing) -> str:
    """The DXF document serialised in memory (the store writes it to disk)."""
    buf = io.StringIO()
    doc.write(buf)
    return buf.getvalue()


def outline_from_dxf(doc: Drawing) -> tuple[np.ndarray, np.ndarray]:
    """The outline points [m] of a document made by ``spool_dxf`` (the closed LWPOLYLINE)."""
    code = doc.header.get("$INSUNITS", 0)
    scale = {c: s for c, s in _UNITS.values()}.get(code)
    if scale is None:
        raise ValueError(f"drawing unit $INSUNITS = {code} is neither metres (6) nor millimetres (4)")
    polylines = [e for e in doc.modelspace().query("LWPOLYLINE") if e.dxf.layer == OUTLINE_LAYER]
    if len(polylines) != 1 or not polylines[0].closed:
        raise ValueError(f"expected one closed LWPOLYLINE on layer {OUTLINE_LAYER}, found {len(polylines)}")
    pts = np.asarray(list(polylines[0].get_points(format="xy")), dtype=float) / scale
    return pts[:, 0], pts[:, 1]


def spool_svg(x: np.ndarray, y: np.ndarray, *, units: str = "mm") -> str:
    """SVG text of the outline (filled path) and the centre cross, 1 user unit = 1 ``units``.

    The y axis is flipped (SVG's points down) so the drawing looks like the DXF.
    """
    x, y = _points(x, y)
    _, scale = _unit(units)
    X, Y = x * scale, -y * scale
    a = _mark_size(x, y) * scale
    pad = 0.05 * float(max(np.ptp(X), np.ptp(Y)))
    x0, x1 = min(float(X.min()), -a) - pad, max(float(X.max()), a) + pad
    y0, y1 = min(float(Y.min()), -a) - pad, max(float(Y.max()), a) + pad
    w, h = x1 - x0, y1 - y0
    mm = 1000.0 / scale  # CSS knows mm but not m: the physical size is always given in mm
    path = "M " + " L ".join(f"{u:.9g} {v:.9g}" for u, v in zip(X, Y, strict=True)) + " Z"
    stroke = 0.005 * max(w, h)
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w * mm:.9g}mm" height="{h * mm:.9g}mm" '
        f'viewBox="{x0:.9g} {y0:.9g} {w:.9g} {h:.9g}">\n'
        f'  <path d="{path}" fill="#d9d9d9" stroke="black" stroke-width="{stroke:.6g}"/>\n'
        f'  <line x1="{-a:.9g}" y1="0" x2="{a:.9g}" y2="0" stroke="red" stroke-width="{stroke:.6g}"/>\n'
        f'  <line x1="0" y1="{-a:.9g}" x2="0" y2="{a:.9g}" stroke="red" stroke-width="{stroke:.6g}"/>\n'
        "</svg>\n"
    )
