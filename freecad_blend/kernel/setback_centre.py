"""The centre region of a setback corner: one centre point, or the seed's multi-stage split.

Seed (part A): "for more than five edges, a multi-stage setback split, so that the number of centre
surfaces stays odd or below six" -- the twist compatibility at a centre point where an even number
v >= 6 of patches meet is ill-posed (with an affine-regular tangent star the G1 conditions round
the point close only up to the alternating sum of the twists, which a fair solve cannot zero).

Single stage (``stages = 1``): the n centre patches ``Q_1 .. Q_n`` meet at one point C (valence n).

Two stages (``stages = 2``, the default for even n >= 6): the corners are split into two
consecutive groups G_1 = ``Q_{a+1} .. Q_b`` and G_2 = ``Q_{b+1} .. Q_a`` (indices mod n), each round
its own centre point C_1, C_2. The two IB midpoints that bound the groups, ``x_a`` and ``x_b``, get
two spokes each (to C_1 and C_2), and the middle region ``(x_a, C_1, x_b, C_2)`` is one more
4-sided patch, the bridge: the centre hole of the first stage split once more by a setback-like
strip. Centre surfaces: n + 1; valences: C_k has ``|G_k| + 1`` patches, x_a and x_b have five
(two transitional halves, two corner patches, the bridge), every other interior point four.
|G_1| is picked so that both centre valences are odd or below six (n = 6: 3 + 3 -> 4, 4;
n = 8: 4 + 4 -> 5, 5; n = 10: 4 + 6 -> 5, 7; n = 12: 6 + 6 -> 7, 7).

The tangent stars (G1 ``b + a - gamma c' = 0``, alpha = 1 on every seam):

* at C_k (valence v): the spokes' tangents are an affine image of a regular v-gon, so
  gamma(C_k) = -2 cos(2 pi / v) on every spoke seam there, the bridge's included;
* at a bounding point x (two spokes): let ``a`` be the derivative of the IB half at x towards
  ``m_{i+1}`` (the cross derivative of the corner patch on that side across its spoke), and ``w``
  the transitional cross tangent continued into the hole. The spokes are ``d+ = w + a/2`` (to the
  centre of the group on the a side) and ``d- = w - a/2``: a half hexagon. Then on the spoke d+,
  between that corner patch (cross derivative a) and the bridge (cross derivative d-),
  ``a + d- = d+`` (gamma = 1); on d-, between the bridge (d+) and the other corner patch (-a),
  ``d+ - a = d-`` (gamma = 1); on the IB halves, with the transitional surface's cross
  derivative -w, ``-w + d+ = a/2`` and ``-w + d- = -a/2``: gamma = -1/2 against each half's
  derivative pointing to x. The transitional cross derivative at x is an unknown of the solve
  and may slide along the IB tangent, t = -w - s a; then the IB-half gammas are -1/2 - s and
  -1/2 + s: their sum -1 is what the star fixes (d+ - d- = a). The conditions close round x
  exactly; the second-order (twist) conditions are left to the joint solve, as at every vertex.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import cos, pi

import numpy as np

from freecad_blend.kernel import bezier

__all__ = [
    "CentreLayout",
    "CentreNetwork",
    "centre_layout",
    "centre_network",
    "group_sizes",
    "valence_ok",
]


def valence_ok(v: int) -> bool:
    """The seed's rule for an interior point: an odd number of patches, or fewer than six."""
    return v % 2 == 1 or v < 6


def group_sizes(n: int) -> tuple[int, int]:
    """(|G_1|, |G_2|) for a two-stage split of n corners: both centre valences ``|G_k| + 1`` odd
    or below six, as balanced as possible."""
    for h in sorted(range(2, n - 1), key=lambda h: (abs(n - 2 * h), h)):
        if valence_ok(h + 1) and valence_ok(n - h + 1):
            return h, n - h
    raise ValueError(f"no two-stage split of {n} corners keeps both centre valences admissible")


