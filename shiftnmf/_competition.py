"""The local competition penalty between activations (eqs. 7-8 of the method).

``h(H) = sum_n sum_{k,t} H[n,k,t] sum_{k',t'} z(k,k',t-t') H[n,k',t']`` with a
triangular kernel ``z(k, k', dt) = max(0, 1 - 2|dt| / width)`` shared by all
pairs of primitives, except that the self term ``(k = k', dt = 0)`` is zero.

Because the kernel does not depend on ``(k, k')``, the inner sum is one
convolution of the activations summed over primitives, ``s = sum_k H[:, k]``:

``h_n = <s_n, z * s_n> - ||H_n||^2``  and
``dh/dH[n,k,t] = 2 ((z * s_n)[t] - H[n,k,t])``.

The kernel is wide (``2 L`` steps) but the convolution is of one series per
sample, so it is done by FFT. Codes are component-major, ``(K, N, T)``, as in
:mod:`shiftnmf._convolution`.
"""

import math

import numpy as np
from scipy import fft as sp_fft


def fft_length(n_timesteps, max_lag):
    """Fast FFT length holding a linear convolution with lags up to ``max_lag``."""
    return sp_fft.next_fast_len(n_timesteps + max_lag, real=True)


def kernel_max_lag(width):
    """Largest ``|dt|`` at which the triangular kernel of ``width`` is non-zero."""
    return max(0, math.ceil(width / 2) - 1)


def triangular_kernel(width):
    """Kernel values ``z(dt)`` for ``dt = -m, ..., m`` with ``m = kernel_max_lag``."""
    m = kernel_max_lag(width)
    lags = np.arange(-m, m + 1)
    return np.maximum(0.0, 1.0 - 2.0 * np.abs(lags) / width)


def kernel_spectrum(width, n_fft, dtype):
    """Spectrum of the kernel laid out circularly (lag ``dt`` at ``dt % n_fft``)."""
    z = triangular_kernel(width)
    m = kernel_max_lag(width)
    circular = np.zeros(n_fft, dtype=dtype)
    circular[: m + 1] = z[m:]
    if m:
        circular[-m:] = z[:m]
    # The kernel is symmetric, so its spectrum is real: keeping only the real part
    # halves the cost of every product with it.
    return sp_fft.rfft(circular).real.astype(dtype, copy=False)


def smoothed_total_activity(total, z_hat, n_fft, n_timesteps):
    """``z * total`` of shape ``(N, T)`` for ``total = sum_k H[k]``."""
    total_hat = sp_fft.rfft(total, n=n_fft, axis=-1)
    total_hat *= z_hat
    return sp_fft.irfft(total_hat, n=n_fft, axis=-1)[:, :n_timesteps]


def competition_per_sample(H, total, smoothed):
    """``h_n`` for every sample, given ``total = sum_k H[k]`` and ``z * total``."""
    return np.einsum("nt,nt->n", total, smoothed, dtype=np.float64) - np.einsum(
        "knt,knt->n", H, H, dtype=np.float64
    )


def competition_gradient(H, smoothed, weight, offset=0.0, *, out):
    """Add ``weight * dh/dH + offset`` to ``out`` (shape ``(K, N, T)``) in place.

    ``dh/dH = 2 (z * sum_k H[:, k] - H)``; folding the per-step terms into one
    ``(N, T)`` array first saves passes over the large code arrays.
    """
    per_step = (2.0 * weight) * smoothed + offset
    out += per_step
    out -= (2.0 * weight) * H
    return out
