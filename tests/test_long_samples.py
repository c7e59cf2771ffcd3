"""Long samples encoded in overlapping windows."""

import pickle
from dataclasses import replace

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.metrics import primitive_similarity
from shiftnmf.primitives._encoding import encode_in_one_piece
from shiftnmf.primitives._long_samples import encode_long, spans, window_sizes
from shiftnmf.primitives._rows import last_starts


@pytest.mark.parametrize("length", [1, 99, 100, 101, 1234])
def test_cores_tile_the_sample_and_windows_stay_inside(length):
    rows = spans(length, core=100, margin=30)
    c0, c1, a, b = rows.T
    assert c0[0] == 0 and c1[-1] == length
    np.testing.assert_array_equal(c0[1:], c1[:-1])
    assert np.all(c1 > c0) and np.all(c1 - c0 <= 100)
    assert np.all(a == np.maximum(c0 - 30, 0)) and np.all(
        b == np.minimum(c1 + 30, length)
    )


def test_windows_are_stitched_back_in_place():
    V = np.random.default_rng(0).standard_normal((2, 1000))
    calls = []

    def encode(windows, last_start):
        calls.append((len(windows), last_start))
        return np.repeat(windows[:, :1], 3, axis=1)  # "codes": channel 0, 3 times

    H = np.zeros((3, 1000))
    encode_long(V, H, core=128, margin=40, encode=encode, last_start=990, group=3)
    np.testing.assert_array_equal(H, np.repeat(V[:1], 3, axis=0))
    assert [n for n, _ in calls] == [3, 3, 2]  # 8 windows, 3 per call
    first_windows = spans(1000, 128, 40)[:3, 2]
    np.testing.assert_array_equal(calls[0][1], 990 - first_windows)


@pytest.fixture(scope="module")
def long_sample():
    d = make_motion_primitives(
        n_samples=1, n_timesteps=6000, n_events=200, noise=0.01, random_state=0
    )
    # Short samples of the same primitives (same seed) to learn them from.
    letters = make_motion_primitives(n_samples=40, noise=0.01, random_state=0).data
    model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0).fit(letters)
    return model, d.data


def in_one_piece(model):
    """``encode(X, last_start)`` in one piece, with ``model``'s primitives and terms
    as windows have them (their refit without the pen-space terms)."""

    def encode(X, last_start):
        terms = replace(model._terms(X), debias_end_weight=0.0, debias_path_weight=0.0)
        return encode_in_one_piece(
            X, model.components_, terms, last_start,
            max_iter=model.transform_max_iter, tol=model.transform_tol, debias=True,
        )  # fmt: skip

    return encode


def relative_energy(A, X):
    return float(np.sum(A**2) / np.sum(X**2))


def test_long_sample_encodes_as_well_as_in_one_piece(long_sample):
    model, X = long_sample
    core, margin = window_sizes(16, 32)
    assert X.shape[2] > 2 * (core + 2 * margin)  # so transform uses windows
    H = model.transform(X)
    whole = in_one_piece(model)(X, last_starts(X, 16, inside=True))
    R, R_whole = model.inverse_transform(H), model.inverse_transform(whole)
    error, error_whole = relative_energy(X - R, X), relative_energy(X - R_whole, X)
    assert error < 1.02 * error_whole, (error, error_whole)
    # Another grid of windows (cores of 500 steps instead of 768) gives the
    # same reconstruction, to far below the error: the cuts do not reach the
    # kept codes. (On real letters, whose encoding is less well determined,
    # the grids differ about as much as a one-step shift of the input changes
    # the encoding in one piece; see benchmarks/bench_long_recording.py.)
    other = np.zeros_like(H)
    encode_long(
        X[0], other[0], 500, margin, in_one_piece(model),
        last_start=last_starts(X, 16, inside=True)[0], group=4,
    )  # fmt: skip
    shift = relative_energy(model.inverse_transform(other) - R, X)
    assert shift < 1e-4 * error, (shift, error)


@pytest.mark.parametrize(
    "weights", [{"debias_end_weight": 0.1}, {"debias_path_weight": 1e-3}]
)
def test_long_sample_windows_are_refitted_without_the_pen_terms(long_sample, weights):
    model, X = long_sample
    weighted = pickle.loads(pickle.dumps(model)).set_params(**weights)
    np.testing.assert_array_equal(weighted.transform(X), model.transform(X))


def test_long_sample_codes_do_not_depend_on_the_batch(long_sample):
    model, X = long_sample
    letters = make_motion_primitives(n_samples=3, n_timesteps=6000, random_state=2)
    short = letters.data.copy()
    short[:, :, 150:] = 0  # ends after 150 steps: encoded in one piece
    batch = np.concatenate([short[:1], X, short[1:]])
    H_batch = model.transform(batch)
    np.testing.assert_array_equal(H_batch[1], model.transform(X)[0])
    np.testing.assert_array_equal(H_batch[[0, 2, 3]], model.transform(short))
    assert not H_batch[[0, 2, 3], :, 150:].any()


def test_partial_fit_learns_from_one_long_recording(long_sample):
    X = long_sample[1]
    planted = make_motion_primitives(n_samples=1, random_state=0).components
    model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0)
    for _ in range(5):
        model.partial_fit(X)
    similarity = primitive_similarity(planted, model.components_)
    assert similarity.max(axis=1).min() >= 0.95, similarity.round(2)
