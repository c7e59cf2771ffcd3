"""Temporal convolutions and correlations of the model, computed directly.

The reconstruction (eq. 2) is the linear convolution truncated to the first
``T`` steps, ``R[n, d, t] = sum_k sum_s H[n, k, s] W[k, d, t - s]``.

The primitives are short (``L`` = 32 against ``T`` ~ 200) and the codes sparse,
so no FFT is used:

- the correlation of a residual with the primitives (the codes' gradient) is
  a matrix product of the residual's windows with the primitives; the
  solver's step forms only the windows it needs (:mod:`shiftnmf.primitives._code_step`);
- the reconstruction and the primitives' gradient are spread from, or
  gathered at, the non-zero codes (:func:`find_events`) by compiled loops that
  cost ``D * L`` per event. Even at the density of the first iterations (a
  quarter of the codes non-zero) this is as fast as a dense product; only
  the initial noise codes, all non-zero, cost more (``bench_kernels.py``).

Codes are laid out *component-major* here, ``(n_components, n_samples,
n_timesteps)``: a block of samples is then a ``(K, b * T)`` matrix without any
copy. Residuals and trajectories keep the public ``(n_samples, n_channels,
n_timesteps)`` layout.
"""

from typing import NamedTuple

import numba
import numpy as np

from ._threads import for_each, shares

# Working memory per block of samples of the code step, sized by the lagged
# windows of the residual that a block could gather at most. Blocks are the
# unit of work shared by the threads.
_BLOCK_BYTES = 4 * 2**20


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


class Events(NamedTuple):
    """The non-zero codes of a ``(K, N, T)`` array, sample by sample.

    Sample-major order keeps the kernels that spread or gather them in one
    sample's part of the residual at a time, which stays in cache. Sample
    ``n``'s events are ``start[n]:start[n+1]``, in no particular order (the
    sample of each is not stored: :func:`event_samples` gives them).
    """

    k: np.ndarray
    t: np.ndarray
    value: np.ndarray
    start: np.ndarray


def event_samples(events):
    """The sample of every event."""
    counts = np.diff(events.start)
    return np.repeat(np.arange(counts.size), counts)


def dense_codes(events, n_components, n_timesteps):
    """The ``(N, K, T)`` codes whose non-zero entries are ``events``."""
    n_samples = events.start.size - 1
    H = np.zeros((n_samples, n_components, n_timesteps), dtype=events.value.dtype)
    H[event_samples(events), events.k, events.t] = events.value
    return H


def take_events(events, samples):
    """The :class:`Events` of the samples ``samples`` (index array), renumbered."""
    counts = events.start[samples + 1] - events.start[samples]
    start = np.zeros(samples.size + 1, dtype=np.int64)
    np.cumsum(counts, out=start[1:])
    # Positions of the kept events: each sample's run start[n]:start[n + 1].
    offsets = np.repeat(events.start[samples] - start[:-1], counts)
    index = np.arange(start[-1]) + offsets
    return Events(events.k[index], events.t[index], events.value[index], start)


def slice_events(events, samples):
    """The :class:`Events` of the samples of the slice ``samples``, renumbered."""
    first, stop, _ = samples.indices(events.start.size - 1)
    a, b = events.start[first], events.start[stop]
    return Events(
        events.k[a:b], events.t[a:b], events.value[a:b],
        events.start[first : stop + 1] - a,
    )  # fmt: skip


def join_events(parts):
    """The :class:`Events` of the samples of ``parts``, one after the other."""
    ends = np.cumsum([0] + [part.start[-1] for part in parts[:-1]])
    return Events(
        *(np.concatenate([part[i] for part in parts]) for i in range(3)),
        np.concatenate(
            [parts[0].start[:1]]
            + [part.start[1:] + end for part, end in zip(parts, ends, strict=True)]
        ),
    )


def find_events(Hk):
    """The :class:`Events` (non-zero entries) of codes ``Hk`` ``(K, N, T)``."""
    return Events(*_find_events(Hk))


