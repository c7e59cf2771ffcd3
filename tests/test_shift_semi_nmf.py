import pickle
import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import GridSearchCV

from shiftnmf import ShiftSemiNMF, pad_trajectories
from shiftnmf.datasets import fetch_character_trajectories, make_motion_primitives
from shiftnmf.metrics import event_crowding, primitive_similarity


@pytest.fixture(scope="module")
def planted():
    return make_motion_primitives(n_samples=150, noise=0.01, random_state=0)


@pytest.fixture(scope="module")
def fitted(planted):
    model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0)
    codes = model.fit_transform(planted.data)
    return model, codes


def test_planted_primitives_are_recovered(planted, fitted):
    model, codes = fitted
    similarity = primitive_similarity(planted.components, model.components_)
    assert similarity.max(axis=1).min() >= 0.9, similarity.round(2)
    np.testing.assert_allclose((model.components_**2).sum(axis=(1, 2)), 1.0)
    relative_error = np.sum(
        (model.inverse_transform(codes) - planted.data) ** 2
    ) / np.sum(planted.data**2)
    assert relative_error < 0.02
    events = (codes > 0).sum(axis=(1, 2)).mean()
    assert 3 <= events <= 6  # 4 planted events per sample


def test_fit_transform_equals_fit_then_transform(planted, fitted):
    model, codes = fitted
    np.testing.assert_allclose(model.transform(planted.data), codes, rtol=0, atol=0)


def test_objective_trace_is_monotone(fitted):
    model, _ = fitted
    objective = model.objective_
    assert objective.shape == (model.n_iter_ + 1,)
    assert np.all(np.diff(objective) <= 1e-10 * np.abs(objective[:-1]))


def test_same_random_state_same_result(planted):
    kwargs = dict(n_components=3, atom_length=16, max_iter=15, tol=0)
    a = ShiftSemiNMF(random_state=1, **kwargs).fit(planted.data[:40])
    b = ShiftSemiNMF(random_state=1, **kwargs).fit(planted.data[:40])
    c = ShiftSemiNMF(random_state=2, **kwargs).fit(planted.data[:40])
    np.testing.assert_array_equal(a.components_, b.components_)
    assert not np.allclose(a.components_, c.components_)


def test_transform_codes_samples_independently(planted, fitted):
    model, codes = fitted
    order = np.random.default_rng(0).permutation(20)
    np.testing.assert_allclose(
        model.transform(planted.data[order]), codes[order], atol=1e-10
    )
    np.testing.assert_allclose(
        model.transform(planted.data[7:8]), codes[7:8], atol=1e-10
    )


def test_variable_length_list_matches_padded_array():
    d = make_motion_primitives(n_samples=30, n_timesteps=60, random_state=3)
    rng = np.random.default_rng(0)
    lengths = rng.integers(40, 61, size=30)
    series = [x[:, :t] for x, t in zip(d.data, lengths, strict=True)]
    padded, got_lengths = pad_trajectories(series)
    np.testing.assert_array_equal(got_lengths, lengths)
    kwargs = dict(n_components=3, atom_length=12, max_iter=30, random_state=0)
    from_list = ShiftSemiNMF(**kwargs).fit(series)
    from_array = ShiftSemiNMF(**kwargs).fit(padded)
    np.testing.assert_allclose(from_list.components_, from_array.components_)
    np.testing.assert_allclose(
        from_list.transform(series), from_array.transform(padded)
    )
    assert (
        from_list.inverse_transform(from_list.transform(series)).shape == padded.shape
    )


def test_float32_stays_float32(planted):
    X = planted.data[:20].astype(np.float32)
    model = ShiftSemiNMF(n_components=3, atom_length=16, max_iter=10, random_state=0)
    codes = model.fit_transform(X)
    assert model.components_.dtype == np.float32
    assert codes.dtype == np.float32
    assert model.inverse_transform(codes).dtype == np.float32


def test_two_dimensional_input_is_one_channel(planted):
    X = planted.data[:20, 0]
    model = ShiftSemiNMF(n_components=2, atom_length=16, max_iter=10, random_state=0)
    codes = model.fit_transform(X)
    assert model.components_.shape == (2, 1, 16)
    assert codes.shape == (20, 2, 100)
    assert model.inverse_transform(codes).shape == X.shape
    with pytest.raises(ValueError, match="fitted on a 2-D array"):
        model.transform(X[:, None, :])


def test_score_is_negative_mean_squared_error(planted, fitted):
    model, _ = fitted
    X = planted.data[:10]
    residual = model.inverse_transform(model.transform(X)) - X
    assert model.score(X) == pytest.approx(-np.mean(np.sum(residual**2, axis=(1, 2))))


