"""Regular pyramid apexes with n = 4, 5, 6, 8, 12 blended edges: one valid solid, G1 measured."""

import sys
from pathlib import Path

import pytest

pytest.importorskip("FreeCAD")

sys.path.insert(0, str(Path(__file__).parent))
import vertex_blend_cases as cases  # noqa: E402

import freecad_blend  # noqa: E402


@pytest.mark.freecad
@pytest.mark.parametrize("n", [4, 5, 6, 8, 12])
def test_regular_apex(n):
    label, shape, names, radius, _ = cases.regular_apex(n)
    assert len(names) == n
    result = freecad_blend.blend(shape, names, radius)
    solid = result.shape
    assert solid.isValid()
    solid.check(True)
    assert len(solid.Solids) == 1
    assert solid.Volume < shape.Volume
    (rep,) = result.report.vertices.values()
    # "auto": the seed's two-stage split (one more centre face, the bridge) for even n >= 6
    # (falling back on one stage where the two-stage solves miss); odd n keeps one centre
    extra = 1 if rep["stages"] == 2 else 0
    assert n % 2 == 0 or rep["stages"] == 1
    assert len(result.faces["transitional"]) == n and len(result.faces["center"]) == n + extra
    cont = result.report.continuity
    assert cont.max_angle(kind="smooth") <= 0.01
    assert cont.max_gap(kind="smooth") <= 1e-4
    for kind in (
        "edge-transitional",
        "transitional-transitional",
        "transitional-centre",
        "centre-centre",
    ):
        assert rep["measured"][kind]["angle"] <= 0.01, kind
    assert rep["measured"]["transitional-base"]["angle"] <= 0.1
    assert rep["measured"]["transitional-base"]["gap"] <= 1e-4
