"""Setback corners on curved base faces beyond the cylinder (issue 5, item 2).

Six corners of ``vertex_blend_curved_cases`` (a cone, a conical hole, a spherical dome, a
sphere octant, a B-spline bump, each with two planes; two crossing cylinders with one plane) through
``freecad_blend.blend`` at the default setback and at 2 r, measured on the result; the spring
fit's knot insertion on a curved face; the face projectors (closed form and spline Newton)
against OCCT, across periodic seams; the base surface's second fundamental form that the IB
curves and the centre twists follow at the base points (``setback._second_form``).
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("FreeCAD")

sys.path.insert(0, str(Path(__file__).parent))
import FreeCAD  # noqa: E402
import Part  # noqa: E402
import vertex_blend_curved_cases as curved  # noqa: E402

import freecad_blend  # noqa: E402
from freecad_blend.kernel.setback import CornerFace, _second_form  # noqa: E402
from freecad_blend.kernel.setback_spring import fit_spring  # noqa: E402
from freecad_blend.occ.vertex_blend import _projector  # noqa: E402

EXACT = ("edge-transitional", "transitional-transitional", "transitional-centre", "centre-centre")
CASES = {
    "cone": curved.cone_corner,
    "cone_hole": curved.cone_hole_corner,
    "sphere": curved.sphere_corner,
    "bspline": curved.bspline_top_corner,
    "two_cylinders": curved.two_cylinders_corner,
    "sphere_octant": curved.sphere_octant,
}
# the two-cylinder corner at 3.5-5 mm: one centre face folds (BOP self-intersection), so only its
# default setback is asserted (docs/vertex-blends.md, "Curved base faces"); the cone at 3 r cuts
# the frustum's bottom circle at a point 1.4e-7 mm off it (the rebuild's cut tolerance)
PARAMS = [(c, s) for c in CASES for s in ("default", "2r") if (c, s) != ("two_cylinders", "2r")]
PARAMS.append(("cone", "3r"))
FACTORS = {"2r": 2.0, "3r": 3.0}


_BLENDS: dict = {}


def _blend(case, which):
    """(label, input shape, BlendResult, the corner's report), computed once per module."""
    if (case, which) not in _BLENDS:
        label, shape, names, radius, convexity = CASES[case]()
        setback = None if which == "default" else FACTORS[which] * radius
        result = freecad_blend.blend(shape, names, radius, setback=setback)
        (rep,) = result.report.vertices.values()
        _BLENDS[case, which] = (label, shape, result, rep)
    return _BLENDS[case, which]


@pytest.fixture(scope="module", params=PARAMS, ids=[f"{c}-{s}" for c, s in PARAMS])
def blended(request):
    return _blend(*request.param)


@pytest.mark.freecad
def test_one_valid_solid(blended):
    label, shape, result, rep = blended
    solid = result.shape
    assert solid.isValid() and len(solid.Solids) == 1, label
    solid.check(True)
    assert len(result.faces["transitional"]) == 3 and len(result.faces["center"]) == 3
    assert rep["faces"] == {"transitional": 3, "center": 3}
    # the corner's faces are B-spline faces of the solid
    kinds = {
        type(f.Surface).__name__ for f in result.faces["transitional"] + result.faces["center"]
    }
    assert kinds == {"BSplineSurface"}


@pytest.mark.freecad
def test_seams(blended):
    label, shape, result, rep = blended
    measured = rep["measured"]
    assert max(measured[k]["angle"] for k in EXACT) <= 0.01, (label, measured)
    assert max(measured[k]["gap"] for k in EXACT) <= 1e-6, (label, measured)
    assert measured["transitional-base"]["angle"] <= 0.1, (label, measured)
    assert measured["transitional-base"]["gap"] <= 1e-4, (label, measured)
    cont = result.report.continuity
    assert cont.max_angle(kind="smooth") <= 0.1, label
    assert cont.max_gap(kind="smooth") <= 1e-4, label
    # twist compatibility: the seed's twist at m (with the base's normal part) holds, and the G1
    # equations at m, x and C are met to within the sewing tolerance
    assert max(rep["seed_twist_at_m"]) <= 1e-9, rep["seed_twist_at_m"]
    tw = rep["twist_residual"]
    assert max(tw["m"]) <= 1e-4 and max(tw["x"]) <= 1e-5 and tw["C"] <= 1e-5, (label, tw)


@pytest.mark.freecad
def test_springs_on_curved_and_planar_faces(blended):
    label, shape, result, rep = blended
    kinds = [type(shape.Faces[int(n[4:]) - 1].Surface).__name__ for n in rep["base_faces"]]
    assert sum(k != "Plane" for k in kinds) == (2 if "two cylinders" in label else 1), kinds
    assert min(rep["spring_samples"]) >= 100
    for kind, knots, dev in zip(kinds, rep["knots_inserted"], rep["spring_deviation"], strict=True):
        if kind == "Plane":
            # the cubic Hermite spring is exact on a plane: no knot
            assert knots == 0 and dev <= 1e-12, (label, kinds, rep["knots_inserted"])
        else:
            # on the curved face it is a fit, within the spring tolerance over >= 100 samples
            assert 1e-8 < dev <= 1e-4, (label, kind, dev)


@pytest.mark.freecad
def test_cone_hole_spring_needs_a_knot_at_a_longer_setback():
    # at 3 mm the degree-5 spring on the concave cone misses the 1e-4 mm tolerance by itself; one
    # knot in the middle of its span brings it within (4.3e-6 mm)
    label, shape, result, rep = _blend("cone_hole", "2r")
    kinds = [type(shape.Faces[int(n[4:]) - 1].Surface).__name__ for n in rep["base_faces"]]
    cone = kinds.index("Cone")
    assert rep["knots_inserted"][cone] >= 1
    assert rep["spring_deviation"][cone] <= 1e-4


def _pcurve_gap(face, edge, samples=200):
    """Largest distance between ``edge`` and ``face``'s surface along its pcurve (same t)."""
    c2d, a, b = face.curveOnSurface(edge)
    gap = 0.0
    for t in np.linspace(a, b, samples):
        uv = c2d.value(float(t))
        gap = max(gap, (face.Surface.value(uv.x, uv.y) - edge.valueAt(float(t))).Length)
    return gap


@pytest.mark.freecad
@pytest.mark.parametrize("which", ["default", "2r"])
def test_sphere_octant_keeps_its_sphere_face(which):
    # the blended meridian runs into the pole: the pole's edge is consumed, and the rebuilt sphere
    # face is the octant less the blends (it was the sphere's complement, 4533 mm^2 for 628); the
    # meridian blend's contact curve passes 6.4 deg from the pole, where ShapeFix's pcurve was
    # 2.6e-3 mm off: the face is rebuilt on the same sphere with its poles turned away
    label, shape, result, rep = _blend("sphere_octant", which)
    solid = result.shape
    (sphere,) = [f for f in shape.Faces if isinstance(f.Surface, Part.Sphere)]
    (rebuilt,) = [f for f in solid.Faces if isinstance(f.Surface, Part.Sphere)]
    assert 0.6 * sphere.Area < rebuilt.Area < sphere.Area
    assert 0.0 < shape.Volume - solid.Volume < 0.05 * shape.Volume
    # the same sphere
    assert rebuilt.Surface.Radius == pytest.approx(20.0, abs=1e-12)
    assert (rebuilt.Surface.Center - sphere.Surface.Center).Length <= 1e-12
    # every boundary point of the rebuilt face is far from the poles of its surface (> 40 deg)
    axis = np.array(rebuilt.Surface.Axis)
    pts = np.array([p for e in rebuilt.Edges for p in e.discretize(50)]) / 20.0
    assert np.abs(pts @ axis).max() < math.cos(math.radians(40.0))
    # and every pcurve is within its edge's tolerance, which is within the spring tolerance
    for edge in rebuilt.Edges:
        gap = _pcurve_gap(rebuilt, edge)
        assert gap <= edge.Tolerance <= 1e-4, (gap, edge.Tolerance)


@pytest.mark.freecad
@pytest.mark.parametrize("tolerance", [1e-4, 1e-6, 1e-8])
def test_spring_fit_inserts_knots_until_within_tolerance(tolerance):
    # a spring across the frustum's cone (the corner's contact-curve ends, rounded): the knots
    # inserted grow as the tolerance tightens, and every check sample is within it
    face = Part.makeCone(15, 10, 20, FreeCAD.Vector(), FreeCAD.Vector(0, 0, 1), 90).Faces[0]
    project = _projector(face)
    (p0, p1), (n0, n1) = project(np.array([[10.5, 2.4, 17.0], [9.9, 3.1, 18.5]]))
    # end derivatives in the tangent planes (the fit keeps them exactly)
    d0 = np.array([0.0, 0.0, 4.0])
    d1 = np.array([-2.0, 6.0, 0.0])
    d0 = d0 - (d0 @ n0) * n0
    d1 = d1 - (d1 @ n1) * n1
    spring = fit_spring(p0, d0, p1, d1, project, tolerance=tolerance)
    assert spring.max_deviation <= tolerance
    assert spring.samples >= 100
    coarse = fit_spring(p0, d0, p1, d1, project, tolerance=tolerance, max_knots=0)
    if coarse.max_deviation > tolerance or coarse.max_tilt > 0.01:
        assert spring.knots_inserted > 0
    else:
        assert spring.knots_inserted == 0
    if tolerance <= 1e-6:
        assert spring.knots_inserted > 0
    plane = _projector(Part.makeBox(5, 5, 5).Faces[0])  # x = 0
    flat = fit_spring(
        np.zeros(3), np.array([0, 3.0, 0]), np.array([0, 1.0, 2.0]), np.array([0, 0, 3.0]), plane
    )
    assert flat.knots_inserted == 0 and flat.max_deviation <= 1e-12


def _faces_for_projection():
    out = [
        ("cone", Part.makeCone(15, 10, 20).Faces[0]),
        ("cone opening", Part.makeCone(5, 12, 20).Faces[0]),
        ("sphere", Part.makeSphere(20).Faces[0]),
        ("cylinder", Part.makeCylinder(15, 20).Faces[0]),
    ]
    label, shape, *_ = curved.bspline_top_corner()
    out += [("bspline", f) for f in shape.Faces if isinstance(f.Surface, Part.BSplineSurface)]
    return out


@pytest.mark.freecad
def test_projector_agrees_with_occt():
    rng = np.random.default_rng(3)
    for name, face in _faces_for_projection():
        surf = face.Surface
        u = rng.uniform(*face.ParameterRange[:2], 60)
        v = rng.uniform(*face.ParameterRange[2:], 60)
        base = np.array([surf.value(a, b) for a, b in zip(u, v, strict=True)])
        normal = np.array([surf.normal(a, b) for a, b in zip(u, v, strict=True)])
        closest, normals = _projector(face)(base + rng.uniform(-1.0, 1.0, (60, 1)) * normal)
        assert np.abs(closest - base).max() <= 1e-9, name
        assert np.abs(np.abs(np.sum(normals * normal, axis=1)) - 1.0).max() <= 1e-12, name
        # one orientation over the face: the same side as OCCT's normal everywhere
        side = np.sign(np.sum(normals * normal, axis=1))
        assert np.all(side == side[0]), name


@pytest.mark.freecad
@pytest.mark.parametrize("kind", ["sphere", "cylinder", "cone"])
def test_projector_across_the_seam(kind):
    # points on both sides of the periodic seam (u = 0 = 2 pi)
    if kind == "sphere":
        face = Part.makeSphere(20).Faces[0]
    elif kind == "cylinder":
        face = Part.makeCylinder(15, 20).Faces[0]
    else:
        face = Part.makeCone(15, 10, 20).Faces[0]
    surf = face.Surface
    rng = np.random.default_rng(5)
    u = np.concatenate([rng.uniform(-0.05, 0.0, 20), rng.uniform(0.0, 0.05, 20)])
    v_lo, v_hi = face.ParameterRange[2:]
    v = rng.uniform(v_lo + 0.3 * (v_hi - v_lo), v_hi - 0.3 * (v_hi - v_lo), 40)
    uv = [(float(a) % (2 * math.pi), float(b)) for a, b in zip(u, v, strict=True)]
    base = np.array([surf.value(a, b) for a, b in uv])
    normal = np.array([surf.normal(a, b) for a, b in uv])
    closest, normals = _projector(face)(base + rng.uniform(-1.0, 1.0, (40, 1)) * normal)
    assert np.abs(closest - base).max() <= 1e-9
    assert np.abs(np.abs(np.sum(normals * normal, axis=1)) - 1.0).max() <= 1e-12
    side = np.sign(np.sum(normals * normal, axis=1))
    assert np.all(side == side[0])


@pytest.mark.freecad
def test_second_form_of_sphere_cylinder_and_plane():
    sphere = CornerFace(_projector(Part.makeSphere(20).Faces[0]), "sphere")
    cyl = CornerFace(_projector(Part.makeCylinder(15, 20).Faces[0]), "cylinder")
    plane = CornerFace(_projector(Part.makeBox(5, 5, 5).Faces[0]), "plane")
    p = 20.0 * np.array([math.cos(0.3) * math.cos(0.2), math.sin(0.3) * math.cos(0.2), 0.0])
    p[2] = 20.0 * math.sin(0.2)
    _, n = sphere.project(p[None])
    n = n[0]
    a = np.cross(n, [0.0, 0.0, 1.0])
    b = np.cross(n, a)
    # II(a, b) = -dN(a) . b: -(a . b) / R on a sphere with outward normals
    sign = float(np.sign(n @ p))
    assert _second_form(sphere, p, n, a, a) == pytest.approx(-sign * (a @ a) / 20.0, rel=1e-6)
    assert _second_form(sphere, p, n, a + b, a - b) == pytest.approx(0.0, abs=1e-9)
    q = np.array([15.0, 0.0, 7.0])
    _, m = cyl.project(q[None])
    m = m[0]
    sign = float(np.sign(m[0]))
    around = np.array([0.0, 2.0, 0.0])
    along = np.array([0.0, 0.0, 3.0])
    assert _second_form(cyl, q, m, around, around) == pytest.approx(-sign * 4.0 / 15.0, rel=1e-6)
    assert _second_form(cyl, q, m, along, along) == pytest.approx(0.0, abs=1e-9)
    assert _second_form(cyl, q, m, around, along) == pytest.approx(0.0, abs=1e-9)
    origin = np.zeros(3)
    _, k = plane.project(origin[None])
    assert _second_form(plane, origin, k[0], around, along + around) == 0.0
