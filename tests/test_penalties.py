"""The penalty interface: value, gradient, threshold, curvature bound, reach,
debias, and a penalty added by the recipe of ``doc/architecture.rst``
(:class:`~tests._squared_l2.SquaredL2`) fitted end to end."""

from dataclasses import replace

import numpy as np
import pytest

from shiftnmf.datasets import make_motion_primitives
from shiftnmf.primitives import _solver, _tiles
from shiftnmf.primitives._competition import sample_totals
from shiftnmf.primitives._convolution import codes_major, find_events
from shiftnmf.primitives._penalties import (
    L1,
    Competition,
    combine,
    field_value,
    sample_value,
    self_curvature,
    values,
    zero_gradient,
)

from . import _reference
from ._squared_l2 import SquaredL2

PENALTIES = {
    "l1": [L1(0.7)],
    "competition": [Competition(0.4, 6.0)],
    "squared_l2": [SquaredL2(0.9)],
    "all": [L1(0.3), Competition(0.2, 9.0), SquaredL2(0.5)],
}


def interface_gradient(Hk, weights):
    """``dP/dH`` ``(K, N, T)`` and the thresholds ``(N, T)``, from the compiled
    parts the code step uses: ``threshold[t] + curvature H[k, t]``."""
    K, N, T = Hk.shape
    G, thresholds = np.empty_like(Hk), np.empty((N, T))
    total, smoothed = np.empty(T), np.zeros(T)
    for n in range(N):
        linear, square = sample_totals(Hk, n, total)
        sample_value(weights, total, linear, square, smoothed)
        zero_gradient(weights, n, smoothed, thresholds[n])
        G[:, n] = thresholds[n] + self_curvature(weights) * Hk[:, n]
    return G, thresholds


def total_value(Hk, weights):
    """The penalty of all samples, the field's part included."""
    value = values(Hk, weights).sum()
    if weights.field.size:
        value += sum(
            field_value(weights.field, n, Hk[:, n].sum(axis=0))
            for n in range(Hk.shape[1])
        )
    return value


def sparse_codes(rng, shape=(3, 2, 20), density=0.4):
    return rng.random(shape) * (rng.random(shape) < density)


@pytest.mark.parametrize("name", PENALTIES)
@pytest.mark.parametrize("with_field", [False, True])
def test_gradient_and_threshold_match_finite_differences(name, with_field):
    rng = np.random.default_rng(0)
    Hk = sparse_codes(rng)
    field = rng.standard_normal((2, 20)) if with_field else None
    weights = combine(PENALTIES[name], field)
    G, thresholds = interface_gradient(Hk, weights)
    eps = 1e-6
    for k, n, t in [(0, 0, 0), (2, 1, 19), (1, 0, 7), (1, 1, 11), (0, 1, 4)]:
        plus, minus = Hk.copy(), Hk.copy()
        plus[k, n, t] += eps
        minus[k, n, t] -= eps
        numeric = (total_value(plus, weights) - total_value(minus, weights)) / (2 * eps)
        np.testing.assert_allclose(G[k, n, t], numeric, rtol=1e-6, atol=1e-8)
    # At a zero code the gradient is the threshold, the same for every primitive.
    zero = Hk == 0
    assert zero.any()
    np.testing.assert_array_equal(G[zero], np.broadcast_to(thresholds, Hk.shape)[zero])


def test_values_match_the_brute_force_forms():
    rng = np.random.default_rng(1)
    Hk = sparse_codes(rng)
    H = _reference.samples_major(Hk)
    weights = combine(PENALTIES["all"])
    expected = 0.3 * H.sum() + 0.2 * _reference.competition(H, 9.0)
    expected += 0.5 / 2 * np.sum(H**2)
    assert values(Hk, weights).sum() == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("name", PENALTIES)
def test_lipschitz_share_bounds_the_penalty_curvature(name):
    # The penalties are quadratic in the codes: their second difference along
    # any direction d is d' Hess d, at most the share times ||d||^2 in size.
    rng = np.random.default_rng(2)
    penalties = PENALTIES[name]
    weights = combine(penalties)
    share = sum(penalty.lipschitz(3) for penalty in penalties)
    Hk = np.abs(rng.standard_normal((3, 1, 30)))
    largest = 0.0
    for _ in range(50):
        d = rng.standard_normal(Hk.shape)
        curvature = (
            values(Hk + d, weights) - 2 * values(Hk, weights) + values(Hk - d, weights)
        )[0] / np.sum(d * d)
        assert abs(curvature) <= share * (1 + 1e-12) + 1e-12
        largest = max(largest, abs(curvature))
    if name == "l1":
        assert share == 0.0 and largest < 1e-12
    # The bound is an upper bound, not a loose one: competition reaches a
    # fair part of it along the dense direction that concentrates the kernel.
    if name == "competition":
        d = np.ones(Hk.shape)
        curvature = (
            values(Hk + d, weights) - 2 * values(Hk, weights) + values(Hk - d, weights)
        )[0] / np.sum(d * d)
        assert curvature > 0.5 * share


@pytest.mark.parametrize("width", [1.0, 2.5, 8.0, 64.0])
def test_competition_reach_is_where_two_codes_stop_competing(width):
    reach = Competition(1.0, width).reach
    weights = combine([Competition(1.0, width)])
    # Two different primitives' codes: they compete even at the same step.
    for lag, competes in [(reach, True), (reach + 1, False)]:
        Hk = np.zeros((2, 1, 200))
        Hk[0, 0, 50], Hk[1, 0, 50 + lag] = 1.0, 1.0
        assert (values(Hk, weights)[0] > 0) == competes
    assert L1(1.0).reach == 0 and SquaredL2(1.0).reach == 0
    assert _solver.Terms.build(300, 16, 0.1, 0.0, width, None).reach == reach


