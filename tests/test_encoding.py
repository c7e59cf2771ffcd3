"""The codes of samples for fixed primitives: in one piece or window by window."""

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.primitives._encoding import encode, encode_in_one_piece
from shiftnmf.primitives._long_samples import window_sizes
from shiftnmf.primitives._rows import last_starts


@pytest.fixture(scope="module")
def model():
    data = make_motion_primitives(n_samples=30, noise=0.01, random_state=0)
    return ShiftSemiNMF(n_components=4, atom_length=16, random_state=0).fit(data.data)


def options(model, **changes):
    return {
        "max_iter": model.transform_max_iter,
        "tol": model.transform_tol,
        "debias": True,
        **changes,
    }


def test_short_samples_are_encoded_in_one_piece(model):
    X = make_motion_primitives(n_samples=5, random_state=1).data
    W, terms = model.components_, model._terms(X)
    H = encode(X, W, terms, width=32, inside=True, **options(model))
    last_start = last_starts(X, 16, inside=True)
    np.testing.assert_array_equal(
        H, encode_in_one_piece(X, W, terms, last_start, **options(model))
    )
    plain = encode(X, W, terms, width=32, inside=True, **options(model, debias=False))
    assert np.all(H[plain == 0] == 0)  # debiasing keeps the events found
    assert not np.array_equal(H, plain)


def test_long_samples_are_encoded_window_by_window_beside_short_ones(model):
    core, margin = window_sizes(16, 32)
    n_timesteps = 2 * (core + 2 * margin) + 200
    long = make_motion_primitives(
        n_samples=1, n_timesteps=n_timesteps, n_events=60, random_state=0
    ).data
    short = np.zeros_like(long)
    short[:, :, :100] = make_motion_primitives(n_samples=1, random_state=0).data
    X = np.concatenate([short, long])
    W, terms = model.components_, model._terms(X)
    H = encode(X, W, terms, width=32, inside=True, **options(model))
    # The short sample gets the events it gets alone (their exact refit may
    # round differently over its zero padding); the long one, those of its
    # windows, within its last start.
    alone = encode(short[:, :, :100], W, model._terms(short[:, :, :100]), width=32,
                   inside=True, **options(model))  # fmt: skip
    np.testing.assert_array_equal(H[0, :, :100] > 0, alone[0] > 0)
    np.testing.assert_allclose(H[0, :, :100], alone[0], rtol=1e-10, atol=1e-12)
    assert np.all(H[0, :, 100:] == 0)
    assert np.all(H[1, :, n_timesteps - 16 + 1 :] == 0)
    residual = X[1] - model.inverse_transform(H[1:])[0]
    assert np.sum(residual**2) < 0.01 * np.sum(X[1] ** 2)


def test_the_pen_space_term_refuses_windows(model):
    core, margin = window_sizes(16, 32)
    X = np.ones((1, 2, 2 * (core + 2 * margin) + 1))
    terms = ShiftSemiNMF(atom_length=16, end_weight=0.1)._terms(X)
    with pytest.raises(NotImplementedError, match="encoded in windows"):
        encode(X, model.components_, terms, width=32, inside=True, **options(model))
