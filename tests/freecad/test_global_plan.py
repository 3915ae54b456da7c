"""The global blending planner: which edges, chains, corners and ends, and every interaction
handled or refused with the place named (issue 7, item 1). No surface is built here."""

import math

import pytest

FreeCAD = pytest.importorskip("FreeCAD")
import Part  # noqa: E402

from freecad_blend import BlendError  # noqa: E402
from freecad_blend.occ import global_blend, parts  # noqa: E402

V = FreeCAD.Vector


def _edge_at(shape, point):
    """Name of the edge whose midpoint is ``point``."""
    for i, e in enumerate(shape.Edges):
        mid = e.valueAt(0.5 * (e.FirstParameter + e.LastParameter))
        if (mid - point).Length < 1e-6:
            return f"Edge{i + 1}"
    raise AssertionError(f"no edge at {point}")


@pytest.mark.freecad
def test_all_on_a_box_finds_twelve_edges_and_eight_corners():
    box = Part.makeBox(20, 30, 40)
    plan = global_blend.plan(box, "all", 2.0)
    assert plan.edges == [f"Edge{i}" for i in range(1, 13)]
    assert len(plan.corners) == 8 and all(len(es) == 3 for es in plan.corners.values())
    assert plan.ends == {} and plan.excluded == {}
    assert len(plan.chains) == 12
    assert all(d == pytest.approx(3.0) for d in plan.setbacks.values())  # 1.5 r by default
    assert all(o == pytest.approx(2.0) for o in plan.offsets.values())  # r tan(45 deg)
    assert plan.interactions == []


@pytest.mark.freecad
def test_all_skips_seams_and_smooth_edges():
    cylinder = Part.makeCylinder(5, 10)
    plan = global_blend.plan(cylinder, "all", 1.0)
    assert len(plan.edges) == 2
    assert sorted(plan.excluded.values()) == ["seam"]
    # an OCCT fillet's seams are smooth: left alone, the rest are sharp
    box = Part.makeBox(10, 10, 10)
    filleted = box.makeFillet(2.0, [box.Edges[0]])
    plan = global_blend.plan(filleted, "all", 0.5, strict=False)
    assert list(plan.excluded.values()).count("smooth") == 2
    assert len(plan.edges) == len(filleted.Edges) - 2


@pytest.mark.freecad
def test_tangent_joints_between_g1_faces_are_handled():
    """The rims of a face next to an OCCT fillet run line-arc-line with tangent joints; the
    faces on each side are G1 across them (the fillet is tangent to the box faces), so the
    planner hands them to the edge blender (tests/freecad/test_edge_blend_chains.py builds
    such chains) and cuts the fillet's smooth seam edges at the contacts."""
    box = Part.makeBox(10, 10, 10)
    filleted = box.makeFillet(2.0, [box.Edges[0]])
    plan = global_blend.plan(filleted, "all", 0.5)
    joints = [i for i in plan.interactions if i.kind == "tangent_joint"]
    assert len(joints) == 4  # two ends of the two arcs
    assert all(i.place.startswith("Vertex") and i.handled for i in joints)
    assert all("cut at the contacts" in i.action for i in joints)
    assert not set(plan.corners) & {i.place for i in joints}
    chained = [c for c in plan.chains if len(c) > 1]
    assert len(chained) == 2 and all(len(c) == 3 for c in chained)


@pytest.mark.freecad
def test_partial_corner_is_refused():
    box = Part.makeBox(10, 10, 10)
    a = _edge_at(box, V(0, 0, 5))
    b = _edge_at(box, V(5, 0, 0))
    c = _edge_at(box, V(0, 5, 0))
    with pytest.raises(BlendError) as err:
        global_blend.plan(box, [a, b], 1.0)
    origin = next(i for i, v in enumerate(box.Vertexes) if v.Point.Length < 1e-9)
    assert err.value.place == f"Vertex{origin + 1}"
    assert f"{c} is not blended" in str(err.value)
    plan = global_blend.plan(box, [a, b, c], 1.0)
    assert list(plan.corners) == [f"Vertex{origin + 1}"]
    assert sorted(plan.corners[f"Vertex{origin + 1}"]) == sorted([a, b, c])
    assert len(plan.ends) == 3  # each edge's far end meets unblended neighbours