def resolve_stages(stages, n: int) -> int:
    """1 or 2 from the ``stages`` option ("auto": two stages for even n >= 6, the seed's rule)."""
    if stages == "auto":
        return 2 if n >= 6 and n % 2 == 0 else 1
    if stages in (1, 2) and not isinstance(stages, bool):
        if stages == 2 and n < 4:
            raise ValueError(f"a two-stage split needs at least 4 edge blends, got {n}")
        return int(stages)
    raise ValueError(f'stages must be "auto", 1 or 2, got {stages!r}')


@dataclass(frozen=True)
class CentreLayout:
    """Topology of the centre region of an n-sided corner.

    groups : per centre point, the corner indices i of the patches ``Q_i`` round it.
    bounds : (a, b), the IB-midpoint indices that bound the two groups (two stages), else None.
    spokes : (x index, centre index) per centre subdivision curve, x -> C.
    corner_spokes : per corner patch Q_i, (spoke id of its side at x_{i-1}, spoke id at x_i).
    bridge : spoke ids (a -> C_1, a -> C_2, b -> C_1, b -> C_2) of the bridge patch, or None.
    """

    n: int
    groups: tuple
    bounds: tuple | None
    spokes: tuple
    corner_spokes: tuple
    bridge: tuple | None

    @property
    def stages(self) -> int:
        return 1 if self.bridge is None else 2

    @property
    def patches(self) -> int:
        return self.n + (0 if self.bridge is None else 1)

    def spoke_name(self, sid: int) -> str:
        i, c = self.spokes[sid]
        if self.bridge is not None and i in self.bounds:
            return f"D{i + 1}.{c + 1}"
        return f"D{i + 1}"

    def valences(self) -> dict:
        """Patches round every interior point: base points m_i (the base face counted),
        IB midpoints x_i (two transitional halves counted) and centre points C_k."""
        x = [5 if self.bounds is not None and i in self.bounds else 4 for i in range(self.n)]
        extra = 0 if self.bridge is None else 1
        return {"m": [4] * self.n, "x": x, "C": [len(g) + extra for g in self.groups]}

    def star(self, centre: int) -> list:
        """Spoke ids round centre point ``centre`` in cyclic order."""
        group = self.groups[centre]
        first = group[0] - 1
        ids = [self.corner_spokes[group[0]][0]]
        ids.extend(self.corner_spokes[i][1] for i in group)
        if self.bridge is None:
            ids.pop()  # the last spoke closes the cycle on the first
        assert self.spokes[ids[0]][0] == first % self.n
        return ids


def centre_layout(n: int, stages: int, first: int = 0) -> CentreLayout:
    """The layout for ``stages`` (1 or 2); a two-stage split bounded at x_first."""
    if stages == 1:
        spokes = tuple((i, 0) for i in range(n))
        corner = tuple(((i - 1) % n, i) for i in range(n))
        return CentreLayout(n, (tuple(range(n)),), None, spokes, corner, None)
    h, _ = group_sizes(n)
    a, b = first % n, (first + h) % n
    g1 = tuple((a + 1 + k) % n for k in range(h))
    g2 = tuple((b + 1 + k) % n for k in range(n - h))
    owner = {i: 0 for i in g1} | {i: 1 for i in g2}
    spokes = []
    index = {}
    for i in range(n):
        cs = (0, 1) if i in (a, b) else (owner[i],)
        for c in cs:
            index[(i, c)] = len(spokes)
            spokes.append((i, c))
    corner = tuple((index[((i - 1) % n, owner[i])], index[(i, owner[i])]) for i in range(n))
    bridge = (index[(a, 0)], index[(a, 1)], index[(b, 0)], index[(b, 1)])
    return CentreLayout(n, (g1, g2), (a, b), tuple(spokes), corner, bridge)


@dataclass
class CentreNetwork:
    """The centre points and the spokes (centre subdivision curves) of one corner.

    centres : (k, 3) float64. spokes : list of (p + 1, 3) Bézier control polygons, x -> C, in the
    layout's spoke order. star_gamma : per centre, gamma at that point (-2 cos(2 pi / v)).
    """

    layout: CentreLayout
    centres: np.ndarray
    spokes: list
    star_gamma: list


