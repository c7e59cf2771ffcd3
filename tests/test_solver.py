import numpy as np
import pytest

from shiftnmf.datasets import make_motion_primitives
from shiftnmf.primitives import _code_step, _convolution, _solver
from shiftnmf.primitives._convolution import codes_major, reconstruct

from ._reference import codes_gradient, samples_major, state_codes
from ._reference import codes_step as reference_codes_step
from ._reference import objective as reference_objective

ALPHA, LAM, WIDTH = 0.3, 0.2, 9


@pytest.fixture
def problem():
    rng = np.random.default_rng(0)
    V = rng.standard_normal((2, 2, 18))
    W = rng.standard_normal((3, 2, 5)) * 1.7  # deliberately not unit norm
    H = np.abs(rng.standard_normal((2, 3, 18)))
    terms = _solver.Terms.build(18, 5, ALPHA, LAM, WIDTH, None)
    return V, W, H, terms


def _state(V, W, H, terms):
    W_unit = _solver.unit_normalize(W)
    return W_unit, _solver.evaluate(V, codes_major(H), W_unit, terms)


def test_objective_matches_reference(problem):
    V, W, H, terms = problem
    _, state = _state(V, W, H, terms)
    expected = reference_objective(V, H, W, ALPHA, LAM, WIDTH)
    np.testing.assert_allclose(state.f.sum(), expected, rtol=1e-10)


def test_codes_gradient_matches_finite_differences(problem):
    V, W, H, terms = problem
    W_unit, state = _state(V, W, H, terms)
    G = samples_major(codes_gradient(state, W_unit, terms))
    eps = 1e-6
    for idx in [(0, 0, 0), (1, 2, 17), (0, 1, 9), (1, 0, 14), (0, 2, 3)]:
        Hp, Hm = H.copy(), H.copy()
        Hp[idx] += eps
        Hm[idx] -= eps
        numeric = (
            reference_objective(V, Hp, W, ALPHA, LAM, WIDTH)
            - reference_objective(V, Hm, W, ALPHA, LAM, WIDTH)
        ) / (2 * eps)
        np.testing.assert_allclose(G[idx], numeric, rtol=1e-6, atol=1e-8)


def test_primitives_gradient_through_normalization_matches_finite_differences(problem):
    # dF/dW for raw W is the tangential part of dF/dW_hat divided by ||W_k||.
    V, W, H, terms = problem
    W_unit, state = _state(V, W, H, terms)
    norms = np.sqrt((W**2).sum(axis=(1, 2)))
    G = _solver.tangent(_solver.primitives_gradient(state, terms), W_unit)
    G /= norms[:, None, None]
    eps = 1e-6
    for idx in [(0, 0, 0), (1, 1, 4), (2, 0, 2), (2, 1, 3)]:
        Wp, Wm = W.copy(), W.copy()
        Wp[idx] += eps
        Wm[idx] -= eps
        numeric = (
            reference_objective(V, H, Wp, ALPHA, LAM, WIDTH)
            - reference_objective(V, H, Wm, ALPHA, LAM, WIDTH)
        ) / (2 * eps)
        np.testing.assert_allclose(G[idx], numeric, rtol=1e-6, atol=1e-8)


@pytest.fixture
def cut_problem(problem):
    """The problem with sample 0 ending at step 12, cut at its own end."""
    V, W, H, _ = problem
    V = V.copy()
    V[0, :, 12:] = 0.0
    terms = _solver.Terms.build(18, 5, ALPHA, LAM, WIDTH, None, cut_at_end=True)
    return V, W, H, terms


def _cut_objective(V, H, W):
    return reference_objective(V, H, W, ALPHA, LAM, WIDTH, cut_at=[12, 18])


