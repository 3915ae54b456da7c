"""The seed's multi-stage setback split (two centre points and a bridge patch) on exact data.

Exact plane-plane rolling-ball blends (kernel.setback_analytic) at regular pyramid apexes n = 6, 8,
12 and at the irregular 6- and 8-edge apexes of the corner suite (tests/freecad/
vertex_blend_cases.py, same outlines and apex, radius 1.5). Every figure is sampled on the built
patches (measure_corner); the stars at the bounding IB midpoints and at the centre points are
checked against the solved gamma functions, which the solve finds freely.
"""

from math import cos, pi

import numpy as np
import pytest

from freecad_blend.kernel import bezier
from freecad_blend.kernel.setback import CornerEnd, CornerFace, build_corner, measure_corner
from freecad_blend.kernel.setback_analytic import planar_corner_ends, regular_apex_normals
from freecad_blend.kernel.setback_centre import (
    centre_layout,
    group_sizes,
    resolve_stages,
    valence_ok,
)

EXACT = ("transitional-transitional", "transitional-centre", "centre-centre", "edge-transitional")

# the outlines of vertex_blend_cases.irregular_apex, apex at (1, 2, 13)
OUTLINES = {
    6: [(20, 0), (9, 17), (-8, 15), (-19, 2), (-9, -15), (10, -14)],
    8: [(20, 0), (14, 13), (1, 19), (-13, 15), (-20, 1), (-14, -13), (0, -18), (15, -14)],
}


def irregular_normals(n):
    apex = np.array([1.0, 2.0, 13.0])
    pts = [np.array([x, y, 0.0]) for x, y in OUTLINES[n]]
    normals = []
    for k in range(n):
        nrm = np.cross(pts[k] - apex, pts[(k + 1) % n] - apex)
        normals.append(nrm / np.linalg.norm(nrm) * np.sign(nrm[2]))
    return np.array(normals)


def _corner(normals, radius, setback, stages):
    surfaces, projectors = planar_corner_ends(normals, radius, setback)
    ends = [CornerEnd(s, float(setback), -1) for s in surfaces]
    faces = [CornerFace(p) for p in projectors]
    corner = build_corner(ends, faces, stages=stages)
    return corner, measure_corner(corner, ends, faces)


# (label, normals, radius, setback, bound on the exactly-G1 seams in deg); the irregular apexes at
# the corner suite's default setback (1.5 r), the 8-edge one also at 3 mm
CASES = {
    "regular 6": (regular_apex_normals(6, 45), 1.0, 3.0, 1e-3),
    "regular 8": (regular_apex_normals(8, 45), 1.0, 3.0, 1e-3),
    "regular 12": (regular_apex_normals(12, 45), 1.0, 3.0, 1e-3),
    "irregular 6": (irregular_normals(6), 1.5, 2.25, 1e-3),
    "irregular 8": (irregular_normals(8), 1.5, 2.25, 5e-3),
    "irregular 8, setback 3": (irregular_normals(8), 1.5, 3.0, 0.01),
}


@pytest.fixture(scope="module", params=list(CASES))
def two_stage(request):
    normals, radius, setback, bound = CASES[request.param]
    corner, measured = _corner(normals, radius, setback, 2)
    return request.param, len(normals), corner, measured, bound


def test_stage_rule_and_group_sizes():
    assert [group_sizes(n) for n in (6, 8, 10, 12)] == [(3, 3), (4, 4), (4, 6), (6, 6)]
    assert [resolve_stages("auto", n) for n in (3, 4, 5, 6, 7, 8, 12)] == [1, 1, 1, 2, 1, 2, 2]
    for n in range(6, 17, 2):
        lay = centre_layout(n, 2)
        assert lay.patches == n + 1 and (n + 1) % 2 == 1
        assert all(valence_ok(v) for vs in lay.valences().values() for v in vs)
        # every spoke lies between two centre patches; the bridge has four spokes
        assert len(lay.spokes) == n + 2
    assert not valence_ok(6) and not valence_ok(8) and valence_ok(5) and valence_ok(7)
    with pytest.raises(ValueError):
        resolve_stages(3, 8)


