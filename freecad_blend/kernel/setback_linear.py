"""Affine expressions of unknown control points, and the constrained least-squares solve.

The setback split writes every G1 condition across a seam as linear equations in the control points
next to the seam and in the scalar functions of the G1 condition (see ``setback.py``). Rather than
solving them patch by patch with the seed's closed-form twist formulas, all of one corner's
conditions are collected here and solved at once: equalities ``E z = f`` (G1 across every internal
seam, tangency to planar base faces) and a fairness objective ``min |A z - g|^2`` (a discrete thin
plate energy of every control net plus a weak pull towards the Coons nets). The seed's twist
corrections are the closed-form solutions of the same equations at the three kinds of vertices; the
joint solve also reaches corners where the closed forms are incompatible, and its equality residual
is the measured twist residual.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["LinearProblem", "PointExpr", "Solution", "apply", "combine"]


class PointExpr:
    """``sum_k coeff_k * X_k + const``: an affine combination of unknown 3-D points ``X_k``."""

    __slots__ = ("terms", "const")

    def __init__(self, terms: dict[int, float] | None = None, const=None):
        self.terms = dict(terms or {})
        self.const = np.zeros(3) if const is None else np.asarray(const, dtype=float).copy()

    @staticmethod
    def _owned(terms: dict, const: np.ndarray) -> PointExpr:
        """An expression taking ``terms`` and ``const`` as they are (fresh objects, no copies)."""
        out = PointExpr.__new__(PointExpr)
        out.terms = terms
        out.const = const
        return out

    @staticmethod
    def fixed(point) -> PointExpr:
        return PointExpr(None, point)

    @property
    def is_fixed(self) -> bool:
        return not self.terms

    def __add__(self, other: PointExpr) -> PointExpr:
        terms = dict(self.terms)
        for k, c in other.terms.items():
            terms[k] = terms.get(k, 0.0) + c
        return PointExpr._owned(terms, self.const + other.const)

    def __sub__(self, other: PointExpr) -> PointExpr:
        terms = dict(self.terms)
        for k, c in other.terms.items():
            terms[k] = terms.get(k, 0.0) - c
        return PointExpr._owned(terms, self.const - other.const)

    def __mul__(self, s: float) -> PointExpr:
        return PointExpr._owned({k: c * s for k, c in self.terms.items()}, self.const * s)

    __rmul__ = __mul__


def combine(weights, exprs) -> PointExpr:
    """``sum_j weights[j] * exprs[j]`` for a 1-D sequence of weights."""
    terms: dict = {}
    const = np.zeros(3)
    for w, e in zip(weights, exprs, strict=True):
        if w != 0.0:
            w = float(w)
            for k, c in e.terms.items():
                terms[k] = terms.get(k, 0.0) + c * w
            const = const + e.const * w
    return PointExpr._owned(terms, const)


def apply(matrix: np.ndarray, exprs: list[PointExpr]) -> list[PointExpr]:
    """``matrix @ exprs`` for a (m, n) matrix and n expressions."""
    return [combine(row, exprs) for row in np.asarray(matrix)]


@dataclass
class Solution:
    points: np.ndarray  # (n_points, 3)
    scalars: np.ndarray  # (n_scalars,)
    equality_residual: np.ndarray  # (n_equations,) |E z - f| per equation
    equation_tags: list

    def value(self, expr: PointExpr) -> np.ndarray:
        if not expr.terms:
            return expr.const.copy()
        keys = np.fromiter(expr.terms.keys(), dtype=np.int64, count=len(expr.terms))
        coeffs = np.fromiter(expr.terms.values(), dtype=float, count=len(expr.terms))
        return expr.const + coeffs @ self.points[keys]

    def residual_by_tag(self) -> dict:
        """Largest equality residual per tag (the tag names the vertex an equation belongs to)."""
        out: dict = {}
        for tag, r in zip(self.equation_tags, self.equality_residual, strict=True):
            if tag is not None:
                out[tag] = max(out.get(tag, 0.0), float(r))
        return out


#: an equation whose coefficients cancel to below this fraction of the largest equation's norm
#: states nothing (the same condition written from two seams); scaled to unit norm it would turn
#: round-off into a random equation with an O(1) right-hand side
CANCELLED_ROW = 1e-12
#: singular values of the scaled equalities below this fraction of the largest count as zero
#: (those of the corners fall into a gap: 1e-7 of the largest and above, then round-off at 1e-15)
RANK_CUT = 1e-11


class _Rows:
    """Sparse rows as triplets, appended row by row (so the triplets are grouped by row).

    A column ``c >= 0`` is coordinate ``c % 3`` of point ``c // 3``; ``c < 0`` is scalar ``-c - 1``
    (scalars get their columns after the points once the problem is complete).
    """

    __slots__ = ("rows", "cols", "vals", "rhs", "extra")

    def __init__(self):
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.rhs: list[float] = []
        self.extra: list = []  # the tag (equalities) or the weight (objective) of each row

    def add(self, cols, vals, rhs: float, extra) -> None:
        i = len(self.rhs)
        self.rows.extend([i] * len(cols))
        self.cols.extend(cols)
        self.vals.extend(vals)
        self.rhs.append(rhs)
        self.extra.append(extra)

    def __len__(self) -> int:
        return len(self.rhs)

    def triplets(self, n_points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        cols = np.array(self.cols, dtype=np.int64)
        cols = np.where(cols >= 0, cols, 3 * n_points - cols - 1)
        return np.array(self.rows, dtype=np.int64), cols, np.array(self.vals, dtype=float)


def _expr_cols(expr: PointExpr, coord: int, scale: float = 1.0) -> tuple[list, list]:
    return [3 * k + coord for k in expr.terms], [c * scale for c in expr.terms.values()]


def _components(rows: np.ndarray, cols: np.ndarray, n_cols: int) -> np.ndarray:
    """Connected components of the columns, two columns being linked by a row using both.

    rows, cols : (nnz,) the non-zeros. Returns (n_cols,) int64 labels (a root column per
    component; an unused column is its own component).
    """
    parent = list(range(n_cols))

    def root(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    first: dict[int, int] = {}
    for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
        f = first.setdefault(r, c)
        if f != c:
            ra, rb = root(f), root(c)
            if ra != rb:
                parent[ra] = rb
    return np.array([root(c) for c in range(n_cols)], dtype=np.int64)


def _gram(rows, cols, vals, weights, rhs, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``A^T W A`` (n, n) and ``A^T W g`` (n,) of sparse rows grouped by row, weights W per row."""
    if rows.size == 0:
        return np.zeros((n, n)), np.zeros(n)
    starts = np.flatnonzero(np.concatenate([[True], rows[1:] != rows[:-1]]))
    counts = np.diff(np.append(starts, rows.size))
    per = np.repeat(counts, counts)  # entries in the row of each entry
    first = np.repeat(np.arange(rows.size), per)
    offset = np.arange(first.size) - np.repeat(np.cumsum(per) - per, per)
    second = np.repeat(np.repeat(starts, counts), per) + offset
    wv = weights[rows] * vals
    gram = np.bincount(
        cols[first] * n + cols[second], weights=wv[first] * vals[second], minlength=n * n
    ).reshape(n, n)
    atg = np.bincount(cols, weights=wv * rhs[rows], minlength=n)
    return gram, atg


