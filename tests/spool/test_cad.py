"""DXF and SVG export of spool outlines: units in the header, points survive a file round trip."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import ezdxf
import numpy as np
import pytest

from pnsa_cli.spool.cad import outline_from_dxf, spool_dxf, spool_svg
from pnsa_cli.spool.synthesis import LinearSpring, synthesize_spool


@pytest.fixture(scope="module")
def spool():
    phi = np.linspace(-1.0, 1.0, 101)
    return synthesize_spool(phi, 1.0 + 0.4 * np.sin(1.5 * phi) + 0.2 * phi, LinearSpring(300.0, 40.0, 0.15),
                            joint="j")


@pytest.mark.parametrize("units, code", [("mm", 4), ("m", 6)])
def test_dxf_round_trip_keeps_points_and_units(tmp_path, spool, units, code):
    doc = spool_dxf(spool.outline_x, spool.outline_y, units=units)
    path = tmp_path / f"spool_{units}.dxf"
    doc.saveas(path)
    back = ezdxf.readfile(path)
    assert back.header["$INSUNITS"] == code
    x, y = outline_from_dxf(back)
    assert x.size == spool.outline_x.size
    assert np.max(np.abs(x - spool.outline_x)) < 1e-9
    assert np.max(np.abs(y - spool.outline_y)) < 1e-9
    lines = back.modelspace().query("LINE")
    assert len(lines) == 2  # centre cross through O
    for ln in lines:
        mid = (np.asarray(ln.dxf.start) + np.asarray(ln.dxf.end)) / 2
        assert np.allclose(mid, 0.0)


def test_unknown_units_are_refused(spool):
    with pytest.raises(ValueError, match="units"):
        spool_dxf(spool.outline_x, spool.outline_y, units="inch")


def test_svg_path_holds_the_outline_in_mm_with_y_up(spool):
    root = ET.fromstring(spool_svg(spool.outline_x, spool.outline_y))
    ns = {"s": "http://www.w3.org/2000/svg"}
    d = root.find("s:path", ns).attrib["d"]
    tokens = d.replace("M", " ").replace("L", " ").replace("Z", " ").split()
    pts = np.asarray(tokens, dtype=float).reshape(-1, 2)
    assert pts.shape[0] == spool.outline_x.size
    assert np.max(np.abs(pts[:, 0] / 1000 - spool.outline_x)) < 1e-9
    assert np.max(np.abs(-pts[:, 1] / 1000 - spool.outline_y)) < 1e-9
    assert root.attrib["width"].endswith("mm")
