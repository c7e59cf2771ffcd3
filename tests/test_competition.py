import numpy as np
import pytest

from shiftnmf._competition import (
    competition_gradient,
    competition_per_sample,
    fft_length,
    kernel_max_lag,
    kernel_spectrum,
    smoothed_total_activity,
    triangular_kernel,
)
from shiftnmf._convolution import codes_major, samples_major

from ._reference import competition as reference_competition


def _penalty_and_gradient(H, width):
    """Penalty per sample and gradient ``(N, K, T)`` of codes ``H`` ``(N, K, T)``."""
    T = H.shape[2]
    n_fft = fft_length(T, kernel_max_lag(width) + 1)
    z_hat = kernel_spectrum(width, n_fft, H.dtype)
    Hk = codes_major(H)  # the solver's layout
    total = Hk.sum(axis=0)
    smoothed = smoothed_total_activity(total, z_hat, n_fft, T)
    gradient = competition_gradient(Hk, smoothed, 1.0, out=np.zeros_like(Hk))
    return competition_per_sample(Hk, total, smoothed), samples_major(gradient)


def test_triangular_kernel_shape():
    z = triangular_kernel(8)
    np.testing.assert_allclose(z, [0.25, 0.5, 0.75, 1.0, 0.75, 0.5, 0.25])
    assert kernel_max_lag(2) == 0


@pytest.mark.parametrize("width", [2, 5, 8, 64])
def test_penalty_matches_explicit_double_sum(width):
    rng = np.random.default_rng(1)
    H = np.abs(rng.standard_normal((2, 3, 20)))
    value, _ = _penalty_and_gradient(H, width)
    assert value.shape == (2,)
    np.testing.assert_allclose(value.sum(), reference_competition(H, width), rtol=1e-10)


def test_single_isolated_spike_has_no_penalty():
    H = np.zeros((1, 3, 30))
    H[0, 1, 10] = 2.0
    value, _ = _penalty_and_gradient(H, 16)
    assert abs(value[0]) < 1e-12


def test_gradient_matches_finite_differences():
    rng = np.random.default_rng(2)
    H = np.abs(rng.standard_normal((2, 3, 15)))
    width = 10
    _, grad = _penalty_and_gradient(H, width)
    eps = 1e-6
    for idx in [(0, 0, 0), (1, 2, 7), (0, 1, 14), (1, 0, 3)]:
        Hp, Hm = H.copy(), H.copy()
        Hp[idx] += eps
        Hm[idx] -= eps
        numeric = (
            reference_competition(Hp, width) - reference_competition(Hm, width)
        ) / (2 * eps)
        np.testing.assert_allclose(grad[idx], numeric, rtol=1e-6)
