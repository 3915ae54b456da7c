"""Setback vertex blend: the seed's six-step split of an n-sided corner into 4-sided NURBS patches.

Seed (``shared/seed``, part A) and ``shared/docs/method-blending.md``. Around a vertex, n edge
blends ``B_1 .. B_n`` stop at their setbacks; ``B_i`` lies between base faces ``F_i`` and
``F_{i+1}``. The hole they leave has 2n sides ``P_1, S_2, P_2, ..., P_n, S_1`` and is filled with n
transitional surfaces ``T_i`` (bounded by ``P_i``, half of ``S_{i+1}``, ``IB_i``, half of ``S_i``;
each split at u = 1/2, so 2n faces) and n centre surfaces ``Q_i`` (bounded by halves of ``IB_{i-1}``
and ``IB_i`` and by the centre subdivision curves ``D_{i-1}``, ``D_i``), plus the bridge patch of a
two-stage split (below).

Parametrisation used throughout (B-splines of degree p along the internal seams, degree q = 5
along the springs; polynomial except the first two rows of each T_i, which carry the weights of
the edge blend's rational end section):

* ``T_i(u, v)``: u in [0, 1] along ``P_i`` (u = 0 on ``F_i``), v in [0, 1] from ``P_i`` (v = 0) to
  ``IB_i`` (v = 1). Column u = 0 is the second half of ``S_i``; column u = 1 the first half of
  ``S_{i+1}``. Rows v = 0, 1 continue ``B_i``: ``T_v(u, 0) = lambda_i * dB_i/dv`` (pointing to the
  vertex), so T_i meets B_i with G1 (and C1 up to the constant lambda_i).
* ``Q_i(s, t)``: corner (0, 0) at the base point ``m_i``, s along the first half of ``IB_i`` to
  ``x_i``, t along the second half of ``IB_{i-1}`` (reversed) to ``x_{i-1}``, corner (1, 1) at C.

G1 across every internal seam is imposed as the linear condition (Farin/Peters form)::

    b(t) + alpha * a(t) - gamma(t) * c'(t) = 0

with ``a``, ``b`` the cross derivatives pointing into the two patches, ``c`` the seam curve,
``alpha = 1`` (a constant) and ``gamma`` a cubic whose coefficients are unknowns. The constant
alpha is what the seed's collinear control-point triples express; making it exactly 1 on every seam
fixes the magnitudes of the network's tangents:

* at a base point m_i (seed: C11 - m = (e1 - m) + (e4 - m)): the two IB tangents at m_i add up to
  the spring tangent, ``IB_{i-1}'(1) + IB_i'(0) = S_i'(1/2)``; then gamma(m) = 1 on both T-Q seams
  and every first-ring control point of the three patches at m_i lies in F_i's tangent plane;
* at x_i (seed: beta = -1, gamma = 0): IB_i is split at its parameter midpoint, so the two centre
  patches' cross derivatives are opposite and gamma(x) = 0 on D_i;
* at C (seed, n = 3: beta = 1, gamma0 = 1, gamma1 = 0): the tangents of the D curves at C are an
  affine image of a regular n-gon, ``delta_k = A (cos 2 pi k / n, sin 2 pi k / n)``, so
  ``delta_{i+1} + delta_{i-1} = 2 cos(2 pi / n) delta_i`` and gamma(C) = -2 cos(2 pi / n) on every D
  seam: 1 for n = 3 (the seed's case), 0 for n = 4, (1 - sqrt 5) / 2 for n = 5. This is the
  generalisation to any n.

Improvements over the seed, and why:

* The seed's closed-form twist points at m, x and C are replaced by one equality-constrained
  least-squares solve of all the G1 equations of the corner (``setback_linear``), with a thin-plate
  fairness objective and a weak pull towards the Coons nets. The seed's formulas are solutions of
  the same equations; the joint solve keeps them where they are compatible and otherwise finds the
  twist points that satisfy all equations, which the closed forms cannot do when gamma varies along
  a seam.
  The equality residual, split by vertex, is the reported twist residual.
* gamma is cubic instead of linear: with a linear gamma the twist conditions at the 4-valent
  vertex x_i over-determine its twist points. The two lowest G1 coefficients at each base point
  are soft (heavily weighted) equations: G1 at m_i holds by construction, and as hard equations
  they over-determined the twist points together with the seed's zero twist.
* Reentrant base faces (mixed convexity, e.g. an L-block vertex): when the profile's end tangents
  would put IB_{i-1} and IB_i in the wrong order around m_i, the hole side of the spring is split
  into three equal sectors instead.
* Curved base faces: tangency to the base surface along the springs is imposed in the
  least-squares sense at samples (not per control point), with extra rows near the base points.
* The internal boundary curves are cubic Hermite curves (elevated to degree p) whose inner control
  points lie on the profile's end tangents (the seed's construction; when the two tangent lines
  intersect, the cubic is the seed's quadratic elevated), with the end magnitudes set by the
  alpha = 1 rule above; their third control points are projected into the base tangent planes, which
  is the seed's "three planes" remark carried to the second derivative: it keeps the transitional
  surfaces' twist points in the base plane, so T_i meets a planar F_i with exact G1.
* Profile curves are the edge blend's own rational end sections, degree-elevated, so T_i meets
  B_i exactly (G0 and G1); a polynomial Hermite fit (with parameter correction) is the fallback
  for edge blends with interior knots across.
* Alternating passes on the D curves (``_refined_corners``): with the network fixed, the
  equations at x_i and C can be incompatible (they involve the D curves' second derivatives);
  gamma on the D seams and the D curves' inner control points are solved for in turn, each pass
  measured, solves whose poles leave the corner rejected. This brings the irregular 6- and 7-edge
  apexes within the G1 figures in one stage.
* Multi-stage setback (the seed's rule for more than five edges, ``setback_centre``): for an even
  n >= 6 the centre region is split into two groups round two centre points C_1, C_2, joined by
  one more 4-sided "bridge" patch between the two bounding IB midpoints, so that n + 1 (odd)
  centre surfaces meet and every interior point has an odd valence or one below six. The
  bounding midpoints get a half-hexagon tangent star (spokes w +- a/2, gamma = 1 on both), the
  centre points affine-regular stars of their valences. ``stages="auto"`` (the default) builds
  it for even n >= 6 and falls back on one centre where its solves miss GOOD_ANGLE.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import cos, pi

import numpy as np

from freecad_blend.kernel import bezier
from freecad_blend.kernel.coons import coons_net
from freecad_blend.kernel.nurbs import NurbsCurve, NurbsSurface, basis_functions, find_span
from freecad_blend.kernel.setback_centre import (
    CentreLayout,
    centre_layout,
    centre_network,
    choose_first,
    patch_sides,
    resolve_stages,
    spoke_sides,
)
from freecad_blend.kernel.setback_linear import LinearProblem, PointExpr, apply, combine
from freecad_blend.kernel.setback_spring import Projector, SpringCurve, fit_spring, split_curve

__all__ = [
    "CornerEnd",
    "CornerFace",
    "SetbackCorner",
    "SetbackError",
    "build_corner",
    "centre_gamma",
    "measure_corner",
]

SPRING_DEGREE = 5
#: degree of the scalar function gamma(t) of the G1 condition along every internal seam
GAMMA_DEGREE = 3
#: gamma's degree at a corner with a curved base face. There the transitional surfaces turn with
#: the base along the springs and gamma on a T-Q seam runs from 1 at m_i to a value away from 0
#: at x_i; a cubic cannot also meet the seam's interior equations, which the solve then pays for
#: at the base points (measured at setback 3, r = 2: B-spline top corner 0.62 deg inner /
#: 0.89 deg base with a cubic, 1.2e-4 / 7.7e-4 deg with a quartic; cone corner 2.1 / 2.1 deg
#: against 4.8e-4 / 1.4e-3 deg; degree 5 gives the same as 4)
CURVED_GAMMA_DEGREE = 4
#: weight of the soft G1 equations at the base points, relative to the fairness energy
M_WEIGHT = 1e6
#: knots added across the transitional surfaces next to curved base faces. Empty since the IB
#: curves osculate the base surface at the base points (step 3): with (0.2, 0.4, 0.6, 0.8, 0.9,
#: 0.95, 0.98), tuned for the cylinder before that, the short spans next to the IB row let the
#: base-tangency samples pull T_i's twist at m_i away from the base's (measured: sphere octant
#: transitional-centre 4.6 deg with them, 8.7e-3 deg without; sphere corner 1.2 deg / 8e-4 deg;
#: cylinder unchanged at 4.5e-5 deg, transitional-base 1.7e-3 / 2.5e-3 deg)
CURVED_EXTRA_KNOTS: tuple = ()
#: most alternating passes on the centre subdivision curves after the first joint solve
D_PASSES = 4
#: margin (deg) of the fanned internal boundary directions (``_fanned_directions``). Measured on
#: the dart (first solve, degree 5): 15 deg gives G1 to 1e-7 deg at setback 6 mm but misses by
#: 1.6 deg at 7.5 mm; 25 deg the other way round (2e-8 deg at 7.5 and 9 mm, 2 deg at 6 mm); with
#: either, some patches of those solves intersect themselves (``vertex_blend`` rejects them)
FAN_MARGIN = 15.0


class SetbackError(ValueError):
    """The corner cannot be split; ``reason`` is a short class ("setback too small", ...)."""

    def __init__(self, message: str, reason: str, end: int | None = None):
        super().__init__(message)
        self.reason = reason
        self.end = end


@dataclass(frozen=True)
class CornerEnd:
    """One edge blend stopped at its setback, as arrays.

    surface : the edge blend ``B_i``. v_end : parameter of the stopped end. towards : +1 when v
    increases towards the vertex. u_flipped : True when the surface's u = u_max side lies on ``F_i``
    (the face before the blend in the cyclic order), so that u is reversed to put u = 0 on F_i.
    """

    surface: NurbsSurface
    v_end: float
    towards: int
    u_flipped: bool = False

    def sample(self, u: np.ndarray):
        """Profile points, d/du (u over [0, 1]) and cross derivative towards the vertex, (k, 3)."""
        lo, hi = self.surface.domain_u
        s = (1.0 - u) if self.u_flipped else u
        uu = lo + (hi - lo) * np.clip(s, 0.0, 1.0)
        d = self.surface.derivatives(uu, np.full_like(uu, self.v_end), 1)
        sign = -1.0 if self.u_flipped else 1.0
        return d[:, 0, 0], d[:, 1, 0] * (hi - lo) * sign, d[:, 0, 1] * float(self.towards)


@dataclass(frozen=True)
class CornerFace:
    """A base face around the corner, through its projector (closest point and unit normal)."""

    project: Projector
    name: str = ""


@dataclass
class SetbackCorner:
    """The patches of one vertex blend and what was measured while building them.

    transitional : 2n NurbsSurface, ``[T_1^L, T_1^R, T_2^L, ...]`` (T_i split at u = 1/2).
    center : n NurbsSurface ``Q_1 .. Q_n``. springs : n SpringCurve, spring i on face i.
    network : dict of the curve network (base points, IB and D curves, C) as arrays, and
    ``transitional_full``: the n unsplit T_i (one B-rep face each, its IB edge split at x_i).
    report : dict of figures (see :func:`build_corner`).
    """

    transitional: list
    center: list
    springs: list
    network: dict
    report: dict = field(default_factory=dict)
    seams: list = field(default_factory=list)
    #: the other solves tried (degrees, passes), best first by the sampled inner G1 angle
    alternatives: list = field(default_factory=list, repr=False)
    #: measure_corner of this solve with its default sampling (filled when the solve is scored)
    measured: dict = field(default_factory=dict, repr=False)


def centre_gamma(n: int) -> float:
    """gamma at the centre point for n centre patches with an affine-regular tangent star."""
    return -2.0 * cos(2.0 * pi / n)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _in_plane(v: np.ndarray, normal: np.ndarray) -> np.ndarray:
    return v - np.dot(v, normal) * normal


def _exact_profile(end: CornerEnd, degree: int):
    """The profile as one rational Bézier segment of ``degree`` (homogeneous degree elevation), or
    None when the edge blend's u direction has interior knots or a higher degree."""
    surf = end.surface
    if surf.degree_u > degree or np.unique(surf.knots_u).shape[0] != 2:
        return None
    curve = surf.iso_v(end.v_end)
    hom = curve.homogeneous()
    if end.u_flipped:
        hom = hom[::-1]
    hom = bezier.elevate(hom, degree)
    return hom[:, :3] / hom[:, 3:], hom[:, 3]


