"""Setback vertex blends on analytic data: planes (box corner, regular apexes) and a sphere.

Every figure is measured by sampling the built patches (kernel.setback.measure_corner), not taken
from the construction; the seed's claims are checked one by one: which seams are exactly G1, the
zero twist at the base points, the centre gamma for n = 3, the collinear triples of the split.
"""

import numpy as np
import pytest

from freecad_blend.kernel import bezier
from freecad_blend.kernel.setback import (
    CornerEnd,
    CornerFace,
    SetbackError,
    build_corner,
    centre_gamma,
    measure_corner,
)
from freecad_blend.kernel.setback_analytic import (
    planar_corner_ends,
    regular_apex_normals,
    sphere_projector,
)
from freecad_blend.kernel.setback_spring import fit_spring, split_curve


def _corner(normals, radii, setbacks):
    surfaces, projectors = planar_corner_ends(normals, radii, setbacks)
    setbacks = np.broadcast_to(np.asarray(setbacks, dtype=float), (len(surfaces),))
    ends = [CornerEnd(s, float(d), -1) for s, d in zip(surfaces, setbacks, strict=True)]
    faces = [CornerFace(p) for p in projectors]
    return build_corner(ends, faces), ends, faces


@pytest.fixture(scope="module")
def box():
    return _corner(np.eye(3), 2.0, 4.0)


def test_bezier_split_and_elevate_are_exact():
    rng = np.random.default_rng(5)
    ctrl = rng.normal(size=(6, 3))
    left, right = bezier.split(ctrl, 0.5)
    t = np.linspace(0, 1, 11)
    assert np.allclose(bezier.evaluate(left, t), bezier.evaluate(ctrl, 0.5 * t), atol=1e-13)
    assert np.allclose(bezier.evaluate(right, t), bezier.evaluate(ctrl, 0.5 + 0.5 * t), atol=1e-13)
    assert np.allclose(bezier.evaluate(bezier.elevate(ctrl, 9), t), bezier.evaluate(ctrl, t))
    f, g = rng.normal(size=3), rng.normal(size=(5, 1))
    prod = np.einsum("kij,i,jd->kd", bezier.product_matrix(2, 4), f, g)
    want = bezier.evaluate(f[:, None], t) * bezier.evaluate(g, t)
    assert np.allclose(bezier.evaluate(prod, t), want, atol=1e-12)


def test_spring_on_a_sphere_inserts_knots_until_within_tolerance():
    proj = sphere_projector(np.zeros(3), 10.0)
    a, b = np.array([10.0, 0, 0]), np.array([0, 10.0, 0])
    spring = fit_spring(a, [0, 12.0, 4.0], b, [-12.0, 0, -4.0], proj, tolerance=1e-4)
    assert spring.knots_inserted > 0
    assert spring.samples >= 100
    s = np.linspace(0, 1, 777)
    pts = spring.curve.evaluate(s)
    assert np.abs(np.linalg.norm(pts, axis=1) - 10.0).max() <= 1e-4
    # the end tangents continue the contact curves exactly
    ders = spring.curve.derivatives(np.array([0.0, 1.0]), 1)[:, 1]
    assert np.allclose(ders, [[0, 12.0, 4.0], [-12.0, 0, -4.0]], atol=1e-9)
    left, right = split_curve(spring.curve, 0.5)
    assert np.allclose(left.evaluate([1.0]), spring.curve.evaluate([0.5]), atol=1e-12)


def test_box_corner_seams_the_seed_makes_exact_are_exact(box):
    corner, ends, faces = box
    m = measure_corner(corner, ends, faces)
    for kind in ("transitional-transitional", "transitional-centre", "centre-centre"):
        gap, angle = m[kind]
        assert gap < 1e-9, kind
        assert angle < 1e-6, kind
    # planar base faces: the construction keeps every control point next to a spring in the plane
    gap, angle = m["transitional-base"]
    assert gap < 1e-9 and angle < 1e-6
    gap, angle = m["edge-transitional"]
    assert gap < 1e-5 and angle < 0.01
    assert corner.report["knots_inserted"] == [0, 0, 0]


