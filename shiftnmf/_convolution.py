"""Temporal convolutions and correlations of the model, computed directly.

The reconstruction (eq. 2) is the linear convolution truncated to the first
``T`` steps, ``R[n, d, t] = sum_k sum_s H[n, k, s] W[k, d, t - s]``.

The primitives are short (``L`` = 32 against ``T`` ~ 200), so both directions
are done as one matrix product per block of samples against all ``D * L``
lags of the primitives, which runs at BLAS speed. Codes are laid out
*component-major* here, ``(n_components, n_samples, n_timesteps)``: a block of
samples is then a ``(K, b * T)`` matrix without any copy. Residuals and
trajectories keep the public ``(n_samples, n_channels, n_timesteps)`` layout.

Once the codes are sparse (a few events per sample), the reconstruction and
the primitives' gradient are computed from the events alone
(:func:`find_events`).
"""

from typing import NamedTuple

import numpy as np
from numpy.lib.stride_tricks import as_strided, sliding_window_view

# Working memory per block of samples (the im2col matrix of the residual and
# the lagged products of the codes): small enough to stay in the CPU cache.
_BLOCK_BYTES = 4 * 2**20

# Below this fraction of non-zero codes the event-wise kernels are cheaper: an
# event costs about 100 times more than a code entry in the dense products
# (measured at K = 20, L = 32, N = 2858 with benchmarks/bench_kernels.py).
_SPARSE_DENSITY = 0.01


