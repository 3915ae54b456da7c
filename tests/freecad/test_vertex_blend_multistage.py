"""The seed's multi-stage setback split through ``freecad_blend.blend``: apexes with 6, 8, 12 edges.

Regular pyramid apexes n = 6, 8, 12 and the irregular 6- and 8-edge apexes of the corner suite
(vertex_blend_cases.py), blended with ``stages=2``: two centre points joined by a bridge patch,
n + 1 centre faces. Every figure is sampled on the result (the corner's measure_corner report and
the shared continuity checker on the whole solid).
"""

import sys
from pathlib import Path

import pytest

pytest.importorskip("FreeCAD")

sys.path.insert(0, str(Path(__file__).parent))
import vertex_blend_cases as cases  # noqa: E402

import freecad_blend  # noqa: E402
from freecad_blend.kernel.setback_centre import group_sizes, valence_ok  # noqa: E402

EXACT = ("edge-transitional", "transitional-transitional", "transitional-centre", "centre-centre")

CASES = {
    "apex n=6": (lambda: cases.regular_apex(6), None),
    "apex n=8": (lambda: cases.regular_apex(8), None),
    "apex n=12": (lambda: cases.regular_apex(12), None),
    "irregular n=6": (lambda: cases.irregular_apex(6), None),
    "irregular n=8": (lambda: cases.irregular_apex(8), None),
}


@pytest.fixture(scope="module", params=list(CASES))
def blended(request):
    make, setback = CASES[request.param]
    _, shape, names, radius, _ = make()
    result = freecad_blend.blend(shape, names, radius, setback=setback, stages=2)
    return request.param, shape, names, result


@pytest.mark.freecad
def test_multistage_corner_is_one_valid_g1_solid(blended):
    label, shape, names, result = blended
    n = len(names)
    solid = result.shape
    assert solid.isValid()
    solid.check(True)
    assert len(solid.Solids) == 1 and solid.Volume < shape.Volume
    assert len(result.faces["transitional"]) == n
    assert len(result.faces["center"]) == n + 1
    (rep,) = result.report.vertices.values()
    assert rep["stages"] == 2 and rep["faces"]["center"] == n + 1 and len(rep["centres"]) == 2
    assert all(valence_ok(v) for vs in rep["valences"].values() for v in vs), rep["valences"]
    assert sorted(rep["valences"]["C"]) == sorted(g + 1 for g in group_sizes(n))
    for kind in EXACT:
        assert rep["measured"][kind]["angle"] <= 0.01, (label, kind, rep["measured"][kind])
    assert rep["measured"]["transitional-base"]["angle"] <= 0.1
    assert rep["measured"]["transitional-base"]["gap"] <= 1e-4
    tw = rep["twist_residual"]
    assert max(tw["m"]) < 1e-4 and max(tw["x"]) < 1e-4 and max(tw["centres"]) < 1e-4, tw
    cont = result.report.continuity
    assert cont.max_angle(kind="smooth") <= 0.01
    assert cont.max_gap(kind="smooth") <= 1e-4


@pytest.mark.freecad
def test_stages_option_is_checked():
    _, shape, names, radius, _ = cases.regular_apex(6)
    with pytest.raises(freecad_blend.BlendError, match="stages must be"):
        freecad_blend.blend(shape, names, radius, stages=3)