def _fit_profiles(ends, degree, samples=200, corrections=8):
    """Hermite-constrained polynomial fits of every profile and its cross tangent.

    The profile is fitted geometrically: after each least-squares fit the sample parameters are
    moved to the foot points on the fitted curve (Hoschek's parameter correction), since the
    polynomial cannot follow the rational arc's parametrisation but can follow its shape closely.
    The cross tangents are fitted at the corrected parameters.
    """
    u = np.linspace(0.0, 1.0, samples)
    out = []
    worst_gap = 0.0
    worst_angle = 0.0
    for end in ends:
        pts, du, cross = end.sample(u)
        exact = _exact_profile(end, degree)
        if exact is not None:
            # the edge blend's own end section: T_i then shares it exactly; the cross tangent is
            # fitted as w(u) X(u), so that T_v(u, 0) = sum B_a w_a D_a / sum B_a w_a follows it
            ctrl, weights = exact
            t = u
            wsum = bezier.evaluate(weights[:, None], t)
            scaled = bezier.fit_curve(t, cross * wsum, degree, start=cross[0], end=cross[-1])
            xc = scaled / weights[:, None]
            n_true = np.cross(du, cross)
            n_fit = np.cross(du, bezier.evaluate(scaled, t) / wsum)
            cosang = np.abs(np.sum(n_true * n_fit, axis=1)) / (
                np.linalg.norm(n_true, axis=1) * np.linalg.norm(n_fit, axis=1)
            )
            ang = np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0))).max()
            worst_angle = max(worst_angle, float(ang))
            out.append((ctrl, xc, weights))
            continue
        t = u.copy()
        for _ in range(corrections + 1):
            ctrl = bezier.fit_curve(
                t,
                pts,
                degree,
                start=pts[0],
                end=pts[-1],
                start_tangent=du[0],
                end_tangent=du[-1],
            )
            d1 = bezier.derivative(ctrl)
            d2 = bezier.derivative(d1)
            for _ in range(2):
                r = bezier.evaluate(ctrl, t) - pts
                c1 = bezier.evaluate(d1, t)
                c2 = bezier.evaluate(d2, t)
                step = np.sum(r * c1, axis=1) / (np.sum(c1 * c1, axis=1) + np.sum(r * c2, axis=1))
                t = np.clip(t - step, 0.0, 1.0)
                t[0], t[-1] = 0.0, 1.0
        xc = bezier.fit_curve(t, cross, degree, start=cross[0], end=cross[-1])
        gap = np.linalg.norm(bezier.evaluate(ctrl, t) - pts, axis=1).max()
        fitted = bezier.evaluate(xc, t)
        # angle between the planes (tangent, cross) of the fit and of the edge blend
        n_true = np.cross(du, cross)
        n_fit = np.cross(bezier.evaluate(bezier.derivative(ctrl), t), fitted)
        cosang = np.abs(np.sum(n_true * n_fit, axis=1)) / (
            np.linalg.norm(n_true, axis=1) * np.linalg.norm(n_fit, axis=1)
        )
        ang = np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0))).max()
        worst_gap = max(worst_gap, float(gap))
        worst_angle = max(worst_angle, float(ang))
        out.append((ctrl, xc, np.ones(degree + 1)))
    return out, worst_gap, worst_angle


