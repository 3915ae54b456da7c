"""NURBS curves and surfaces on numpy arrays (numpy and the standard library only).

Algorithms follow The NURBS Book (Piegl & Tiller, 2nd ed.): span search A2.1, basis functions
A2.2, basis derivatives A2.3, rational curve derivatives A4.2, rational surface derivatives A4.4,
curve knot insertion A5.1 (applied row by row for surfaces). Every evaluator is vectorised over
the parameters: ``t`` is a ``(k,)`` array and the result has ``k`` as its first axis.

Rational curves and surfaces are evaluated in homogeneous coordinates ``(w*x, w*y, w*z, w)``;
``poles`` always hold the Cartesian (not weighted) control points, like ``Part.BSplineCurve``.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np

__all__ = [
    "NurbsCurve",
    "NurbsSurface",
    "basis_functions",
    "basis_derivatives",
    "circular_arc",
    "find_span",
    "insert_knot_curve",
    "clamped_uniform_knots",
    "interpolate_open",
    "interpolate_periodic",
]


def find_span(knots: np.ndarray, degree: int, n_poles: int, t: np.ndarray) -> np.ndarray:
    """Knot span index of each parameter (The NURBS Book A2.1, vectorised).

    knots : (n_poles + degree + 1,) float64, clamped. t : (k,) float64.
    Returns (k,) int64 spans ``i`` with ``knots[i] <= t < knots[i + 1]``, ``degree <= i < n_poles``;
    the last non-empty span is used at the end of the domain (``t == knots[n_poles]``).
    """
    t = np.asarray(t, dtype=float)
    span = np.searchsorted(knots, t, side="right") - 1
    return np.clip(span, degree, n_poles - 1).astype(np.int64)


def basis_derivatives(
    knots: np.ndarray, degree: int, span: np.ndarray, t: np.ndarray, order: int
) -> np.ndarray:
    """Non-zero B-spline basis functions and their derivatives (The NURBS Book A2.2/A2.3).

    span, t : (k,). Returns (k, order + 1, degree + 1) float64: ``[..., m, j]`` is the m-th
    derivative of ``N_{span - degree + j, degree}`` at ``t``. Derivatives above the degree are 0.

    Vectorised over the parameters and over the functions of one degree: the triangle of A2.2 is
    built one degree at a time, keeping the quotients ``N_{i, d-1} / (u_{i+d} - u_i)``; the m-th
    derivative of degree d is ``d * (q_{i-1} - q_i)`` applied to the (m-1)-th derivatives of
    degree d - 1 (NURBS Book eq. 2.9). Every denominator is at least the span's length, so none
    is zero.
    """
    t = np.asarray(t, dtype=float)
    p = degree
    k = t.shape[0]
    span = np.asarray(span)
    j_all = np.arange(1, p + 1)
    left = t[:, None] - knots[span[:, None] + 1 - j_all[None, :]]  # left[:, j-1] = t - u_{s+1-j}
    right = knots[span[:, None] + j_all[None, :]] - t[:, None]  # right[:, j-1] = u_{s+j} - t
    top = min(order, p)
    levels = []  # basis of degree d (k, d + 1), kept for the last `top` degrees
    denoms = []  # (k, d) denominators of the step to degree d
    basis = np.ones((k, 1))
    for d in range(1, p + 1):
        r_part = right[:, :d]  # u_{s+r+1} - t for r = 0..d-1
        l_part = left[:, d - 1 :: -1]  # t - u_{s+1-d+r} for r = 0..d-1
        den = r_part + l_part
        temp = basis / den
        new = np.empty((k, d + 1))
        new[:, :d] = r_part * temp
        new[:, d] = 0.0
        new[:, 1:] += l_part * temp
        if d > p - top:
            levels.append(basis)
            denoms.append(den)
        basis = new
    ders = np.zeros((k, order + 1, p + 1))
    ders[:, 0, :] = basis
    for m in range(1, top + 1):
        # m-th derivative of degree p from the (m-1)-th derivatives of degree p - 1, ... down
        # to the basis of degree p - m
        cur = levels[top - m]
        for d in range(p - m + 1, p + 1):
            q = cur / denoms[d - (p - top) - 1]
            nxt = np.zeros((k, d + 1))
            nxt[:, :-1] -= q
            nxt[:, 1:] += q
            cur = d * nxt
        ders[:, m, :] = cur
    return ders


#: the evaluators' last (knots, parameters) -> (spans, basis derivatives), oldest first: sampling
#: evaluates points and then normals at the same parameters, and many patches share knots
_BASIS_CACHE: dict = {}
_BASIS_CACHE_SIZE = 128


def _cached_basis(knots: np.ndarray, degree: int, n_poles: int, t: np.ndarray, order: int):
    """``find_span`` and ``basis_derivatives`` of at least first order, remembered.

    Returns (spans (k,), derivatives (k, order + 1, degree + 1)); the arrays are shared, not to
    be written to.
    """
    need = max(order, 1)
    key = (degree, n_poles, need, knots.tobytes(), t.tobytes())
    hit = _BASIS_CACHE.get(key)
    if hit is None:
        span = find_span(knots, degree, n_poles, t)
        hit = (span, basis_derivatives(knots, degree, span, t, need))
        if len(_BASIS_CACHE) >= _BASIS_CACHE_SIZE:
            del _BASIS_CACHE[next(iter(_BASIS_CACHE))]
        _BASIS_CACHE[key] = hit
    return hit[0], hit[1][:, : order + 1]


def basis_functions(knots: np.ndarray, degree: int, span: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Non-zero basis functions (The NURBS Book A2.2): (k, degree + 1) float64."""
    return basis_derivatives(knots, degree, span, t, 0)[:, 0, :]


