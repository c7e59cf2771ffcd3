import numpy as np
import pytest

from shiftnmf._unit_norm import unit_normalize


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_primitives_get_unit_norm_over_channels_and_lags(dtype):
    W = np.random.default_rng(0).standard_normal((4, 3, 7)).astype(dtype)
    before = W.copy()
    U = unit_normalize(W)
    assert U.dtype == dtype
    np.testing.assert_allclose(
        np.sqrt((U.astype(np.float64) ** 2).sum(axis=(1, 2))), 1, rtol=1e-6
    )
    # Each primitive keeps its direction: U[k] is W[k] divided by a positive number.
    np.testing.assert_allclose(
        U * np.linalg.norm(W, axis=(1, 2))[:, None, None], W, rtol=1e-6
    )
    np.testing.assert_array_equal(W, before)


def test_a_zero_primitive_stays_zero():
    W = np.ones((2, 1, 4))
    W[1] = 0
    U = unit_normalize(W)
    np.testing.assert_array_equal(U[1], 0)
    np.testing.assert_allclose(U[0], 0.5)