def test_cut_objective_and_gradients_leave_out_what_lies_past_an_end(cut_problem):
    V, W, H, terms = cut_problem
    np.testing.assert_array_equal(terms.data_ends(V), [12, 18])
    W_unit, state = _state(V, W, H, terms)
    np.testing.assert_allclose(state.f.sum(), _cut_objective(V, H, W), rtol=1e-10)
    uncut = reference_objective(V, H, W, ALPHA, LAM, WIDTH)
    assert not np.isclose(state.f.sum(), uncut, rtol=1e-3)
    G_codes = samples_major(codes_gradient(state, W_unit, terms))
    norms = np.sqrt((W**2).sum(axis=(1, 2)))
    G_primitives = _solver.tangent(_solver.primitives_gradient(state, terms), W_unit)
    G_primitives /= norms[:, None, None]
    eps = 1e-6
    # Codes of sample 0 that draw only past its end, partly past it, before it.
    for idx in [(0, 0, 14), (0, 1, 10), (0, 2, 3), (1, 0, 14)]:
        Hp, Hm = H.copy(), H.copy()
        Hp[idx] += eps
        Hm[idx] -= eps
        numeric = (_cut_objective(V, Hp, W) - _cut_objective(V, Hm, W)) / (2 * eps)
        np.testing.assert_allclose(G_codes[idx], numeric, rtol=1e-6, atol=1e-8)
    for idx in [(0, 0, 0), (1, 1, 4), (2, 0, 2), (2, 1, 3)]:
        Wp, Wm = W.copy(), W.copy()
        Wp[idx] += eps
        Wm[idx] -= eps
        numeric = (_cut_objective(V, H, Wp) - _cut_objective(V, H, Wm)) / (2 * eps)
        np.testing.assert_allclose(G_primitives[idx], numeric, rtol=1e-6, atol=1e-8)


def test_cut_code_steps_lower_the_cut_objective(cut_problem):
    V, W, H, terms = cut_problem
    W_unit, state = _state(V, W, H, terms)
    step = np.full(V.shape[0], 0.05)
    momentum = np.ones(V.shape[0])
    f = [state.f.sum()]
    for _ in range(5):
        state, momentum, step, _, _ = _solver.momentum_codes_step(
            V, state, state, momentum, W_unit, step, terms
        )
        H_now = samples_major(state_codes(state))
        f.append(_cut_objective(V, H_now, W_unit))
        np.testing.assert_allclose(state.f.sum(), f[-1], rtol=1e-10)
    assert np.all(np.diff(f) <= 1e-12 * abs(f[0])) and f[-1] < f[0]


def test_radial_gradient_is_zero():
    # Scaling a primitive does not change F, so the gradient has no radial part.
    rng = np.random.default_rng(3)
    G, W = rng.standard_normal((2, 3, 2, 6))
    W = _solver.unit_normalize(W)
    radial = np.einsum("kdl,kdl->k", _solver.tangent(G, W), W)
    np.testing.assert_allclose(radial, 0, atol=1e-12)


def test_fit_objective_never_increases_and_keeps_unit_norm():
    d = make_motion_primitives(n_samples=40, random_state=0)
    terms = _solver.Terms.build(100, 16, 0.3, 0.05, 32, None)
    rng = np.random.default_rng(0)
    W0 = _solver.unit_normalize(rng.standard_normal((4, 2, 16)))
    H0 = 1e-3 * np.abs(rng.standard_normal((40, 4, 100)))
    W, H, objective, n_iter, _ = _solver.fit(d.data, W0, H0, terms, max_iter=60, tol=0)
    assert n_iter == 60 and len(objective) == 61
    steps = np.diff(objective)
    assert np.all(steps <= 1e-10 * np.abs(objective[:-1])), steps.max()
    assert objective[-1] < 0.2 * objective[0]
    np.testing.assert_allclose((W**2).sum(axis=(1, 2)), 1.0, rtol=1e-12)
    assert H.min() >= 0