def test_debias_drops_every_penalty_of_the_model():
    terms = _solver.Terms.build(30, 5, 0.3, 0.2, 9, None)
    plain = terms.debiased()
    assert plain.penalties == ()
    weights = plain.weights()
    assert (weights.linear, weights.quadratic, weights.coupling) == (0.0, 0.0, 0.0)
    assert replace(terms, penalties=(*terms.penalties, SquaredL2(1.0))).debiased() == (
        plain
    )


def test_two_couplings_are_refused():
    with pytest.raises(ValueError, match="one competition kernel"):
        combine([Competition(0.1, 8.0), Competition(0.2, 4.0)])


@pytest.fixture(scope="module")
def ridge_problem():
    d = make_motion_primitives(n_samples=6, noise=0.05, random_state=3)
    plain = _solver.Terms.build(100, 16, 0.1, 0.05, 32, None)
    terms = replace(plain, penalties=(*plain.penalties, SquaredL2(2.0)))
    return d, plain, terms


def ridge_objective(V, H, W, weight):
    """F of the model plus ``weight/2 ||H||^2``, written from the equations."""
    base = _reference.objective(V, H, W, 0.1, 0.05, 32)
    return base + weight / 2 * np.sum(H**2)


def test_an_added_penalty_enters_the_objective_and_the_gradient(ridge_problem):
    d, _, terms = ridge_problem
    rng = np.random.default_rng(4)
    V, W = d.data[:2], d.components
    H = np.abs(rng.standard_normal((2, W.shape[0], V.shape[2]))) * 0.1
    state = _solver.evaluate(V, codes_major(H), W, terms)
    assert state.f.sum() == pytest.approx(ridge_objective(V, H, W, 2.0), rel=1e-10)
    # The data term's gradient by brute force, the penalties' through the
    # interface, against finite differences of the whole objective.
    data_gradient = _reference.correlate_primitives(state.E, W)
    G, _ = interface_gradient(codes_major(H), terms.weights())
    G = _reference.samples_major(data_gradient + G)
    eps = 1e-6
    for idx in [(0, 0, 0), (1, 2, 50), (0, 3, 99), (1, 1, 20)]:
        plus, minus = H.copy(), H.copy()
        plus[idx] += eps
        minus[idx] -= eps
        numeric = (
            ridge_objective(V, plus, W, 2.0) - ridge_objective(V, minus, W, 2.0)
        ) / (2 * eps)
        np.testing.assert_allclose(G[idx], numeric, rtol=1e-6, atol=1e-8)


def test_a_fit_with_an_added_penalty_decreases_it_and_shrinks_the_codes(
    ridge_problem,
):
    d, plain, terms = ridge_problem
    rng = np.random.default_rng(5)
    V = d.data
    W0 = _solver.unit_normalize(rng.standard_normal(d.components.shape))
    H0 = np.abs(rng.standard_normal((V.shape[0], W0.shape[0], V.shape[2]))) * 1e-3
    W, H, objective, _, _ = _solver.fit(
        V, W0, H0, terms, max_iter=60, tol=0, reseed_interval=0
    )
    assert np.all(np.diff(objective) <= 1e-12 * np.abs(objective[:-1]))
    assert objective[-1] < 0.5 * objective[0]
    assert objective[-1] == pytest.approx(ridge_objective(V, H, W, 2.0), rel=1e-9)
    # With the primitives fixed, the codes are stationary for the objective
    # that includes the added penalty: zero gradient on the events, none
    # negative elsewhere; without it they are not.
    H_ridge, _ = _solver.encode(V, W, terms, max_iter=3000, tol=1e-13)
    H_plain, _ = _solver.encode(V, W, plain, max_iter=3000, tol=1e-13)
    state = _solver.evaluate(V, codes_major(H_ridge), W, terms)
    G = _reference.correlate_primitives(state.E, W)
    G = _reference.samples_major(
        G + interface_gradient(codes_major(H_ridge), terms.weights())[0]
    )
    np.testing.assert_allclose(G[H_ridge > 0], 0, atol=1e-5)
    assert G[H_ridge == 0].min() > -1e-5
    assert np.sum(H_ridge**2) < np.sum(H_plain**2)


def test_tiles_count_an_added_penalty_in_each_rows_own_part():
    rng = np.random.default_rng(6)
    lengths = np.array([900, 70, 1500])
    tiles = _tiles.plan(lengths, 16, 32.0)
    last_start = _tiles.row_last_starts(tiles, lengths, 16, inside=True)
    H_rows = rng.random((tiles.sample.size, 3, tiles.n_timesteps))
    H_rows *= rng.random(H_rows.shape) < 0.05
    H_rows = np.where(
        np.arange(tiles.n_timesteps) <= last_start[:, None, None], H_rows, 0
    )
    plain = _solver.Terms.build(tiles.n_timesteps, 16, 0.3, 0.2, 32.0, None)
    terms = replace(plain, penalties=(*plain.penalties, SquaredL2(0.8)))
    events = find_events(codes_major(H_rows))
    with_it = _tiles.row_penalties(events, tiles, terms)
    without = _tiles.row_penalties(events, tiles, plain)
    np.testing.assert_allclose(
        with_it.own - without.own, 0.4 * np.sum(H_rows**2, axis=(1, 2)), rtol=1e-12
    )
    # It couples no codes: the field across tiles is the competition's alone.
    np.testing.assert_array_equal(with_it.field, without.field)
