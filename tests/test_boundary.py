"""Primitives kept inside each sample: reconstructions stop where the data do."""

import warnings

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF, pad_trajectories
from shiftnmf._validation import data_lengths
from shiftnmf.datasets import make_motion_primitives

L = 12


@pytest.fixture(scope="module")
def ragged():
    d = make_motion_primitives(n_samples=30, n_timesteps=60, random_state=3)
    lengths = np.random.default_rng(0).integers(30, 61, size=30)
    return [x[:, :t] for x, t in zip(d.data, lengths, strict=True)], lengths


def _fit(X, **params):
    model = ShiftSemiNMF(
        n_components=3, atom_length=L, max_iter=40, random_state=0, **params
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return model.fit(X)


def test_data_lengths_end_at_the_last_non_zero_step():
    X = np.zeros((3, 2, 10))
    X[0, 1, 6] = 1.0
    X[1, 0, :] = 2.0
    X[1, :, 9] = 0.0  # a still last step is not data either
    np.testing.assert_array_equal(data_lengths(X), [7, 9, 0])


@pytest.mark.parametrize("as_list", [True, False])
def test_inside_codes_and_reconstruction_stop_at_each_end(ragged, as_list):
    series, lengths = ragged
    X = series if as_list else pad_trajectories(series)[0]
    model = _fit(X)
    codes = model.transform(X)
    steps = np.arange(codes.shape[2])
    assert codes.max() > 0
    after = steps[None, :] > (lengths - L)[:, None]
    assert np.all(codes.transpose(1, 0, 2)[:, after] == 0)
    R = model.inverse_transform(codes)
    beyond = steps[None, :] >= lengths[:, None]
    assert np.all(R.transpose(1, 0, 2)[:, beyond] == 0)


def test_cut_lets_primitives_run_past_the_end(ragged):
    series, lengths = ragged
    model = _fit(series, boundary="cut", competition=0.0)
    codes = model.transform(series)
    steps = np.arange(codes.shape[2])
    after = steps[None, :] > (lengths - L)[:, None]
    # Without the constraint, codes in the last L steps appear (and only there
    # could they run past the end).
    assert np.any(codes.transpose(1, 0, 2)[:, after] > 0)


def test_inside_fits_the_data_better_than_nothing_and_decreases_f(ragged):
    series, _ = ragged
    model = _fit(series)
    objective = model.objective_
    assert np.all(np.diff(objective) <= 1e-10 * np.abs(objective[:-1]))
    padded = pad_trajectories(series)[0]
    assert model.score(series) > -np.mean(np.sum(padded**2, axis=(1, 2)))


def test_sample_shorter_than_a_primitive_is_refused():
    d = make_motion_primitives(n_samples=5, n_timesteps=40, random_state=0)
    X = d.data.copy()
    X[2, :, 8:] = 0.0  # its data end after 8 steps, before a primitive's 12
    with pytest.raises(ValueError, match=r"Trajectory 2 ends .* atom_length = 12"):
        _fit(X)
    _fit(X, boundary="cut")  # allowed when primitives may run past the end


def test_all_zero_sample_gets_no_codes():
    d = make_motion_primitives(n_samples=6, n_timesteps=40, random_state=0)
    X = d.data.copy()
    X[4] = 0.0
    codes = _fit(X).transform(X)
    assert np.all(codes[4] == 0)
    assert codes[:4].max() > 0
