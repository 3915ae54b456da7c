"""The STEP lever with ``blend(shape, "all", 2)``: 20 edges and 12 three-edge convex corners
(issue 7's "done when" for a part with corners): one valid solid, the right volume, every smooth
seam at issue 5's figures, the STEP round trip, booleans and the FEM mesh afterwards (checks in
global_all_checks.py).

Every edge of the lever is convex, so the blended solid lies inside the original one and its
volume change is close to the sum over the edges of the rolling-ball section times the edge
length (the corners take a little more or less than the overlap of two prisms there).
"""

import sys
from pathlib import Path

import pytest

pytest.importorskip("FreeCAD")

sys.path.insert(0, str(Path(__file__).parent))
import global_all_checks as checks  # noqa: E402

import freecad_blend  # noqa: E402
from freecad_blend.occ import parts  # noqa: E402

pytestmark = pytest.mark.freecad

RADIUS = 2.0
_CACHE = {}


def _lever_all():
    if not _CACHE:
        shape = parts.step_lever()
        _CACHE["shape"] = shape
        _CACHE["result"] = freecad_blend.blend(shape, "all", RADIUS)
    return _CACHE["shape"], _CACHE["result"]


def test_lever_all_is_one_valid_solid_inside_the_part():
    shape, result = _lever_all()
    checks.assert_solid(
        shape,
        result.shape,
        RADIUS,
        convex=True,
        faces=[f for fs in result.faces.values() for f in fs],
    )
    assert len(result.faces["edge_blend"]) == 20


def test_lever_all_seams_meet_issue_5():
    # was a strict xfail (one centre-centre seam at 0.0109 deg with vertex_blend 11f79ea); met
    # since the solver stopped scaling round-off equality rows to unit rows (multi-stage work)
    _, result = _lever_all()
    checks.assert_seams(result)


def test_lever_all_survives_step_booleans_and_fem(tmp_path):
    shape, result = _lever_all()
    checks.assert_solid(
        shape,
        result.shape,
        RADIUS,
        convex=True,
        faces=[f for fs in result.faces.values() for f in fs],
    )
    checks.assert_step_booleans_fem(result, tmp_path, max_size=3.0)  # 5 mm: -0.51 %