def _merge_knots(curves: list[NurbsCurve]) -> list[NurbsCurve]:
    """Insert into each curve the interior knots of the others (same degree, domain [0, 1])."""
    all_knots = np.unique(np.concatenate([c.knots for c in curves]))
    out = []
    for c in curves:
        cur = c
        for k in all_knots:
            if 0.0 < k < 1.0:
                have = int(np.sum(np.abs(cur.knots - k) < 1e-12))
                need = max(int(np.sum(np.abs(o.knots - k) < 1e-12)) for o in curves)
                if need > have:
                    cur = cur.insert_knot(float(k), need - have)
        out.append(cur)
    return out


def _simple_turn(curve: NurbsCurve, normal: np.ndarray) -> bool:
    """True when the spring turns one way only (its end tangents and its chord agree)."""
    d = curve.derivatives(np.array([0.0, 1.0]), 1)[:, 1]
    pts = curve.evaluate(np.array([0.0, 1.0]))
    chord = pts[1] - pts[0]
    return float(np.cross(d[0], d[1]) @ normal) * float(np.cross(d[0], chord) @ normal) > 0.0


def _trisected_directions(sigma, towards_hole, normal):
    """(e, f): IB_{i-1} arrives along e, IB_i leaves along f, at 120 and 60 degrees from the
    spring tangent on the hole side."""
    s = _unit(sigma)
    w = _in_plane(towards_hole, normal)
    w = _unit(w - (w @ s) * s)
    f = 0.5 * s + 0.5 * np.sqrt(3.0) * w
    e = 0.5 * s - 0.5 * np.sqrt(3.0) * w
    return e, f


def _fanned_directions(e, f, sigma, towards_hole, normal, margin):
    """(e, f) turned as little as possible so that the spring tangent lies strictly between them.

    Angles are measured in the base tangent plane from the spring tangent ``sigma``, positive on
    the hole side: IB_i leaves m_i at angle a_f (direction f) and IB_{i-1} arrives from angle
    a_e (direction -e). The split needs 0 < a_f < a_e < 180 deg; both are clamped into
    [margin, 180 deg - margin] with at least ``margin`` (rad) between them, so that directions
    that already satisfy this are kept exactly (the seed's rule).
    """
    s = _unit(sigma)
    w = _in_plane(towards_hole, normal)
    w = _unit(w - (w @ s) * s)
    a_f = float(np.arctan2(f @ w, f @ s))
    a_e = float(np.arctan2(-e @ w, -e @ s))
    if 0.0 < a_f < pi and 0.0 < a_e < pi and a_e <= a_f:
        # both on the hole side but in the wrong order (a reentrant face, e.g. the top face
        # of an L-block vertex): three equal sectors, the rule that tiles such a corner
        return _trisected_directions(sigma, towards_hole, normal)
    a_f = min(max(a_f, margin), pi - 2.0 * margin)
    a_e = min(max(a_e, a_f + margin), pi - margin)
    f_new = np.cos(a_f) * s + np.sin(a_f) * w
    e_new = -(np.cos(a_e) * s + np.sin(a_e) * w)
    return e_new, f_new


def _is_flat(face: CornerFace, curve: NurbsCurve) -> bool:
    _, normals = face.project(curve.evaluate(np.linspace(0.0, 1.0, 9)))
    return bool(np.ptp(normals, axis=0).max() < 1e-12)


def _plane_project(point, origin, normal):
    return point - np.dot(point - origin, normal) * normal


#: step (mm) of the central differences of the base normal in :func:`_second_form`
FORM_STEP = 1e-3


def _second_form(face: CornerFace, point, normal, a, b) -> float:
    """The base surface's second fundamental form II(a, b) = -dN(a) . b at ``point`` (mm^-1 mm^2).

    ``a``, ``b`` are tangent vectors at ``point`` (on the surface, unit normal ``normal`` from the
    face's projector); dN is taken by central differences of the projector's normals (step
    ``FORM_STEP`` along the unit directions), symmetrised. Zero on a plane. A curve on the surface
    through ``point`` with velocity a has c'' . N = II(a, a).
    """
    a = _in_plane(np.asarray(a, dtype=float), normal)
    b = _in_plane(np.asarray(b, dtype=float), normal)
    la, lb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if la == 0.0 or lb == 0.0:
        return 0.0
    h = FORM_STEP
    da, db = h * a / la, h * b / lb
    probe = np.array([point + da, point - da, point + db, point - db])
    _, nrm = face.project(probe)
    nrm = nrm * np.sign(nrm @ normal)[:, None]  # normals of one orientation
    dn_a = (nrm[0] - nrm[1]) / (2.0 * h) * la
    dn_b = (nrm[2] - nrm[3]) / (2.0 * h) * lb
    return -0.5 * float(dn_a @ b + dn_b @ a)


def build_corner(
    ends: list[CornerEnd],
    faces: list[CornerFace],
    *,
    tolerance: float = 1e-4,
    spring_tolerance: float = 1e-4,
    degree: int | None = None,
    seed_twist: bool = True,
    fan_margin: float = FAN_MARGIN,
    stages="auto",
) -> SetbackCorner:
    """Build the transitional and centre surfaces of one setback vertex blend.

    ends : n CornerEnd in cyclic order, end i between faces[i] (u = 0) and faces[i + 1] (u = 1).
    faces : n CornerFace. tolerance : mm, the profile fit and G0 tolerance. spring_tolerance : mm,
    the largest allowed distance of a spring curve from its base surface. degree : the degree p
    along the internal seams (default: 5, then 7 if the joint solve of degree 5 leaves a G1
    residual). seed_twist : impose the seed's zero twist at the base points. fan_margin : deg,
    the margin of the fanned internal boundary directions at base points where the seed's rule
    fails (``_fanned_directions``; ``report["fanned"]`` lists those base points). stages : "auto"
    (the seed's rule: a two-stage centre split for an even n >= 6, one centre otherwise; where
    the two-stage solves of a degree miss ``GOOD_ANGLE``, the single stage is tried as well and
    the better measured corner kept), 1 or 2 (see ``setback_centre``).

    Report keys: ``stages``, ``centres`` (positions, one per centre point), ``valences``
    ({"m": [...], "x": [...], "C": [...]}, patches round each interior point), ``bounds`` (the
    two IB midpoints bounding the groups, or None), ``degree``, ``profile_gap`` (mm),
    ``profile_angle`` (deg), ``spring_deviation`` (mm per face), ``knots_inserted`` (per face),
    ``twist_residual`` ({"m": [...], "x": [...], "C": float, "centres": [...], "seams": float}:
    the largest G1-breaking residual of the equations at each vertex, mm; "C" the largest over
    the centre points), ``seed_twist_at_m`` (|C11 - (e1 + e4 - m) - II(Q_s, Q_t) N / p^2| per
    base point, mm; the II term is 0 on a plane), ``gamma_centre``.
    """
    try:
        chosen = resolve_stages(stages, len(ends))
    except ValueError as err:
        raise SetbackError(str(err), "option") from None
    # "auto" follows the seed (two stages for an even n >= 6) and falls back on one stage only
    # where the two-stage solves miss GOOD_ANGLE; the best measured candidate is kept
    order = (2, 1) if stages == "auto" and chosen == 2 else (chosen,)
    candidates = []
    for p in (degree,) if degree is not None else (5, 7):
        for n_stages in order:
            candidates.extend(
                _refined_corners(
                    ends,
                    faces,
                    tolerance=tolerance,
                    spring_tolerance=spring_tolerance,
                    degree=p,
                    seed_twist=seed_twist,
                    stages=n_stages,
                    fan_margin=fan_margin,
                )
            )
            if min(c.report["inner_angle"] for c in candidates) <= GOOD_ANGLE:
                break
        if min(c.report["inner_angle"] for c in candidates) <= GOOD_ANGLE:
            break
    candidates.sort(key=lambda c: c.report["inner_angle"])
    best = candidates[0]
    best.alternatives = candidates[1:]
    return best


