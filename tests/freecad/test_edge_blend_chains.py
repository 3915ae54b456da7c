"""Tangent chains: blended edges that continue each other through a tangent vertex (a slot's rim,
a filleted outline). Each edge keeps its own blend surface, ending exactly at the vertex's normal
plane on the ball it shares with the next edge; valid solid, seams, volume against makeFillet."""

import math

import pytest

FreeCAD = pytest.importorskip("FreeCAD")
import Part  # noqa: E402

import freecad_blend  # noqa: E402
from freecad_blend import BlendError  # noqa: E402
from freecad_blend.occ import global_blend  # noqa: E402

V = FreeCAD.Vector


def _stadium(cx, cy, half, r, z):
    """Line-arc-line-arc wire: a slot of width 2 r whose arc centres are half apart from cx."""
    p1, p2 = V(cx - half, cy - r, z), V(cx + half, cy - r, z)
    p3, p4 = V(cx + half, cy + r, z), V(cx - half, cy + r, z)
    return Part.Wire(
        [
            Part.LineSegment(p1, p2).toShape(),
            Part.Arc(p2, V(cx + half + r, cy, z), p3).toShape(),
            Part.LineSegment(p3, p4).toShape(),
            Part.Arc(p4, V(cx - half - r, cy, z), p1).toShape(),
        ]
    )


def _slot_plate():
    """A 40 x 30 x 10 plate with a blind rounded-end slot (12 + 2 x 4 mm long, 8 wide, 6 deep):
    its top rim is a convex line-arc-line-arc chain, its floor rim a concave one."""
    plate = Part.makeBox(40, 30, 10)
    pocket = Part.Face(_stadium(20, 15, 6, 4, 4)).extrude(V(0, 0, 7))
    return plate.cut(pocket).removeSplitter()


def _filleted_block():
    """A 30 x 20 x 10 block whose four vertical edges are OCCT fillets of 3 mm: its top
    outline is a closed line-arc chain of 8 edges."""
    box = Part.makeBox(30, 20, 10)
    upright = [e for e in box.Edges if abs(e.tangentAt(e.FirstParameter).z) > 0.99]
    return box.makeFillet(3.0, upright)


def _edges_at_height(shape, z, inside=None):
    out = []
    for i, e in enumerate(shape.Edges):
        if all(abs(v.Point.z - z) < 1e-9 for v in e.Vertexes) and (inside is None or inside(e)):
            out.append(f"Edge{i + 1}")
    return out


def _in_slot(e):
    return all(13.0 < v.Point.x < 27.0 and 10.0 < v.Point.y < 20.0 for v in e.Vertexes)


def _face_index(solid, face):
    return next(f"Face{i + 1}" for i, f in enumerate(solid.Faces) if f.isSame(face))


def _check_chain(shape, edges, radius, convex, res=None):
    res = res or freecad_blend.blend(shape, edges, radius)
    solid = res.shape
    assert solid.ShapeType == "Solid"
    assert solid.isValid()
    solid.check(True)
    n = len(edges)
    assert sorted(res.blends) == sorted(edges)
    assert all(b.info["ends"] == ["joint", "joint"] for b in res.blends.values())
    blend_faces = {_face_index(solid, f) for f in res.faces["edge_blend"]}
    assert len(blend_faces) == n
    rep = res.report.continuity
    # the seams between successive pieces of the closed chain, and against the base faces
    joints = [e for e in rep.edges if e.face_a in blend_faces and e.face_b in blend_faces]
    contacts = [e for e in rep.edges if (e.face_a in blend_faces) != (e.face_b in blend_faces)]
    assert len(joints) == n
    assert len(contacts) == 2 * n
    for seam in joints + contacts:
        assert seam.kind == "smooth"
        assert seam.max_angle <= 0.01, seam
        assert seam.max_gap <= 1e-4, seam
    dv = solid.Volume - shape.Volume
    assert (dv < 0) if convex else (dv > 0)
    ref = shape.makeFillet(radius, [shape.Edges[int(e[4:]) - 1] for e in edges])
    assert dv == pytest.approx(ref.Volume - shape.Volume, rel=1e-4)
    return res


@pytest.mark.freecad
def test_slot_rim_convex():
    shape = _slot_plate()
    rim = _edges_at_height(shape, 10.0, _in_slot)
    assert [type(shape.Edges[int(e[4:]) - 1].Curve).__name__ for e in rim].count("Circle") == 2
    assert len(rim) == 4
    _check_chain(shape, rim, 1.0, convex=True)


@pytest.mark.freecad
def test_slot_floor_rim_concave():
    shape = _slot_plate()
    rim = _edges_at_height(shape, 4.0)
    assert len(rim) == 4
    res = _check_chain(shape, rim, 1.0, convex=False)
    # the smooth edges between the slot's flat and round walls are cut at the contact points
    cut = {ename for b in res.blends.values() for _, ename, _ in b.joint_cuts}
    assert len(cut) == 4


