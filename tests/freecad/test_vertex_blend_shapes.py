"""Vertex blends beyond the plain box corner: variable radius, an L-block vertex (2 convex + 1
concave, one reentrant base face), a corner with a cylindrical base face, irregular apexes of 4 to 7
edges, the dart (3 convex + 1 concave) at a setback that gives its acute faces room; a dart at the
default setback is refused with an error naming the vertex and the smallest practical setback (the
STEP lever's corners: test_vertex_blend_lever.py)."""

import sys
from pathlib import Path

import pytest

pytest.importorskip("FreeCAD")

sys.path.insert(0, str(Path(__file__).parent))
import vertex_blend_cases as cases  # noqa: E402

import freecad_blend  # noqa: E402
from freecad_blend.errors import BlendError  # noqa: E402

INNER = ("edge-transitional", "transitional-transitional", "transitional-centre", "centre-centre")


def _measure(result):
    solid = result.shape
    assert solid.isValid()
    solid.check(True)
    assert len(solid.Solids) == 1
    (rep,) = result.report.vertices.values()
    inner = max(rep["measured"][k]["angle"] for k in INNER)
    base_angle = rep["measured"]["transitional-base"]["angle"]
    base_gap = rep["measured"]["transitional-base"]["gap"]
    return result.report.continuity, rep, inner, base_angle, base_gap


@pytest.mark.freecad
@pytest.mark.parametrize("case", ["box_variable", "l_block", "cylinder_corner"])
def test_corner(case):
    label, shape, names, radius, _ = getattr(cases, case)()
    cont, rep, inner, base_angle, base_gap = _measure(freecad_blend.blend(shape, names, radius))
    assert inner <= 0.01, (label, rep["measured"])
    assert base_angle <= 0.1 and base_gap <= 1e-4, (label, rep["measured"])
    assert cont.max_angle(kind="smooth") <= 0.1
    assert cont.max_gap(kind="smooth") <= 1e-4
    assert max(rep["spring_deviation"]) <= 1e-4


@pytest.mark.freecad
@pytest.mark.parametrize("n", [4, 5, 6, 7])
def test_irregular_apex(n):
    # n = 6 (an even number of centre patches without symmetry) missed G1 by 1.13 deg with the
    # D curves fixed before the solve; the alternating D-curve passes bring it to ~1e-3 deg
    label, shape, names, radius, _ = cases.irregular_apex(n)
    cont, rep, inner, base_angle, base_gap = _measure(freecad_blend.blend(shape, names, radius))
    assert inner <= 0.01 and base_angle <= 0.1 and base_gap <= 1e-4, rep["measured"]
    assert cont.max_angle(kind="smooth") <= 0.01
    assert cont.max_gap(kind="smooth") <= 1e-4


@pytest.mark.freecad
def test_dart_with_room_for_its_acute_faces():
    # mixed convexity on two base faces (each carries the concave blend and a convex one)
    label, shape, names, radius, _ = cases.dart()
    result = freecad_blend.blend(shape, names, radius, setback=12.0)
    cont, rep, inner, base_angle, base_gap = _measure(result)
    assert inner <= 0.01 and base_angle <= 0.1 and base_gap <= 1e-4, rep["measured"]
    assert cont.max_angle(kind="smooth") <= 0.01
    assert result.shape.Volume < shape.Volume


@pytest.mark.freecad
def test_cylinder_corner_spring_stays_on_the_cylinder():
    label, shape, names, radius, _ = cases.cylinder_corner()
    result = freecad_blend.blend(shape, names, radius)
    (rep,) = result.report.vertices.values()
    # the spring on the cylinder is not exact (it is on the two planes) but within tolerance,
    # checked over at least 100 samples
    assert min(rep["spring_samples"]) >= 100
    assert 0.0 < max(rep["spring_deviation"]) <= 1e-4


@pytest.mark.freecad
def test_dart_below_the_smallest_practical_setback_names_it():
    # the concave edge's deep groove puts its contact curves 4.9 mm from the edge; a given
    # setback of 1.5 r = 2.25 mm is below that, and the message says so consistently
    label, shape, names, radius, _ = cases.dart()
    with pytest.raises(BlendError) as err:
        freecad_blend.blend(shape, names, radius, setback=2.25)
    assert err.value.place is not None and err.value.place.startswith("Vertex")
    assert err.value.place in str(err.value)
    assert "too small" in str(err.value)
    assert err.value.suggestion > 2.25


@pytest.mark.freecad
@pytest.mark.parametrize("case", ["box_corner", "cylinder_corner"])
@pytest.mark.parametrize("factor", [1.2, 2.0, 3.0])
def test_setback_sweep(case, factor):
    label, shape, names, radius, _ = getattr(cases, case)()
    result = freecad_blend.blend(shape, names, radius, setback=factor * radius)
    cont, rep, inner, base_angle, base_gap = _measure(result)
    assert inner <= 0.01, (label, factor, rep["measured"])
    assert base_angle <= 0.1 and base_gap <= 1e-4, (label, factor, rep["measured"])
