"""Online learning: the running statistics, their primitive step, partial_fit."""

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.metrics import primitive_similarity
from shiftnmf.primitives._convolution import (
    codes_major,
    correlate_codes,
    find_events,
    reconstruct,
)
from shiftnmf.primitives._encoding import encode
from shiftnmf.primitives._online import (
    BatchStats,
    OnlineStats,
    _surrogate,
    batch_stats,
    learn_batch,
    surrogate_step,
)


@pytest.fixture(scope="module")
def planted():
    return make_motion_primitives(n_samples=150, noise=0.01, random_state=0)


def sparse_codes(shape, density, seed):
    rng = np.random.default_rng(seed)
    return np.abs(rng.standard_normal(shape)) * (rng.random(shape) < density)


def batch_of(V, H, W):
    return BatchStats.of(V, find_events(codes_major(H)), W)


def stats_of(V, H, W):
    stats = OnlineStats.empty(*W.shape)
    stats.update(batch_of(V, H, W))
    return stats


def test_statistics_give_the_data_term_and_its_gradient(planted):
    V, W = planted.data[:20], planted.components
    # Dense enough for events at the same step, overlapping ones and ones whose
    # primitive runs past the end of the series.
    H = sparse_codes((20, W.shape[0], V.shape[2]), 0.05, seed=0)
    stats = stats_of(V, H, W)
    E = reconstruct(H, W) - V
    value, gradient = _surrogate(stats, W)
    np.testing.assert_allclose(value, 0.5 * np.sum(E * E) / 20, rtol=1e-12)
    expected = correlate_codes(find_events(codes_major(H)), E, W.shape[0], 16) / 20
    np.testing.assert_allclose(gradient, expected, rtol=1e-10, atol=1e-12)


def test_statistics_are_weighted_averages_of_the_batches(planted):
    V, W = planted.data, planted.components
    H = sparse_codes((150, W.shape[0], V.shape[2]), 0.02, seed=1)
    batch = batch_of(V[:30], H[:30], W)
    stats = stats_of(V[:30], H[:30], W)
    once = stats.gram.copy(), stats.cross.copy(), stats.energy
    for _ in range(3):  # the same batch again: the averages stay
        stats.update(batch)
    np.testing.assert_allclose(stats.gram, once[0], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(stats.cross, once[1], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(stats.energy, once[2], rtol=1e-12)
    assert stats.n_steps == 4
    # A second, different batch moves them towards its own, part of the way.
    other = stats_of(V[30:60], H[30:60], W).cross
    stats.update(batch_of(V[30:60], H[30:60], W))
    share = (stats.cross - once[1]).ravel() @ (other - once[1]).ravel()
    share /= np.sum((other - once[1]) ** 2)
    assert 0 < share < 0.5


def test_parts_of_a_batch_combine_into_the_whole(planted):
    V, W = planted.data[:50], planted.components
    H = sparse_codes((50, W.shape[0], V.shape[2]), 0.02, seed=2)
    whole = batch_of(V, H, W)
    parts = [batch_of(V[a:b], H[a:b], W) for a, b in [(0, 7), (7, 30), (30, 50)]]
    combined = BatchStats.combine([parts[0], BatchStats.combine(parts[1:])])
    assert combined.n_samples == 50
    np.testing.assert_array_equal(combined.counts, whole.counts)
    np.testing.assert_allclose(combined.gram, whole.gram, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(combined.cross, whole.cross, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(combined.energy, whole.energy, rtol=1e-12)
    # The K largest residual windows, from different samples, largest first.
    assert whole.windows.shape == (W.shape[0], *W.shape[1:])
    assert np.all(np.diff(whole.window_energy) <= 0)
    np.testing.assert_array_equal(combined.window_energy, whole.window_energy)
    np.testing.assert_array_equal(combined.windows, whole.windows)


def test_primitive_step_recovers_primitives_from_their_codes(planted):
    V, H, W = planted.data, planted.activations, planted.components
    stats = stats_of(V, H, W)
    rng = np.random.default_rng(0)
    W0 = W + 0.3 * rng.standard_normal(W.shape)
    W0 /= np.sqrt((W0**2).sum(axis=(1, 2)))[:, None, None]
    W1, n_iter = surrogate_step(stats, W0, max_iter=200)
    assert n_iter > 1
    np.testing.assert_allclose((W1**2).sum(axis=(1, 2)), 1.0)
    assert stats.surrogate(W1) < stats.surrogate(W0)
    assert np.abs(W1 - W).max() < 0.2 * np.abs(W0 - W).max()


def test_partial_fit_recovers_planted_primitives(planted):
    # The method's kernel (w = 2L): with the default narrow one the third
    # epoch of this planted set scores below the second.
    kernel = dict(competition=0.07, competition_width=None)
    model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0, **kernel)
    scores = []
    for _ in range(3):
        for start in range(0, 150, 30):
            model.partial_fit(planted.data[start : start + 30])
        scores.append(model.score(planted.data))
    assert model.n_steps_ == 15
    similarity = primitive_similarity(planted.components, model.components_)
    assert similarity.max(axis=1).min() >= 0.95, similarity.round(2)
    np.testing.assert_allclose((model.components_**2).sum(axis=(1, 2)), 1.0)
    # Every epoch fits the data better, and the last within 5 % of the
    # full-batch fit's mean squared error.
    assert scores[0] < scores[1] < scores[2]
    full = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0, **kernel)
    assert scores[2] >= 1.05 * full.fit(planted.data).score(planted.data)


def test_partial_fit_same_random_state_same_result(planted):
    def run():
        model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=3)
        for start in range(0, 60, 20):
            model.partial_fit(planted.data[start : start + 20])
        return model.components_

    np.testing.assert_array_equal(run(), run())


def test_partial_fit_after_fit_starts_from_the_fitted_primitives(planted):
    model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0)
    model.partial_fit(planted.data[:30])
    assert model.n_steps_ == 1
    model.fit(planted.data)
    assert not hasattr(model, "n_steps_")
    fitted = model.components_.copy()
    model.partial_fit(planted.data[:50])
    assert model.n_steps_ == 1  # the statistics of the first call are gone
    np.testing.assert_allclose(model.components_, fitted, atol=0.1)