def _meeting_point(points, directions) -> np.ndarray:
    """Least-squares point closest to the lines ``points[k] + t directions[k]`` (unit)."""
    lhs = np.zeros((3, 3))
    rhs = np.zeros(3)
    for x, d in zip(points, directions, strict=True):
        pm = np.eye(3) - np.outer(d, d)
        lhs += pm
        rhs += pm @ x
    return np.linalg.lstsq(lhs, rhs, rcond=None)[0]


def _regular_star(centre, far_points) -> np.ndarray:
    """Tangents at ``centre`` towards ``far_points`` (v, 3) in cyclic order: the least-squares
    affine image of a regular v-gon (magnitudes about the distances)."""
    v = len(far_points)
    normal = np.zeros(3)
    for k in range(v):
        normal += np.cross(far_points[k] - centre, far_points[(k + 1) % v] - centre)
    normal /= np.linalg.norm(normal)
    helper = [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0]
    e1 = np.cross(normal, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    w2 = np.array([[np.dot(x - centre, e1), np.dot(x - centre, e2)] for x in far_points])
    theta = 2.0 * pi * np.arange(v) / v
    unit2 = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    amap = (w2.T @ unit2) * (2.0 / v)
    return (unit2 @ amap.T) @ np.stack([e1, e2])


#: a two-stage centre point lies this fraction of the way from the hole's middle to the mean of
#: its group's IB midpoints (in the hole's plane; the height follows a paraboloid dome)
CENTRE_SHIFT = 0.6


def _dome_point(single, x_pts, group_x) -> np.ndarray:
    """A centre point for one group: ``single`` (the one-centre meeting point) moved towards the
    mean of the group's IB midpoints by ``CENTRE_SHIFT`` in the plane of the hole, and lowered
    on the paraboloid through ``single`` and the ring of IB midpoints."""
    mean = x_pts.mean(axis=0)
    normal = np.zeros(3)
    for k in range(len(x_pts)):
        normal += np.cross(x_pts[k] - mean, x_pts[(k + 1) % len(x_pts)] - mean)
    normal /= np.linalg.norm(normal)
    flat = x_pts - mean
    flat -= np.outer(flat @ normal, normal)
    radius = float(np.linalg.norm(flat, axis=1).mean())
    offset = CENTRE_SHIFT * (group_x.mean(axis=0) - mean)
    offset -= (offset @ normal) * normal
    height = float((single - mean) @ normal)
    return single + offset - height * (float(offset @ offset) / radius**2) * normal


def choose_first(x_pts: np.ndarray, lead: np.ndarray, n: int) -> int:
    """The bounding IB midpoint x_a of a two-stage split: the pair (x_a, x_b) whose transitional
    cross tangents point best along the chord between them, so the bridge runs straight across."""
    h, _ = group_sizes(n)
    best, best_cost = 0, float("inf")
    candidates = range(n) if 2 * h != n else range(n // 2)
    for a in candidates:
        b = (a + h) % n
        chord = x_pts[b] - x_pts[a]
        chord = chord / np.linalg.norm(chord)
        cost = (1.0 - float(lead[a] @ chord)) + (1.0 + float(lead[b] @ chord))
        if cost < best_cost - 1e-12:
            best, best_cost = a, cost
    return best


def centre_network(
    layout: CentreLayout,
    x_pts: np.ndarray,
    lead: np.ndarray,
    ib_halves: list,
    degree: int,
) -> CentreNetwork:
    """Step 5 of the seed for any layout: centre points and spokes.

    x_pts : (n, 3) IB midpoints. lead : (n, 3) unit transitional cross tangents continued into the
    hole at x_i. ib_halves : per IB curve its two halves (degree p control polygons), the second
    starting at x_i. A spoke leaves x_i along ``lead`` (one spoke) or along the half-hexagon star
    ``w +- a/2`` (a bounding point, see the module docstring), and reaches C_k with the tangent of
    an affine-regular star of its valence. Each centre point is the least-squares meeting point of
    its spokes' leaving lines (a few fixed-point rounds, since the star at a bounding point depends
    on the spoke lengths); where a spoke would leave away from its centre, the centre falls back
    to the mean of its IB midpoints.
    """
    n = layout.n
    p = degree
    n_c = len(layout.groups)
    spoke_x = [i for i, _ in layout.spokes]
    # the derivative of the IB half at x_i towards m_{i+1}: the corner patch's cross derivative
    along = [p * (ib_halves[i][1][1] - ib_halves[i][1][0]) for i in range(n)]
    # first guess of every centre: the single-stage meeting point shifted towards its group
    single = _meeting_point(x_pts, lead)
    if np.any(np.einsum("ij,ij->i", single - x_pts, lead) <= 0.0):
        single = x_pts.mean(axis=0)
    members = [sorted({spoke_x[s] for s in layout.star(c)}) for c in range(n_c)]
    if n_c == 1:
        centres = single[None, :]
    else:
        centres = np.array([_dome_point(single, x_pts, x_pts[m]) for m in members])
    # at a bounding point the leaving length |w| is set so that the half-hexagon spokes w +- a/2
    # aim at their centres (least squares over the two)
    reach = {}
    if layout.bounds is not None:
        for i in layout.bounds:
            ests = []
            for sid, (xi, c) in enumerate(layout.spokes):
                if xi != i:
                    continue
                sign = 1.0 if layout.corner_spokes[(i + 1) % n][0] == sid else -1.0
                basis = np.stack([lead[i], along[i]], axis=1)
                (alpha, beta), *_ = np.linalg.lstsq(basis, centres[c] - x_pts[i], rcond=None)
                if sign * beta > 0.0 and alpha > 0.0:
                    ests.append(sign * alpha / (2.0 * beta))
            fallback = float(np.mean([np.linalg.norm(x_pts[i] - cc) for cc in centres]))
            reach[i] = float(np.mean(ests)) if len(ests) == 2 else fallback

    def leaving(sid, centres):
        i, c = layout.spokes[sid]
        if i not in reach:
            return float(np.linalg.norm(x_pts[i] - centres[c])) * lead[i]
        w = reach[i] * lead[i]
        # the corner patch Q_{i+1} lies on the a side: its centre gets w + a/2
        sign = 1.0 if layout.corner_spokes[(i + 1) % n][0] == sid else -1.0
        return w + 0.5 * sign * along[i]

    spokes: list = [None] * len(layout.spokes)
    star_gamma = []
    for c in range(n_c):
        ids = layout.star(c)
        far = np.array([x_pts[spoke_x[s]] for s in ids])
        delta = _regular_star(centres[c], far)
        star_gamma.append(-2.0 * cos(2.0 * pi / len(ids)))
        for s, dc in zip(ids, delta, strict=True):
            x = x_pts[spoke_x[s]]
            d0 = leaving(s, centres)
            cubic = np.array([x, x + d0 / 3.0, centres[c] + dc / 3.0, centres[c]])
            spokes[s] = bezier.elevate(cubic, p)
    return CentreNetwork(layout, centres, spokes, star_gamma)


def patch_sides(layout: CentreLayout) -> list:
    """Per centre patch (the n corner patches, then the bridge), its spoke sides as
    ``{side: (spoke id, forward)}``; forward when the side's parameter runs x -> C.

    Sides are named as in ``setback._side_params`` for a net indexed [s][t]: "u0" s = 0,
    "u1" s = p, "v0" t = 0, "v1" t = p. A corner patch Q_i has its spokes at t = p (from x_{i-1})
    and s = p (from x_i); the bridge has x_a at (0, 0), C_1 at (p, 0), C_2 at (0, p), x_b at (p, p).
    """
    out = [{"v1": (top, True), "u1": (right, True)} for top, right in layout.corner_spokes]
    if layout.bridge is not None:
        a1, a2, b1, b2 = layout.bridge
        out.append({"v0": (a1, True), "u0": (a2, True), "u1": (b1, False), "v1": (b2, False)})
    return out


def spoke_sides(layout: CentreLayout) -> list:
    """Per spoke, the two (patch index, side, forward) that share it (patch n: the bridge)."""
    out: list = [[] for _ in layout.spokes]
    for patch, sides in enumerate(patch_sides(layout)):
        for side, (sid, forward) in sides.items():
            out[sid].append((patch, side, forward))
    if any(len(s) != 2 for s in out):
        raise ValueError("centre layout: a spoke does not lie between two patches")
    return out
