import numpy as np
import pytest

from shiftnmf._convolution import (
    correlate_spectra_with_atoms,
    correlate_spectra_with_codes,
    fft_length,
    inverse,
    reconstruct,
    spectrum,
)

from ._reference import reconstruct as reference_reconstruct


@pytest.fixture
def problem():
    rng = np.random.default_rng(0)
    H = np.abs(rng.standard_normal((3, 4, 23)))
    W = rng.standard_normal((4, 2, 7))
    E = rng.standard_normal((3, 2, 23))
    return H, W, E


def test_reconstruct_matches_direct_convolution(problem):
    H, W, _ = problem
    np.testing.assert_allclose(
        reconstruct(H, W), reference_reconstruct(H, W), atol=1e-12
    )


def test_correlations_are_adjoints_of_the_convolution(problem):
    # <E, conv(H, W)> = <corr_W(E), H> = <corr_H(E), W>: both correlations are
    # the exact adjoints (gradients) of eq. 2, boundaries included.
    H, W, E = problem
    T, L = H.shape[2], W.shape[2]
    n_fft = fft_length(T, L)
    E_hat, H_hat, W_hat = spectrum(E, n_fft), spectrum(H, n_fft), spectrum(W, n_fft)
    lhs = np.sum(E * reference_reconstruct(H, W))
    corr_h = inverse(correlate_spectra_with_atoms(E_hat, W_hat), n_fft, T)
    corr_w = inverse(correlate_spectra_with_codes(H_hat, E_hat), n_fft, L)
    assert corr_h.shape == H.shape and corr_w.shape == W.shape
    np.testing.assert_allclose(np.sum(corr_h * H), lhs, rtol=1e-12)
    np.testing.assert_allclose(np.sum(corr_w * W), lhs, rtol=1e-12)


def test_float32_stays_float32(problem):
    H, W, _ = problem
    assert reconstruct(H.astype(np.float32), W.astype(np.float32)).dtype == np.float32