def block_rows(n_channels, atom_length, n_timesteps, itemsize):
    """Samples per block so that one block's lagged arrays fit ``_BLOCK_BYTES``."""
    per_sample = n_channels * atom_length * (n_timesteps + atom_length) * itemsize
    return max(1, _BLOCK_BYTES // per_sample)


def blocks(n_samples, rows):
    """Slices covering ``range(n_samples)`` in steps of ``rows``."""
    return [slice(a, min(a + rows, n_samples)) for a in range(0, n_samples, rows)]


def codes_major(H):
    """``(N, K, T)`` codes as a contiguous ``(K, N, T)`` array."""
    return np.ascontiguousarray(H.transpose(1, 0, 2))


def samples_major(Hk):
    """Inverse of :func:`codes_major`."""
    return np.ascontiguousarray(Hk.transpose(1, 0, 2))


class Events(NamedTuple):
    """The non-zero codes of a ``(K, N, T)`` array, in its flat order."""

    k: np.ndarray
    n: np.ndarray
    t: np.ndarray
    value: np.ndarray


def find_events(Hk):
    """The :class:`Events` of codes ``Hk``, or None if they are too dense to pay."""
    mask = Hk != 0
    if np.count_nonzero(mask) > _SPARSE_DENSITY * mask.size:
        return None
    flat = np.flatnonzero(mask)
    k, rest = np.divmod(flat, Hk.shape[1] * Hk.shape[2])
    n, t = np.divmod(rest, Hk.shape[2])
    return Events(k, n, t, Hk.reshape(-1)[flat])


def _event_index(events, n_channels, atom_length, n_timesteps):
    """Flat indices into ``(N, D, T + L - 1)`` of the ``D * L`` steps of each event."""
    stride = n_timesteps + atom_length - 1
    lags = np.arange(n_channels)[:, None] * stride + np.arange(atom_length)
    return (events.n * (n_channels * stride) + events.t)[:, None] + lags.ravel()


def _padded(E, atom_length):
    """``E`` followed by ``L - 1`` zero steps, so every lag window is in bounds."""
    N, D, T = E.shape
    out = np.zeros((N, D, T + atom_length - 1), dtype=E.dtype)
    out[:, :, :T] = E
    return out


def _windows(E, atom_length):
    """im2col ``(D * L, N * T)`` of ``E``: ``[(d, l), (n, t)]`` is ``E[n, d, t+l]``."""
    N, D, T = E.shape
    view = sliding_window_view(_padded(E, atom_length), T, axis=2)  # (N, D, L, T)
    return np.ascontiguousarray(view.transpose(1, 2, 0, 3)).reshape(D * atom_length, -1)


def correlate_atoms(E, W):
    """``G[k, n, t] = sum_d sum_l W[k, d, l] E[n, d, t + l]`` (``E`` is 0 past ``T``).

    The gradient of ``1/2 ||E||^2`` with respect to the codes when ``E = R - V``.

    Parameters
    ----------
    E : ndarray of shape (n_samples, n_channels, n_timesteps)
    W : ndarray of shape (n_components, n_channels, atom_length)

    Returns
    -------
    G : ndarray of shape (n_components, n_samples, n_timesteps)
    """
    N, D, T = E.shape
    K, _, L = W.shape
    G = np.empty((K, N * T), dtype=E.dtype)
    W_rows = W.reshape(K, D * L).astype(E.dtype, copy=False)
    for rows in blocks(N, block_rows(D, L, T, E.itemsize)):
        cols = slice(rows.start * T, rows.stop * T)
        np.matmul(W_rows, _windows(E[rows], L), out=G[:, cols])
    G = G.reshape(K, N, T)
    return G


def convolve(Hk, W, events):
    """Reconstruction ``R`` of shape ``(N, D, T)`` from codes ``Hk`` ``(K, N, T)``.

    ``events`` is ``find_events(Hk)``, passed in because callers reuse it.
    """
    K, N, T = Hk.shape
    _, D, L = W.shape
    W = W.astype(Hk.dtype, copy=False)
    if events is not None:
        return convolve_events(events, W, N, T)
    R = np.empty((N, D, T), dtype=Hk.dtype)
    W_cols = np.ascontiguousarray(W.transpose(1, 2, 0)).reshape(D * L, K)
    for rows in blocks(N, block_rows(D, L, T, Hk.itemsize)):
        block = Hk[:, rows]
        b = block.shape[1]
        # With L - 1 zero steps before every sample, lagged[(d, l), n, L-1+s] =
        # sum_k W[k, d, l] H[k, n, s] is zero for s < 0, so R[n, d, t] = sum_l
        # lagged[(d, l), n, L-1+t-l] is a sum along a strided diagonal view.
        padded = np.empty((K, b, T + L - 1), dtype=Hk.dtype)
        padded[:, :, : L - 1] = 0
        padded[:, :, L - 1 :] = block
        lagged = W_cols @ padded.reshape(K, -1)
        lagged = lagged.reshape(D * L, b, T + L - 1)
        s_dl, s_n, s_t = lagged.strides
        diagonal = as_strided(
            lagged[:, :, L - 1 :],
            shape=(b, D, L, T),
            strides=(s_n, L * s_dl, s_dl - s_t, s_t),
            writeable=False,
        )
        np.sum(diagonal, axis=2, out=R[rows])
    return R


def convolve_events(events, W, n_samples, n_timesteps):
    """Reconstruction ``(N, D, T)`` from :class:`Events` alone.

    Where the events are too many for the event-wise kernel, they are laid out
    as dense codes for :func:`convolve` instead.
    """
    K, D, L = W.shape
    if events.k.size > _SPARSE_DENSITY * K * n_samples * n_timesteps:
        Hk = np.zeros((K, n_samples, n_timesteps), dtype=events.value.dtype)
        Hk[events.k, events.n, events.t] = events.value
        return convolve(Hk, W, None)
    index = _event_index(events, D, L, n_timesteps)
    values = events.value[:, None] * W.reshape(K, D * L)[events.k]
    stride = n_timesteps + L - 1
    R = np.bincount(index.ravel(), values.ravel(), minlength=n_samples * D * stride)
    R = R.reshape(n_samples, D, stride)[:, :, :n_timesteps]
    return R.astype(events.value.dtype)


def correlate_codes(Hk, E, atom_length, events):
    """``G[k, d, l] = sum_n sum_t H[k, n, t] E[n, d, t + l]`` of shape ``(K, D, L)``.

    The gradient of ``1/2 ||E||^2`` with respect to the primitives when
    ``E = R - V``; ``events`` is ``find_events(Hk)``.
    """
    K, N, T = Hk.shape
    D, L = E.shape[1], atom_length
    dtype = np.result_type(Hk, E)
    if events is not None:
        index = _event_index(events, D, L, T)
        windows = _padded(E, L).reshape(-1)[index]  # (n_events, D * L)
        weights = np.zeros((K, events.k.size), dtype=dtype)
        weights[events.k, np.arange(events.k.size)] = events.value
        return (weights @ windows).reshape(K, D, L)
    G = np.zeros((K, D * L), dtype=dtype)
    for rows in blocks(N, block_rows(D, L, T, E.itemsize)):
        G += Hk[:, rows].reshape(K, -1) @ _windows(E[rows], L).T
    return G.reshape(K, D, L)


def reconstruct(H, W):
    """Trajectories ``(N, D, T)`` generated by codes ``H`` and primitives ``W`` (eq. 2).

    Parameters
    ----------
    H : ndarray of shape (n_samples, n_components, n_timesteps)
    W : ndarray of shape (n_components, n_channels, atom_length)

    Returns
    -------
    R : ndarray of shape (n_samples, n_channels, n_timesteps)
    """
    Hk = codes_major(H)
    return convolve(Hk, W, find_events(Hk))