@dataclass
class LinearProblem:
    """Unknown points and scalars, linear equalities, and a least-squares objective."""

    n_points: int = 0
    n_scalars: int = 0
    guesses: list = field(default_factory=list)
    _eq: _Rows = field(default_factory=_Rows)  # equalities, tagged
    _obj: _Rows = field(default_factory=_Rows)  # objective rows, weighted

    def point(self, guess) -> PointExpr:
        self.guesses.append(np.asarray(guess, dtype=float))
        self.n_points += 1
        return PointExpr({self.n_points - 1: 1.0})

    def scalar(self) -> int:
        self.n_scalars += 1
        return self.n_scalars - 1

    @staticmethod
    def _vector_rows(target: _Rows, expr: PointExpr, scalar_terms, extra) -> None:
        # the three coordinate rows at once (the same triplets, in the same order, as three
        # ``_Rows.add`` calls of ``_expr_cols``)
        base = [3 * k for k in expr.terms]
        coeffs = list(expr.terms.values())
        s_cols = [-sid - 1 for sid, _ in scalar_terms]
        width = len(base) + len(s_cols)
        first = len(target.rhs)
        const = expr.const.tolist()
        for c in range(3):
            target.rows.extend([first + c] * width)
            target.cols.extend([b + c for b in base] if c else base)
            target.cols.extend(s_cols)
            target.vals.extend(coeffs)
            target.vals.extend([float(vec[c]) for _, vec in scalar_terms])
            target.rhs.append(-const[c])
            target.extra.append(extra)

    @staticmethod
    def _plane_row(target: _Rows, expr: PointExpr, normal, extra) -> None:
        cols: list = []
        vals: list = []
        for c in range(3):
            cc, vv = _expr_cols(expr, c, float(normal[c]))
            cols.extend(cc)
            vals.extend(vv)
        target.add(cols, vals, -float(np.dot(normal, expr.const)), extra)

    def vector_equation(self, expr: PointExpr, scalar_terms=(), tag=None) -> None:
        """``expr + sum_l s_l * vec_l = 0`` (three equations); scalar_terms: [(scalar id, (3,))]."""
        if expr.is_fixed and not scalar_terms:
            return
        self._vector_rows(self._eq, expr, scalar_terms, tag)

    def soft_vector_equation(self, expr: PointExpr, scalar_terms=(), weight: float = 1.0) -> None:
        """Add ``weight * |expr + sum_l s_l * vec_l|^2`` to the objective (a soft equation)."""
        self._vector_rows(self._obj, expr, scalar_terms, weight)

    def plane_equation(self, expr: PointExpr, normal, tag=None) -> None:
        """``normal . expr = 0``: a point difference lies in the plane with this normal."""
        if expr.is_fixed:
            return
        self._plane_row(self._eq, expr, normal, tag)

    def soft_plane_equation(self, expr: PointExpr, normal, weight: float = 1.0) -> None:
        """Add ``weight * (normal . expr)^2`` to the objective."""
        if expr.is_fixed:
            return
        self._plane_row(self._obj, expr, normal, weight)

    def objective(self, expr: PointExpr, weight: float = 1.0) -> None:
        """Add ``weight * |expr|^2`` to the objective."""
        if expr.is_fixed:
            return
        self._vector_rows(self._obj, expr, (), weight)

    def scalar_objective(self, sid: int, target: float, weight: float) -> None:
        self._obj.add([-sid - 1], [1.0], float(target), weight)

    def solve(self, regularisation: float = 1e-9) -> Solution:
        """Minimise the objective subject to the equalities (null-space method).

        ``z = z0 + N y``: ``z0`` solves the equalities in the least-squares sense (an incompatible
        corner shows as a residual rather than as a failure), the orthonormal ``N`` spans their
        null space (rank from the singular values: the equations repeat at the vertices, where
        several seams state the same condition), and ``y`` minimises the objective plus
        ``regularisation * |y|^2``. The equalities are scaled to unit row norm so that one rank
        tolerance fits every kind of equation; rows that cancel to round-off are left out.

        The equalities fall apart into independent blocks of columns (the points of one seam
        and its scalars, ...; unknowns in no equality are free), so the singular value
        decompositions are of the blocks, with the rank cut relative to the largest singular
        value of all of them, and the objective's normal matrix is assembled from its sparse
        rows; both give the same ``z`` as one decomposition of the whole system.
        """
        n = 3 * self.n_points + self.n_scalars
        m = len(self._eq)
        e_rows, e_cols, e_vals = self._eq.triplets(self.n_points)
        e_rhs = np.array(self._eq.rhs, dtype=float)
        e_mat = np.zeros((m, n))
        np.add.at(e_mat, (e_rows, e_cols), e_vals)
        norms = np.linalg.norm(e_mat, axis=1)
        live = norms > CANCELLED_ROW * (norms.max() if m else 0.0)
        # blocks of the live equations
        nz_r, nz_c = np.nonzero(e_mat[live])
        live_idx = np.flatnonzero(live)
        label = _components(nz_r, nz_c, n)
        used = np.zeros(n, dtype=bool)
        used[nz_c] = True
        row_label = np.full(m, -1, dtype=np.int64)
        row_label[live_idx[nz_r]] = label[nz_c]
        blocks = []
        for root in np.unique(label[used]):
            cols = np.flatnonzero(used & (label == root))
            rows = np.flatnonzero(row_label == root)
            sub = e_mat[np.ix_(rows, cols)] / norms[rows, None]
            u, sv, vt = np.linalg.svd(sub, full_matrices=True)
            blocks.append((rows, cols, u, sv, vt))
        sv_max = max((float(b[3][0]) for b in blocks if b[3].size), default=1.0)
        z0 = np.zeros(n)
        null_cols = []  # (column indices, (len, k) orthonormal null basis of the block)
        for rows, cols, u, sv, vt in blocks:
            rank = int(np.sum(sv > RANK_CUT * sv_max))
            f_b = e_rhs[rows] / norms[rows]
            z0[cols] = vt[:rank].T @ ((u[:, :rank].T @ f_b) / sv[:rank])
            if rank < cols.size:
                null_cols.append((cols, vt[rank:].T))
        # null space: the blocks' null bases, then the free columns
        free = np.flatnonzero(~used)
        k_c = sum(b.shape[1] for _, b in null_cols)
        c_idx = np.concatenate([c for c, _ in null_cols]) if null_cols else np.zeros(0, int)
        n_c = np.zeros((c_idx.size, k_c))
        r0 = k0 = 0
        for cols, basis in null_cols:
            n_c[r0 : r0 + cols.size, k0 : k0 + basis.shape[1]] = basis
            r0 += cols.size
            k0 += basis.shape[1]
        a_rows, a_cols, a_vals = self._obj.triplets(self.n_points)
        weights = np.array(self._obj.extra, dtype=float)
        gram, atg = _gram(a_rows, a_cols, a_vals, weights, np.array(self._obj.rhs), n)
        b = atg - gram @ z0
        h_cc = gram[np.ix_(c_idx, c_idx)]
        h_cf = gram[np.ix_(c_idx, free)]
        lhs = np.empty((k_c + free.size, k_c + free.size))
        lhs[:k_c, :k_c] = n_c.T @ h_cc @ n_c
        lhs[:k_c, k_c:] = n_c.T @ h_cf
        lhs[k_c:, :k_c] = lhs[:k_c, k_c:].T
        lhs[k_c:, k_c:] = gram[np.ix_(free, free)]
        lhs[np.diag_indices_from(lhs)] += regularisation
        rhs = np.concatenate([n_c.T @ b[c_idx], b[free]])
        y = np.linalg.solve(lhs, rhs)
        z = z0.copy()
        z[c_idx] += n_c @ y[:k_c]
        z[free] += y[k_c:]
        resid = np.abs(e_mat @ z - e_rhs)
        return Solution(
            points=z[: 3 * self.n_points].reshape(-1, 3),
            scalars=z[3 * self.n_points :],
            equality_residual=resid,
            equation_tags=list(self._eq.extra),
        )
