"""The subsample start of the fit (``init="subsample"``): primitives fitted on a
random subset, every other sample encoded exactly with them, then the fit of
all samples from there."""

import pickle

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.metrics import primitive_similarity
from shiftnmf.primitives import _restarts


@pytest.fixture(scope="module")
def planted():
    return make_motion_primitives(n_samples=300, noise=0.01, random_state=0)


def model(**params):
    return ShiftSemiNMF(n_components=4, atom_length=16, random_state=0, **params)


@pytest.fixture(scope="module")
def fitted(planted):
    # Either start ends in a poor local minimum for some draws: over seeds 0
    # to 39 the final objectives of the two starts had the same spread
    # (medians 5168 and 5047, truth about 3870), so the best of five is kept.
    return model(init="subsample", init_size=40, n_init=5).fit(planted.data)


def assert_same_fit(a, b):
    np.testing.assert_array_equal(a.components_, b.components_)
    np.testing.assert_array_equal(a.objective_, b.objective_)


def test_planted_primitives_are_recovered(planted, fitted):
    similarity = primitive_similarity(planted.components, fitted.components_)
    assert similarity.max(axis=1).min() >= 0.9, similarity.round(2)
    codes = fitted.transform(planted.data)
    error = np.sum((fitted.inverse_transform(codes) - planted.data) ** 2)
    # 0.048: one primitive at a similarity of 0.975 leaves more than the
    # noise start's best run, at 1.000 (0.02 in test_shift_semi_nmf).
    assert error / np.sum(planted.data**2) < 0.05


def test_the_fit_of_all_samples_starts_near_its_end_and_only_descends(
    planted, fitted
):  # fmt: skip
    noise = model(n_init=5).fit(planted.data)
    objective = fitted.objective_
    # The start already holds every sample's codes: its objective is that of
    # a fitted model, not of the noise.
    assert objective[0] < 0.5 * noise.objective_[0]
    assert fitted.n_iter_ < noise.n_iter_
    assert np.all(np.diff(objective) <= 1e-9 * objective[:-1])


def start(planted, **params):
    """The subsample start on 40 samples, its subset and an estimator with
    the start's primitives and the encoding of the other samples."""
    estimator = model(init="subsample", init_size=40, **params)
    rows = estimator._training_rows(planted.data)[0]
    terms = estimator._terms(rows.V, estimator._l1_weight(rows.V))
    options = dict(max_iter=500, tol=1e-4, reseed_interval=10)
    encoding = dict(max_iter=1000, tol=1e-7)
    W, H, _ = _restarts._subsample_start(
        rows, terms, 4, np.random.RandomState(0), 40, options, encoding
    )
    # The subset is the generator's first draw.
    subset = np.zeros(len(rows.V), bool)
    subset[np.random.RandomState(0).choice(len(rows.V), 40, replace=False)] = True
    encoder = model(debias=False, **params).fit(planted.data[:20])
    encoder.components_ = W
    return H, subset, encoder


def test_the_other_samples_start_from_their_exact_codes(planted):
    H, subset, encoder = start(planted)
    encoder.set_params(transform_algorithm="active_set")
    np.testing.assert_array_equal(H[~subset], encoder.transform(planted.data[~subset]))
    # The subset's codes are its fit's: every sample of it has events.
    assert np.all(H[subset] >= 0) and np.all((H[subset] > 0).any(axis=(1, 2)))


def test_primitives_cut_at_the_end_start_from_exact_codes_too(planted):
    # boundary="cut" lets primitives run past the end; the exact solves take
    # off what lies beyond it.
    H, subset, encoder = start(planted, boundary="cut")
    encoder.set_params(transform_algorithm="active_set")
    np.testing.assert_array_equal(H[~subset], encoder.transform(planted.data[~subset]))
    cut = model(init="subsample", init_size=40, boundary="cut").fit(planted.data)
    objective = cut.objective_
    assert np.all(np.diff(objective) <= 1e-9 * objective[:-1])


def test_settings_the_exact_encode_does_not_take_start_by_gradient(planted):
    # The pen-path term couples every code of a sample: the other samples
    # are encoded by gradient steps.
    H, subset, encoder = start(planted, path_weight=1e-3)
    np.testing.assert_array_equal(H[~subset], encoder.transform(planted.data[~subset]))
    pen = model(init="subsample", init_size=40, path_weight=1e-3).fit(planted.data)
    objective = pen.objective_
    assert np.all(np.diff(objective) <= 1e-9 * objective[:-1])