def test_box_corner_twist_residuals_and_seed_twist(box):
    corner, _, _ = box
    tw = corner.report["twist_residual"]
    assert max(tw["m"]) < 1e-8 and max(tw["x"]) < 1e-8 and tw["C"] < 1e-8
    # the seed's twist correction at the base points, C11 - m = (e1 - m) + (e4 - m)
    assert max(corner.report["seed_twist_at_m"]) < 1e-8
    # the seed's n = 3 centre condition: gamma(C) = 1 when the three tangents at C sum to zero
    assert centre_gamma(3) == pytest.approx(1.0)
    net = corner.network
    d_tangents = np.array(
        [p * (d[-2] - d[-1]) for d, p in zip(net["d"], [corner.report["degree"]] * 3, strict=True)]
    )
    assert np.linalg.norm(d_tangents.sum(axis=0)) < 1e-9 * np.linalg.norm(d_tangents)


def test_split_seam_has_collinear_triples_with_equal_ratio(box):
    corner, _, _ = box
    for i in range(3):
        left, right = corner.transitional[2 * i], corner.transitional[2 * i + 1]
        a, b, c = left.poles[-2], left.poles[-1], right.poles[1]
        assert np.allclose(b - a, c - b, atol=1e-12)


def test_base_points_ring_lies_in_the_tangent_plane(box):
    corner, _, faces = box
    for i, m in enumerate(corner.network["base_points"]):
        q = corner.center[i].poles
        normal = faces[i].project(m[None, :])[1][0]
        ring = np.array([q[1, 0], q[0, 1], q[1, 1]]) - m
        assert np.abs(ring @ normal).max() < 1e-9


@pytest.mark.parametrize("n", [4, 5, 6, 8, 12])
def test_regular_apex_is_exact_g1(n):
    corner, ends, faces = _corner(regular_apex_normals(n, 45), 1.0, 3.0)
    m = measure_corner(corner, ends, faces, samples=40)
    for kind in (
        "transitional-transitional",
        "transitional-centre",
        "centre-centre",
        "transitional-base",
    ):
        assert m[kind][1] < 1e-3, (n, kind, m[kind])
    assert m["edge-transitional"][1] < 0.01
    # "auto": the seed's two-stage split (one more centre patch, the bridge) for even n >= 6
    two = n >= 6 and n % 2 == 0
    assert corner.report["stages"] == (2 if two else 1)
    assert len(corner.transitional) == 2 * n and len(corner.center) == n + two


def test_unequal_radii_box_corner():
    corner, ends, faces = _corner(np.eye(3), [1.0, 2.0, 3.0], [4.0, 5.0, 6.0])
    m = measure_corner(corner, ends, faces)
    assert max(v[1] for k, v in m.items() if k != "edge-transitional") < 1e-6
    assert m["edge-transitional"][1] < 0.01


def test_setback_smaller_than_the_radius_is_refused():
    with pytest.raises(SetbackError) as err:
        _corner(np.eye(3), 2.0, 1.0)
    assert err.value.reason == "setback too small"


def test_coons_nets_interpolate_their_boundaries_and_rows():
    from freecad_blend.kernel.coons import coons_net, hermite_coons_net, twist_vectors

    rng = np.random.default_rng(7)
    net0 = rng.normal(size=(6, 6, 3))
    bottom, top, left, right = net0[:, 0], net0[:, -1], net0[0, :], net0[-1, :]
    net = coons_net(bottom, top, left, right)
    for got, want in ((net[:, 0], bottom), (net[:, -1], top), (net[0], left), (net[-1], right)):
        assert np.allclose(got, want)
    # a bilinear net is reproduced exactly, and its corner twists are constant
    s, t = np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 6), indexing="ij")
    bil = np.stack([s, t, s * t], axis=2)
    assert np.allclose(coons_net(bil[:, 0], bil[:, -1], bil[0], bil[-1]), bil)
    assert np.allclose(twist_vectors(bil), [[0, 0, 1]] * 4)
    h = hermite_coons_net(
        bottom, top, left, right, net0[:, 1], net0[:, -2], net0[1, :], net0[-2, :]
    )
    assert np.allclose(h[2:4, 1], net0[2:4, 1]) and np.allclose(h[1, 2:4], net0[1, 2:4])
    assert np.allclose(h[:, 0], bottom) and np.allclose(h[-1], right)