def test_two_stage_corner_is_g1(two_stage):
    label, n, corner, measured, bound = two_stage
    rep = corner.report
    assert rep["stages"] == 2
    assert len(corner.center) == n + 1 and len(corner.transitional) == 2 * n
    # the seed's rule: every interior point odd or below six, the centre surfaces odd
    assert all(valence_ok(v) for vs in rep["valences"].values() for v in vs), rep["valences"]
    assert sorted(rep["valences"]["C"]) == sorted(g + 1 for g in group_sizes(n))
    assert len(rep["centres"]) == 2
    # centre-centre covers the n + 2 spokes, the bridge's four included
    spokes = [s for s in corner.seams if s[0] == "centre-centre"]
    assert len(spokes) == n + 2
    assert sum(("Q", n) in (s[1], s[3]) for s in spokes) == 4
    for kind in EXACT:
        gap, angle = measured[kind]
        assert angle <= bound, (label, kind, angle)
        assert gap <= 1e-9, (label, kind, gap)
    # the spokes, bridge included, are exact (on the symmetric regular apexes this failed by
    # 0.006-0.03 deg while the solver scaled round-off equality rows up to unit rows)
    assert measured["centre-centre"][1] <= 1e-6, (label, measured["centre-centre"])
    gap, angle = measured["transitional-base"]
    assert angle <= 0.1 and gap <= 1e-4, (label, gap, angle)
    tw = rep["twist_residual"]
    assert max(tw["m"]) < 1e-4 and max(tw["x"]) < 1e-4 and max(tw["centres"]) < 1e-4, tw


def test_half_hexagon_star_at_the_bounding_points(two_stage):
    """At x_a, x_b the solve finds gamma = 1 on both spokes and gammas adding up to -1 on the two
    IB halves (-1/2 each for the symmetric star; the derivation in setback_centre), and the
    spokes are w +- a/2."""
    label, n, corner, _, _ = two_stage
    rep, net = corner.report, corner.network
    p = rep["degree"]
    for i in rep["bounds"]:
        k = (i + 1) % n
        g_left = rep["gamma"][f"T{i + 1}L-Q{i + 1}"][-1]  # the IB half from m_i, at x_i
        g_right = rep["gamma"][f"T{i + 1}R-Q{k + 1}"][-1]  # the half from m_{i+1}, at x_i
        # -1/2 each when T's cross derivative at x is exactly -w; it may slide along the IB
        # tangent, which moves the two in opposite senses: their sum is -1 (d+ - d- = a)
        assert g_left + g_right == pytest.approx(-1.0, abs=1e-6), (label, g_left, g_right)
        assert -1.0 < g_left < 0.0 and -1.0 < g_right < 0.0
        names = [nm for nm in net["spoke_names"] if nm.startswith(f"D{i + 1}.")]
        assert len(names) == 2
        for nm in names:
            assert rep["gamma"][nm][0] == pytest.approx(1.0, abs=1e-3), (label, nm)
        d = [net["d"][net["spoke_names"].index(nm)] for nm in names]
        tangents = [p * (c[1] - c[0]) for c in d]
        # d+ - d- is the IB half's derivative at x towards m_{i+1} (a), up to the spokes' order
        _, second = bezier.split(np.asarray(net["ib"][i]), 0.5)
        a = p * (second[1] - second[0])
        diff = tangents[0] - tangents[1]
        assert min(np.linalg.norm(diff - a), np.linalg.norm(diff + a)) < 1e-9 * np.linalg.norm(a)


def test_regular_star_at_the_centre_points(two_stage):
    label, n, corner, _, _ = two_stage
    rep, net = corner.report, corner.network
    layout = net["layout"]
    for c, v in enumerate(rep["valences"]["C"]):
        want = -2.0 * cos(2.0 * pi / v)
        for sid in layout.star(c):
            got = rep["gamma"][layout.spoke_name(sid)][-1]
            assert got == pytest.approx(want, abs=1e-4), (label, c, got, want)


def test_auto_keeps_the_seed_rule_and_one_stage_matches_the_old_path():
    normals = regular_apex_normals(6, 45)
    auto, m_auto = _corner(normals, 1.0, 3.0, "auto")
    single, m_single = _corner(normals, 1.0, 3.0, 1)
    assert auto.report["stages"] == 2 and len(auto.center) == 7
    assert single.report["stages"] == 1 and len(single.center) == 6
    assert single.report["valences"]["C"] == [6]
    for kind in EXACT:
        assert m_auto[kind][1] <= 1e-3 and m_single[kind][1] <= 1e-3, kind


def test_round_off_equality_rows_are_not_scaled_up():
    """An equality row of round-off zeros (coefficients 1e-17, right-hand side 1e-15) must not
    become a unit equation: x = 1 stays the solution, not x = 100."""
    from freecad_blend.kernel.setback_linear import LinearProblem, PointExpr

    lp = LinearProblem()
    x = lp.point(np.zeros(3))
    lp.vector_equation(x - PointExpr.fixed(np.ones(3)))
    lp.vector_equation(x * 1e-17 - PointExpr.fixed(np.full(3, 1e-15)))
    lp.objective(x, 1e-6)
    sol = lp.solve()
    assert np.allclose(sol.points[0], 1.0, atol=1e-9)
