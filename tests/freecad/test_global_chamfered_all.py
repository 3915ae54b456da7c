"""``blend(shape, "all", 2)`` on a block with one corner cut off by a small triangle (issue 7:
"blends that consume a small face"): at r = 2 the triangle's 4.24 mm edges cannot take the
setbacks of corners at its vertices, so the planner consumes it, and the three block edges ending
on it meet in a corner without a vertex where their lines meet (issue 5, item 4). One valid
solid, every smooth seam at issue 5's figures, the STEP round trip (global_all_checks.py)."""

import math
import sys
from pathlib import Path

import pytest

FreeCAD = pytest.importorskip("FreeCAD")
import Part  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
import global_all_checks as checks  # noqa: E402

import freecad_blend  # noqa: E402
from freecad_blend.occ import global_blend, parts  # noqa: E402

pytestmark = pytest.mark.freecad

RADIUS = 2.0
TRIANGLE = 4.5 * 3**0.5  # the 3 mm cut's triangle (mm^2)
EXACT = ("edge-transitional", "transitional-transitional", "transitional-centre", "centre-centre")
_CACHE = {}


def _blended():
    if not _CACHE:
        shape = parts.chamfered_block()
        _CACHE["shape"] = shape
        _CACHE["result"] = freecad_blend.blend(shape, "all", RADIUS)
    return _CACHE["shape"], _CACHE["result"]


def test_the_plan_consumes_the_triangle():
    shape = parts.chamfered_block()
    plan = global_blend.plan(shape, "all", RADIUS)
    assert len(plan.virtual) == 1
    corner = plan.virtual[0]
    assert shape.Faces[int(corner.face[4:]) - 1].Area == pytest.approx(TRIANGLE)
    assert corner.apex == pytest.approx((40.0, 30.0, 20.0), abs=1e-9)
    assert len(plan.edges) == 12 and len(plan.corners) == 7
    assert sorted(plan.excluded.values()) == [f"consumed by {corner.face}"] * 3
    consumed = [i for i in plan.interactions if i.kind == "consumed_face"]
    assert len(consumed) == 1 and consumed[0].handled and consumed[0].place == corner.face
    assert sorted(consumed[0].edges) == sorted(corner.edges)


def test_chamfered_block_all_is_one_valid_solid_inside_the_part():
    """Inside the part but for the blend faces' fitting error; the material taken is the
    rolling-ball prisms of the twelve edges of the whole block (the consumed triangle's edges
    are not blended) and the cut-off tip, plus what the setback corners take beyond the prisms'
    overlap (measured: 344.7 mm^3 against 309.0 for the prisms, 8 corners)."""
    shape, result = _blended()
    solid = result.shape
    assert solid.isValid() and len(solid.Solids) == 1
    solid.check(True)
    faces = [f for fs in result.faces.values() for f in fs]
    assert solid.cut(shape).Volume <= 1e-4 * sum(f.Area for f in faces)
    prisms = checks.prism_volume(Part.makeBox(40, 30, 20), RADIUS)
    assert prisms == pytest.approx(RADIUS**2 * (1 - math.pi / 4) * 360)
    tip = 3.0**3 / 6.0  # the tetrahedron cut off the block
    removed = tip - (solid.Volume - shape.Volume)
    assert prisms <= removed <= 1.2 * prisms, (removed, prisms)
    assert len(result.faces["edge_blend"]) == 12
    assert len(result.faces["transitional"]) == 8 * 3 and len(result.faces["center"]) == 8 * 3
    assert all(abs(f.Area - TRIANGLE) > 1e-6 for f in result.shape.Faces)
    info = result.report.vertices["virtual"]
    assert info["consumed_face"] == global_blend.plan(shape, "all", RADIUS).virtual[0].face
    assert info["setback"] == pytest.approx(3.0 + 1.5 * RADIUS)
    assert len([k for k in result.report.vertices if k != "virtual"]) == 8


def test_chamfered_block_all_seams_meet_issue_5():
    _, result = _blended()
    checks.assert_seams(result)
    for vertex, rep in result.report.vertices.items():
        if vertex == "virtual":
            continue
        m = rep["measured"]
        assert max(m[k]["angle"] for k in EXACT) <= checks.EXACT_G1_DEG, vertex
        assert m["transitional-base"]["angle"] <= checks.BASE_G1_DEG, vertex
        assert m["transitional-base"]["gap"] <= checks.G0_MM, vertex


def test_chamfered_block_all_survives_step_and_booleans(tmp_path):
    _, result = _blended()
    checks.assert_step_booleans_fem(result, tmp_path, max_size=5.0)


def test_two_corners_without_a_vertex_in_one_blend():
    """Both opposite corners cut: two triangles consumed, two virtual corners and six real ones
    in one blend (measured: 346.8 mm^3 less, smooth seams 7.7e-7 deg / 1.2e-13 mm)."""
    shape = parts.chamfered_block(opposite=True)
    plan = global_blend.plan(shape, "all", RADIUS)
    assert len(plan.virtual) == 2 and len(plan.corners) == 6 and len(plan.edges) == 12
    apexes = sorted(tuple(round(x, 9) for x in c.apex) for c in plan.virtual)
    assert apexes == [(0.0, 0.0, 0.0), (40.0, 30.0, 20.0)]
    result = freecad_blend.blend(shape, "all", RADIUS)
    solid = result.shape
    assert solid.isValid() and len(solid.Solids) == 1 and solid.Volume < shape.Volume
    corners = result.report.vertices["virtual"]["corners"]
    assert sorted(c["consumed_face"] for c in corners) == sorted(c.face for c in plan.virtual)
    assert {"Virtual1", "Virtual2"} <= set(result.report.vertices)
    assert len(result.faces["transitional"]) == 8 * 3
    assert all(abs(f.Area - TRIANGLE) > 1e-6 for f in solid.Faces)
    checks.assert_seams(result)
