"""Gaussian noise with the cross-spectra (and the envelope) of given series.

The estimate is Welch's: every series is cut into half-overlapping segments of
``m`` steps, each is tapered by a Hann window scaled to a mean square of 1,
and the products ``X X^H / m`` of their discrete Fourier transforms are
averaged. At the frequencies ``j / m`` this is the two-sided cross-spectral
density ``S(f)``, a Hermitian non-negative ``(D, D)`` matrix per frequency,
whose integral over ``[-1/2, 1/2)`` is the covariance of the channels at one
step. The windows weigh the middle of a series more than its ends, so each
channel is then scaled to the mean square of every step of the series.

Drawing reverses it: at the frequencies ``k / T`` of a length-``T`` series,
``S`` is interpolated linearly (a mean of non-negative matrices stays
non-negative), and the Fourier coefficients are complex Gaussian with
covariance ``T S(f)``, real at 0 and at the Nyquist frequency, so that the
inverse transform has the estimated covariance at every step and the
estimated correlation between steps and channels.

A series whose size changes along it (a residual that is large where a
movement starts and small where it rests) is modelled as a stationary series
times an *envelope*, each channel's root mean square at each step over the
series: the spectra are then those of the series divided by the envelope.
"""

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import get_window

from ._psd import psd_factor


def envelope(series, n_timesteps, smoothing):
    """Each channel's root mean square at each step, over the series covering it.

    ``series`` is a list of ``(D, T_i)`` arrays, ``T_i <= n_timesteps``; the mean
    square is smoothed along time by a Gaussian of ``smoothing`` steps (0: not
    at all). Returns ``(D, n_timesteps)``, 0 where no series reaches.
    """
    n_channels = series[0].shape[0]
    total = np.zeros((n_channels, n_timesteps))
    count = np.zeros(n_timesteps)
    for x in series:
        total[:, : x.shape[1]] += x**2
        count[: x.shape[1]] += 1
    covered = count > 0
    mean_square = np.zeros_like(total)
    mean_square[:, covered] = total[:, covered] / count[covered]
    if smoothing > 0:
        mean_square = gaussian_filter1d(mean_square, smoothing, axis=1, mode="nearest")
    return np.sqrt(mean_square) * covered


def flattened(series, scale):
    """Every series divided by ``scale`` ``(D, T)``, 0 where the scale is 0."""
    out = []
    for x in series:
        s = scale[:, : x.shape[1]]
        out.append(np.divide(x, s, out=np.zeros_like(x), where=s > 0))
    return out


def cross_spectra(series, segment_length):
    """Welch's estimate of the cross-spectral density of ``series``.

    Parameters
    ----------
    series : list of ndarray of shape (n_channels, T_i)
        Every ``T_i`` at least ``segment_length``.
    segment_length : int
        Steps per segment, ``m``.

    Returns
    -------
    spectra : ndarray of shape (m // 2 + 1, n_channels, n_channels), complex
        ``S(j / m)`` for ``j = 0 .. m // 2``.
    """
    m = segment_length
    window = get_window("hann", m)
    window /= np.sqrt(np.mean(window**2))
    hop = max(m // 2, 1)
    total, count = 0.0, 0
    for x in series:
        starts = np.arange(0, x.shape[1] - m + 1, hop)
        segments = x[:, starts[:, None] + np.arange(m)].transpose(1, 0, 2)
        coefficients = np.fft.rfft(segments * window, axis=2)
        total = total + np.einsum("sdf,sef->fde", coefficients, coefficients.conj())
        count += len(starts)
    spectra = total / (count * m)
    # A residual larger in some part of the series than in others would get
    # too much or too little power from the windows alone.
    mean_square = sum(np.sum(x**2, axis=1) for x in series) / sum(
        x.shape[1] for x in series
    )
    variance = _variance(spectra, m)
    level = np.zeros_like(mean_square)
    moving = variance > 0
    level[moving] = np.sqrt(mean_square[moving] / variance[moving])
    return spectra * level[:, None] * level[None, :]


def _variance(spectra, m):
    """Each channel's variance, the integral of its density over ``j / m``."""
    # Every frequency but 0 and (for even m) 1/2 stands for its mirror too.
    weights = np.full(spectra.shape[0], 2.0)
    weights[0] = 1.0
    if m % 2 == 0:
        weights[-1] = 1.0
    diagonal = np.einsum("fdd->fd", spectra).real
    return weights @ diagonal / m


def noise_factors(spectra, segment_length, n_timesteps):
    """Square roots of ``T S(k / T)``, one per frequency of a length-``T`` series.

    ``spectra`` is :func:`cross_spectra` with ``segment_length``. Returns
    ``(T // 2 + 1, D, D)`` complex factors ``F`` with ``F F^H = T S``, real at
    the frequencies whose coefficient is real.
    """
    m = segment_length
    grid = np.arange(spectra.shape[0]) / m
    wanted = np.arange(n_timesteps // 2 + 1) / n_timesteps
    flat = spectra.reshape(len(grid), -1)
    interpolated = np.stack(
        [
            np.interp(wanted, grid, flat[:, i].real)
            + 1j * np.interp(wanted, grid, flat[:, i].imag)
            for i in range(flat.shape[1])
        ],
        axis=1,
    ).reshape(len(wanted), *spectra.shape[1:])
    real = np.zeros(len(wanted), dtype=bool)
    real[0] = True
    if n_timesteps % 2 == 0:
        real[-1] = True
    interpolated = 0.5 * (interpolated + interpolated.conj().transpose(0, 2, 1))
    factors = psd_factor(n_timesteps * interpolated)
    # Real matrices get real factors (eigh may give complex eigenvectors).
    factors[real] = psd_factor(n_timesteps * interpolated[real].real)
    return factors


def draw_noise(factors, n_samples, n_timesteps, rng):
    """``n_samples`` series ``(n_samples, D, T)`` of noise with the factors' spectra.

    ``factors`` is :func:`noise_factors` for ``n_timesteps``; ``rng`` a
    :class:`numpy.random.RandomState`.
    """
    n_frequencies, n_channels, _ = factors.shape
    shape = (n_samples, n_frequencies, n_channels)
    white = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) / np.sqrt(2)
    # The coefficients that must be real get a real unit variance.
    white[:, 0] = rng.standard_normal((n_samples, n_channels))
    if n_timesteps % 2 == 0:
        white[:, -1] = rng.standard_normal((n_samples, n_channels))
    coefficients = np.einsum("fde,nfe->ndf", factors, white)
    return np.fft.irfft(coefficients, n=n_timesteps, axis=2)
