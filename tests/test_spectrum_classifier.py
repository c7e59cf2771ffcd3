"""Tests of spectrum_classifier, the phase-blind judge of ongoing movements."""

import numpy as np
import pytest
from sklearn.svm import SVC

from shiftnmf.metrics import spectrum_classifier
from shiftnmf.metrics._series import _band_powers


def test_band_powers_from_first_principles():
    rng = np.random.RandomState(0)
    X = rng.normal(size=(3, 2, 40))
    before = X.copy()
    # One band: the mean over the 21 bins of |rfft|^2 / T, which by
    # Parseval's theorem is about the mean square of the series.
    one = _band_powers(X, n_bands=1).reshape(3, 2)
    power = np.abs(np.fft.rfft(X, axis=-1)) ** 2 / 40
    np.testing.assert_allclose(one, np.log(power.mean(axis=-1) + 1e-12), rtol=1e-12)
    # A pure tone of 5 periods over 40 steps has all its power in bin 5,
    # so in the band holding bins 3-5 of 7 bands of 3 bins.
    tone = np.sin(2 * np.pi * 5 * np.arange(40) / 40)[None, None]
    bands = _band_powers(tone, n_bands=7)[0]
    assert bands.argmax() == 1
    assert bands[1] == pytest.approx(np.log((20**2 / 40) / 3 + 1e-12), rel=1e-9)
    assert np.all(np.delete(bands, 1) < -20)
    np.testing.assert_array_equal(X, before)


def test_band_powers_do_not_see_the_phase():
    rng = np.random.RandomState(1)
    X = rng.normal(size=(4, 3, 64))
    shifted = np.roll(X, 17, axis=-1)
    np.testing.assert_allclose(_band_powers(X), _band_powers(shifted), atol=1e-10)


def test_a_list_is_transformed_over_each_series_own_length():
    rng = np.random.RandomState(2)
    series = [rng.normal(size=(2, length)) for length in (30, 57, 100)]
    features = _band_powers(series, n_bands=6)
    for x, row in zip(series, features, strict=True):
        np.testing.assert_allclose(row, _band_powers(x[None], n_bands=6)[0])
    # A 2-D array is one channel.
    X = rng.normal(size=(5, 50))
    np.testing.assert_allclose(_band_powers(X), _band_powers(X[:, None, :]))


def test_tells_paces_apart_from_any_phase():
    # Two paces of a noisy oscillation, each series from a random phase:
    # the same movement at every time, so only its pace tells the class.
    rng = np.random.RandomState(0)
    t = np.arange(100)
    X, y = [], []
    for n in range(80):
        period = 20.0 if n % 2 else 6.0
        phase = rng.rand()
        x = np.sin(2 * np.pi * (t / period + phase)) + 0.3 * rng.normal(size=100)
        X.append(np.stack([x, np.roll(x, 3)]))
        y.append(n % 2)
    X, y = np.array(X), np.array(y)
    assert spectrum_classifier().fit(X[:40], y[:40]).score(X[40:], y[40:]) == 1.0
    # Any classifier after the band powers.
    judge = spectrum_classifier(SVC(), n_bands=16).fit(X[:40], y[:40])
    assert judge.score(X[40:], y[40:]) == 1.0


@pytest.mark.parametrize(
    "X, message",
    [
        (np.zeros((2, 2, 2, 5)), "must be"),
        (np.full((2, 1, 20), np.inf), "NaN or infinit"),
        ([np.zeros((2, 20)), np.zeros((3, 20))], "channels"),
        ([np.zeros((1, 20)), np.zeros((1, 13))], "Series 1 of X has 13 time steps"),
        (np.zeros((2, 1, 0)), "must be"),
    ],
)
def test_bad_series_are_named(X, message):
    with pytest.raises(ValueError, match=message):
        spectrum_classifier().fit(X, np.arange(len(X)) % 2)


def test_bad_parameters():
    with pytest.raises(ValueError, match="n_bands"):
        spectrum_classifier(n_bands=0)
    with pytest.raises(ValueError, match="estimator"):
        spectrum_classifier("logistic")