def test_grid_search_over_n_components(planted):
    search = GridSearchCV(
        ShiftSemiNMF(atom_length=16, max_iter=40, random_state=0),
        {"n_components": [1, 4]},
        cv=2,
        error_score="raise",
    ).fit(planted.data[:40])
    scores = search.cv_results_["mean_test_score"]
    assert scores[1] > scores[0]
    assert search.best_params_ == {"n_components": 4}


def test_convergence_warning_when_max_iter_is_hit(planted):
    with pytest.warns(ConvergenceWarning, match="max_iter=2") as caught:
        ShiftSemiNMF(n_components=2, atom_length=16, max_iter=2).fit(planted.data[:10])
    # The warning points at the caller's line, not inside scikit-learn.
    assert caught[0].filename == __file__
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        ShiftSemiNMF(n_components=2, atom_length=16, max_iter=2, tol=0).fit(
            planted.data[:10]
        )


def test_unused_primitives_are_finite(planted):
    # Far too many primitives for the data: some lose their activations; they are
    # re-seeded or reported, never NaN.
    model = ShiftSemiNMF(
        n_components=12, atom_length=16, alpha=3.0, max_iter=40, random_state=0
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.fit(planted.data[:20])
    assert np.all(np.isfinite(model.components_))
    np.testing.assert_allclose((model.components_**2).sum(axis=(1, 2)), 1.0)


def test_pickle_round_trip(planted, fitted):
    model, codes = fitted
    clone = pickle.loads(pickle.dumps(model))
    X = planted.data[:5]
    np.testing.assert_array_equal(clone.transform(X), model.transform(X))


@pytest.mark.parametrize(
    "X, message",
    [
        (np.full((3, 2, 40), np.nan), "NaN"),
        (np.full((3, 2, 40), np.inf), "infinity"),
        (np.ones((3, 2, 40), dtype=complex), "[Cc]omplex"),
        (np.ones((0, 2, 40)), "0 sample"),
        (np.ones(40), r"ndim=1\. Reshape your data"),
        (np.ones((3, 2, 10)), "atom_length = 16"),
        (np.ones((3, 2, 4, 40)), "ndim=4"),
        ([np.ones((2, 40)), np.ones((2, 10))], r"trajectory 1.*atom_length = 16"),
        ([np.ones((2, 40)), np.ones((3, 40))], "channels"),
    ],
)
def test_bad_input_raises_clear_value_error(X, message):
    with pytest.raises(ValueError, match=message):
        ShiftSemiNMF(n_components=2, atom_length=16, max_iter=2).fit(X)


@pytest.mark.parametrize("ndim", [1, 4])
def test_a_fitted_model_names_the_wrong_ndim_first(ndim):
    # Not a feature count read from the wrong axis of the array.
    model = ShiftSemiNMF(n_components=2, atom_length=8, max_iter=2)
    model.fit(np.random.RandomState(0).rand(3, 2, 30))
    X = np.ones((1, 3, 2, 30) if ndim == 4 else 30)
    for method in (model.transform, model.score):
        with pytest.raises(ValueError, match=f"ndim={ndim}"):
            method(X)


@pytest.mark.parametrize(
    "params",
    [
        {"n_components": 0},
        {"atom_length": -1},
        {"alpha": -0.1},
        {"competition": float("nan")},
        {"competition": -1.0},
        {"tol": float("inf")},
        {"n_init": 0},
        {"n_jobs": 0},
    ],
)
def test_bad_parameters_raise_value_error(planted, params):
    with pytest.raises(ValueError):
        ShiftSemiNMF(**{"atom_length": 16, **params}).fit(planted.data[:5])


def test_channel_mismatch_and_bad_codes(planted, fitted):
    model, codes = fitted
    with pytest.raises(ValueError, match="3 channels.*fitted with 2 channels"):
        model.transform(np.ones((2, 3, 100)))
    with pytest.raises(ValueError, match=">= 0"):
        model.inverse_transform(-codes[:2])
    with pytest.raises(ValueError, match="n_components=4"):
        model.inverse_transform(codes[:2, :3])


def test_inputs_are_not_modified(planted, fitted):
    model, codes = fitted
    X = planted.data[:10].copy()
    X_before, codes_before = X.copy(), codes.copy()
    ShiftSemiNMF(n_components=2, atom_length=16, max_iter=5).fit_transform(X)
    model.transform(X)
    model.score(X)
    model.inverse_transform(codes)
    series = [x for x in X]
    model.transform(series)
    np.testing.assert_array_equal(X, X_before)
    np.testing.assert_array_equal(codes, codes_before)


@pytest.fixture(scope="module")
def real_letters(shared_data_dir):
    X, _ = fetch_character_trajectories(
        data_home=shared_data_dir / "uea",
        subset="train",
        return_X_y=True,
        download_if_missing=False,
    )
    order = np.random.default_rng(0).permutation(len(X))
    return X[order[:300]], X[order[300:400]]


def test_defaults_on_real_letters(real_letters):
    """Defaults decrease F monotonically and give spikes, as in the paper's Fig. 4."""
    train, held_out = real_letters
    model = ShiftSemiNMF(random_state=0, max_iter=150, tol=1e-4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(train)
    objective = model.objective_
    assert np.all(np.diff(objective) <= 1e-10 * np.abs(objective[:-1]))
    assert objective[-1] < 0.5 * objective[0]

    codes = model.transform(held_out)
    relative_error = np.sum((model.inverse_transform(codes) - held_out) ** 2) / np.sum(
        held_out**2
    )
    events = (codes > 0).sum(axis=(1, 2)).mean()
    assert relative_error < 0.05
    # A letter has a few strokes; the narrow competition kernel keeps each
    # stroke's events apart without making the strokes compete.
    assert events < 12
    assert event_crowding(codes) < 0.1

    smeared = model.set_params(competition=0.0).transform(held_out)
    assert (smeared > 0).sum(axis=(1, 2)).mean() > 2 * events
    assert event_crowding(smeared) > 0.5


def test_n_init_keeps_the_best_initialisation(planted):
    # The first initialisation of n_init=3 is the n_init=1 fit (same seed stream),
    # so keeping the best can only lower the final objective.
    kwargs = dict(n_components=4, atom_length=16, max_iter=30, tol=0, random_state=3)
    single = ShiftSemiNMF(n_init=1, **kwargs).fit(planted.data[:40])
    best = ShiftSemiNMF(n_init=3, **kwargs).fit(planted.data[:40])
    assert best.objective_[-1] <= single.objective_[-1]
    runs = [single.objective_[-1]]
    rng = np.random.RandomState(3)
    for _ in range(3):
        model = ShiftSemiNMF(n_init=1, **{**kwargs, "random_state": rng})
        runs.append(model.fit(planted.data[:40]).objective_[-1])
    assert best.objective_[-1] == pytest.approx(min(runs[1:]))


def test_debias_lowers_the_error_and_keeps_the_events(planted, fitted):
    model, refit = fitted
    assert model.debias  # the default
    penalised = clone_with(model, debias=False)
    codes = penalised.transform(planted.data)
    assert not np.any((refit > 0) & (codes == 0))
    assert model.score(planted.data) > penalised.score(planted.data)
    # Shrinkage made the penalised amplitudes too small; the refit raises them.
    assert refit.sum() > codes.sum()


def clone_with(model, **params):
    clone = pickle.loads(pickle.dumps(model))
    return clone.set_params(**params)


@pytest.fixture(scope="module")
def fitted_end_point(planted):
    model = ShiftSemiNMF(n_components=4, atom_length=16, end_weight=0.1, random_state=0)
    return model, model.fit_transform(planted.data)


def test_end_point_term_keeps_planted_primitives_and_spikes(planted, fitted_end_point):
    model, codes = fitted_end_point
    similarity = primitive_similarity(planted.components, model.components_)
    assert similarity.max(axis=1).min() >= 0.9, similarity.round(2)
    events = (codes > 0).sum(axis=(1, 2)).mean()
    assert 3 <= events <= 6  # 4 planted events per sample
    objective = model.objective_
    assert np.all(np.diff(objective) <= 1e-10 * np.abs(objective[:-1]))


def test_end_point_term_brings_the_pen_closer_to_its_end(planted, fitted):
    # With the primitives fixed, weighing the end point's residual moves the
    # reconstructed pen's end towards the data's, the more the higher the weight.
    model = clone_with(fitted[0])
    errors = []
    for weight in (0.0, 0.1, 1.0):
        R = model.set_params(end_weight=weight).inverse_transform(
            model.transform(planted.data)
        )
        errors.append(np.median(np.linalg.norm((R - planted.data).sum(axis=2), axis=1)))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.2 * errors[0]


def test_end_point_term_transform_codes_samples_independently(
    planted, fitted_end_point
):
    model, codes = fitted_end_point
    order = np.random.default_rng(0).permutation(20)
    np.testing.assert_allclose(
        model.transform(planted.data[order]), codes[order], atol=1e-10
    )
    np.testing.assert_allclose(
        model.transform(planted.data[7:8]), codes[7:8], atol=1e-10
    )


def test_debias_end_weight_sizes_the_events_found_for_the_end_point(planted, fitted):
    # The added weight changes the refit alone: the events stay those the
    # encoding found, their amplitudes solve the refit's least squares with
    # the end point's D rows (zero gradient on every event, checked here from
    # the residual itself), and the pen's end comes closer as the weight grows
    # while the velocity error grows a little.
    model = clone_with(fitted[0])
    V = planted.data
    W = model.components_
    found = model.set_params(debias=False).transform(V) > 0
    model.set_params(debias=True)
    ends, errors = [], []
    for weight in (0.0, 0.03, 1.0):
        H = model.set_params(debias_end_weight=weight).transform(V)
        assert np.all(found[H > 0])
        E = model.inverse_transform(H) - V
        end = E.sum(axis=2)
        n, k, t = np.nonzero(H)
        L = W.shape[2]
        windows = np.stack([E[i, :, s : s + L] for i, s in zip(n, t, strict=True)])
        gradient = np.einsum("edl,edl->e", W[k], windows) + weight * np.einsum(
            "ed,ed->e", W[k].sum(axis=2), end[n]
        )
        np.testing.assert_allclose(gradient, 0, atol=1e-8)
        ends.append(np.median(np.linalg.norm(end, axis=1)))
        errors.append(float(np.sum(E**2)))
    assert ends[0] > ends[1] > ends[2]
    assert errors[0] < errors[1] < errors[2] < 1.5 * errors[0]


def test_debias_path_weight_sizes_the_events_found_for_the_pen_path(planted, fitted):
    # The pen path's weight in the refit alone: the events stay those the
    # encoding found, their amplitudes solve the refit's least squares (zero
    # gradient on every event, from the residual and its running sum, over
    # each sample's own steps), and the pen path comes closer as the weight
    # grows while the velocity error grows a little. One sample is cut
    # short, so that its path is summed over fewer steps than the array has.
    model = clone_with(fitted[0])
    V = planted.data[:40].copy()
    V[3, :, 70:] = 0
    lengths = [100] * 40
    lengths[3] = 70
    W = model.components_
    L = W.shape[2]
    found = model.set_params(debias=False).transform(V) > 0
    model.set_params(debias=True)
    paths, errors = [], []
    for weight in (0.0, 1e-3, 1e-1):
        H = model.set_params(debias_path_weight=weight).transform(V)
        assert np.all(found[H > 0])
        E = model.inverse_transform(H) - V
        P = np.cumsum(E, axis=2)
        for i in range(40):
            P[i, :, lengths[i] :] = 0  # the path is weighed over the sample's steps
        n, k, t = np.nonzero(H)
        gradient = []
        for i, j, s in zip(n, k, t, strict=True):
            column = np.zeros_like(V[0])
            column[:, s : s + L] = W[j][:, : V.shape[2] - s]
            path = np.cumsum(column, axis=1)
            gradient.append(np.sum(column * E[i]) + weight * np.sum(path * P[i]))
        np.testing.assert_allclose(gradient, 0, atol=1e-8)
        paths.append(float(np.sum(P**2)))
        errors.append(float(np.sum(E**2)))
    assert paths[0] > paths[1] > paths[2]
    assert errors[0] < errors[1] < errors[2] < 1.5 * errors[0]


@pytest.mark.parametrize(
    "params",
    [
        {"end_weight": -0.1},
        {"path_weight": -1.0},
        {"debias_end_weight": -0.1},
        {"debias_end_weight": np.nan},
        {"debias_end_weight": np.inf},
        {"debias_path_weight": -1e-3},
        {"debias_path_weight": np.nan},
        {"debias_path_weight": np.inf},
    ],
)
def test_bad_pen_weights_raise_value_error(planted, params):
    with pytest.raises(ValueError):
        ShiftSemiNMF(**{"atom_length": 16, **params}).fit(planted.data[:5])


def test_pen_term_on_long_recordings_raises_not_implemented(planted):
    long = np.tile(planted.data[:1], (1, 1, 60))  # 6000 steps: tiles and windows
    model = ShiftSemiNMF(n_components=2, atom_length=16, end_weight=0.1, max_iter=2)
    with pytest.raises(NotImplementedError, match="end_weight"):
        model.fit(long)
    model.set_params(end_weight=0.0).fit(planted.data[:10])
    with pytest.raises(NotImplementedError, match="end_weight"):
        model.set_params(end_weight=0.1).transform(long)
