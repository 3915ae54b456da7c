"""The STEP lever (``parts.step_lever``) blended whole at 2 mm: twelve three-edge corners, some of
them oblique (a 100 deg vertical edge at the pointed end). Before the alternating D-curve passes
their transitional-centre seams measured up to 0.31 deg (0.019 deg after EDGE's end-face work),
after the passes 0.0109 deg (Vertex7). The cause was in the solver: equality rows of round-off
zeros scaled to unit rows (setback_linear, fixed with the multi-stage split); since then every
corner meets issue 5's 0.01 deg on the exactly-G1 seams in the first solve (measured: <= 1e-5 deg,
no D-curve pass needed)."""

import pytest

pytest.importorskip("FreeCAD")

import freecad_blend  # noqa: E402
from freecad_blend.occ import parts  # noqa: E402

EXACT = ("edge-transitional", "transitional-transitional", "transitional-centre", "centre-centre")


@pytest.mark.freecad
def test_lever_all_edges_every_corner_meets_the_g1_figures():
    shape = parts.step_lever()
    result = freecad_blend.blend(shape, "all", 2.0)
    solid = result.shape
    assert solid.isValid()
    solid.check(True)
    assert len(solid.Solids) == 1
    assert solid.Volume < shape.Volume
    assert len(result.report.vertices) == 12
    within = 0
    for vertex, rep in result.report.vertices.items():
        m = rep["measured"]
        worst = max(m[k]["angle"] for k in EXACT)
        assert worst <= 0.01, (vertex, m)
        within += worst <= 1e-4
        assert m["transitional-base"]["angle"] <= 0.1, (vertex, m)
        assert m["transitional-base"]["gap"] <= 1e-4, (vertex, m)
    # the checker on the whole solid: corner seams and the edge blends' own seams (EDGE's fit
    # leaves ~5e-4 deg between edge blends and base faces)
    assert within == 12
    cont = result.report.continuity
    assert cont.max_angle(kind="smooth") <= 0.01
    assert cont.max_gap(kind="smooth") <= 1e-4