#: sampled G1 angle (deg) on the exactly-G1 seams below which no further pass or degree is tried
#: (half the issue's 0.01 deg; lower values sent the regular 12-edge apex, 2.4e-3 deg, into 140 s
#: of passes)
GOOD_ANGLE = 5e-3
#: a pole farther from the centre point than this many hole radii marks a solve as ill-shaped
SHAPE_REACH = 3.0
#: the seams the construction makes exactly G1
EXACT_SEAMS = (
    "edge-transitional",
    "transitional-transitional",
    "transitional-centre",
    "centre-centre",
)


def _g1_worst(corner: SetbackCorner) -> float:
    tw = corner.report["twist_residual"]
    return max(max(tw["m"]), max(tw["x"]), tw["C"], tw["seams"])


def _well_shaped(corner: SetbackCorner) -> bool:
    """False when a patch leaves the corner.

    The G1 equations and the seam sampling only see the patches' boundaries; a solve whose free
    points are weakly held (the D-curve passes) can leave them satisfied with interior control
    points far outside the corner (measured on the lever: centre faces with centroids 10^4 mm
    away, poles up to 8e4 hole radii out). Every pole must lie within ``SHAPE_REACH`` times the
    hole's radius (the largest distance of a profile point from the centre point). A test on the
    turning of the normals cannot be used: on a regular 8-edge apex the transitional surfaces'
    normals legitimately turn by more than 90 deg across the profile.
    """
    centre = corner.network["centre"]
    hole = max(float(np.linalg.norm(c - centre, axis=1).max()) for c in corner.network["profiles"])
    return all(
        np.linalg.norm(surface.poles - centre, axis=-1).max() <= SHAPE_REACH * hole
        for surface in corner.transitional + corner.center
    )


def _scored(corner: SetbackCorner, ends, faces, passes: int) -> SetbackCorner:
    measured = measure_corner(corner, ends, faces)
    corner.measured = measured
    corner.report["g1_residual"] = _g1_worst(corner)
    corner.report["inner_angle"] = max(measured[k][1] for k in EXACT_SEAMS)
    corner.report["well_shaped"] = _well_shaped(corner)
    if not corner.report["well_shaped"]:
        corner.report["inner_angle"] = float("inf")
    corner.report["d_passes"] = passes
    return corner


def _refined_corners(ends, faces, *, degree, **options) -> list[SetbackCorner]:
    """One degree: the joint solve, then alternating passes on the centre subdivision curves.

    With the curve network fixed, the equations at x_i and C can be incompatible: they involve
    the D curves' second derivatives there, which step 5 fixes beforehand (measured: 1e-4 mm
    residuals and 0.015-0.019 deg on an oblique corner of the STEP lever). The G1 condition along a
    D seam is bilinear in gamma and the D curve, so the passes alternate between two linear
    problems: gamma fixed at the last solution with the D curves' inner control points free, then
    the D curves fixed at the new solution with gamma free. Every pass is measured by sampling
    (``measure_corner``) and the one with the smallest angle on the exactly-G1 seams is kept (the
    equation residual alone is not a faithful guide: a pass with 3e-7 mm residual measured
    0.011 deg, the next one 1.3e-4 mm and 5e-5 deg). ``d_passes`` reports the pass kept. Returns
    every pass (the caller keeps the best one that also builds into valid faces).
    """
    corner = _scored(_build_corner_once(ends, faces, degree=degree, **options), ends, faces, 0)
    out = [corner]
    for k in range(D_PASSES):
        if min(c.report["inner_angle"] for c in out) <= GOOD_ANGLE:
            break
        if k % 2 == 0:
            if corner.report.get("stages", 1) == 1:
                gam = _gammas_pinned_at_centre(corner, len(ends))
            else:
                gam = [
                    np.array(corner.report["gamma"][name]) for name in corner.network["spoke_names"]
                ]
            nxt = _build_corner_once(
                ends, faces, degree=degree, d_initial=corner.network["d"], d_gamma=gam, **options
            )
        else:
            nxt = _build_corner_once(
                ends, faces, degree=degree, d_initial=corner.network["d"], **options
            )
        corner = _scored(nxt, ends, faces, k + 1)
        out.append(corner)
    return out


def _gammas_pinned_at_centre(corner: SetbackCorner, n: int) -> list[np.ndarray]:
    """The D seams' gamma coefficients of ``corner``, each with its value at C set to the one
    the fixed ends of the next (gamma-fixed) pass allow.

    That pass keeps the D curves' last two control points, so the seam equation at C (t = 1:
    D_{i-1}'(1) + D_{i+1}'(1) = gamma_i(1) D_i'(1), all three tangents fixed) has no free term
    left; the earlier solve's gamma_i(1) is a least-squares compromise where its equations were
    incompatible (the lever's Vertex7: 0.9667 instead of 1), and would stay in the seam as a
    residual (0.037 mm at C there, the centre-centre seam 0.0109 deg; pinned: 0.0025 deg). The
    value at x_i is left alone: pinning it too (to 0) moved the misfit to the
    transitional-centre seams (1.3 deg) on the same corner.
    """
    ds = corner.network["d"]
    out = []
    for i in range(n):
        gam = np.array(corner.report["gamma"][f"D{i + 1}"], dtype=float)
        tangent = ds[i][-1] - ds[i][-2]
        others = (ds[i - 1][-2] - ds[i - 1][-1]) + (ds[(i + 1) % n][-2] - ds[(i + 1) % n][-1])
        gam[-1] = float(others @ tangent) / float(tangent @ tangent)
        out.append(gam)
    return out