def test_partial_fit_reseeds_primitives_without_activations(planted):
    # Far more primitives than the data need: some lose all activations.
    model = ShiftSemiNMF(n_components=12, atom_length=16, random_state=0)
    for start in range(0, 150, 50):
        model.partial_fit(planted.data[start : start + 50])
    assert model.n_reseeded_ > 0
    assert np.all(np.isfinite(model.components_))
    np.testing.assert_allclose((model.components_**2).sum(axis=(1, 2)), 1.0)


def test_partial_fit_float32_stays_float32(planted):
    model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0)
    model.partial_fit(planted.data[:30].astype(np.float32))
    assert model.components_.dtype == np.float32


def test_partial_fit_checks_later_batches_against_the_first(planted):
    model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0)
    model.partial_fit(planted.data[:20])
    with pytest.raises(ValueError, match="X has 1 channels"):
        model.partial_fit(planted.data[20:40, :1])
    with pytest.raises(ValueError, match="fitted on 3-D"):
        model.partial_fit(planted.data[20:40, 0])
    X = planted.data[:20].copy()
    X[0, 0, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        model.partial_fit(X)
    with pytest.raises(ValueError, match="atom_length = 16"):
        model.partial_fit(planted.data[:20, :, :10])


def test_partial_fit_does_not_modify_its_input(planted):
    X = planted.data[:30].copy()
    ShiftSemiNMF(n_components=4, atom_length=16, random_state=0).partial_fit(X)
    np.testing.assert_array_equal(X, planted.data[:30])


def test_statistics_with_the_end_point_term_give_its_data_term(planted):
    # The end point's residual is a quadratic in the primitives of the same
    # form; compare value and gradient with the solver's data term.
    from shiftnmf.primitives import _solver

    V, W = planted.data[:20], planted.components
    H = sparse_codes((20, W.shape[0], V.shape[2]), 0.05, seed=0)  # some cut at T
    stats = OnlineStats.empty(*W.shape)
    stats.update(BatchStats.of(V, find_events(codes_major(H)), W, end_weight=0.7))
    terms = _solver.Terms.build(V.shape[2], 16, 0.0, 0.0, 32, None, 0.0, 0.7)
    state = _solver.evaluate(V, codes_major(H), W, terms)
    value, gradient = _surrogate(stats, W)
    np.testing.assert_allclose(value, state.rec.sum() / 20, rtol=1e-12)
    expected = _solver.primitives_gradient(state, terms, V) / 20
    np.testing.assert_allclose(gradient, expected, rtol=1e-10, atol=1e-12)
    assert value > _surrogate(stats_of(V, H, W), W)[0]


def test_partial_fit_refuses_the_pen_path_term(planted):
    with pytest.raises(NotImplementedError, match="path_weight"):
        ShiftSemiNMF(n_components=2, atom_length=16, path_weight=0.01).partial_fit(
            planted.data[:10]
        )


def test_a_batch_is_summarised_from_its_codes_without_debiasing(planted):
    model = ShiftSemiNMF(n_components=4, atom_length=16, end_weight=0.3).fit(
        planted.data[:20]
    )
    V, W = planted.data[20:40], model.components_
    terms, options = model._terms(V), model._encoding_options()
    batch = batch_stats(V, W, terms, **options)
    H = encode(V, W, terms, debias=False, **options)
    expected = BatchStats.of(V, find_events(codes_major(H)), W, 0.3)
    np.testing.assert_array_equal(batch.gram, expected.gram)
    np.testing.assert_array_equal(batch.cross, expected.cross)
    assert batch.energy == expected.energy and batch.n_samples == 20
    np.testing.assert_array_equal(batch.counts, expected.counts)


def test_learning_from_a_batch_reseeds_forgets_and_folds_it_in(planted):
    V = planted.data[:30]
    W = planted.components
    H = sparse_codes((30, 4, V.shape[2]), 0.02, seed=0)
    H[:, 3] = 0  # primitive 3 has no events in this batch
    batch = batch_of(V, H, W)
    old = stats_of(V, sparse_codes(H.shape, 0.02, seed=1), W)
    for reseed_dead, expected_reseeded in [(True, 1), (False, 0)]:
        stats = OnlineStats(old.gram.copy(), old.cross.copy(), old.energy, 1.0, 1)
        W1, n_reseeded = learn_batch(stats, batch, W, reseed_dead=reseed_dead)
        assert n_reseeded == expected_reseeded and stats.n_steps == 2
        np.testing.assert_allclose(np.sum(W1**2, axis=(1, 2)), 1.0)
        if reseed_dead:
            # What the past held of primitive 3 is gone, and the batch has none.
            assert np.all(stats.gram[3] == 0) and np.all(stats.cross[3] == 0)
            assert primitive_similarity(batch.windows[:1], W1[3:])[0, 0] > 0.99
        else:
            assert np.any(stats.gram[3] != 0)
