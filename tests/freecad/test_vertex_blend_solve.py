"""Corners the joint solve's round-off used to refuse (``setback_linear.solve``, docs "Speed").

Before the solve left out equations that cancel to round-off and took the SVD's own left singular
vectors, the irregular apex of eight edges was refused with a G1 miss of 4.6 deg and the star
(4 convex + 4 concave) at a 5 mm setback with 1.22 deg. (The dart at 6 and 9 mm now meets G1 too,
0.93 and 0.24 deg before, but its solid fails ``check(True)`` with self-intersecting faces, so it
is not asserted here.)
"""

import sys
from pathlib import Path

import pytest

pytest.importorskip("FreeCAD")

sys.path.insert(0, str(Path(__file__).parent))
import vertex_blend_cases as cases  # noqa: E402

import freecad_blend  # noqa: E402

EXACT = ("edge-transitional", "transitional-transitional", "transitional-centre", "centre-centre")


def _blend_and_measure(factory, setback):
    label, shape, names, radius, *_ = factory()
    result = freecad_blend.blend(shape, names, radius, setback=setback)
    solid = result.shape
    assert solid.isValid(), label
    solid.check(True)
    assert len(solid.Solids) == 1
    (rep,) = result.report.vertices.values()
    m = rep["measured"]
    assert m["transitional-base"]["angle"] <= 0.1, (label, m)
    assert m["transitional-base"]["gap"] <= 1e-4, (label, m)
    return max(m[k]["angle"] for k in EXACT), result.report.continuity


@pytest.mark.freecad
def test_irregular_apex_of_eight_edges():
    # measured 1.9e-3 deg on the whole solid
    worst, cont = _blend_and_measure(lambda: cases.irregular_apex(8), None)
    assert worst <= 0.01
    assert cont.max_angle(kind="smooth") <= 0.01
    assert cont.max_gap(kind="smooth") <= 1e-4


@pytest.mark.freecad
def test_star_of_four_convex_and_four_concave_edges_at_5_mm():
    # measured 8.5e-4 deg on the exactly-G1 seams (two D-curve passes)
    worst, cont = _blend_and_measure(cases.star, 5.0)
    assert worst <= 0.01
    assert cont.max_angle(kind="smooth") <= 0.01
    assert cont.max_gap(kind="smooth") <= 1e-4
