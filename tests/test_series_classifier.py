"""Tests of series_classifier, the judge of movements that are not letters."""

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.neighbors import KNeighborsClassifier

from shiftnmf.metrics import series_classifier
from shiftnmf.metrics._series import _resample_series


def test_resampling_is_linear_interpolation_on_each_series_own_steps():
    rng = np.random.RandomState(0)
    X = rng.normal(size=(3, 2, 37))
    features = _resample_series(X, n_points=50).reshape(3, 2, 50)
    for n in range(3):
        for d in range(2):
            expected = np.interp(np.linspace(0, 36, 50), np.arange(37), X[n, d])
            np.testing.assert_allclose(features[n, d], expected, atol=1e-12)
    # A list: each series over its own length, so a series and its copy
    # stretched by linear interpolation to twice the steps nearly agree.
    short = np.sin(np.linspace(0, 3, 40))[None]
    long = np.interp(np.linspace(0, 39, 79), np.arange(40), short[0])[None]
    a, b = _resample_series([short, long], n_points=64)
    np.testing.assert_allclose(a, b, atol=1e-12)
    # A 2-D array is one channel; the input is not changed.
    before = X[:, 0].copy()
    np.testing.assert_allclose(
        _resample_series(X[:, 0], n_points=50), features[:, 0], atol=1e-12
    )
    np.testing.assert_array_equal(X[:, 0], before)


def test_classifies_series_by_their_shape():
    # Two classes: a rising and a falling ramp, with noise, of any length.
    rng = np.random.RandomState(0)
    X, y = [], []
    for n in range(40):
        length = rng.randint(30, 90)
        ramp = np.linspace(0, 1, length) * (1 if n % 2 else -1)
        X.append(np.stack([ramp, -ramp]) + 0.3 * rng.normal(size=(2, length)))
        y.append(n % 2)
    y = np.array(y)
    judge = series_classifier().fit(X[:20], y[:20])
    assert judge.score(X[20:], y[20:]) == 1.0
    nearest = series_classifier(KNeighborsClassifier(1), n_points=16)
    assert nearest.fit(X[:20], y[:20]).score(X[20:], y[20:]) == 1.0
    assert clone(nearest).get_params()["kneighborsclassifier__n_neighbors"] == 1


@pytest.mark.parametrize(
    "X, message",
    [
        (np.zeros((2, 2, 2, 5)), "must be"),
        (np.zeros(5), "must be"),
        (np.zeros((0, 2, 5)), "must be"),
        (np.full((2, 1, 5), np.nan), "NaN or infinit"),
        ([np.zeros((2, 5)), np.zeros((3, 5))], "channels"),
        ([np.zeros((2, 5)), np.zeros((2, 0))], "no time steps"),
    ],
)
def test_bad_series_are_named(X, message):
    with pytest.raises(ValueError, match=message):
        series_classifier().fit(X, np.arange(len(X)) % 2)


def test_bad_parameters():
    with pytest.raises(ValueError, match="n_points"):
        series_classifier(n_points=1)
    with pytest.raises(ValueError, match="estimator"):
        series_classifier("svm")