def test_encode_is_sample_independent():
    d = make_motion_primitives(n_samples=12, random_state=1)
    terms = _solver.Terms.build(100, 16, 0.3, 0.1, 32, None)
    W = d.components
    H_all, n_iter = _solver.encode(d.data, W, terms, max_iter=100, tol=1e-6)
    order = np.random.default_rng(0).permutation(12)
    H_perm, _ = _solver.encode(d.data[order], W, terms, max_iter=100, tol=1e-6)
    H_one, _ = _solver.encode(d.data[[5]], W, terms, max_iter=100, tol=1e-6)
    np.testing.assert_allclose(H_perm, H_all[order], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(H_one[0], H_all[5], rtol=1e-9, atol=1e-9)
    assert len(set(n_iter.tolist())) > 1  # samples do stop on their own


def test_dead_primitives_are_reseeded_from_residual():
    d = make_motion_primitives(n_samples=10, random_state=2)
    terms = _solver.Terms.build(100, 16, 0.3, 0.0, 32, None)
    W = d.components.copy()
    H = d.activations.copy()
    H[:, 3] = 0.0
    state = _solver.evaluate(d.data, codes_major(H), W, terms)
    dead = np.array([False, False, False, True])
    W_new = _solver.reseed_dead_primitives(W, state.E, dead)
    np.testing.assert_array_equal(W_new[:3], W[:3])
    assert np.all(np.isfinite(W_new))
    np.testing.assert_allclose((W_new[3] ** 2).sum(), 1.0)
    # The residual window is (a shifted piece of) the true primitive it replaces.
    a, b = W_new[3], d.components[3]
    best = max(
        max(
            abs(np.sum(a[:, : 16 - s] * b[:, s:])),
            abs(np.sum(a[:, s:] * b[:, : 16 - s])),
        )
        for s in range(8)
    )
    assert best > 0.5


def test_debias_is_non_negative_least_squares_on_the_support():
    from scipy.optimize import nnls

    d = make_motion_primitives(n_samples=6, noise=0.05, random_state=4)
    terms = _solver.Terms.build(100, 16, 0.3, 0.2, 32, None)
    W = d.components
    H, _ = _solver.encode(d.data, W, terms, max_iter=500, tol=1e-9)
    refit = _solver.debias(d.data, W, H, terms, max_iter=2000, tol=1e-12)
    np.testing.assert_array_equal(refit > 0, (H > 0) & (refit > 0))  # no new events
    for n in range(6):
        events = np.argwhere(H[n] > 0)
        # Columns: each event's shifted primitive, truncated to the series (eq. 2).
        columns = []
        for k, t in events:
            unit = np.zeros((1, 4, 100))
            unit[0, k, t] = 1.0
            columns.append(reconstruct(unit, W).ravel())
        amplitudes, _ = nnls(np.column_stack(columns), d.data[n].ravel())
        np.testing.assert_allclose(refit[n][tuple(events.T)], amplitudes, atol=1e-6)
    before = np.sum((reconstruct(H, W) - d.data) ** 2)
    after = np.sum((reconstruct(refit, W) - d.data) ** 2)
    assert after < before


@pytest.mark.parametrize(
    "path_weight, end_weight", [(0.0, 0.0), (0.0, 0.5), (1e-3, 0.0), (1e-3, 0.5)]
)
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_exact_debias_meets_the_projected_gradient_refit(
    monkeypatch, dtype, path_weight, end_weight
):
    # The exact refit and the projected-gradient one (taken by samples with
    # more events than _EXACT_EVENTS) solve the same convex problem, with or
    # without the pen-space terms (the steps take their gradient from the
    # compiled running sums, the exact refit from rows of least squares): the
    # exact one ends no higher, both satisfy its optimality conditions, and
    # events that hit the end of the series (truncated primitives) are
    # refitted as they are.
    d = make_motion_primitives(n_samples=6, noise=0.05, random_state=4)
    V, W = d.data.astype(dtype), d.components.astype(dtype)
    V[2, :, 80:] = 0  # a shorter sample: the path is summed over its own steps
    terms = _solver.Terms.build(100, 16, 0.3, 0.2, 32, None, path_weight, end_weight)
    H, _ = _solver.encode(V, W, terms, max_iter=500, tol=1e-9)
    H[0, 1, 95] = 0.5  # a primitive cut by the end of the series
    exact = _solver.debias(V, W, H, terms, max_iter=5000, tol=1e-14)
    monkeypatch.setattr(_solver, "_EXACT_EVENTS", 0)
    stepped = _solver.debias(V, W, H, terms, max_iter=5000, tol=1e-14)
    assert exact.dtype == stepped.dtype == dtype
    plain = terms.debiased()

    def error(codes):
        return _solver.evaluate(V, codes_major(codes), W, plain).rec

    assert np.all(error(exact) <= error(stepped) * (1 + 1e-6))
    # In float32 the steps stop early where the path term's curvature (up to
    # path_weight * T^2) makes the problem ill-conditioned.
    tolerance = (3e-3 if path_weight else 1e-3) if dtype == np.float32 else 1e-6
    np.testing.assert_allclose(exact, stepped, atol=tolerance)
    state = _solver.evaluate(V, codes_major(exact), W, plain)
    G = samples_major(codes_gradient(state, W, plain, V))
    np.testing.assert_allclose(G[exact > 0], 0, atol=10 * tolerance)
    assert np.all(G[(H > 0) & (exact == 0)] >= -10 * tolerance)
    assert np.all(exact[H == 0] == 0)


@pytest.mark.parametrize("competition", [0.0, 0.2])
@pytest.mark.parametrize("constrained", [False, True])
def test_code_step_matches_the_reference_step(competition, constrained):
    # The compiled step visits only the entries that can be non-zero; it must
    # still be the plain projected-gradient step with backtracking.
    rng = np.random.default_rng(8)
    N, K, D, T, L = 6, 3, 2, 30, 5
    V = rng.standard_normal((N, D, T))
    V[:, :, T // 2 :] *= 1e-3  # quiet steps, where the gradient is screened out
    W = _solver.unit_normalize(rng.standard_normal((K, D, L)))
    H = np.abs(rng.standard_normal((N, K, T))) * (rng.random((N, K, T)) < 0.3)
    H_prev = np.abs(rng.standard_normal((N, K, T))) * (rng.random((N, K, T)) < 0.3)
    support = rng.random((N, K, T)) < 0.7 if constrained else np.ones(H.shape, bool)
    H, H_prev = H * support, H_prev * support
    H[:, :, T // 2 - L :] *= 1e-3  # and small codes there
    H_prev[:, :, T // 2 - L :] *= 1e-3
    terms = _solver.Terms.build(T, L, ALPHA, competition, WIDTH, None)
    momentum = np.array([1.0, 1.0, 2.0, 3.0, 5.0, 8.0])  # two plain steps
    # Steps from far too long (many halvings) to short (accepted at once).
    step = np.logspace(1, -3, N) / _solver.codes_lipschitz(W, terms)

    state = _solver.evaluate(V, codes_major(H), W, terms)
    previous = _solver.evaluate(V, codes_major(H_prev), W, terms)
    new, _, new_step, restart, moved = _solver.momentum_codes_step(
        V, state, previous, momentum, W, step, terms,
        codes_major(support) if constrained else None,
    )  # fmt: skip

    beta = (momentum - 1) / ((1 + np.sqrt(1 + 4 * momentum**2)) / 2)

    def gradient(Y):
        at_Y = _solver.evaluate(V, codes_major(Y), W, terms)
        return samples_major(codes_gradient(at_Y, W, terms))

    expected, accepted, worse = reference_codes_step(
        V, H, H_prev, beta, W, step, gradient, ALPHA, competition, WIDTH, support
    )
    np.testing.assert_allclose(
        samples_major(state_codes(new)), expected, rtol=1e-10, atol=1e-12
    )
    np.testing.assert_array_equal(restart, worse)
    np.testing.assert_array_equal(moved, [eta is not None for eta in accepted])
    first_try = [eta == s for eta, s in zip(accepted, step, strict=True)]
    grown = np.where(first_try, step * _solver._GROW, [a or 0 for a in accepted])
    np.testing.assert_allclose(new_step[moved], grown[moved])
    assert np.any(~np.array(first_try)) and np.any(first_try)
    # Both kinds of steps were there: screened out (some with non-zero codes
    # there, whose gradient is computed on its own) and kept.
    column = np.empty((N, T), dtype=np.int64)
    threshold = np.full(T, ALPHA)  # at most the penalties' gradient at zero codes
    kept = [
        _code_step.screen(E, threshold, L, c)
        for E, c in zip(state.E, column, strict=True)
    ]
    assert 0 < sum(kept) < N * T
    assert np.any((column[:, None, :] < 0) & (H != 0))
    reference = _solver.evaluate(V, state_codes(new), W, terms)
    np.testing.assert_allclose(new.E, reference.E, atol=1e-12)
    np.testing.assert_allclose(new.f, reference.f, rtol=1e-12)


def test_threads_give_the_same_result(monkeypatch):
    monkeypatch.setattr(_convolution, "_BLOCK_BYTES", 2**16)  # two samples a block
    d = make_motion_primitives(n_samples=40, random_state=6)
    rng = np.random.default_rng(0)
    W0 = _solver.unit_normalize(rng.standard_normal((4, 2, 16)))
    H0 = 1e-3 * np.abs(rng.standard_normal((40, 4, 100)))
    results = []
    # Three threads share the 40 samples, and their 20 blocks, unevenly.
    for n_jobs in (None, 2, 3):
        terms = _solver.Terms.build(100, 16, 0.3, 0.2, 32, n_jobs)
        W, H, objective, _, _ = _solver.fit(d.data, W0, H0, terms, max_iter=20, tol=0)
        codes, n_iter = _solver.encode(d.data, W, terms, max_iter=50, tol=1e-8)
        results.append((W, H, objective, codes, n_iter))
    for one, *others in zip(*results, strict=True):
        for other in others:
            np.testing.assert_array_equal(one, other)


def test_float32_encode_stops_at_its_precision():
    # Below float32's resolution the objective cannot fall by tol; samples must
    # still stop (on the first plain step that rounding makes worse).
    d = make_motion_primitives(n_samples=20, noise=0.05, random_state=7)
    V32, W32 = d.data.astype(np.float32), d.components.astype(np.float32)
    terms = _solver.Terms.build(100, 16, 0.3, 0.2, 32, None)
    H32, n_iter = _solver.encode(V32, W32, terms, max_iter=3000, tol=1e-12)
    assert H32.dtype == np.float32
    assert n_iter.max() < 3000
    terms64 = _solver.Terms.build(100, 16, 0.3, 0.2, 32, None)
    H64, _ = _solver.encode(d.data, d.components, terms64, max_iter=3000, tol=1e-12)
    f32, f64 = (
        _solver.evaluate(d.data, codes_major(H.astype(float)), d.components, terms64)
        for H in (H32, H64)
    )
    np.testing.assert_allclose(f32.f.sum(), f64.f.sum(), rtol=1e-3)


# The pen-space data term: the residual of the pen path (over each sample's own
# steps) and of its end point.
PEN_WEIGHTS = [(0.05, 0.0), (0.0, 0.3), (0.05, 0.3)]


@pytest.fixture
def pen_problem():
    rng = np.random.default_rng(10)
    V = rng.standard_normal((3, 2, 18))
    V[1, :, 13:] = 0.0  # a shorter sample, zero-padded
    W = rng.standard_normal((3, 2, 5)) * 1.7
    H = np.abs(rng.standard_normal((3, 3, 18)))
    lengths = np.array([18, 13, 18])
    return V, W, H, lengths


@pytest.mark.parametrize(("path", "end"), PEN_WEIGHTS)
def test_pen_term_objective_matches_reference(pen_problem, path, end):
    V, W, H, lengths = pen_problem
    terms = _solver.Terms.build(18, 5, ALPHA, LAM, WIDTH, None, path, end)
    _, state = _state(V, W, H, terms)
    expected = reference_objective(V, H, W, ALPHA, LAM, WIDTH, path, end, lengths)
    np.testing.assert_allclose(state.f.sum(), expected, rtol=1e-10)
    plain = _solver.Terms.build(18, 5, ALPHA, LAM, WIDTH, None)
    assert state.f.sum() > _state(V, W, H, plain)[1].f.sum()


def test_pen_term_at_zero_is_eq_1(pen_problem):
    V, W, H, _ = pen_problem
    zero = _solver.Terms.build(18, 5, ALPHA, LAM, WIDTH, None, 0.0, 0.0)
    plain = _solver.Terms.build(18, 5, ALPHA, LAM, WIDTH, None)
    assert not zero.pen_space
    expected = reference_objective(V, H, W, ALPHA, LAM, WIDTH)
    for terms in (zero, plain):
        np.testing.assert_allclose(_state(V, W, H, terms)[1].f.sum(), expected, 1e-12)
    assert _solver.codes_lipschitz(W, zero) == _solver.codes_lipschitz(W, plain)


@pytest.mark.parametrize(("path", "end"), PEN_WEIGHTS)
def test_pen_term_codes_gradient_matches_finite_differences(pen_problem, path, end):
    V, W, H, lengths = pen_problem
    terms = _solver.Terms.build(18, 5, ALPHA, LAM, WIDTH, None, path, end)
    W_unit, state = _state(V, W, H, terms)
    G = samples_major(codes_gradient(state, W_unit, terms, V))
    eps = 1e-6
    for idx in [(0, 0, 0), (1, 2, 11), (1, 0, 16), (2, 1, 9), (0, 2, 15)]:
        Hp, Hm = H.copy(), H.copy()
        Hp[idx] += eps
        Hm[idx] -= eps
        numeric = (
            reference_objective(V, Hp, W, ALPHA, LAM, WIDTH, path, end, lengths)
            - reference_objective(V, Hm, W, ALPHA, LAM, WIDTH, path, end, lengths)
        ) / (2 * eps)
        np.testing.assert_allclose(G[idx], numeric, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize(("path", "end"), PEN_WEIGHTS)
def test_pen_term_primitives_gradient_matches_finite_differences(
    pen_problem, path, end
):
    V, W, H, lengths = pen_problem
    terms = _solver.Terms.build(18, 5, ALPHA, LAM, WIDTH, None, path, end)
    W_unit, state = _state(V, W, H, terms)
    norms = np.sqrt((W**2).sum(axis=(1, 2)))
    G = _solver.tangent(_solver.primitives_gradient(state, terms, V), W_unit)
    G /= norms[:, None, None]
    eps = 1e-6
    for idx in [(0, 0, 0), (1, 1, 4), (2, 0, 2), (2, 1, 3)]:
        Wp, Wm = W.copy(), W.copy()
        Wp[idx] += eps
        Wm[idx] -= eps
        numeric = (
            reference_objective(V, H, Wp, ALPHA, LAM, WIDTH, path, end, lengths)
            - reference_objective(V, H, Wm, ALPHA, LAM, WIDTH, path, end, lengths)
        ) / (2 * eps)
        np.testing.assert_allclose(G[idx], numeric, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize(("path", "end"), PEN_WEIGHTS)
def test_pen_term_lipschitz_bounds_the_curvature(pen_problem, path, end):
    # The data term is quadratic in the codes: its curvature along any
    # direction must stay below the bound the first step size comes from.
    V, W, _, _ = pen_problem
    terms = _solver.Terms.build(18, 5, 0.0, 0.0, WIDTH, None, path, end)
    W_unit = _solver.unit_normalize(W)
    bound = _solver.codes_lipschitz(W_unit, terms)
    rng = np.random.default_rng(1)
    zero = np.zeros_like(V)
    for _ in range(20):
        D = rng.standard_normal((1, 3, 18))
        # F(D) with V = 0 and no penalties is 1/2 D^T A D: the curvature.
        curvature = 2 * _state(zero[:1], W_unit, D, terms)[1].f.sum() / np.sum(D**2)
        assert curvature <= bound


@pytest.mark.parametrize(("path", "end"), [(0.05, 0.3)])
def test_pen_term_code_step_matches_the_reference_step(path, end):
    rng = np.random.default_rng(8)
    N, K, D, T, L = 6, 3, 2, 30, 5
    V = rng.standard_normal((N, D, T))
    V[2, :, 22:] = 0.0  # a shorter sample
    W = _solver.unit_normalize(rng.standard_normal((K, D, L)))
    H = np.abs(rng.standard_normal((N, K, T))) * (rng.random((N, K, T)) < 0.3)
    H_prev = np.abs(rng.standard_normal((N, K, T))) * (rng.random((N, K, T)) < 0.3)
    terms = _solver.Terms.build(T, L, ALPHA, LAM, WIDTH, None, path, end)
    lengths = np.array([T, T, 22, T, T, T])
    momentum = np.array([1.0, 1.0, 2.0, 3.0, 5.0, 8.0])
    step = np.logspace(1, -3, N) / _solver.codes_lipschitz(W, terms) * 50
    state = _solver.evaluate(V, codes_major(H), W, terms)
    previous = _solver.evaluate(V, codes_major(H_prev), W, terms)
    new, _, _, restart, moved = _solver.momentum_codes_step(
        V, state, previous, momentum, W, step, terms
    )
    beta = (momentum - 1) / ((1 + np.sqrt(1 + 4 * momentum**2)) / 2)

    def gradient(Y):
        at_Y = _solver.evaluate(V, codes_major(Y), W, terms)
        return samples_major(codes_gradient(at_Y, W, terms, V))

    expected, accepted, worse = reference_codes_step(
        V, H, H_prev, beta, W, step, gradient, ALPHA, LAM, WIDTH,
        np.ones(H.shape, bool), path, end, lengths,
    )  # fmt: skip
    np.testing.assert_allclose(
        samples_major(state_codes(new)), expected, rtol=1e-10, atol=1e-12
    )
    np.testing.assert_array_equal(restart, worse)
    np.testing.assert_array_equal(moved, [eta is not None for eta in accepted])
    reference = _solver.evaluate(V, state_codes(new), W, terms)
    np.testing.assert_allclose(new.f, reference.f, rtol=1e-12)


@pytest.mark.parametrize(("path", "end"), [(0.002, 0.0), (0.0, 0.05)])
def test_pen_term_fit_objective_never_increases(path, end):
    d = make_motion_primitives(n_samples=30, random_state=0)
    terms = _solver.Terms.build(100, 16, 0.3, 0.05, 32, None, path, end)
    rng = np.random.default_rng(0)
    W0 = _solver.unit_normalize(rng.standard_normal((4, 2, 16)))
    H0 = 1e-3 * np.abs(rng.standard_normal((30, 4, 100)))
    W, H, objective, n_iter, _ = _solver.fit(d.data, W0, H0, terms, max_iter=40, tol=0)
    steps = np.diff(objective)
    assert np.all(steps <= 1e-10 * np.abs(objective[:-1])), steps.max()
    assert objective[-1] < 0.2 * objective[0]
    np.testing.assert_allclose((W**2).sum(axis=(1, 2)), 1.0, rtol=1e-12)


def test_pen_term_encode_is_sample_independent():
    d = make_motion_primitives(n_samples=10, random_state=1)
    terms = _solver.Terms.build(100, 16, 0.3, 0.1, 32, None, 0.001, 0.05)
    W = d.components
    H_all, _ = _solver.encode(d.data, W, terms, max_iter=100, tol=1e-6)
    order = np.random.default_rng(0).permutation(10)
    H_perm, _ = _solver.encode(d.data[order], W, terms, max_iter=100, tol=1e-6)
    H_one, _ = _solver.encode(d.data[[5]], W, terms, max_iter=100, tol=1e-6)
    np.testing.assert_allclose(H_perm, H_all[order], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(H_one[0], H_all[5], rtol=1e-9, atol=1e-9)


def test_pen_term_debias_fits_the_pen_path_on_the_support():
    # With the end-point term, debiasing minimises the whole data term on the
    # events found: its gradient vanishes at every event kept positive.
    d = make_motion_primitives(n_samples=4, noise=0.05, random_state=4)
    terms = _solver.Terms.build(100, 16, 0.3, 0.2, 32, None, 0.0, 0.5)
    W = d.components
    H, _ = _solver.encode(d.data, W, terms, max_iter=500, tol=1e-9)
    refit = _solver.debias(d.data, W, H, terms, max_iter=5000, tol=1e-14)
    plain = terms.debiased()
    state = _solver.evaluate(d.data, codes_major(refit), W, plain)
    G = samples_major(codes_gradient(state, W, plain, d.data))
    np.testing.assert_allclose(G[refit > 0], 0, atol=1e-4)


def test_encode_with_support_reuses_the_compiled_code_step(monkeypatch):
    # A support taken for some samples is not C-ordered; passed as it is, it
    # compiled a second code step (seconds on a cold start) for debiasing
    # under the pen-path term by the projected-gradient refit, which samples
    # with many events take.
    monkeypatch.setattr(_solver, "_EXACT_EVENTS", 0)
    d = make_motion_primitives(n_samples=6, random_state=3)
    terms = _solver.Terms.build(100, 16, 0.3, 0.1, 32, None, 1e-4, 0.0)
    H, _ = _solver.encode(d.data, d.components, terms, max_iter=50, tol=1e-6)
    compiled = set(_code_step.code_step.signatures)
    H_debiased = _solver.debias(d.data, d.components, H, terms, max_iter=50, tol=1e-6)
    assert set(_code_step.code_step.signatures) == compiled
    assert np.all(H_debiased[H == 0] == 0)
