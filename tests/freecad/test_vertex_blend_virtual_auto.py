"""Corners without a vertex found by ``blend()`` itself (``virtual_vertex=None``, the default):
blended straight edges that end on one small unblended face whose lines meet in a point are
blended round that point, the face consumed; a large face, or edges whose lines do not meet,
keep the normal path (the edge blends end on the face)."""

import sys
from pathlib import Path

import pytest

FreeCAD = pytest.importorskip("FreeCAD")
import Part  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
import vertex_blend_cases as cases  # noqa: E402

import freecad_blend  # noqa: E402
from freecad_blend.occ.vertex_blend import find_virtual_corners, virtual_corner_at  # noqa: E402

V = FreeCAD.Vector
TRIANGLE = 4.5 * 3**0.5  # area of the 3 mm truncation's triangle (mm^2)


def _truncated(cut):
    """A 20 mm box with its corner (20, 20, 20) cut off ``cut`` mm down each edge, and the names
    of the three edges that end on the cut triangle."""
    box = Part.makeBox(20, 20, 20)
    pts = [V(20 - cut, 20, 20), V(20, 20 - cut, 20), V(20, 20, 20 - cut), V(20, 20, 20)]
    tri = ((0, 1, 2), (0, 1, 3), (1, 2, 3), (0, 2, 3))
    faces = [Part.Face(Part.makePolygon([pts[a], pts[b], pts[c], pts[a]])) for a, b, c in tri]
    shape = box.cut(Part.Solid(Part.Shell(faces))).Solids[0]
    names = [
        f"Edge{i + 1}"
        for i, e in enumerate(shape.Edges)
        if abs(e.Length - (20 - cut)) < 1e-9
        and any(v.Point.distanceToPoint(V(20, 20, 20)) < cut + 1e-6 for v in e.Vertexes)
    ]
    return shape, names


@pytest.mark.freecad
def test_blend_finds_the_truncated_corner_by_itself():
    label, shape, names, radius, _ = cases.truncated_corner()
    found = find_virtual_corners(shape, names)
    assert len(found) == 1
    corner = found[0]
    assert sorted(corner.edges) == sorted(names)
    assert corner.reach == pytest.approx(3.0) and corner.miss < 1e-9
    small = shape.Faces[int(corner.face[4:]) - 1]
    assert small.Area == pytest.approx(TRIANGLE)
    # small against the blends too: the triangle reaches 3 mm, at most 3 radii
    assert virtual_corner_at(shape, corner.face, names, radius)[0] == corner
    none, why = virtual_corner_at(shape, corner.face, names, 0.9)
    assert none is None and "3 times the largest radius (0.9 mm)" in why
    result = freecad_blend.blend(shape, names, radius)  # no option given
    solid = result.shape
    assert solid.isValid() and len(solid.Solids) == 1 and solid.Volume < shape.Volume
    solid.check(True)
    info = result.report.vertices["virtual"]
    assert info["consumed_face"] == corner.face and info["vertex"] == "Virtual1"
    assert info["apex"] == pytest.approx([20.0, 20.0, 20.0], abs=1e-9)
    assert info["setback"] == pytest.approx(3.0 + 1.5 * radius)  # reach + 1.5 r by default
    assert "Virtual1" in result.report.vertices
    assert all(abs(f.Area - TRIANGLE) > 1e-6 for f in solid.Faces)  # the triangle is consumed
    assert len(result.faces["transitional"]) == 3 and len(result.faces["center"]) == 3
    cont = result.report.continuity
    assert cont.max_angle(kind="smooth") <= 0.01
    assert cont.max_gap(kind="smooth") <= 1e-4
    # the same corner as the explicit request
    forced = freecad_blend.blend(shape, names, radius, virtual_vertex=True)
    assert forced.shape.Volume == pytest.approx(solid.Volume, rel=1e-9)


@pytest.mark.freecad
def test_a_large_face_is_not_consumed():
    """Cut 12 mm down each edge: the triangle reaches 12 mm from the point where the 8 mm edges
    meet, more than half their length; the edge blends end on it, and it stays."""
    shape, names = _truncated(12.0)
    assert len(names) == 3
    assert find_virtual_corners(shape, names) == []
    triangle = next(
        f"Face{j + 1}" for j, f in enumerate(shape.Faces) if f.Area == pytest.approx(72 * 3**0.5)
    )
    corner, why = virtual_corner_at(shape, triangle, names)
    assert corner is None and "is not small" in why and "12 mm" in why
    result = freecad_blend.blend(shape, names, 1.0)
    assert result.shape.isValid() and len(result.shape.Solids) == 1
    assert "virtual" not in result.report.vertices and result.report.vertices == {}
    assert result.faces["transitional"] == [] and result.faces["center"] == []
    # the big triangle is still a face of the result, trimmed by the three edge blends' ends
    planes = [f for f in result.shape.Faces if isinstance(f.Surface, Part.Plane)]
    tri_normal = V(1, 1, 1).normalize()
    assert any(abs(f.Surface.Axis.dot(tri_normal)) > 1 - 1e-9 for f in planes)
    assert result.report.continuity.max_angle(kind="smooth") <= 0.05


@pytest.mark.freecad
def test_edges_whose_lines_do_not_meet_are_not_a_virtual_corner():
    """A triangular prism's three vertical edges end on the top triangle, but are parallel."""
    prism = Part.Face(Part.makePolygon([V(0, 0, 0), V(20, 0, 0), V(5, 15, 0), V(0, 0, 0)]))
    shape = prism.extrude(V(0, 0, 10))
    names = [
        f"Edge{i + 1}"
        for i, e in enumerate(shape.Edges)
        if abs(e.Vertexes[0].Point.z - e.Vertexes[-1].Point.z) > 5
    ]
    assert len(names) == 3
    assert find_virtual_corners(shape, names) == []
    top = next(
        f"Face{j + 1}" for j, f in enumerate(shape.Faces) if f.CenterOfMass.z == pytest.approx(10)
    )
    assert virtual_corner_at(shape, top, names)[0] is None


@pytest.mark.freecad
def test_virtual_vertex_false_keeps_the_old_refusal():
    label, shape, names, radius, _ = cases.truncated_corner()
    with pytest.raises(freecad_blend.BlendError):
        freecad_blend.blend(shape, names, radius, virtual_vertex=False, check=False)