@pytest.mark.freecad
def test_filleted_block_top_outline():
    shape = _filleted_block()
    top = _edges_at_height(shape, 10.0)
    assert len(top) == 8
    _check_chain(shape, top, 1.0, convex=True)


def _in_middle(e):
    return all(13.0 < v.Point.x < 27.0 and 9.0 < v.Point.y < 21.0 for v in e.Vertexes)


@pytest.mark.freecad
@pytest.mark.parametrize("z,convex", [(10.0, True), (4.0, False)], ids=["top_rim", "base_rim"])
def test_rounded_end_boss(z, convex):
    """A stadium boss on a plate: its top rim (convex) and its base rim (concave, a hole loop of
    the plate's top face)."""
    plate = Part.makeBox(40, 30, 4)
    boss = Part.Face(_stadium(20, 15, 6, 4, 4)).extrude(V(0, 0, 6))
    shape = plate.fuse(boss).removeSplitter()
    rim = _edges_at_height(shape, z, _in_middle)
    assert len(rim) == 4
    _check_chain(shape, rim, 1.0, convex=convex)


@pytest.mark.freecad
def test_tapered_slot_rim():
    """A slot whose walls lean out (a ruled loft: planes and cones): the smooth edges between
    the walls are sloped lines in the joints' normal planes."""
    lower = _stadium(20, 15, 6, 3.0, 3.0)
    upper = _stadium(20, 15, 6, 4.0, 11.0)
    shape = Part.makeBox(40, 30, 10).cut(Part.makeLoft([lower, upper], True, True))
    shape = shape.removeSplitter()
    assert sorted({type(f.Surface).__name__ for f in shape.Faces}) == ["Cone", "Plane"]
    rim = _edges_at_height(shape, 10.0, _in_middle)
    assert len(rim) == 4
    _check_chain(shape, rim, 1.0, convex=True)


@pytest.mark.freecad
def test_open_chain_line_arc_line_with_box_ends():
    """A block with one rounded vertical edge: its top line-arc-line (only the arc given) is an
    open chain whose two ends meet the block's end faces (box-like ends)."""
    box = Part.makeBox(30, 20, 10)
    upright = next(
        e
        for e in box.Edges
        if abs(e.tangentAt(e.FirstParameter).z) > 0.99
        and e.Vertexes[0].Point.x > 1
        and e.Vertexes[0].Point.y > 1
    )
    shape = box.makeFillet(4.0, [upright])
    arc = [
        f"Edge{i + 1}"
        for i, e in enumerate(shape.Edges)
        if isinstance(e.Curve, Part.Circle) and all(abs(v.Point.z - 10) < 1e-9 for v in e.Vertexes)
    ]
    assert len(arc) == 1
    res = freecad_blend.blend(shape, arc, 2.0)
    assert len(res.blends) == 3
    ends = sorted(sorted(info["ends"]) for info in res.report.blends.values())
    assert ends == [["cap", "joint"], ["cap", "joint"], ["joint", "joint"]]
    solid = res.shape
    assert solid.isValid()
    solid.check(True)
    rep = res.report.continuity
    assert len(rep.smooth()) == 2 * 3 + 2 + 2  # contacts, joints, the fillet's two seams
    assert rep.max_angle(kind="smooth") <= 0.01
    assert max(e.max_gap for e in rep.edges) <= 1e-4
    ref = shape.makeFillet(2.0, [shape.Edges[int(arc[0][4:]) - 1]])  # OCCT propagates too
    assert solid.Volume - shape.Volume == pytest.approx(ref.Volume - shape.Volume, rel=1e-4)


@pytest.mark.freecad
@pytest.mark.parametrize("radius", [0.5, 1.0])
def test_outline_after_a_variable_radius_fillet(radius):
    """The top outline of a block whose vertical edges carry OCCT variable-radius fillets
    (2 -> 4 mm, B-spline faces): the smooth edges between the fillets and the sides lean off
    the joints' normal planes, so each piece hands over where its contact crosses them: the
    lines run on past their vertices, the fillets' top edges start after theirs."""
    box = Part.makeBox(30, 20, 10)
    upright = [e for e in box.Edges if abs(e.tangentAt(e.FirstParameter).z) > 0.99]
    shape = box.makeFillet(2.0, 4.0, upright)
    top = _edges_at_height(shape, 10.0)
    assert len(top) == 8
    res = _check_chain(shape, top, radius, convex=True)
    outside = [b.positions[0] < -1e-6 and b.positions[-1] > 1 + 1e-6 for b in res.blends.values()]
    inside = [b.positions[0] > 1e-6 and b.positions[-1] < 1 - 1e-6 for b in res.blends.values()]
    assert sum(outside) == 4 and sum(inside) == 4


