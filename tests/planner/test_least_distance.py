"""The least-distance form (planner/least_distance.py): its rows, bounds and solution map are the QP's, only the rows
that changed are transformed again, and a new Hessian is factored again."""

from __future__ import annotations

import numpy as np

from planner.least_distance import LeastDistanceForm


def _qp(rng: np.random.Generator, n: int = 7, n_eq: int = 2, n_in: int = 10):
    m = rng.normal(size=(n, n))
    h = m @ m.T + n * np.eye(n)
    a, c = rng.normal(size=(n_eq, n)), rng.normal(size=(n_in, n))
    c[:, rng.random(size=n) < 0.4] = 0.0  # sparse columns, as the NMPC's rows are
    l, u = -rng.random(n_in), rng.random(n_in)
    l[0], u[1] = -np.inf, np.inf
    return h, rng.normal(size=n), a, rng.normal(size=n_eq), c, l, u


def _loaded(seed: int, hessian_id: int):
    """A form factored and loaded with a random QP, and the QP."""
    h, g, a, b, c, l, u = qp = _qp(np.random.default_rng(seed))
    form = LeastDistanceForm(h.shape[0], b.size, l.size)
    form.factor(h, hessian_id=hessian_id)
    form.load(a, b, c, l, u, g)
    return form, qp


def test_rows_bounds_and_solution_are_the_qps_in_least_distance_form() -> None:
    rng = np.random.default_rng(0)
    h, g, a, b, c, l, u = _qp(rng)
    form = LeastDistanceForm(h.shape[0], b.size, l.size)
    assert form.factor(h, hessian_id=1)
    rows, lower, upper = form.load(a, b, c, l, u, g)
    r = np.linalg.cholesky(h).T  # H = R^T R
    v = np.linalg.solve(r.T, g)
    expected_rows = np.vstack([a, c]) @ np.linalg.inv(r)
    np.testing.assert_allclose(rows, expected_rows, rtol=0, atol=1e-13)
    shift = expected_rows @ v
    np.testing.assert_allclose(lower, np.concatenate([b, l]) + shift, rtol=0, atol=1e-13)
    np.testing.assert_allclose(upper, np.concatenate([b, u]) + shift, rtol=0, atol=1e-13)
    assert lower[b.size] == -np.inf and upper[b.size + 1] == np.inf
    # the cost 1/2 x^T H x + g^T x is 1/2 |y|^2 - 1/2 |v|^2 at y = R x + v, and the map takes y back to x
    x = rng.normal(size=h.shape[0])
    y = r @ x + v
    np.testing.assert_allclose(form.solution(y), x, rtol=0, atol=1e-12)
    assert np.isclose(0.5 * x @ h @ x + g @ x, 0.5 * y @ y - 0.5 * v @ v, rtol=0, atol=1e-10)
    np.testing.assert_allclose(rows @ y, np.vstack([a, c]) @ x + shift, rtol=0, atol=1e-12)


def test_only_changed_rows_are_transformed_and_the_result_is_a_fresh_forms() -> None:
    assert LeastDistanceForm(7, 2, 10).rows_transformed == 0  # nothing loaded yet
    form, (h, g, a, b, c, l, u) = _loaded(1, hessian_id=3)
    rng = np.random.default_rng(10)
    assert form.rows_transformed == b.size + l.size
    form.load(a, b, c, l + 0.1, u, g + 1.0)  # bounds and gradient only: no row again
    assert form.rows_transformed == 0
    c2 = c.copy()
    c2[[2, 5]] += rng.normal(size=(2, h.shape[0]))
    rows, lower, upper = form.load(a, b, c2, l, u, g)
    assert form.rows_transformed == 2
    fresh = LeastDistanceForm(h.shape[0], b.size, l.size)
    fresh.factor(h, hessian_id=3)
    expected = fresh.load(a, b, c2, l, u, g)
    for got, want in zip((rows, lower, upper), expected):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-14)  # the same rows' products


def test_a_new_hessian_is_factored_again_and_every_row_transformed() -> None:
    form, (h, g, a, b, c, l, u) = _loaded(2, hessian_id=5)
    form.factor(4.0 * h, hessian_id=5)  # the same identity: the factor is kept (the caller's contract)
    form.load(a, b, c, l, u, g)
    assert form.rows_transformed == 0
    assert form.factor(4.0 * h, hessian_id=6)
    rows, _, _ = form.load(a, b, c, l, u, g)
    assert form.rows_transformed == b.size + l.size
    np.testing.assert_allclose(rows, np.vstack([a, c]) @ np.linalg.inv(2.0 * np.linalg.cholesky(h).T), rtol=0,
                               atol=1e-13)
    big = 10**6
    assert form.factor(h, hessian_id=big)
    form.load(a, b, c, l, u, g)
    form.factor(4.0 * h, hessian_id=int(str(big)))  # an equal identity, another int object: kept
    form.load(a, b, c, l, u, g)
    assert form.rows_transformed == 0
    assert form.factor(4.0 * h, hessian_id=None)  # no identity: factored at every call
    assert not form.factor(-h, hessian_id=7)


