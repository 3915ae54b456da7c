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

#: singular values of the (row-normalised) equality matrix below this fraction of the largest
#: count as rank deficiency. Directions with smaller singular values are nearly redundant
#: restatements of other equations (the same condition written at a vertex by several seams);
#: solving along them amplifies their small inconsistencies by 1 / sigma: on the irregular
#: 8-edge apex three of them (2e-8 .. 3e-10 relative) pushed a transitional surface's poles 75
#: hole radii out and its base point 0.17 mm off G1; with 1e-7 the corner measures 3.7e-4 deg.
RANK_TOLERANCE = 1e-7


class PointExpr:
    """``sum_k coeff_k * X_k + const``: an affine combination of unknown 3-D points ``X_k``."""

    __slots__ = ("terms", "const")

    def __init__(self, terms: dict[int, float] | None = None, const=None):
        self.terms = dict(terms or {})
        self.const = np.zeros(3) if const is None else np.asarray(const, dtype=float).copy()

    @staticmethod
    def fixed(point) -> PointExpr:
        return PointExpr(None, point)

    @property
    def is_fixed(self) -> bool:
        return not self.terms

    def __add__(self, other: PointExpr) -> PointExpr:
        out = PointExpr(self.terms, self.const + other.const)
        for k, c in other.terms.items():
            out.terms[k] = out.terms.get(k, 0.0) + c
        return out

    def __sub__(self, other: PointExpr) -> PointExpr:
        return self + other * -1.0

    def __mul__(self, s: float) -> PointExpr:
        return PointExpr({k: c * s for k, c in self.terms.items()}, self.const * s)

    __rmul__ = __mul__


def combine(weights, exprs) -> PointExpr:
    """``sum_j weights[j] * exprs[j]`` for a 1-D sequence of weights."""
    out = PointExpr()
    for w, e in zip(weights, exprs, strict=True):
        if w != 0.0:
            out = out + e * float(w)
    return out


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
        out = expr.const.copy()
        for k, c in expr.terms.items():
            out += c * self.points[k]
        return out

    def residual_by_tag(self) -> dict:
        """Largest equality residual per tag (the tag names the vertex an equation belongs to)."""
        out: dict = {}
        for tag, r in zip(self.equation_tags, self.equality_residual, strict=True):
            if tag is not None:
                out[tag] = max(out.get(tag, 0.0), float(r))
        return out