@pytest.mark.freecad
def test_one_edge_takes_its_chain_along():
    """Like Part Fillet, one edge of a chain given with a constant radius blends the chain."""
    shape = _slot_plate()
    rim = _edges_at_height(shape, 10.0, _in_slot)
    res = freecad_blend.blend(shape, rim[:1], 1.0)
    assert sorted(res.blends) == sorted(rim)
    sources = {n: info.get("propagated_from") for n, info in res.report.blends.items()}
    assert sources == {n: (None if n == rim[0] else rim[0]) for n in rim}
    _check_chain(shape, rim, 1.0, convex=True, res=res)
    # without propagation the end at the tangent vertex is refused by name
    with pytest.raises(BlendError, match="continues tangentially into") as err:
        freecad_blend.blend(shape, rim[:1], 1.0, propagate=False)
    assert err.value.place.startswith("Vertex")


@pytest.mark.freecad
def test_different_radii_at_a_joint_are_refused():
    shape = _slot_plate()
    rim = _edges_at_height(shape, 10.0, _in_slot)
    radius = {n: 1.0 for n in rim}
    radius[rim[0]] = 1.5
    with pytest.raises(BlendError, match="different radii") as err:
        freecad_blend.blend(shape, rim, radius)
    assert err.value.place.startswith("Vertex")


def _creased_block():
    """A block whose front top edge runs straight on through Vertex at x = 5, where the front
    face creases: vertical for x < 5, leaning back 20 deg beyond. The two top edges are tangent
    but their front faces are not."""
    box = Part.makeBox(10, 10, 10)
    lean = math.tan(math.radians(20.0))
    wedge = Part.Face(
        Part.makePolygon([V(5, 0, 10), V(5, 0, 0), V(5, 10 * lean, 0), V(5, 0, 10)])
    ).extrude(V(6, 0, 0))
    return box.cut(wedge).removeSplitter()


@pytest.mark.freecad
def test_joint_between_creased_faces_is_refused_naming_the_vertex():
    shape = _creased_block()
    front = [
        f"Edge{i + 1}"
        for i, e in enumerate(shape.Edges)
        if all(abs(v.Point.z - 10) < 1e-9 and abs(v.Point.y) < 1e-9 for v in e.Vertexes)
    ]
    assert len(front) == 2
    vx = next(i for i, v in enumerate(shape.Vertexes) if (v.Point - V(5, 0, 10)).Length < 1e-9)
    with pytest.raises(BlendError, match="are not tangent across it") as err:
        freecad_blend.blend(shape, front, 1.0)
    assert err.value.place == f"Vertex{vx + 1}"
    assert f"Vertex{vx + 1}" in str(err.value)
    assert "20 deg" in str(err.value)


@pytest.mark.freecad
def test_all_blends_through_tangent_joints():
    """blend(shape, "all", r): the planner hands the chains' tangent joints to the edge blender
    instead of refusing them (the two outlines of the filleted block: 16 joints, no corner)."""
    shape = _filleted_block()
    plan = global_blend.plan(shape, "all", 1.0)
    joints = [i for i in plan.interactions if i.kind == "tangent_joint"]
    assert len(joints) == 16 and all(i.handled for i in joints)
    assert plan.corners == {}
    assert sorted(len(c) for c in plan.chains) == [8, 8]
    res = freecad_blend.blend(shape, "all", 1.0)
    solid = res.shape
    assert solid.isValid()
    solid.check(True)
    rep = res.report.continuity
    assert rep.max_angle(kind="smooth") <= 0.01
    assert rep.max_gap(kind="smooth") <= 1e-4
    edges = _edges_at_height(shape, 10.0) + _edges_at_height(shape, 0.0)
    ref = shape.makeFillet(1.0, [shape.Edges[int(e[4:]) - 1] for e in edges])
    assert solid.Volume - shape.Volume == pytest.approx(ref.Volume - shape.Volume, rel=1e-4)


@pytest.mark.freecad
def test_all_on_an_already_blended_box():
    """A box with one OCCT fillet, every sharp edge at 0.5 mm: the two line-arc-line rims of
    the end faces are open chains whose ends go to setback corners with the other edges."""
    box = Part.makeBox(10, 10, 10)
    shape = box.makeFillet(2.0, [box.Edges[0]])
    res = freecad_blend.blend(shape, "all", 0.5)
    solid = res.shape
    assert solid.isValid()
    solid.check(True)
    ends = [info["ends"] for info in res.report.blends.values()]
    assert sum(e.count("joint") for e in ends) == 8  # 4 joints, two blends each
    assert sum(e.count("setback") for e in ends) == 18  # 6 corners of 3 edges
    blend_faces = {_face_index(solid, f) for f in res.faces["edge_blend"]}
    rep = res.report.continuity
    joints = [e for e in rep.edges if e.face_a in blend_faces and e.face_b in blend_faces]
    assert len(joints) == 4
    assert max(e.max_angle for e in joints) <= 0.01
    assert max(e.max_gap for e in joints) <= 1e-4
    assert rep.max_angle(kind="smooth") <= 0.05
    assert rep.max_gap(kind="smooth") <= 1e-4