def _build_corner_once(
    ends: list[CornerEnd],
    faces: list[CornerFace],
    *,
    tolerance: float = 1e-4,
    spring_tolerance: float = 1e-4,
    degree: int | None = None,
    seed_twist: bool = True,
    stages="auto",
    d_initial: list | None = None,
    d_gamma: list | None = None,
    fan_margin: float = FAN_MARGIN,
) -> SetbackCorner:
    """Build the transitional and centre surfaces of one setback vertex blend.

    ends : n CornerEnd in cyclic order, end i between faces[i] (u = 0) and faces[i + 1] (u = 1).
    faces : n CornerFace. tolerance : mm, the profile fit and G0 tolerance. spring_tolerance : mm,
    the largest allowed distance of a spring curve from its base surface. degree : the degree p
    along the internal seams (default: 5, or 7 when 5 does not fit the profiles
    within a tenth of the tolerance).
    d_initial : n (p + 1, 3) control polygons replacing the constructed D curves (same end points
    and end tangents; from an earlier pass). d_gamma : n gamma coefficient vectors of the D seams;
    given, gamma is fixed there and the inner control points of the D curves (all but the two at
    each end) become unknowns instead, which keeps the problem linear.

    Report keys: ``degree``, ``profile_gap`` (mm), ``profile_angle`` (deg), ``spring_deviation``
    (mm per face), ``knots_inserted`` (per face), ``twist_residual`` ({"m": [...], "x": [...],
    "C": float}, the largest G1-equation residual of the equations at each vertex, mm),
    ``seed_twist_at_m`` (|C11 - (e1 + e4 - m) - II(Q_s, Q_t) N / p^2| per base point, mm; the
    II term is 0 on a plane), ``gamma_centre``.
    """
    n = len(ends)
    if n < 3:
        raise SetbackError(f"a setback corner needs at least 3 edge blends, got {n}", "topology")
    if len(faces) != n:
        raise SetbackError("one base face per edge blend is needed", "topology")

    # step 2a: profile curves P_i and their cross tangents (from B_i), as polynomial fits
    if degree is None:
        # degree 9 and above make the Bernstein equations too ill-conditioned for the joint solve
        for p in (5, 7):
            profiles, gap, ang = _fit_profiles(ends, p)
            if gap <= 0.1 * tolerance and ang <= 1e-3:
                break
    else:
        p = int(degree)
        profiles, gap, ang = _fit_profiles(ends, p)
    q = SPRING_DEGREE
    prof = [c for c, _, _ in profiles]
    cross = [x for _, x, _ in profiles]
    prof_w = [w for _, _, w in profiles]
    p_start = [c[0] for c in prof]
    p_end = [c[-1] for c in prof]
    d_start = [p * (c[1] - c[0]) for c in prof]
    d_end = [p * (c[-1] - c[-2]) for c in prof]

    # step 2b: spring curves S_i on F_i, from P_{i-1}(1) to P_i(0)
    chord = [float(np.linalg.norm(p_start[i] - p_end[i - 1])) for i in range(n)]
    lam = []
    for i in range(n):
        xmag = 0.5 * (np.linalg.norm(cross[i][0]) + np.linalg.norm(cross[i][-1]))
        lam.append(0.25 * (chord[i] + chord[(i + 1) % n]) / xmag)
    springs: list[SpringCurve] = []
    for i in range(n):
        j = i - 1
        springs.append(
            fit_spring(
                p_end[j],
                2.0 * lam[j] * cross[j][-1],
                p_start[i],
                -2.0 * lam[i] * cross[i][0],
                faces[i].project,
                tolerance=spring_tolerance,
                degree=q,
            )
        )
    halves = [split_curve(s.curve, 0.5) for s in springs]
    m_pts = np.array([s.curve.evaluate([0.5])[0] for s in springs])
    sigma = np.array([s.curve.derivatives([0.5], 1)[0, 1] for s in springs])
    m_norm = np.array([faces[i].project(m_pts[i : i + 1])[1][0] for i in range(n)])

    # step 3: internal boundary curves IB_i from m_i to m_{i+1}
    hole_centre = 0.5 * (np.mean(p_start, axis=0) + np.mean(p_end, axis=0))
    e_dir = []
    f_dir = []
    fanned = []
    fan = np.radians(fan_margin)
    mu = np.zeros(n)
    nu = np.zeros(n)
    for i in range(n):
        e = _unit(_in_plane(d_end[i - 1], m_norm[i]))
        f = _unit(_in_plane(d_start[i], m_norm[i]))
        s_t = _in_plane(sigma[i], m_norm[i])
        coef, *_ = np.linalg.lstsq(np.stack([e, f], axis=1), s_t, rcond=None)
        if min(coef) <= 0.0 and _simple_turn(springs[i].curve, m_norm[i]):
            # mixed convexity: the seed's rule cannot tile the corner at m_i. On a reentrant
            # base face (the spring turns round the hole the other way, both profile tangents
            # on the hole side but in the wrong order) the hole side of the spring is split into
            # three equal sectors (S+, IB_i, IB_{i-1}, S-); where one tangent points off the hole
            # side (an acute face next to a deep concave groove, the dart) it is turned just
            # far enough in (``_fanned_directions``). Both keep the alpha = 1 rule
            # IB_{i-1}'(1) + IB_i'(0) = S_i'(1/2) with positive magnitudes.
            e, f = _fanned_directions(e, f, s_t, hole_centre - m_pts[i], m_norm[i], fan)
            fanned.append(i)
            coef, *_ = np.linalg.lstsq(np.stack([e, f], axis=1), s_t, rcond=None)
        mu[i], nu[i] = coef
        if coef[0] <= 0.0 or coef[1] <= 0.0:
            raise SetbackError(
                f"base point {i + 1}: the spring curve does not run between the internal boundary "
                "curves (setback too small for the radii)",
                "setback too small",
                end=i,
            )
        e_dir.append(e)
        f_dir.append(f)
    ib = []
    for i in range(n):
        k = (i + 1) % n
        cubic = np.array(
            [m_pts[i], m_pts[i] + nu[i] * f_dir[i] / 3, m_pts[k] - mu[k] * e_dir[k] / 3, m_pts[k]]
        )
        ctrl = bezier.elevate(cubic, p)
        # second derivative at the base points: on a plane the third control points lie in the
        # base plane; on a curved face IB_i osculates the base surface at m_i and m_{i+1}
        # (IB'' . N = II(IB', IB')), which makes the second-order data of T_{i-1}, Q_i and T_i at
        # m_i one surface's (the base's): their G1 conditions at m_i are then compatible
        # (with the third control points in the tangent plane they ask II(f, sigma) / mu =
        # II(e, sigma) / nu of the base, measured as 1.5 mm residuals on a cone corner)
        for c_idx, end_pt, nrm_end, d_end_ib in (
            (2, m_pts[i], m_norm[i], p * (ctrl[1] - ctrl[0])),
            (p - 2, m_pts[k], m_norm[k], p * (ctrl[p] - ctrl[p - 1])),
        ):
            face = faces[i] if c_idx == 2 else faces[k]
            kappa = _second_form(face, end_pt, nrm_end, d_end_ib, d_end_ib)
            ctrl[c_idx] = (
                _plane_project(ctrl[c_idx], end_pt, nrm_end) + (kappa / (p * (p - 1))) * nrm_end
            )
        ib.append(ctrl)
    ib_halves = [bezier.split(c, 0.5) for c in ib]
    x_pts = np.array([c[-1] for c, _ in ib_halves])

    # step 5: centre point(s) and centre subdivision curves (setback_centre: one centre, or the
    # seed's multi-stage split with a bridge patch between two centres)
    lead = []
    for i in range(n):
        k = (i + 1) % n
        # the transitional cross tangent along IB_i, blended between its two ends, at x_i
        lead.append(_unit(-(0.25 * sigma[i] - 0.25 * sigma[k])))
    lead = np.array(lead)
    n_stages = resolve_stages(stages, n)
    first = choose_first(x_pts, lead, n) if n_stages == 2 else 0
    layout = centre_layout(n, n_stages, first)
    centre_net = centre_network(layout, x_pts, lead, ib_halves, p)
    d_curves = centre_net.spokes
    centre = centre_net.centres.mean(axis=0)
    if d_initial is not None:
        d_curves = [np.array(c, dtype=float) for c in d_initial]

    # step 4 + 6: transitional and centre control nets, with unknown interiors
    lp = LinearProblem()
    fix = PointExpr.fixed
    d_exprs = []
    for c in d_curves:
        if d_gamma is None:
            d_exprs.append([fix(pt) for pt in c])
        else:
            d_exprs.append(
                [fix(pt) if a < 2 or a > p - 2 else lp.point(pt) for a, pt in enumerate(c)]
            )
    t_grids = []
    t_knots = []
    for i in range(n):
        k = (i + 1) % n
        col0, colp = _merge_knots([halves[i][1].reversed(), halves[k][0]])
        if not (_is_flat(faces[i], col0) and _is_flat(faces[k], colp)):
            # a curved base face: more rows across T_i, so that the control points next to the
            # springs can follow the turning tangent plane (G1 with the base face is approximate)
            for extra in CURVED_EXTRA_KNOTS:
                if not np.any(np.abs(col0.knots - extra) < 1e-9):
                    col0 = col0.insert_knot(extra)
                    colp = colp.insert_knot(extra)
        knots = col0.knots
        nv = col0.poles.shape[0]
        h0 = knots[q + 1] - knots[0]
        row0 = prof[i]
        row1 = prof[i] + h0 / q * lam[i] * cross[i]
        for got, want in ((row1[0], col0.poles[1]), (row1[-1], colp.poles[1])):
            if np.linalg.norm(got - want) > 1e-7 * (1.0 + np.linalg.norm(want)):
                raise SetbackError(
                    f"edge blend {i + 1}: spring and cross tangent disagree", "internal", i
                )
        guess = coons_net(row0, ib[i], col0.poles, colp.poles)
        grid = []
        for a in range(p + 1):
            col = []
            for b in range(nv):
                if b == 0:
                    col.append(fix(row0[a]))
                elif b == 1:
                    col.append(fix(row1[a]))
                elif b == nv - 1:
                    col.append(fix(ib[i][a]))
                elif a == 0:
                    col.append(fix(col0.poles[b]))
                elif a == p:
                    col.append(fix(colp.poles[b]))
                else:
                    col.append(lp.point(guess[a, b]))
            grid.append(col)
        # G1 with the base faces. Along each spring the cross derivative of T_i,
        # T_u(0, v) = p sum_b N_b(v) w_b (P_1b - S(v)) / W, must lie in the base surface's tangent
        # plane at S(v): on a plane that is the control points lying in the plane (imposed hard);
        # on a curved face it is imposed in the least-squares sense at samples along the spring,
        # which follows the turning tangent plane much better than per-control-point planes.
        for a, face, col, _ in (
            (1, faces[i], col0, m_norm[i]),
            (p - 1, faces[k], colp, m_norm[k]),
        ):
            vs = np.linspace(0.0, 1.0, 8 * nv + 2)[1:]
            pts = col.evaluate(vs)
            _, normals = face.project(pts)
            flat = np.ptp(normals, axis=0).max() < 1e-12
            if flat:
                for b in range(2, nv - 1):
                    lp.plane_equation(grid[a][b] - fix(col.poles[b]), normals[0], tag=("base", i))
                continue
            span = find_span(knots, q, nv, vs)
            basis = basis_functions(knots, q, span, vs)
            w_row = np.ones(nv)
            w_row[:2] = prof_w[i][a]
            for kk in range(vs.shape[0]):
                expr = PointExpr()
                for jj in range(q + 1):
                    b = int(span[kk]) - q + jj
                    coef = basis[kk, jj] * w_row[b]
                    expr = expr + (grid[a][b] - fix(pts[kk])) * coef
                lp.soft_plane_equation(expr, normals[kk], weight=M_WEIGHT)
        t_grids.append(grid)
        t_knots.append(knots)

    q_grids = []
    twist_targets = []  # the seed twist C11 - e1 - e4 + m per base point (0 on a plane)
    sides_of = patch_sides(layout)

    def spoke_polygon(sid, forward, exprs):
        poly = exprs[sid] if exprs is not None else list(d_curves[sid])
        return poly if forward else poly[::-1]

    for i, sides in enumerate(sides_of):
        # the boundary of each centre patch as (bottom t = 0, left s = 0, top t = p, right s = p)
        if i < n:
            j = i - 1
            bottom_f = bottom = ib_halves[i][0]
            left_f = left = ib_halves[j][1][::-1]
            bottom, left = [fix(c) for c in bottom], [fix(c) for c in left]
        else:
            bottom = spoke_polygon(*sides["v0"], d_exprs)
            left = spoke_polygon(*sides["u0"], d_exprs)
            bottom_f = spoke_polygon(*sides["v0"], None)
            left_f = spoke_polygon(*sides["u0"], None)
        top = spoke_polygon(*sides["v1"], d_exprs)
        right = spoke_polygon(*sides["u1"], d_exprs)
        guess = coons_net(
            bottom_f, spoke_polygon(*sides["v1"], None), left_f, spoke_polygon(*sides["u1"], None)
        )
        grid = []
        for s in range(p + 1):
            col = []
            for t in range(p + 1):
                if t == 0:
                    col.append(bottom[s])
                elif s == 0:
                    col.append(left[t])
                elif t == p:
                    col.append(top[s])
                elif s == p:
                    col.append(right[t])
                else:
                    col.append(lp.point(guess[s, t]))
            grid.append(col)
        if i < n:
            # the seed's twist correction at the base point: C11 - m = (e1 - m) + (e4 - m); on a
            # curved face the twist's normal part is the base's II(Q_s, Q_t) / p^2 (Q_i
            # osculates the base at m_i like the IB curves, see step 3)
            q_s = p * (bottom_f[1] - bottom_f[0])
            q_t = p * (left_f[1] - left_f[0])
            twist = _second_form(faces[i], m_pts[i], m_norm[i], q_s, q_t) / p**2 * m_norm[i]
            twist_targets.append(twist)
            if seed_twist:
                lp.vector_equation(
                    grid[1][1] - grid[1][0] - grid[0][1] + grid[0][0] - fix(twist), tag=("m", i)
                )
        q_grids.append(grid)

    curved = not all(_is_flat(faces[i], springs[i].curve) for i in range(n))
    g = CURVED_GAMMA_DEGREE if curved else GAMMA_DEGREE
    elev = bezier.elevation_matrix(p, p + g - 1)
    prod = bezier.product_matrix(g, p - 1)
    gammas = []
    seam_eqs = []

    def seam(a_exprs, b_exprs, c_ctrl, tag0, tag1, name, fixed_gamma=None):
        ea = apply(elev, a_exprs)
        eb = apply(elev, b_exprs)
        if fixed_gamma is not None:
            # gamma given: the seam curve's control points may be unknowns (still linear)
            cprime = [(c_ctrl[j + 1] - c_ctrl[j]) * float(p) for j in range(p)]
            gam = np.asarray(fixed_gamma, dtype=float)
            gammas.append((name, gam))
            seam_eqs.append((name, tag0, tag1, ea, eb, gam, cprime, b_exprs))
            for kk in range(p + g):
                weights = np.einsum("l,lj->j", gam, prod[kk])
                expr = ea[kk] + eb[kk] - combine(weights, cprime)
                tag = tag0 if kk <= 1 else (tag1 if kk >= p + g - 2 else ("seam", name))
                lp.vector_equation(expr, tag=tag)
            return
        cprime = bezier.derivative(c_ctrl)
        ids = [lp.scalar() for _ in range(g + 1)]
        gammas.append((name, ids))
        seam_eqs.append((name, tag0, tag1, ea, eb, ids, [fix(c) for c in cprime], b_exprs))
        for kk in range(p + g):
            terms = [
                (sid, -np.einsum("j,jd->d", prod[kk, ll], cprime)) for ll, sid in enumerate(ids)
            ]
            tag = tag0 if kk <= 1 else (tag1 if kk >= p + g - 2 else ("seam", name))
            if tag[0] == "m":
                # at a base point the three patches and the base face share its tangent plane
                # by construction, so G1 at the point needs no equation; as hard constraints the
                # two lowest coefficients over-determine the twist points together with the
                # seed's zero twist, so they are kept as heavily weighted soft equations and
                # their residual is reported
                lp.soft_vector_equation(ea[kk] + eb[kk], terms, weight=M_WEIGHT)
                continue
            lp.vector_equation(ea[kk] + eb[kk], terms, tag=tag)

    left_m, right_m = bezier.split_matrices(p, 0.5)
    for i in range(n):
        k = (i + 1) % n
        grid = t_grids[i]
        knots = t_knots[i]
        nv = len(grid[0])
        scale = q / (knots[-1] - knots[nv - 1])
        cross_row = [(grid[a][nv - 2] - grid[a][nv - 1]) * scale for a in range(p + 1)]
        a_left = apply(left_m, cross_row)
        a_right = apply(right_m, cross_row)[::-1]
        qi, qk = q_grids[i], q_grids[k]
        b_i = [(qi[s][1] - qi[s][0]) * p for s in range(p + 1)]
        b_k = [(qk[1][t] - qk[0][t]) * p for t in range(p + 1)]
        seam(a_left, b_i, ib_halves[i][0], ("m", i), ("x", i), f"T{i + 1}L-Q{i + 1}")
        seam(a_right, b_k, ib_halves[i][1][::-1], ("m", k), ("x", i), f"T{i + 1}R-Q{k + 1}")

    def cross_into(grid, side, forward):
        """The cross derivative into a centre patch along one of its sides, in the side's
        parameter, reversed when the side runs C -> x."""
        if side == "u1":
            out = [(grid[p - 1][t] - grid[p][t]) * p for t in range(p + 1)]
        elif side == "v1":
            out = [(grid[s][p - 1] - grid[s][p]) * p for s in range(p + 1)]
        elif side == "v0":
            out = [(grid[s][1] - grid[s][0]) * p for s in range(p + 1)]
        else:
            out = [(grid[1][t] - grid[0][t]) * p for t in range(p + 1)]
        return out if forward else out[::-1]

    for sid, ((pa, sa, fa), (pb, sb, fb)) in enumerate(spoke_sides(layout)):
        i, c = layout.spokes[sid]
        a_d = cross_into(q_grids[pa], sa, fa)
        b_d = cross_into(q_grids[pb], sb, fb)
        name = layout.spoke_name(sid)
        if d_gamma is None:
            seam(a_d, b_d, d_curves[sid], ("x", i), ("C", c), name)
        else:
            seam(a_d, b_d, d_exprs[sid], ("x", i), ("C", c), name, fixed_gamma=d_gamma[sid])

    # fairness: discrete thin-plate energy of every net, and a weak pull to the Coons guesses
    def fair(grid, weight=1.0):
        nu_, nv_ = len(grid), len(grid[0])
        for a in range(nu_):
            for b in range(nv_):
                if a + 2 < nu_:
                    lp.objective(grid[a][b] - grid[a + 1][b] * 2.0 + grid[a + 2][b], weight)
                if b + 2 < nv_:
                    lp.objective(grid[a][b] - grid[a][b + 1] * 2.0 + grid[a][b + 2], weight)
                if a + 1 < nu_ and b + 1 < nv_:
                    twist = grid[a + 1][b + 1] - grid[a + 1][b] - grid[a][b + 1] + grid[a][b]
                    lp.objective(twist, 2.0 * weight)

    for net_exprs in t_grids + q_grids:
        fair(net_exprs)
    for idx, guess in enumerate(lp.guesses):
        lp.objective(PointExpr({idx: 1.0}, -guess), 1e-4)
    for _, ids in gammas:
        if isinstance(ids, np.ndarray):
            continue
        for sid in ids[1:-1]:
            lp.scalar_objective(sid, 0.0, 1e-8)

    sol = lp.solve()

    def net_of(grid):
        return np.array([[sol.value(e) for e in col] for col in grid])

    transitional = []
    transitional_full = []
    for i in range(n):
        net = net_of(t_grids[i])
        ku = np.concatenate([np.zeros(p + 1), np.ones(p + 1)])
        # rows v = 0, 1 carry the profile's weights (so that row 0 is the edge blend's own end
        # section and W_v = 0 there); the rest, the spring columns included, have weight 1
        weights = np.ones(net.shape[:2])
        weights[:, 0] = prof_w[i]
        weights[:, 1] = prof_w[i]
        transitional_full.append(NurbsSurface(p, q, ku, t_knots[i], net, weights))
        hom = np.concatenate([net * weights[..., None], weights[..., None]], axis=2)
        for mat in (left_m, right_m):
            half = np.einsum("ab,bjd->ajd", mat, hom)
            transitional.append(
                NurbsSurface(p, q, ku, t_knots[i], half[..., :3] / half[..., 3:], half[..., 3])
            )
    center = []
    q_nets = []
    for i in range(layout.patches):
        net = net_of(q_grids[i])
        q_nets.append(net)
        ku = np.concatenate([np.zeros(p + 1), np.ones(p + 1)])
        center.append(NurbsSurface(p, p, ku, ku, net, None))

    by_tag = _g1_residuals(sol, seam_eqs, prod, p, g)
    twist = {
        "m": [by_tag.get(("m", i), 0.0) for i in range(n)],
        "x": [by_tag.get(("x", i), 0.0) for i in range(n)],
        "C": max(by_tag.get(("C", c), 0.0) for c in range(len(layout.groups))),
        "centres": [by_tag.get(("C", c), 0.0) for c in range(len(layout.groups))],
        "seams": max([v for t, v in by_tag.items() if t[0] == "seam"], default=0.0),
        "base": max(
            [
                float(r)
                for r, t in zip(sol.equality_residual, sol.equation_tags, strict=True)
                if t is not None and t[0] == "base"
            ],
            default=0.0,
        ),
    }
    seed_twist = [
        float(np.linalg.norm(net[1, 1] - (net[1, 0] + net[0, 1] - net[0, 0]) - target))
        for net, target in zip(q_nets[:n], twist_targets, strict=True)
    ]
    report = {
        "edges": n,
        "degree": p,
        "profile_gap": gap,
        "profile_angle": ang,
        "spring_deviation": [s.max_deviation for s in springs],
        "spring_samples": [s.samples for s in springs],
        "knots_inserted": [s.knots_inserted for s in springs],
        "twist_residual": twist,
        "seed_twist_at_m": seed_twist,
        "gamma_centre": centre_gamma(n) if layout.stages == 1 else centre_net.star_gamma,
        "stages": layout.stages,
        "centres": centre_net.centres.tolist(),
        "valences": layout.valences(),
        "bounds": None if layout.bounds is None else list(layout.bounds),
        "gamma": {name: _gamma_values(sol, ids).tolist() for name, ids in gammas},
        "unknowns": lp.n_points,
        "fanned": fanned,
        "fan_margin": fan_margin,
    }
    network = {
        "base_points": m_pts,
        "ib": ib,
        "x": x_pts,
        "centre": centre,
        "centres": centre_net.centres,
        "layout": layout,
        "spoke_names": [layout.spoke_name(sid) for sid in range(len(layout.spokes))],
        "d": [np.array([sol.value(e) for e in c]) for c in d_exprs],
        "profiles": prof,
        "cross": cross,
        "lambda": lam,
        "transitional_full": transitional_full,
    }
    corner = SetbackCorner(transitional, center, springs, network, report)
    corner.seams = _seam_list(layout)
    return corner


