"""Setback corners on curved base faces beyond the cylinder (issue 5, item 2).

The cone corner (a quarter frustum's top corner: cone, top plane, side plane) through
``freecad_blend.blend`` at two setbacks, measured on the result; the face projector on periodic
surfaces across their seams; the base surface's second fundamental form that the IB curves and
the centre twists at the base points follow (``setback._second_form``). The sphere, B-spline and
conical-hole corners of ``vertex_blend_curved_cases`` do not blend yet (docs/vertex-blends.md,
"Curved base faces").
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("FreeCAD")

sys.path.insert(0, str(Path(__file__).parent))
import FreeCAD  # noqa: E402, F401  (before Part)
import Part  # noqa: E402
import vertex_blend_curved_cases as curved  # noqa: E402

import freecad_blend  # noqa: E402
from freecad_blend.kernel.setback import CornerFace, _second_form  # noqa: E402
from freecad_blend.occ.vertex_blend import _projector  # noqa: E402

EXACT = ("edge-transitional", "transitional-transitional", "transitional-centre", "centre-centre")


@pytest.fixture(scope="module", params=[5.0, 6.0], ids=["setback5", "setback6"])
def cone_blend(request):
    label, shape, names, radius, _, _ = curved.cone_corner()
    result = freecad_blend.blend(shape, names, radius, setback=request.param)
    return shape, result


@pytest.mark.freecad
def test_cone_corner_is_one_valid_solid(cone_blend):
    shape, result = cone_blend
    solid = result.shape
    assert solid.isValid() and len(solid.Solids) == 1
    solid.check(True)
    assert len(result.faces["transitional"]) == 3 and len(result.faces["center"]) == 3
    assert 0.0 < shape.Volume - solid.Volume < 5.0


@pytest.mark.freecad
def test_cone_corner_seams(cone_blend):
    _, result = cone_blend
    (rep,) = result.report.vertices.values()
    measured = rep["measured"]
    assert max(measured[k]["angle"] for k in EXACT) <= 0.01, measured
    assert max(measured[k]["gap"] for k in EXACT) <= 1e-6, measured
    assert measured["transitional-base"]["angle"] <= 0.1, measured
    assert measured["transitional-base"]["gap"] <= 1e-4, measured
    cont = result.report.continuity
    assert cont.max_angle(kind="smooth") <= 0.01
    assert cont.max_gap(kind="smooth") <= 1e-4


@pytest.mark.freecad
def test_cone_spring_needs_knots_the_planes_none(cone_blend):
    shape, result = cone_blend
    (rep,) = result.report.vertices.values()
    # faces in the corner's cyclic order: the cone first (see blend_vertex), then the two planes
    knots = rep["knots_inserted"]
    deviation = rep["spring_deviation"]
    assert knots[0] > 0, knots
    assert knots[1:] == [0, 0], knots
    assert 1e-7 < deviation[0] <= 1e-4, deviation
    assert max(deviation[1:]) <= 1e-12, deviation
    assert min(rep["spring_samples"]) >= 100


@pytest.mark.freecad
@pytest.mark.parametrize("kind", ["sphere", "cylinder", "cone"])
def test_projector_across_the_seam(kind):
    # points on both sides of the periodic seam (u = 0 = 2 pi): the closest point lies on the
    # surface, the offset is along the normal, and the normal is continuous across the seam
    if kind == "sphere":
        face = Part.makeSphere(20).Faces[0]
    elif kind == "cylinder":
        face = Part.makeCylinder(15, 20).Faces[0]
    else:
        face = Part.makeCone(15, 10, 20).Faces[0]
    surf = face.Surface
    project = _projector(face)
    rng = np.random.default_rng(5)
    u = np.concatenate([rng.uniform(-0.05, 0.0, 20), rng.uniform(0.0, 0.05, 20)])
    v_lo, v_hi = face.ParameterRange[2:]
    v = rng.uniform(v_lo + 0.3 * (v_hi - v_lo), v_hi - 0.3 * (v_hi - v_lo), 40)
    base = np.array(
        [surf.value(float(a) % (2 * math.pi), float(b)) for a, b in zip(u, v, strict=True)]
    )
    normal = np.array(
        [surf.normal(float(a) % (2 * math.pi), float(b)) for a, b in zip(u, v, strict=True)]
    )
    offset = rng.uniform(-1.0, 1.0, 40)[:, None]
    closest, normals = project(base + offset * normal)
    assert np.abs(closest - base).max() <= 1e-9
    assert np.abs(np.abs(np.sum(normals * normal, axis=1)) - 1.0).max() <= 1e-12
    # one orientation on both sides of the seam
    assert np.all(np.sum(normals * normals[0], axis=1) > 0.99)


@pytest.mark.freecad
def test_second_form_of_sphere_and_cylinder():
    sphere = CornerFace(_projector(Part.makeSphere(20).Faces[0]), "sphere")
    cyl = CornerFace(_projector(Part.makeCylinder(15, 20).Faces[0]), "cylinder")
    plane = CornerFace(_projector(Part.makeBox(5, 5, 5).Faces[0]), "plane")
    p = np.array([20.0 * math.cos(0.3), 20.0 * math.sin(0.3), 0.0]) * math.cos(0.2)
    p[2] = 20.0 * math.sin(0.2)
    _, n = sphere.project(p[None])
    n = n[0]
    a = np.cross(n, [0.0, 0.0, 1.0])
    b = np.cross(n, a)
    # II = -(a . b) / R relative to the projector's normal (outward here: it points from the
    # centre), so -|a|^2 / R on a sphere in every direction
    sign = float(np.sign(n @ p))
    assert _second_form(sphere, p, n, a, a) == pytest.approx(-sign * (a @ a) / 20.0, rel=1e-6)
    assert _second_form(sphere, p, n, a + b, a - b) == pytest.approx(0.0, abs=1e-9)
    q = np.array([15.0, 0.0, 7.0])
    _, m = cyl.project(q[None])
    m = m[0]
    sign = float(np.sign(m @ np.array([1.0, 0.0, 0.0])))
    around = np.array([0.0, 2.0, 0.0])
    along = np.array([0.0, 0.0, 3.0])
    assert _second_form(cyl, q, m, around, around) == pytest.approx(-sign * 4.0 / 15.0, rel=1e-6)
    assert _second_form(cyl, q, m, along, along) == pytest.approx(0.0, abs=1e-9)
    assert _second_form(cyl, q, m, around, along) == pytest.approx(0.0, abs=1e-9)
    origin = np.zeros(3)
    _, k = plane.project(origin[None])
    assert _second_form(plane, origin, k[0], around, along + around) == 0.0