def interpolate_open(t, data, degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Global interpolation (The NURBS Book A9.1): the clamped B-spline of ``degree`` (lowered to
    len(t) - 1 when there are fewer points) through ``data`` (k, d) at increasing parameters
    ``t`` (k,), knots by averaging (NURBS Book eq. 9.8). Returns (knots, poles (k, d))."""
    t = np.asarray(t, dtype=float)
    data = np.asarray(data, dtype=float)
    k = t.size
    p = min(int(degree), k - 1)
    interior = [float(np.mean(t[j : j + p])) for j in range(1, k - p)]
    knots = np.concatenate([np.full(p + 1, t[0]), interior, np.full(p + 1, t[-1])])
    spans = find_span(knots, p, k, t)
    basis = basis_functions(knots, p, spans, t)
    colloc = np.zeros((k, k))
    for j in range(p + 1):
        colloc[np.arange(k), spans - p + j] = basis[:, j]
    return knots, np.linalg.solve(colloc, data)


def interpolate_periodic(t, data, degree: int) -> np.ndarray:
    """Periodic interpolation: the periodic B-spline of (odd) ``degree`` with knots at the
    parameters ``t`` (k,) in [t0, t0 + 1) (period 1) through ``data`` (k, d) at those knots.
    Returns the poles (k, d): pole i belongs to the basis function whose support starts at knot
    i - degree (the ordering OCCT's periodic B-splines use with knots t0..t_{k-1}, t0 + 1)."""
    t = np.asarray(t, dtype=float)
    data = np.asarray(data, dtype=float)
    n = t.size
    p = int(degree)
    if p % 2 == 0 or p >= n:
        raise ValueError(f"periodic interpolation needs an odd degree below {n}, not {p}")
    j = np.arange(-p, n + p + 1)
    knots = t[j % n] + (j // n)  # the knots extended by whole periods
    spans = find_span(knots, p, n + p, t)
    basis = basis_functions(knots, p, spans, t)
    colloc = np.zeros((n, n))
    for jj in range(p + 1):
        np.add.at(colloc, (np.arange(n), (spans - p + jj) % n), basis[:, jj])
    return np.linalg.solve(colloc, data)


def clamped_uniform_knots(
    n_poles: int, degree: int, lo: float = 0.0, hi: float = 1.0
) -> np.ndarray:
    """Clamped knot vector with uniform interior knots: (n_poles + degree + 1,) float64."""
    if n_poles <= degree:
        raise ValueError(f"{n_poles} poles are too few for degree {degree}")
    inner = np.linspace(lo, hi, n_poles - degree + 1)
    return np.concatenate([np.full(degree, lo), inner, np.full(degree, hi)])


def _check_knots(knots: np.ndarray, degree: int, n_poles: int, what: str) -> None:
    if degree < 1:
        raise ValueError(f"{what}: degree must be at least 1, got {degree}")
    if knots.ndim != 1 or knots.shape[0] != n_poles + degree + 1:
        raise ValueError(
            f"{what}: {n_poles} poles of degree {degree} need {n_poles + degree + 1} knots, "
            f"got {knots.shape}"
        )
    if np.any(np.diff(knots) < 0.0):
        raise ValueError(f"{what}: knots must be non-decreasing")


@dataclass(frozen=True)
class NurbsCurve:
    """A (rational) B-spline curve.

    degree : int. knots : (n + degree + 1,) float64 full clamped knot vector.
    poles : (n, d) float64 Cartesian control points, d = 2 or 3. weights : (n,) float64.
    """

    degree: int
    knots: np.ndarray
    poles: np.ndarray
    weights: np.ndarray

    def __post_init__(self):
        poles = np.array(self.poles, dtype=float)
        if poles.ndim != 2:
            raise ValueError(f"NurbsCurve: poles must be (n, d), got {poles.shape}")
        weights = np.ones(poles.shape[0]) if self.weights is None else self.weights
        weights = np.array(weights, dtype=float).reshape(-1)
        knots = np.array(self.knots, dtype=float).reshape(-1)
        if weights.shape[0] != poles.shape[0]:
            raise ValueError("NurbsCurve: one weight per pole is needed")
        if np.any(weights <= 0.0):
            raise ValueError("NurbsCurve: weights must be positive")
        _check_knots(knots, int(self.degree), poles.shape[0], "NurbsCurve")
        object.__setattr__(self, "degree", int(self.degree))
        object.__setattr__(self, "poles", poles)
        object.__setattr__(self, "weights", weights)
        object.__setattr__(self, "knots", knots)

    @property
    def domain(self) -> tuple[float, float]:
        return float(self.knots[self.degree]), float(self.knots[-self.degree - 1])

    @property
    def is_rational(self) -> bool:
        return bool(np.ptp(self.weights) > 1e-14 * np.max(self.weights))

    def homogeneous(self) -> np.ndarray:
        """(n, d + 1) weighted poles ``(w*P, w)``."""
        return np.hstack([self.poles * self.weights[:, None], self.weights[:, None]])

    def _homogeneous_derivatives(self, t: np.ndarray, order: int) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        n = self.poles.shape[0]
        span, ders = _cached_basis(self.knots, self.degree, n, t, order)
        idx = span[:, None] - self.degree + np.arange(self.degree + 1)[None, :]
        net = self._net()[idx]  # (k, p + 1, c)
        return np.matmul(ders, net)

    def _net(self) -> np.ndarray:
        """The poles the evaluators contract: Cartesian (n, d) for a non-rational curve,
        homogeneous (n, d + 1) otherwise (computed once)."""
        net = self.__dict__.get("_net_cache")
        if net is None:
            net = self.poles if np.all(self.weights == 1.0) else self.homogeneous()
            object.__setattr__(self, "_net_cache", net)
        return net

    def evaluate(self, t) -> np.ndarray:
        """Points at parameters t (k,): (k, d) float64."""
        h = self._homogeneous_derivatives(t, 0)[:, 0, :]
        if self._net() is self.poles:
            return h
        return h[:, :-1] / h[:, -1:]

    def derivatives(self, t, order: int = 1) -> np.ndarray:
        """Rational derivatives (The NURBS Book A4.2): (k, order + 1, d); [:, 0] is the point."""
        h = self._homogeneous_derivatives(t, order)
        if self._net() is self.poles:  # non-rational: w = 1, its derivatives 0
            return h
        a = h[:, :, :-1]
        w = h[:, :, -1]
        out = np.zeros_like(a)
        for m in range(order + 1):
            v = a[:, m, :].copy()
            for i in range(1, m + 1):
                v -= comb(m, i) * w[:, i, None] * out[:, m - i, :]
            out[:, m, :] = v / w[:, 0, None]
        return out

    def insert_knot(self, t: float, times: int = 1) -> NurbsCurve:
        """The same curve with knot ``t`` inserted ``times`` times (The NURBS Book A5.1)."""
        knots, hom = insert_knot_curve(self.knots, self.degree, self.homogeneous(), t, times)
        return NurbsCurve(self.degree, knots, hom[:, :-1] / hom[:, -1:], hom[:, -1])

    def reversed(self) -> NurbsCurve:
        """The same point set traversed backwards over the same domain."""
        lo, hi = self.domain
        knots = (lo + hi) - self.knots[::-1]
        return NurbsCurve(self.degree, knots, self.poles[::-1], self.weights[::-1])

    def reparametrized(self, lo: float, hi: float) -> NurbsCurve:
        """The same curve with its domain mapped linearly onto [lo, hi]."""
        a, b = self.domain
        knots = lo + (self.knots - a) * (hi - lo) / (b - a)
        return NurbsCurve(self.degree, knots, self.poles, self.weights)


def insert_knot_curve(
    knots: np.ndarray, degree: int, hom_poles: np.ndarray, t: float, times: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Insert knot ``t`` ``times`` times (The NURBS Book A5.1) on homogeneous poles.

    hom_poles : (n, c) float64 (any trailing width, e.g. (w*P, w)). Returns the new knots
    (n + times + degree + 1,) and poles (n + times, c). Raises ValueError if the multiplicity
    would exceed the degree or ``t`` is outside the domain.
    """
    p = degree
    knots = np.asarray(knots, dtype=float)
    hom = np.asarray(hom_poles, dtype=float)
    n = hom.shape[0]
    lo, hi = knots[p], knots[n]
    if not lo <= t <= hi:
        raise ValueError(f"knot {t} is outside the domain [{lo}, {hi}]")
    s = int(np.sum(np.abs(knots - t) < 1e-14 * max(1.0, abs(t))))
    if times <= 0:
        return knots.copy(), hom.copy()
    if s + times > p:
        raise ValueError(f"knot {t} would get multiplicity {s + times} > degree {p}")
    k = int(find_span(knots, p, n, np.array([t]))[0])
    new_knots = np.concatenate([knots[: k + 1], np.full(times, t), knots[k + 1 :]])
    q = np.zeros((n + times, hom.shape[1]))
    q[: k - p + 1] = hom[: k - p + 1]
    q[k - s + times :] = hom[k - s :]
    r = hom[k - p : k - s + 1].copy()
    for j in range(1, times + 1):
        low = k - p + j
        for i in range(p - j - s + 1):
            alpha = (t - knots[low + i]) / (knots[i + k + 1] - knots[low + i])
            r[i] = alpha * r[i + 1] + (1.0 - alpha) * r[i]
        q[low] = r[0]
        q[k + times - j - s] = r[p - j - s]
    low = k - p + times
    for i in range(low + 1, k - s):
        q[i] = r[i - low]
    return new_knots, q


@dataclass(frozen=True)
class NurbsSurface:
    """A (rational) tensor-product B-spline surface.

    knots_u : (nu + degree_u + 1,), knots_v : (nv + degree_v + 1,) float64 clamped.
    poles : (nu, nv, 3) float64 Cartesian control points. weights : (nu, nv) float64.
    """

    degree_u: int
    degree_v: int
    knots_u: np.ndarray
    knots_v: np.ndarray
    poles: np.ndarray
    weights: np.ndarray

    def __post_init__(self):
        poles = np.array(self.poles, dtype=float)
        if poles.ndim != 3:
            raise ValueError(f"NurbsSurface: poles must be (nu, nv, d), got {poles.shape}")
        weights = np.ones(poles.shape[:2]) if self.weights is None else self.weights
        weights = np.array(weights, dtype=float)
        if weights.shape != poles.shape[:2]:
            raise ValueError("NurbsSurface: weights must be (nu, nv)")
        if np.any(weights <= 0.0):
            raise ValueError("NurbsSurface: weights must be positive")
        ku = np.array(self.knots_u, dtype=float).reshape(-1)
        kv = np.array(self.knots_v, dtype=float).reshape(-1)
        _check_knots(ku, int(self.degree_u), poles.shape[0], "NurbsSurface (u)")
        _check_knots(kv, int(self.degree_v), poles.shape[1], "NurbsSurface (v)")
        object.__setattr__(self, "degree_u", int(self.degree_u))
        object.__setattr__(self, "degree_v", int(self.degree_v))
        object.__setattr__(self, "poles", poles)
        object.__setattr__(self, "weights", weights)
        object.__setattr__(self, "knots_u", ku)
        object.__setattr__(self, "knots_v", kv)

    @property
    def domain_u(self) -> tuple[float, float]:
        return float(self.knots_u[self.degree_u]), float(self.knots_u[-self.degree_u - 1])

    @property
    def domain_v(self) -> tuple[float, float]:
        return float(self.knots_v[self.degree_v]), float(self.knots_v[-self.degree_v - 1])

    def homogeneous(self) -> np.ndarray:
        """(nu, nv, d + 1) weighted poles ``(w*P, w)``."""
        return np.concatenate(
            [self.poles * self.weights[..., None], self.weights[..., None]], axis=-1
        )

    def _homogeneous_derivatives(self, u, v, order: int) -> np.ndarray:
        u = np.atleast_1d(np.asarray(u, dtype=float))
        v = np.atleast_1d(np.asarray(v, dtype=float))
        u, v = np.broadcast_arrays(u, v)
        nu, nv = self.poles.shape[:2]
        p, q = self.degree_u, self.degree_v
        su, du = _cached_basis(self.knots_u, p, nu, u, order)
        sv, dv = _cached_basis(self.knots_v, q, nv, v, order)
        iu = su[:, None] - p + np.arange(p + 1)[None, :]
        iv = sv[:, None] - q + np.arange(q + 1)[None, :]
        net = self._net()[iu[:, :, None], iv[:, None, :]]  # (k, p+1, q+1, c)
        k, c = net.shape[0], net.shape[-1]
        # contract v, then u, as batched matrix products: (k, p+1, o+1, c), then (k, o+1, o+1, c)
        net_v = np.matmul(dv[:, None, :, :], net)
        out = np.matmul(du, net_v.reshape(k, p + 1, -1))
        return out.reshape(k, order + 1, order + 1, c)

    def _net(self) -> np.ndarray:
        """The poles the evaluators contract: Cartesian (nu, nv, d) for a non-rational surface,
        homogeneous (nu, nv, d + 1) otherwise (computed once)."""
        net = self.__dict__.get("_net_cache")
        if net is None:
            w = self.weights
            net = self.poles if np.all(w == 1.0) else self.homogeneous()
            object.__setattr__(self, "_net_cache", net)
        return net

    def evaluate(self, u, v) -> np.ndarray:
        """Points at (u, v) pairs, u, v (k,): (k, d) float64."""
        h = self._homogeneous_derivatives(u, v, 0)[:, 0, 0, :]
        if self._net() is self.poles:
            return h
        return h[:, :-1] / h[:, -1:]

    def derivatives(self, u, v, order: int = 1) -> np.ndarray:
        """Rational partial derivatives (The NURBS Book A4.4).

        Returns (k, order + 1, order + 1, d): ``[:, i, j]`` = d^(i+j) S / du^i dv^j.
        """
        h = self._homogeneous_derivatives(u, v, order)
        if self._net() is self.poles:  # non-rational: w = 1, its derivatives 0
            return h
        a = h[..., :-1]
        w = h[..., -1]
        out = np.zeros_like(a)
        for i in range(order + 1):
            for j in range(order + 1):
                val = a[:, i, j, :].copy()
                for jj in range(1, j + 1):
                    val -= comb(j, jj) * w[:, 0, jj, None] * out[:, i, j - jj, :]
                for ii in range(1, i + 1):
                    val -= comb(i, ii) * w[:, ii, 0, None] * out[:, i - ii, j, :]
                    for jj in range(1, j + 1):
                        val -= (
                            comb(i, ii)
                            * comb(j, jj)
                            * w[:, ii, jj, None]
                            * out[:, i - ii, j - jj, :]
                        )
                out[:, i, j, :] = val / w[:, 0, 0, None]
        return out

    def normal(self, u, v) -> np.ndarray:
        """Unit normals ``Su x Sv / |Su x Sv|`` at (u, v): (k, 3) float64."""
        d = self.derivatives(u, v, 1)
        n = np.cross(d[:, 1, 0, :], d[:, 0, 1, :])
        length = np.linalg.norm(n, axis=1, keepdims=True)
        return n / np.where(length > 0.0, length, 1.0)

    def points_normals(self, u, v) -> tuple[np.ndarray, np.ndarray]:
        """``evaluate`` and ``normal`` at (u, v) from one evaluation of the first derivatives:
        ((k, 3), (k, 3)) float64."""
        d = self.derivatives(u, v, 1)
        n = np.cross(d[:, 1, 0, :], d[:, 0, 1, :])
        length = np.linalg.norm(n, axis=1, keepdims=True)
        return d[:, 0, 0, :], n / np.where(length > 0.0, length, 1.0)

    def iso_u(self, u: float) -> NurbsCurve:
        """The iso-parametric curve u = const (a curve in v)."""
        hom = self.homogeneous()
        nu = hom.shape[0]
        span = find_span(self.knots_u, self.degree_u, nu, np.array([u]))
        basis = basis_functions(self.knots_u, self.degree_u, span, np.array([u]))[0]
        rows = hom[span[0] - self.degree_u : span[0] + 1]
        h = np.einsum("i,ijc->jc", basis, rows)
        return NurbsCurve(self.degree_v, self.knots_v, h[:, :-1] / h[:, -1:], h[:, -1])

    def iso_v(self, v: float) -> NurbsCurve:
        """The iso-parametric curve v = const (a curve in u)."""
        return self.transposed().iso_u(v)

    def transposed(self) -> NurbsSurface:
        """The same surface with u and v swapped (the normal flips)."""
        return NurbsSurface(
            self.degree_v,
            self.degree_u,
            self.knots_v,
            self.knots_u,
            np.transpose(self.poles, (1, 0, 2)),
            self.weights.T,
        )

    def insert_knot_u(self, u: float, times: int = 1) -> NurbsSurface:
        """The same surface with knot ``u`` inserted ``times`` times (A5.1 on every column)."""
        hom = self.homogeneous()
        nu, nv, c = hom.shape
        flat = hom.reshape(nu, nv * c)
        knots, new = insert_knot_curve(self.knots_u, self.degree_u, flat, u, times)
        new = new.reshape(-1, nv, c)
        return NurbsSurface(
            self.degree_u,
            self.degree_v,
            knots,
            self.knots_v,
            new[..., :-1] / new[..., -1:],
            new[..., -1],
        )

    def insert_knot_v(self, v: float, times: int = 1) -> NurbsSurface:
        """The same surface with knot ``v`` inserted ``times`` times."""
        return self.transposed().insert_knot_u(v, times).transposed()


def circular_arc(center, start, end) -> NurbsCurve:
    """Exact rational quadratic arc from ``start`` to ``end`` about ``center`` (angle < 180 deg).

    The middle pole is where the end tangents meet, with weight ``cos(phi / 2)`` (The NURBS Book
    section 7.3). center, start, end : (d,) with d = 2 or 3 and ``|start - c| == |end - c|``.
    The parameter runs over [0, 1].
    """
    c = np.asarray(center, dtype=float)
    a = np.asarray(start, dtype=float) - c
    b = np.asarray(end, dtype=float) - c
    ra = float(np.linalg.norm(a))
    rb = float(np.linalg.norm(b))
    if ra <= 0.0 or rb <= 0.0:
        raise ValueError("circular_arc: start and end must differ from the centre")
    if abs(ra - rb) > 1e-9 * max(ra, rb):
        raise ValueError(f"circular_arc: start and end radii differ ({ra} vs {rb})")
    bis = a + b
    bis_len = float(np.linalg.norm(bis))
    # |a + b| = 2 r cos(phi / 2): accurate near 180 degrees, unlike arccos of the dot product
    w1 = bis_len / (ra + rb)
    if w1 < 1e-10:
        raise ValueError("circular_arc: the angle must be below 180 degrees")
    middle = c + bis / bis_len * (ra / w1)
    poles = np.vstack([c + a, middle, c + b])
    knots = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0])
    return NurbsCurve(2, knots, poles, np.array([1.0, w1, 1.0]))