def _gamma_values(sol, ids) -> np.ndarray:
    """gamma's coefficients: fixed values, or the solved scalars with ids ``ids``."""
    if isinstance(ids, np.ndarray):
        return ids.astype(float)
    return np.array([float(sol.scalars[s]) for s in ids])


def _g1_residuals(sol, seam_eqs, prod, p, g) -> dict:
    """Largest G1-breaking residual per vertex tag: the part of each coefficient's residual of
    ``b + a - gamma c'`` along the seam's normal (the in-plane part only moves alpha and gamma)."""
    out: dict = {}
    deg = p + g - 1
    for name, tag0, tag1, ea, eb, ids, cprime_exprs, b_exprs in seam_eqs:
        gam = _gamma_values(sol, ids)
        cprime = np.array([sol.value(e) for e in cprime_exprs])
        b_vals = np.array([sol.value(e) for e in b_exprs])
        # the seam's normals at the coefficients' parameters kk / deg, all at once
        tk = np.arange(deg + 1) / deg
        normals = np.cross(bezier.evaluate(cprime, tk), bezier.evaluate(b_vals, tk))
        normals /= np.maximum(np.linalg.norm(normals, axis=1), 1e-300)[:, None]
        resid = np.array([sol.value(ea[kk]) + sol.value(eb[kk]) for kk in range(deg + 1)])
        resid -= np.einsum("l,klj,jd->kd", gam, prod, cprime)
        along = np.abs(np.sum(resid * normals, axis=1))
        for kk in range(deg + 1):
            tag = tag0 if kk <= 1 else (tag1 if kk >= deg - 1 else ("seam", name))
            out[tag] = max(out.get(tag, 0.0), float(along[kk]))
    return out