def test_the_same_random_state_gives_the_same_fit_for_any_n_jobs(planted, fitted):
    params = dict(init="subsample", init_size=40, n_init=5)
    assert_same_fit(fitted, model(**params).fit(planted.data))
    two = model(**params, n_jobs=2).fit(planted.data)
    assert_same_fit(fitted, two)


def test_a_subset_of_all_samples_is_the_noise_start(planted):
    X = planted.data[:60]
    assert_same_fit(
        model(init="subsample", init_size=60).fit(X), model(init="noise").fit(X)
    )
    # By default the subset is a tenth of the samples but at least 100.
    assert_same_fit(model(init="subsample").fit(X), model(init="noise").fit(X))
    assert _restarts.subsample_size(None, 2858) == 286
    assert _restarts.subsample_size(None, 300) == 100


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_float32_and_float64_fits_agree(planted, fitted, dtype):
    params = dict(init="subsample", init_size=40, n_init=5)
    other = model(**params).fit(planted.data.astype(dtype))
    assert other.components_.dtype == dtype
    similarity = primitive_similarity(fitted.components_, other.components_)
    assert np.diag(similarity).min() > 0.99


def test_long_recordings_fitted_as_tiles_start_as_noise():
    data = make_motion_primitives(
        n_samples=2, n_timesteps=600, n_events=24, random_state=0
    ).data
    params = dict(max_iter=5, tol=0.0)
    assert_same_fit(
        model(init="subsample", init_size=1, **params).fit(data),
        model(init="noise", **params).fit(data),
    )


@pytest.mark.parametrize(
    "params, match",
    [
        (dict(init="zeros"), "'init' parameter"),
        (dict(init="subsample", init_size=0), "'init_size' parameter"),
        (dict(init="subsample", init_size=2.5), "'init_size' parameter"),
    ],
)
def test_bad_start_parameters_are_refused(planted, params, match):
    with pytest.raises(ValueError, match=match):
        model(**params).fit(planted.data[:10])


def test_a_bool_init_size_is_refused(planted):
    with pytest.raises(TypeError, match="init_size must be an int or None"):
        model(init="subsample", init_size=True).fit(planted.data[:10])


def test_models_saved_before_the_start_existed_load_with_the_noise_start(fitted):
    state = fitted.__getstate__()
    del state["init"], state["init_size"]
    loaded = pickle.loads(pickle.dumps(fitted))
    loaded.__setstate__(state)
    assert loaded.init == "noise" and loaded.init_size is None


def test_verbose_says_the_start_and_prints_the_fit_of_all_samples(planted, capsys):
    model(init="subsample", init_size=40, max_iter=4, tol=0.0, verbose=2).fit(
        planted.data
    )
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "Subsample start: 40 of 300 samples"
    assert [line.split(":")[0] for line in lines[1:]] == [
        "Iteration    2",
        "Iteration    4",
    ]


STEP_5 = np.arange(1000) == 5


@pytest.mark.parametrize(
    "spoil, error, match",
    [
        (lambda X: np.where(STEP_5[: X.shape[2]], np.nan, X), ValueError, "NaN"),
        (lambda X: np.where(STEP_5[: X.shape[2]], np.inf, X), ValueError, "nfinity"),
        (lambda X: X[:, :, :10], ValueError, "atom_length"),
        (lambda X: X[:, 0, 0], ValueError, "dim"),
    ],
    ids=["nan", "inf", "shorter than a primitive", "1-D"],
)
def test_bad_data_is_refused_before_the_start(planted, spoil, error, match):
    X = spoil(planted.data[:60].copy())
    with pytest.raises(error, match=match):
        model(init="subsample", init_size=20).fit(X)


def test_the_data_passed_is_not_modified(planted):
    X = planted.data[:60].copy()
    model(init="subsample", init_size=20, max_iter=5, tol=0.0).fit(X)
    np.testing.assert_array_equal(X, planted.data[:60])


def test_data_of_other_channels_is_refused_after_the_start(planted, fitted):
    with pytest.raises(ValueError, match="channel"):
        fitted.transform(np.concatenate([planted.data[:5]] * 2, axis=1)[:, :3])