def test_a_nan_row_is_transformed_at_every_load_and_reaches_the_rows() -> None:
    rng = np.random.default_rng(3)
    h, g, a, b, c, l, u = _qp(rng)
    c[4, 0] = np.nan
    form = LeastDistanceForm(h.shape[0], b.size, l.size)
    form.factor(h, hessian_id=0)
    form.load(a, b, c, l, u, g)
    rows, _, _ = form.load(a, b, c, l, u, g)
    assert form.rows_transformed == 1
    assert np.isnan(rows[b.size + 4]).any() and np.isfinite(np.delete(rows, b.size + 4, axis=0)).all()


def test_the_kernels_stay_within_their_arrays() -> None:
    """The kernels compiled with bounds checks (numba checks none in the compiled path, where a write past an
    array's end goes unseen): every row changed, more rows than variables, and an equality block."""
    from numba import njit

    from planner import least_distance

    h, g, a, b, c, l, u = _qp(np.random.default_rng(4), n=5, n_eq=2, n_in=11)
    checked = {name: njit(boundscheck=True)(getattr(least_distance, name).py_func)
               for name in ("_row_profiles", "_transform_changed_rows", "_load", "_solution")}
    r_inv = np.linalg.inv(np.linalg.cholesky(h).T)
    first, last = np.zeros(5, np.int64), np.zeros(5, np.int64)
    checked["_row_profiles"](r_inv, first, last)
    seen, rows = np.full((13, 5), np.nan), np.zeros((13, 5))
    assert checked["_transform_changed_rows"](a, 0, seen, r_inv, first, last, rows) == 2
    assert checked["_transform_changed_rows"](c, 2, seen, r_inv, first, last, rows) == 11
    np.testing.assert_allclose(rows, np.vstack([a, c]) @ r_inv, rtol=0, atol=1e-13)
    seen[:], v, h_inv_g, lower, upper = np.nan, np.zeros(5), np.zeros(5), np.zeros(13), np.zeros(13)
    assert checked["_load"](a, b, c, l, u, g, seen, r_inv, first, last, rows, v, h_inv_g, np.zeros(13), lower,
                            upper) == 13
    shift = np.vstack([a, c]) @ np.linalg.solve(h, g)
    np.testing.assert_allclose(lower, np.concatenate([b, l]) + shift, rtol=0, atol=1e-13)
    np.testing.assert_allclose(upper, np.concatenate([b, u]) + shift, rtol=0, atol=1e-13)
    y = np.arange(5.0)
    np.testing.assert_allclose(checked["_solution"](r_inv, first, last, y, h_inv_g), r_inv @ y - h_inv_g, rtol=0,
                               atol=1e-13)


def _block_diagonal_qp(rng: np.random.Generator):
    """A QP whose Hessian is block-diagonal as the NMPC's (dense blocks, then a diagonal tail), with sparse rows."""
    blocks = [rng.normal(size=(4, 4)) for _ in range(3)]
    h = np.zeros((15, 15))
    for i, m in enumerate(blocks):
        h[4 * i:4 * i + 4, 4 * i:4 * i + 4] = m @ m.T + 4.0 * np.eye(4)
    h[12:, 12:] = np.diag(rng.random(3) + 0.5)
    c = rng.normal(size=(9, 15)) * (rng.random(size=(9, 15)) < 0.3)
    a = rng.normal(size=(2, 15)) * (rng.random(size=(2, 15)) < 0.5)
    return h, rng.normal(size=15), a, rng.normal(size=2), c, -rng.random(9), rng.random(9)


def test_the_products_over_the_factors_profile_are_the_dense_products() -> None:
    """A block-diagonal Hessian's R^-1 is block-diagonal: each row's profile is the rest of its block, and the rows,
    bounds and solution are the dense products' (a zero row of the QP stays zero)."""
    from planner.least_distance import _row_profiles

    h, g, a, b, c, l, u = _block_diagonal_qp(np.random.default_rng(5))
    c[3] = 0.0
    r_inv = np.linalg.inv(np.linalg.cholesky(h).T)
    first, last = np.zeros(15, np.int64), np.zeros(15, np.int64)
    _row_profiles(r_inv, first, last)
    np.testing.assert_array_equal(first, [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14])
    np.testing.assert_array_equal(last, [4] * 4 + [8] * 4 + [12] * 4 + [13, 14, 15])
    zero = np.zeros((2, 2))
    _row_profiles(zero, first[:2], last[:2])
    np.testing.assert_array_equal(np.concatenate([first[:2], last[:2]]), [0, 0, 0, 0])
    form = LeastDistanceForm(15, 2, 9)
    assert form.factor(h, hessian_id=1)
    rows, lower, upper = form.load(a, b, c, l, u, g)
    dense = np.vstack([a, c]) @ r_inv
    np.testing.assert_allclose(rows, dense, rtol=0, atol=1e-14)
    assert not rows[2 + 3].any()
    shift = dense @ np.linalg.solve(np.linalg.cholesky(h).T.T, g)
    np.testing.assert_allclose(lower, np.concatenate([b, l]) + shift, rtol=0, atol=1e-13)
    np.testing.assert_allclose(upper, np.concatenate([b, u]) + shift, rtol=0, atol=1e-13)
    y = np.random.default_rng(6).normal(size=15)
    np.testing.assert_allclose(form.solution(y), np.linalg.solve(h, np.linalg.cholesky(h) @ y - g), rtol=0,
                               atol=1e-12)