@pytest.mark.freecad
def test_single_edges_have_open_ends():
    box = Part.makeBox(10, 10, 10)
    a = _edge_at(box, V(0, 0, 5))
    plan = global_blend.plan(box, [a], 1.0)
    assert plan.corners == {} and len(plan.ends) == 2 and set(plan.ends.values()) == {a}


@pytest.mark.freecad
def test_smooth_or_seam_edges_given_explicitly_are_refused():
    cylinder = Part.makeCylinder(5, 10)
    seam = next(
        f"Edge{i + 1}" for i, e in enumerate(cylinder.Edges) if isinstance(e.Curve, Part.Line)
    )
    with pytest.raises(BlendError, match="seam edge"):
        global_blend.plan(cylinder, [seam], 1.0)


@pytest.mark.freecad
def test_small_face_refused_with_width_and_need():
    shaft = parts.stepped_shaft()
    plan = global_blend.plan(shaft, "all", 2.0, strict=False)
    small = [i for i in plan.refused if i.kind == "small_face"]
    assert len(small) == 2  # the two shoulders, 3 mm wide
    for i in small:
        face = shaft.Faces[int(i.place[4:]) - 1]
        assert isinstance(face.Surface, Part.Plane)
        assert "is 3 mm wide" in i.message and "need 4 mm (2 + 2 mm" in i.message
        assert i.suggestion == pytest.approx(3.0)
    assert global_blend.plan(shaft, "all", 1.4).refused == []


@pytest.mark.freecad
def test_moulded_box_rim_is_consumed_at_one_mm():
    shell = parts.moulded_box()
    with pytest.raises(BlendError) as err:
        global_blend.plan(shell, "all", 1.0)
    rim = shell.Faces[int(err.value.place[4:]) - 1]
    assert rim.CenterOfMass.z == pytest.approx(20.0)  # the rim, 2 mm wide
    assert "is 2 mm wide" in str(err.value) and "need 2 mm" in str(err.value)
    plan = global_blend.plan(shell, "all", 0.8)
    assert len(plan.edges) == 24 and len(plan.corners) == 16


@pytest.mark.freecad
def test_blend_running_off_a_narrow_face():
    """The 2 mm top of a step between its blended outer edge and the unblended concave edge."""
    step = Part.makeBox(20, 10, 10).fuse(Part.makeBox(20, 2, 5, V(0, 10, 0))).removeSplitter()
    top_back = _edge_at(step, V(10, 12, 5))
    plan = global_blend.plan(step, [top_back], 3.0, strict=False)
    assert [i.kind for i in plan.refused] == ["runs_off"]
    assert plan.refused[0].edges == (top_back,)
    assert "would run off the face" in plan.refused[0].message


@pytest.mark.freecad
def test_radius_too_large_for_a_boss_rim():
    bracket = parts.bracket()
    rims = parts.edges_where(bracket, lambda e: parts.is_circle(e, radius=7.0, z=14.0))
    assert len(rims) == 2
    plan = global_blend.plan(bracket, rims, 7.5, strict=False)
    too_large = [i for i in plan.refused if i.kind == "radius_too_large"]
    assert sorted(i.place for i in too_large) == sorted(rims)
    assert all(i.suggestion == pytest.approx(0.99 * 7.0) for i in too_large)
    assert "bends into that face with a radius of 7 mm" in too_large[0].message
    # the boss top is a 4 mm annulus: the same blends also run off it
    assert any(i.kind == "runs_off" for i in plan.refused)
    assert global_blend.plan(bracket, rims, 3.5, strict=False).refused == []