def _seam_list(layout: CentreLayout) -> list:
    """Internal seams as (kind, patch A, side A, patch B, side B, reversed).

    Patches: ("T", 2i) / ("T", 2i + 1) for T_i^L / T_i^R, ("Q", i) for the corner patches and
    ("Q", n) for the bridge of a two-stage split. Sides: "u0", "u1", "v0", "v1". Centre-centre
    seams are the spokes, each between the two centre patches that share it (bridge included).
    """
    n = layout.n
    out = []
    for i in range(n):
        k = (i + 1) % n
        out.append(("transitional-transitional", ("T", 2 * i), "u1", ("T", 2 * i + 1), "u0", False))
        out.append(("transitional-centre", ("T", 2 * i), "v1", ("Q", i), "v0", False))
        out.append(("transitional-centre", ("T", 2 * i + 1), "v1", ("Q", k), "u0", True))
    for (pa, sa, fa), (pb, sb, fb) in spoke_sides(layout):
        out.append(("centre-centre", ("Q", pa), sa, ("Q", pb), sb, fa != fb))
    return out


def _side_params(surface: NurbsSurface, side: str, t: np.ndarray):
    u0, u1 = surface.domain_u
    v0, v1 = surface.domain_v
    if side == "u0":
        return np.full_like(t, u0), v0 + (v1 - v0) * t
    if side == "u1":
        return np.full_like(t, u1), v0 + (v1 - v0) * t
    if side == "v0":
        return u0 + (u1 - u0) * t, np.full_like(t, v0)
    return u0 + (u1 - u0) * t, np.full_like(t, v1)


