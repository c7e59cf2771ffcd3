"""Events summed onto a code's grid, against ``np.add.at`` written out."""

import numpy as np
import pytest

from shiftnmf._codes_grid import summed_codes


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_events_at_one_entry_are_summed(dtype):
    rng = np.random.default_rng(0)
    shape = (4, 3, 10)
    # Few entries for many events, so that most entries take several.
    sample, component = rng.integers(0, 4, 200), rng.integers(0, 3, 200)
    step, amplitude = rng.integers(0, 2, 200), rng.random(200)
    expected = np.zeros(shape)
    np.add.at(expected, (sample, component, step), amplitude)
    codes = summed_codes(sample, component, step, amplitude, shape, dtype)
    assert codes.dtype == dtype and codes.shape == shape
    np.testing.assert_allclose(codes, expected.astype(dtype), rtol=1e-6)
    assert not codes[:, :, 2:].any()


def test_no_events_give_zero_codes():
    empty = np.array([], dtype=np.intp)
    codes = summed_codes(empty, empty, empty, np.array([]), (2, 3, 5), np.float64)
    np.testing.assert_array_equal(codes, np.zeros((2, 3, 5)))
    assert summed_codes(
        empty, empty, empty, np.array([]), (0, 3, 5), np.float64
    ).shape == (0, 3, 5)