@numba.njit(nogil=True, cache=True)
def _find_events(Hk):
    K, N, T = Hk.shape
    offsets = np.zeros(N + 1, np.int64)
    for n in range(N):
        count = 0
        for k in range(K):
            for t in range(T):
                count += Hk[k, n, t] != 0
        offsets[n + 1] = offsets[n] + count
    # 32-bit indices: the events of the dense initial codes are the largest
    # arrays of a fit.
    ks = np.empty(offsets[N], np.int32)
    ts = np.empty(offsets[N], np.int32)
    values = np.empty(offsets[N], Hk.dtype)
    for n in range(N):
        i = offsets[n]
        for k in range(K):
            for t in range(T):
                value = Hk[k, n, t]
                if value != 0:
                    ks[i], ts[i], values[i] = k, t, value
                    i += 1
    return ks, ts, values, offsets


@numba.njit(nogil=True, cache=True)
def spread_sample(k, t, value, start, stop, W, out):
    """``out[:, t + l] += value * W[k, :, l]`` for the events ``start:stop``.

    The events are one sample's; ``out`` is ``(D, T + L)`` so that no window
    is cut. Zero values are skipped: the code step passes candidates that the
    projection set to zero.
    """
    D, L = W.shape[1], W.shape[2]
    for i in range(start, stop):
        v = value[i]
        if v == 0:
            continue
        for d in range(D):
            # 1-D contiguous slices: the loop over the lags then vectorises.
            window, primitive = out[d, t[i] : t[i] + L], W[k[i], d]
            for lag in range(L):
                window[lag] += v * primitive[lag]


def convolve(events, W, n_samples, n_timesteps):
    """Reconstruction ``R`` ``(N, D, T)`` from the :class:`Events` of codes."""
    shape = (n_samples, W.shape[1], n_timesteps)
    return residual(np.zeros(shape, dtype=events.value.dtype), events, W)


# Work (entries of the residual plus multiply-adds of the events) above which
# the residual and the primitives' gradient are shared among threads: below,
# handing a share to a second thread (some 50 microseconds) costs about what
# it saves (400 letters and their 4400 events: 0.096 ms on one thread, 0.106
# ms on two; 1422 letters: 0.32 ms and 0.23 ms).
_WORK_FOR_THREADS = 2**19


def _threads_for(events, E, atom_length, n_jobs):
    """``n_jobs``, or 1 where the work on ``events`` and ``E`` is too small."""
    work = E.size + events.k.size * E.shape[1] * atom_length
    return n_jobs if work > _WORK_FOR_THREADS else 1


def sample_ends(ends, n_samples, n_timesteps):
    """``ends`` ``(N,)`` int64, or every sample's end at ``n_timesteps`` for None."""
    if ends is None:
        return np.full(n_samples, n_timesteps, dtype=np.int64)
    return ends


def cut_at_ends(E, ends):
    """Zero ``E`` ``(N, ..., T)`` from each sample's step ``ends[n]`` on, in
    place (None: nothing), and return it."""
    if ends is not None:
        E *= np.arange(E.shape[-1]) < ends.reshape((-1,) + (1,) * (E.ndim - 1))
    return E


def residual(V, events, W, n_jobs=None, ends=None):
    """``R - V`` for the codes of ``events``, in one pass over memory.

    ``ends`` ``(N,)`` cuts each sample at its own end (the residual is zero
    from there on; None: at ``T``). ``n_jobs`` threads each take a share of
    the samples (the result is the same).
    """
    E = np.empty_like(V)
    W = W.astype(V.dtype, copy=False)
    ends = sample_ends(ends, V.shape[0], V.shape[2])

    def spread_share(part):
        first, stop = part
        _spread(
            events.k, events.t, events.value, events.start[first : stop + 1], W,
            V[first:stop], E[first:stop], ends[first:stop],
        )  # fmt: skip

    parts = shares(V.shape[0], _threads_for(events, V, W.shape[2], n_jobs))
    for_each(spread_share, parts, len(parts))
    return E


