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


def test_open_end_cuts_each_sample_at_its_own_end():
    # A series that stops 8 steps into a primitive: cut at its own end, the
    # one event that draws it is found with its amplitude, whatever the
    # length of the other series the list is padded to.
    d = make_motion_primitives(
        n_samples=40, n_components=3, atom_length=L, n_timesteps=60, random_state=0
    )
    model = _fit(d.data, boundary="open_end", competition=0.0, alpha=0.01)
    whole = np.zeros((2, 60))
    whole[:, 30 : 30 + L] = 2.0 * model.components_[0]
    short = whole[:, :38]
    codes = model.transform([short, whole])
    k, t = np.nonzero(codes[0])
    np.testing.assert_array_equal(np.c_[k, t], [[0, 30]])
    np.testing.assert_allclose(codes[0, 0, 30], 2.0, rtol=1e-6)
    assert model.score([short, whole]) > -1e-10
    # The paper's rule cuts at the padded array's end: the padding past the
    # short series' end is data, zeros that the same event would miss.
    model.set_params(boundary="cut")
    assert model.transform([short, whole])[0, 0, 30] < 1.9
    assert model.score([short, whole]) < -0.01


def test_open_end_codes_do_not_depend_on_the_padding(ragged):
    series, lengths = ragged
    model = _fit(series, boundary="open_end")
    objective = model.objective_
    assert np.all(np.diff(objective) <= 1e-10 * np.abs(objective[:-1]))
    codes = model.transform(series)
    padded = model.transform(pad_trajectories(series)[0])
    np.testing.assert_array_equal(codes, padded)
    for n in [0, 7, int(np.argmin(lengths))]:
        alone = model.transform(series[n][None])[0]
        np.testing.assert_allclose(codes[n, :, : lengths[n]], alone, atol=1e-9)
        assert np.all(codes[n, :, lengths[n] :] == 0)
    # The error left out past each end is what the score leaves out too.
    R = model.inverse_transform(codes)
    X = pad_trajectories(series)[0]
    inside = np.arange(X.shape[2]) < lengths[:, None, None]
    expected = -np.mean(np.sum(((X - R) * inside) ** 2, axis=(1, 2)))
    np.testing.assert_allclose(model.score(series), expected, rtol=1e-10)


def test_open_end_fits_from_the_subsample_start(ragged):
    # The start's exact encode keeps primitives inside, so with open ends it
    # encodes the samples outside the subset by gradient steps instead.
    series, _ = ragged
    model = _fit(series, boundary="open_end", init="subsample", init_size=10)
    objective = model.objective_
    assert np.all(np.diff(objective) <= 1e-10 * np.abs(objective[:-1]))
    assert model.score(series) > -np.mean(
        np.sum(pad_trajectories(series)[0] ** 2, axis=(1, 2))
    )


def test_a_fit_with_a_tiled_recording_cuts_at_the_array_end(ragged):
    series, _ = ragged
    long = make_motion_primitives(n_samples=1, n_timesteps=600, random_state=1)
    data = series + [long.data[0]]
    fits = {b: _fit(data, boundary=b) for b in ("open_end", "cut")}
    np.testing.assert_array_equal(fits["open_end"].components_, fits["cut"].components_)


def test_partial_fit_refuses_open_end_series_of_other_lengths(ragged):
    series, _ = ragged
    model = ShiftSemiNMF(n_components=3, atom_length=L, boundary="open_end")
    with pytest.raises(NotImplementedError, match="boundary='open_end'"):
        model.partial_fit(series)
    d = make_motion_primitives(n_samples=10, n_timesteps=60, random_state=0)
    model.partial_fit(d.data)  # series of one length are cut where they all end
    assert model.n_steps_ == 1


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
    for boundary in ("cut", "open_end"):  # primitives may run past the end
        _fit(X, boundary=boundary)


def test_all_zero_sample_gets_no_codes():
    d = make_motion_primitives(n_samples=6, n_timesteps=40, random_state=0)
    X = d.data.copy()
    X[4] = 0.0
    codes = _fit(X).transform(X)
    assert np.all(codes[4] == 0)
    assert codes[:4].max() > 0