@pytest.mark.freecad
def test_short_edge_setbacks_are_shortened_or_refused():
    plate = Part.makeBox(20, 20, 4)
    plan = global_blend.plan(plate, "all", 1.5)
    short = [i for i in plan.handled if i.kind == "short_edge"]
    assert len(short) == 4  # the four 4 mm vertical edges
    # 1.5 r = 2.25 mm at each end does not fit on 4 mm: both become 0.9 x 4 / 2 = 1.8 mm
    assert sorted(set(round(d, 9) for d in plan.setbacks.values())) == [1.8]
    with pytest.raises(BlendError) as err:
        global_blend.plan(plate, "all", 2.0)
    assert "is 4 mm long" in str(err.value) and "need at least 4.4 mm" in str(err.value)
    assert err.value.suggestion == pytest.approx(4.4)
    # a setback the user gives is never changed: refused where it does not fit
    with pytest.raises(BlendError, match="is 4 mm long"):
        global_blend.plan(plate, "all", 1.5, setback=2.5)


@pytest.mark.freecad
def test_bracket_all_at_one_mm_is_planned():
    bracket = parts.bracket()
    plan = global_blend.plan(bracket, "all", 1.0)
    circles = parts.edges_where(bracket, parts.is_circle)
    assert set(circles) <= set(plan.edges)
    assert len(plan.edges) == len(bracket.Edges) - len(plan.excluded)
    assert sorted(set(plan.excluded.values())) == ["seam"]
    assert all(len(es) == 3 for es in plan.corners.values())
    assert all(d == pytest.approx(1.5) for d in plan.setbacks.values())
    assert plan.offsets[circles[0]] == pytest.approx(math.tan(math.radians(45.0)))


@pytest.mark.freecad
def test_small_triangle_is_consumed_only_where_its_corners_are_refused():
    """The chamfered block: at r 1 the triangle's corners fit (three real corners at its
    vertices); at r 2 its 4.24 mm edges cannot take their setbacks, and it becomes a corner
    without a vertex instead of a refusal."""
    block = parts.chamfered_block()
    at_one = global_blend.plan(block, "all", 1.0)
    assert at_one.virtual == [] and len(at_one.edges) == 15 and len(at_one.corners) == 10
    first = global_blend._plan(block, "all", 2.0, None, 10.0, 1.0, ())
    assert {i.kind for i in first.refused} == {"short_edge"} and len(first.refused) == 3
    plan = global_blend.plan(block, "all", 2.0)
    assert plan.refused == [] and len(plan.virtual) == 1
    corner = plan.virtual[0]
    assert corner.reach == pytest.approx(3.0) and corner.miss < 1e-9
    assert sorted(set(plan.excluded.values())) == [f"consumed by {corner.face}"]
    assert set(plan.excluded) == {i.place for i in first.refused}  # the triangle's own edges
    assert not set(plan.excluded) & set(plan.edges)
    assert plan.ends == {} and len(plan.corners) == 7
    (consumed,) = [i for i in plan.interactions if i.kind == "consumed_face"]
    assert consumed.handled and consumed.place == corner.face
    assert "meet round the virtual vertex (40, 30, 20)" in consumed.message


@pytest.mark.freecad
def test_small_face_that_cannot_be_consumed_is_still_refused():
    """A box with one edge chamfered 1 mm: the 1.41 mm strip's four arriving edges do not meet in
    a point, so the strip cannot be a corner without a vertex; the refusal names it."""
    box = Part.makeBox(20, 20, 20)
    shape = box.makeChamfer(1.0, [box.Edges[0]])
    plan = global_blend.plan(shape, "all", 2.0, strict=False)
    assert plan.virtual == []
    strips = [
        f"Face{j + 1}" for j, f in enumerate(shape.Faces) if f.Area == pytest.approx(20 * 2**0.5)
    ]
    assert len(strips) == 1
    small = [i for i in plan.refused if i.kind == "small_face" and i.place == strips[0]]
    assert len(small) == 1 and "is 1.41 mm wide between" in small[0].message
    assert all(e in small[0].message for e in small[0].edges)
    with pytest.raises(BlendError):
        global_blend.plan(shape, "all", 2.0)