@numba.njit(nogil=True, cache=True)
def copy_into(out, source):
    """``out[d, t] = source[d, t]`` over ``out``'s ``(D, T)``.

    An assignment of one array to another would bring numba's check of their
    shapes, whose error message alone takes seconds to compile on a cold start.
    """
    for d in range(out.shape[0]):
        for t in range(out.shape[1]):
            out[d, t] = source[d, t]


@numba.njit(nogil=True, cache=True)
def sample_residual(k, t, value, start, stop, W, V_n, out, end):
    """``out = R_n - V_n`` from the events ``start:stop`` of one sample, cut
    at its step ``end`` (``T`` for none).

    ``V_n`` is ``(D, T)`` and ``out`` ``(D, T + L)`` (see :func:`spread_sample`):
    past ``T`` it holds the parts of the windows that run beyond the series.
    Between ``end`` and ``T`` it is zero: a sample cut at its own end
    (``boundary="open_end"``) has no data there, and what its primitives draw
    there is no error.
    """
    D, T = V_n.shape
    for d in range(D):
        for j in range(T):
            out[d, j] = -V_n[d, j]
        out[d, T:] = 0
    spread_sample(k, t, value, start, stop, W, out)
    for d in range(D):
        for j in range(end, T):
            out[d, j] = 0


@numba.njit(nogil=True, cache=True)
def _spread(k, t, value, start, W, V, R, ends):
    """``R[n] = R_n - V[n]`` for every sample, cut at ``ends[n]`` (see
    sample_residual)."""
    N, D, T = R.shape
    out = np.empty((D, T + W.shape[2]), R.dtype)
    for n in range(N):
        sample_residual(k, t, value, start[n], start[n + 1], W, V[n], out, ends[n])
        copy_into(R[n], out)


@numba.njit(nogil=True, cache=True)
def _gather(k, t, value, start, E, G):
    """``G[k, :, l] += value * E[n, :, t + l]`` for every event, cut at ``T``."""
    D, L, T = G.shape[1], G.shape[2], E.shape[2]
    for n in range(E.shape[0]):
        for i in range(start[n], start[n + 1]):
            v, first = value[i], t[i]
            span = min(L, T - first)
            for d in range(D):
                # 1-D contiguous slices, as in spread_sample.
                g, e = G[k[i], d, :span], E[n, d, first : first + span]
                for lag in range(span):
                    g[lag] += v * e[lag]


# The primitives' gradient is summed in this many parts of the samples, of
# about as many events each, whatever the number of threads: the threads
# share the parts, and the parts' sums are added in their order, so the
# result does not depend on n_jobs.
_GATHER_PARTS = 8


def correlate_codes(events, E, n_components, atom_length, n_jobs=None):
    """``G[k, d, l] = sum_n sum_t H[k, n, t] E[n, d, t + l]`` of shape ``(K, D, L)``.

    The gradient of ``1/2 ||E||^2`` with respect to the primitives when
    ``E = R - V``; the codes ``H`` are given by their :class:`Events`.
    ``n_jobs`` threads share its parts (the result is the same).
    """
    shape = (n_components, E.shape[1], atom_length)
    dtype = np.result_type(events.value, E)
    N = E.shape[0]
    cuts = np.searchsorted(
        events.start, events.start[-1] * np.arange(1, _GATHER_PARTS) / _GATHER_PARTS
    )
    bounds = np.unique(np.concatenate([[0], np.clip(cuts, 0, N), [N]]))
    parts = list(zip(bounds[:-1], bounds[1:], strict=True))
    G = np.zeros((len(parts), *shape), dtype=dtype)

    def gather_part(index):
        first, stop = parts[index]
        _gather(
            events.k, events.t, events.value, events.start[first : stop + 1],
            E[first:stop], G[index],
        )  # fmt: skip

    def gather_share(share):
        for index in range(*share):
            gather_part(index)

    work = shares(len(parts), _threads_for(events, E, atom_length, n_jobs))
    for_each(gather_share, work, len(work))
    total = G[0]
    for part in G[1:]:
        total += part
    return total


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
    # One layout for the compiled kernels, whatever the caller's arrays.
    W = np.ascontiguousarray(W, dtype=H.dtype)
    return convolve(find_events(codes_major(H)), W, H.shape[0], H.shape[2])
