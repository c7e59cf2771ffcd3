"""The local competition penalty between activations (eqs. 7-8 of the method).

``h(H) = sum_n sum_{k,t} H[n,k,t] sum_{k',t'} z(k,k',t-t') H[n,k',t']`` with a
triangular kernel ``z(k, k', dt) = max(0, 1 - 2|dt| / width)`` shared by all
pairs of primitives, except that the self term ``(k = k', dt = 0)`` is zero.

Because the kernel does not depend on ``(k, k')``, the inner sum is one
convolution of the activations summed over primitives, ``s = sum_k H[:, k]``:

``h_n = <s_n, z * s_n> - ||H_n||^2``  and
``dh/dH[n,k,t] = 2 ((z * s_n)[t] - H[n,k,t])``.
"""

import math

import numpy as np

from ._convolution import inverse, spectrum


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
    return spectrum(circular, n_fft).real.astype(dtype, copy=False)


def smoothed_total_activity(total, z_hat, n_fft, n_timesteps, workers=None):
    """``z * total`` of shape ``(N, T)`` for ``total = sum_k H[:, k]``."""
    return inverse(spectrum(total, n_fft, workers) * z_hat, n_fft, n_timesteps, workers)


def competition_per_sample(H, total, smoothed):
    """``h_n`` for every sample, given ``total = sum_k H[:, k]`` and ``z * total``."""
    return np.einsum("nt,nt->n", total, smoothed, dtype=np.float64) - np.einsum(
        "nkt,nkt->n", H, H, dtype=np.float64
    )


def competition_gradient(H, smoothed, weight, offset=0.0, *, out):
    """Add ``weight * dh/dH + offset`` to ``out`` (shape ``(N, K, T)``) in place.

    ``dh/dH = 2 (z * sum_k H[:, k] - H)``; folding the per-step terms into one
    ``(N, T)`` array first saves passes over the large code arrays.
    """
    per_step = (2.0 * weight) * smoothed + offset
    out += per_step[:, None, :]
    out -= (2.0 * weight) * H
    return out
