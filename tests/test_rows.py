"""The samples as the solver's rows: last starts, tiles, codes back on the samples."""

import numpy as np
import pytest

from shiftnmf.primitives._convolution import codes_major, find_events, reconstruct
from shiftnmf.primitives._rows import (
    Rows,
    last_starts,
    reconstruction_error,
    sample_codes,
    training_rows,
)
from shiftnmf.primitives._tiles import tile_rows


def test_a_primitive_must_end_within_its_sample_inside():
    X = np.zeros((3, 2, 50))
    X[0, :, :50] = 1.0
    X[1, :, :30] = 1.0  # ends at step 30
    # X[2] is all zeros: nothing to explain, no limit to check
    np.testing.assert_array_equal(last_starts(X, 10, inside=True), [40, 20, -10])
    assert last_starts(X, 10, inside=False) is None
    # A list's entries are measured by their own data.
    listed = [np.ones((2, 12)), np.ones((2, 40))]
    np.testing.assert_array_equal(last_starts(listed, 10, inside=True), [2, 30])


def test_a_sample_that_ends_before_one_primitive_is_a_value_error():
    X = np.zeros((2, 1, 50))
    X[0] = 1.0
    X[1, :, :7] = 1.0
    with pytest.raises(ValueError, match="Trajectory 1 ends .* after 7 steps"):
        last_starts(X, 10, inside=True)
    assert last_starts(X, 10, inside=False) is None


def test_short_samples_are_their_own_rows():
    X = np.random.default_rng(0).standard_normal((4, 2, 60))
    rows = training_rows(X, X.dtype, 8, 16, inside=True)
    assert rows.V is X and rows.tiles is None
    np.testing.assert_array_equal(rows.last_start, np.full(4, 52))
    H = np.abs(np.random.default_rng(1).standard_normal((4, 3, 60)))
    assert sample_codes(H, None, H.shape) is H


def test_tiles_put_codes_and_error_back_on_the_samples():
    rng = np.random.default_rng(0)
    L, width = 8, 16
    W = rng.standard_normal((3, 2, L))
    H = np.zeros((2, 3, 900))
    H[0, rng.integers(0, 3, 40), rng.integers(0, 900 - L, 40)] = 1.0
    H[1, :, 5] = 0.5
    X = reconstruct(H, W) + 0.01 * rng.standard_normal((2, 2, 900))
    X[1, :, 100:] = 0  # a short sample among long ones
    H[1, :, 100:] = 0
    rows = training_rows(X, X.dtype, L, width, inside=True)
    assert rows.tiles is not None and rows.V.shape[2] < 900
    tiles = rows.tiles
    assert tiles.n_short == 1 and tiles.tiled.sum() > 2
    # The rows' codes go back in place (a tile's codes are those of its core).
    H_rows = tile_rows(H, tiles, H.dtype)
    np.testing.assert_array_equal(sample_codes(H_rows, tiles, H.shape), H)
    H_rows[tiles.tiled, :, tiles.core :] = 0
    # ... and the rows' error is the samples' error.
    expected = np.linalg.norm(X - reconstruct(H, W))
    events = find_events(codes_major(H_rows))
    assert reconstruction_error(rows, events, W) == pytest.approx(expected, rel=1e-10)


def test_reconstruction_error_of_plain_rows():
    rng = np.random.default_rng(0)
    W = rng.standard_normal((2, 1, 4))
    H = np.abs(rng.standard_normal((3, 2, 20)))
    V = rng.standard_normal((3, 1, 20))
    error = reconstruction_error(Rows(V, None, None), find_events(codes_major(H)), W)
    assert error == pytest.approx(np.linalg.norm(V - reconstruct(H, W)), rel=1e-12)
