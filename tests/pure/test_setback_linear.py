"""The corner's joint solve (``setback_linear.LinearProblem.solve``) against a dense KKT solve."""

import numpy as np

from freecad_blend.kernel.setback_linear import LinearProblem, PointExpr


def _random_problem(rng, repeat_equations=False):
    """Three independent groups of points tied by equalities (two with a scalar each), two free
    points, and a fairness objective over all of them; returns the problem and its dense
    matrices (E, f, A, g, weights) in the solver's column order."""
    lp = LinearProblem()
    groups = [[lp.point(rng.normal(size=3)) for _ in range(4)] for _ in range(3)]
    free = [lp.point(rng.normal(size=3)) for _ in range(2)]
    eqs = []  # (expr, scalar terms)
    for gi, pts in enumerate(groups):
        sid = lp.scalar() if gi < 2 else None
        for k in range(3):
            expr = pts[k] * rng.uniform(0.5, 2.0) - pts[k + 1] + PointExpr.fixed(rng.normal(size=3))
            terms = [(sid, rng.normal(size=3))] if sid is not None and k == 1 else []
            eqs.append((expr, terms))
    for expr, terms in eqs:
        lp.vector_equation(expr, terms, tag="e")
        if repeat_equations:  # the same condition stated again, scaled (as at a vertex)
            lp.vector_equation(expr * 3.0, [(s, 3.0 * v) for s, v in terms], tag="e")
    everything = [p for pts in groups for p in pts] + free
    for a, b in zip(everything, everything[1:], strict=False):
        lp.objective(a - b, rng.uniform(0.5, 2.0))
    for p in everything:
        lp.objective(p - PointExpr.fixed(rng.normal(size=3)), 1e-2)
    for sid in range(lp.n_scalars):
        lp.scalar_objective(sid, 0.5, 1.0)
    return lp


def _dense(lp, rows):
    n = 3 * lp.n_points + lp.n_scalars
    r, c, v = rows.triplets(lp.n_points)
    mat = np.zeros((len(rows), n))
    np.add.at(mat, (r, c), v)
    return mat, np.array(rows.rhs, dtype=float)


def _kkt(lp):
    """min sum w (A z - g)^2 subject to E z = f, by a dense KKT solve (E of full row rank)."""
    e_mat, f = _dense(lp, lp._eq)
    a_mat, g = _dense(lp, lp._obj)
    w = np.array(lp._obj.extra, dtype=float)
    n, m = e_mat.shape[1], e_mat.shape[0]
    kkt = np.zeros((n + m, n + m))
    kkt[:n, :n] = a_mat.T @ (w[:, None] * a_mat)
    kkt[:n, n:] = e_mat.T
    kkt[n:, :n] = e_mat
    rhs = np.concatenate([a_mat.T @ (w * g), f])
    return np.linalg.solve(kkt, rhs)[:n]


def _z(sol):
    return np.concatenate([sol.points.ravel(), sol.scalars])


def test_block_solve_matches_a_dense_kkt_solve():
    rng = np.random.default_rng(5)
    lp = _random_problem(rng)
    sol = lp.solve(regularisation=0.0)
    ref = _kkt(lp)
    assert np.abs(_z(sol) - ref).max() < 1e-9
    assert sol.equality_residual.max() < 1e-12


def test_repeated_equations_give_the_same_solution():
    # every equality twice: rank-deficient, handled by the singular values of each block
    rng = np.random.default_rng(5)
    ref = _kkt(_random_problem(rng))
    rng = np.random.default_rng(5)
    lp = _random_problem(rng, repeat_equations=True)
    sol = lp.solve(regularisation=0.0)
    assert len(lp._eq) == 2 * 27
    assert np.abs(_z(sol) - ref).max() < 1e-9
    assert sol.equality_residual.max() < 1e-12


def test_an_equation_cancelled_to_round_off_states_nothing():
    # X1 * (0.1 + 0.2 - 0.3) + (0.1 + 0.2 - 0.3) = 0: coefficients of 5.6e-17, i.e. no condition.
    # Scaled to unit norm it would read X1 = -1; the objective pulls X1 to (5, 5, 5).
    lp = LinearProblem()
    x0 = lp.point(np.zeros(3))
    x1 = lp.point(np.zeros(3))
    lp.vector_equation(x0 - PointExpr.fixed([1.0, 2.0, 3.0]), tag="x0")
    cancel = x1 * 0.1 + x1 * 0.2 - x1 * 0.3 + PointExpr.fixed(np.full(3, 0.1 + 0.2 - 0.3))
    assert 0.0 < abs(cancel.terms[1]) < 1e-16
    lp.vector_equation(cancel, tag="cancelled")
    lp.objective(x1 - PointExpr.fixed([5.0, 5.0, 5.0]), 1.0)
    sol = lp.solve()
    assert np.abs(sol.points[0] - [1.0, 2.0, 3.0]).max() < 1e-12
    assert np.abs(sol.points[1] - 5.0).max() < 1e-6
    assert sol.residual_by_tag()["cancelled"] < 1e-15