@dataclass
class LinearProblem:
    """Unknown points and scalars, linear equalities, and a least-squares objective."""

    n_points: int = 0
    n_scalars: int = 0
    guesses: list = field(default_factory=list)
    _eq_rows: list = field(default_factory=list)  # (dict col -> coeff, rhs, tag)
    _obj_rows: list = field(default_factory=list)  # (dict col -> coeff, rhs, weight)

    def point(self, guess) -> PointExpr:
        self.guesses.append(np.asarray(guess, dtype=float))
        self.n_points += 1
        return PointExpr({self.n_points - 1: 1.0})

    def scalar(self) -> int:
        self.n_scalars += 1
        return self.n_scalars - 1

    def _point_cols(self, expr: PointExpr, coord: int) -> dict:
        return {("p", k, coord): c for k, c in expr.terms.items()}

    def vector_equation(self, expr: PointExpr, scalar_terms=(), tag=None) -> None:
        """``expr + sum_l s_l * vec_l = 0`` (three equations); scalar_terms: [(scalar id, (3,))]."""
        if expr.is_fixed and not scalar_terms:
            return
        for c in range(3):
            row = self._point_cols(expr, c)
            for sid, vec in scalar_terms:
                key = ("s", sid, 0)
                row[key] = row.get(key, 0.0) + float(vec[c])
            self._eq_rows.append((row, -float(expr.const[c]), tag))

    def soft_vector_equation(self, expr: PointExpr, scalar_terms=(), weight: float = 1.0) -> None:
        """Add ``weight * |expr + sum_l s_l * vec_l|^2`` to the objective (a soft equation)."""
        for c in range(3):
            row = self._point_cols(expr, c)
            for sid, vec in scalar_terms:
                key = ("s", sid, 0)
                row[key] = row.get(key, 0.0) + float(vec[c])
            self._obj_rows.append((row, -float(expr.const[c]), weight))

    def plane_equation(self, expr: PointExpr, normal, tag=None) -> None:
        """``normal . expr = 0``: a point difference lies in the plane with this normal."""
        if expr.is_fixed:
            return
        row: dict = {}
        for c in range(3):
            for key, val in self._point_cols(expr, c).items():
                row[key] = row.get(key, 0.0) + float(normal[c]) * val
        self._eq_rows.append((row, -float(np.dot(normal, expr.const)), tag))

    def soft_plane_equation(self, expr: PointExpr, normal, weight: float = 1.0) -> None:
        """Add ``weight * (normal . expr)^2`` to the objective."""
        if expr.is_fixed:
            return
        row: dict = {}
        for c in range(3):
            for key, val in self._point_cols(expr, c).items():
                row[key] = row.get(key, 0.0) + float(normal[c]) * val
        self._obj_rows.append((row, -float(np.dot(normal, expr.const)), weight))

    def objective(self, expr: PointExpr, weight: float = 1.0) -> None:
        """Add ``weight * |expr|^2`` to the objective."""
        if expr.is_fixed:
            return
        for c in range(3):
            self._obj_rows.append((self._point_cols(expr, c), -float(expr.const[c]), weight))

    def scalar_objective(self, sid: int, target: float, weight: float) -> None:
        self._obj_rows.append(({("s", sid, 0): 1.0}, float(target), weight))

    def _col(self, key) -> int:
        kind, k, c = key
        return 3 * k + c if kind == "p" else 3 * self.n_points + k

    def _matrix(self, rows) -> tuple[np.ndarray, np.ndarray]:
        n = 3 * self.n_points + self.n_scalars
        mat = np.zeros((len(rows), n))
        rhs = np.zeros(len(rows))
        for i, row in enumerate(rows):
            for key, val in row[0].items():
                mat[i, self._col(key)] += val
            rhs[i] = row[1]
        return mat, rhs

    def solve(self, regularisation: float = 1e-9) -> Solution:
        """Minimise the objective subject to the equalities (KKT system, least-squares solve)."""
        n = 3 * self.n_points + self.n_scalars
        e_mat, e_rhs = self._matrix(self._eq_rows)
        a_mat, a_rhs = self._matrix(self._obj_rows)
        w = np.sqrt(np.array([r[2] for r in self._obj_rows])) if self._obj_rows else np.zeros(0)
        a_mat = a_mat * w[:, None]
        a_rhs = a_rhs * w
        # scale the equalities to unit row norm so one tolerance fits every kind of equation
        norms = np.linalg.norm(e_mat, axis=1)
        norms[norms <= 1e-9 * max(float(norms.max(initial=0.0)), 1e-300)] = 1.0
        e_s = e_mat / norms[:, None]
        f_s = e_rhs / norms
        # null-space method: z = z0 + N y with E z0 = f in the least-squares sense (so an
        # incompatible corner shows as a residual rather than as a failure) and the objective
        # minimised over y. The equations repeat at the vertices, where several seams state the
        # same condition, so the rank is found from the singular values.
        _, sv, vt = np.linalg.svd(e_s, full_matrices=e_s.shape[0] < n)
        rank = int(np.sum(sv > RANK_TOLERANCE * (sv[0] if sv.size else 1.0)))
        u_r = e_s @ vt[:rank].T / sv[:rank]
        z0 = vt[:rank].T @ ((u_r.T @ f_s) / sv[:rank])
        null = vt[rank:].T
        lhs = null.T @ (a_mat.T @ a_mat) @ null + regularisation * np.eye(null.shape[1])
        y = np.linalg.solve(lhs, null.T @ (a_mat.T @ (a_rhs - a_mat @ z0)))
        sol = z0 + null @ y
        z = sol[:n]
        resid = np.abs(e_mat @ z - e_rhs)
        return Solution(
            points=z[: 3 * self.n_points].reshape(-1, 3),
            scalars=z[3 * self.n_points :],
            equality_residual=resid,
            equation_tags=[r[2] for r in self._eq_rows],
        )