def _angle(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    c = np.abs(np.sum(n1 * n2, axis=1))
    s = np.linalg.norm(np.cross(n1, n2), axis=1)
    return np.degrees(np.arctan2(s, c))


def _foot_parameters(end: CornerEnd, points: np.ndarray) -> np.ndarray:
    """Parameters on the profile of ``end`` closest to ``points`` (k, 3): dense search + Newton.

    The profile is the edge blend's iso-curve at ``v_end``, evaluated as a curve (the same
    points as ``end.sample``, without the surface's v direction), with its exact second
    derivative in the Newton steps.
    """
    curve = end.surface.iso_v(end.v_end)
    lo, hi = end.surface.domain_u
    span = hi - lo
    sign = -1.0 if end.u_flipped else 1.0

    def profile(u):
        s = (1.0 - u) if end.u_flipped else u
        d = curve.derivatives(lo + span * np.clip(s, 0.0, 1.0), 2)
        return d[:, 0], d[:, 1] * (span * sign), d[:, 2] * (span * span)

    grid = np.linspace(0.0, 1.0, 401)
    dense = profile(grid)[0]
    # squared distances as |p|^2 - 2 p.q + |q|^2 (one matrix product, no (k, 401, 3) array)
    d2 = np.sum(dense * dense, axis=1)[None, :] - 2.0 * (points @ dense.T)
    u = grid[np.argmin(d2, axis=1)]
    for _ in range(6):
        pts, du, ddu = profile(u)
        r = pts - points
        step = np.sum(r * du, axis=1) / (np.sum(du * du, axis=1) + np.sum(r * ddu, axis=1))
        u = np.clip(u - step, 0.0, 1.0)
        if np.abs(step).max() < 1e-12:  # converged (moves the foot by < 1e-11 mm)
            break
    return u


class _PatchSamples:
    """Points and unit normals of the corner's patches at requested (u, v) rows, evaluated with
    one call per patch (the same values as one call per row: the evaluators work per point)."""

    def __init__(self, patches: dict):
        self.patches = patches
        self.wanted: dict = {}  # patch key -> [(u, v), ...]
        self.values: dict = {}  # patch key -> (points, normals) of all its rows

    def want(self, key, side: str, t: np.ndarray):
        """Ask for the side ``side`` of patch ``key`` at ``t``; returns a handle for ``get``."""
        rows = self.wanted.setdefault(key, [])
        rows.append(_side_params(self.patches[key[0]][key[1]], side, t))
        return key, len(rows) - 1, t.shape[0]

    def evaluate(self) -> None:
        for key, rows in self.wanted.items():
            u = np.concatenate([r[0] for r in rows])
            v = np.concatenate([r[1] for r in rows])
            self.values[key] = self.patches[key[0]][key[1]].points_normals(u, v)

    def get(self, handle):
        key, row, k = handle
        pts, nrm = self.values[key]
        return pts[row * k : (row + 1) * k], nrm[row * k : (row + 1) * k]


def measure_corner(corner: SetbackCorner, ends, faces, samples: int = 60) -> dict:
    """Sample every seam of a corner: the largest G0 gap (mm) and G1 angle (deg) per seam kind.

    Kinds: "transitional-transitional", "transitional-centre", "centre-centre", "edge-transitional"
    (B_i against T_i's row v = 0) and "transitional-base" (against the base surface's normal).
    """
    t = np.linspace(0.0, 1.0, samples)
    grid = _PatchSamples({"T": corner.transitional, "Q": corner.center})
    out: dict = {}

    def record(kind, gap, angle):
        g, a = out.get(kind, (0.0, 0.0))
        out[kind] = (max(g, float(gap)), max(a, float(angle)))

    # every row of every patch first, then one evaluation per patch
    seam_rows = [
        (kind, grid.want(a, sa, t), grid.want(b, sb, t[::-1] if rev else t))
        for kind, a, sa, b, sb, rev in corner.seams
    ]
    n = len(ends)
    end_rows = [
        [
            (
                grid.want(("T", 2 * i + h), "v0", t),
                grid.want(("T", 2 * i + h), "u0" if h == 0 else "u1", t),
            )
            for h in range(2)
        ]
        for i in range(n)
    ]
    grid.evaluate()
    for kind, row_a, row_b in seam_rows:
        (pa_pts, na), (pb_pts, nb) = grid.get(row_a), grid.get(row_b)
        record(kind, np.linalg.norm(pa_pts - pb_pts, axis=1).max(), _angle(na, nb).max())
    k = t.shape[0]
    for i, end in enumerate(ends):
        # both halves' profile rows against the edge blend in one foot-point search
        rows, row_normals = zip(*(grid.get(profile) for profile, _ in end_rows[i]), strict=True)
        pts_all, du, cr = end.sample(_foot_parameters(end, np.concatenate(rows)))
        nb_all = np.cross(du, cr)
        nb_all /= np.linalg.norm(nb_all, axis=1, keepdims=True)
        for h in range(2):
            pts, nb = pts_all[h * k : (h + 1) * k], nb_all[h * k : (h + 1) * k]
            record(
                "edge-transitional",
                np.linalg.norm(rows[h] - pts, axis=1).max(),
                _angle(row_normals[h], nb).max(),
            )
            face = faces[i] if h == 0 else faces[(i + 1) % n]
            pts, tr_normals = grid.get(end_rows[i][h][1])
            closest, normals = face.project(pts)
            record(
                "transitional-base",
                np.linalg.norm(pts - closest, axis=1).max(),
                _angle(tr_normals, normals).max(),
            )
    return out
