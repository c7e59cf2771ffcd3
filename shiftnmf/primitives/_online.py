"""Online (mini-batch) learning of the primitives from running statistics.

With the codes ``H`` fixed, the data term of the objective is a quadratic in the
primitives. Over all samples seen so far it is set by two statistics of the
codes, whatever the number of samples (Mairal et al., 2010, for ordinary
dictionaries; here for shifted primitives):

``1/2 ||V - R||^2 = 1/2 sum_d W_d^T C W_d - sum_d B_d^T W_d + 1/2 ||V||^2``,

with ``W_d`` the ``(K * L,)`` vector of channel ``d`` of all primitives,

- ``C[k, l, k', l'] = sum_n sum_{s + l = s' + l' < T} H[n, k, s] H[n, k', s']``,
  the codes' Gram matrix at every pair of lags, ``(K, L, K, L)``;
- ``B[k, d, l] = sum_n sum_{s + l < T} H[n, k, s] V[n, d, s + l]``, the codes'
  correlation with the data, ``(K, D, L)``.

The end-point part of the pen-space data term
(:mod:`shiftnmf.primitives._pen_term`) is a quadratic of the same form: the
reconstructed end point of channel ``d`` is ``sum_{k, l} W[k, d, l] A[n, k,
l]`` with ``A[n, k, l] = sum_{s + l < T} H[n, k, s]``, so it adds ``end
A_n A_n^T`` to ``C`` and ``end S[n, d] A_n`` to ``B`` (``S`` the data's end
point). The pen path's part couples events at any distance and has no such
summary.

:class:`OnlineStats` keeps their running averages; each batch's share is
weighted as in scikit-learn's ``MiniBatchDictionaryLearning`` (Mairal's
``theta`` rule), so that the codes found with the early, poorer primitives
count less as the stream goes on. :func:`surrogate_step` then minimises this
surrogate over unit-norm primitives with the solver's primitive step (a
tangent gradient step, renormalisation and Armijo backtracking), repeated
until it settles: it costs ``O((K L)^2 D)`` per step, independent of the
number of samples.

One batch is one call of ``partial_fit``: :func:`batch_stats` encodes it and
summarises it, and :func:`learn_batch` re-seeds, forgets, folds it in and
moves the primitives.
"""

from dataclasses import dataclass
from functools import partial

import numba
import numpy as np

from . import _encoding
from ._convolution import (
    codes_major,
    correlate_codes,
    event_samples,
    find_events,
    residual,
)
from ._solver import largest_windows, reseed, sphere_step, tangent


@numba.njit(nogil=True, cache=True)
def _codes_gram(k, t, value, start, n_timesteps, G):
    """``G[k, l, k', l'] += h h'`` for each pair of events with ``s + l = s' + l'``.

    Only pairs less than ``L`` steps apart overlap; each sample's events are
    sorted by step so that the scan for partners stops at the first one out of
    reach. The reconstruction is cut at ``T``, so lags with ``s + l >= T`` add
    nothing.
    """
    L = G.shape[1]
    for n in range(start.size - 1):
        first, last = start[n], start[n + 1]
        order = first + np.argsort(t[first:last], kind="mergesort")
        for a in range(order.size):
            i = order[a]
            for b in range(a, order.size):
                j = order[b]
                delta = t[j] - t[i]  # >= 0
                if delta >= L:
                    break
                product = np.float64(value[i]) * np.float64(value[j])
                # Event j at lag l' overlaps event i at lag l = l' + delta.
                for lag_j in range(min(L - delta, n_timesteps - t[j])):
                    lag_i = lag_j + delta
                    G[k[i], lag_i, k[j], lag_j] += product
                    if b != a:
                        G[k[j], lag_j, k[i], lag_i] += product


def _end_point_codes(events, n_components, atom_length, n_timesteps):
    """``A[n, k, l] = sum_{s + l < T} H[n, k, s]`` ``(N, K, L)``, float64.

    Each event adds its value at the lags its primitive keeps within the
    series, ``l < min(L, T - s)``: a reverse running sum of the values put at
    the last such lag.
    """
    A = np.zeros((events.start.size - 1, n_components, atom_length))
    last = np.minimum(atom_length, n_timesteps - events.t) - 1
    np.add.at(A, (event_samples(events), events.k, last), events.value)
    return np.cumsum(A[:, :, ::-1], axis=2)[:, :, ::-1]


def codes_gram(events, n_components, atom_length, n_timesteps):
    """The statistic ``C`` ``(K, L, K, L)`` of the codes given by their events."""
    G = np.zeros((n_components, atom_length, n_components, atom_length))
    _codes_gram(events.k, events.t, events.value, events.start, n_timesteps, G)
    return G


@dataclass
class BatchStats:
    """What one batch, or any part of one, contributes to the online state.

    Sums over its samples: the statistics ``gram`` ``C`` ``(K, L, K, L)`` and
    ``cross`` ``B`` ``(K, D, L)`` (float64), ``energy`` ``1/2 ||V||^2`` and
    ``counts`` ``(K,)``, the events of each primitive; and, to re-seed the
    primitives without events, the ``K`` largest residual windows
    (:func:`~shiftnmf.primitives._solver.largest_windows`). Parts of a batch
    :meth:`combine` into the statistics of the whole, which is how the chunks of
    a dask array are learnt from where they lie.
    """

    n_samples: int
    gram: np.ndarray
    cross: np.ndarray
    energy: float
    counts: np.ndarray
    window_energy: np.ndarray
    windows: np.ndarray

    @classmethod
    def of(cls, V, events, W, end_weight=0.0):
        """The statistics of trajectories ``V`` ``(N, D, T)`` with codes ``events``.

        ``end_weight`` weighs the end point's residual in the data term.
        """
        K, _, L = W.shape
        energy, windows = largest_windows(residual(V, events, W), L, K)
        gram = codes_gram(events, K, L, V.shape[2])
        cross = correlate_codes(events, V, K, L).astype(np.float64)
        data = 0.5 * float(np.einsum("ndt,ndt->", V, V, dtype=np.float64))
        if end_weight:
            A = _end_point_codes(events, K, L, V.shape[2])
            S = V.sum(axis=2, dtype=np.float64)
            gram += end_weight * np.einsum("nkl,nmj->klmj", A, A)
            cross += end_weight * np.einsum("nd,nkl->kdl", S, A)
            data += 0.5 * end_weight * float(np.sum(S * S))
        return cls(
            n_samples=V.shape[0],
            gram=gram,
            cross=cross,
            energy=data,
            counts=np.bincount(events.k, minlength=K),
            window_energy=energy,
            windows=windows,
        )

    @classmethod
    def combine(cls, parts):
        """The statistics of the samples of all ``parts``, in their order."""
        energy = np.concatenate([part.window_energy for part in parts])
        # A stable sort of the parts' candidates in order keeps the samples'
        # order among equal energies, as one batch would.
        best = np.argsort(-energy, kind="stable")[: parts[0].counts.size]
        return cls(
            n_samples=sum(part.n_samples for part in parts),
            gram=sum(part.gram for part in parts),
            cross=sum(part.cross for part in parts),
            energy=sum(part.energy for part in parts),
            counts=sum(part.counts for part in parts),
            window_energy=energy[best],
            windows=np.concatenate([part.windows for part in parts])[best],
        )


@dataclass
class OnlineStats:
    """Weighted averages of the statistics of the codes of all batches seen.

    ``gram`` is ``C`` ``(K, L, K, L)``, ``cross`` is ``B`` ``(K, D, L)`` and
    ``energy`` the average of ``1/2 ||V_n||^2``; all are per sample and float64.
    ``weight`` is the total weight of the batches, ``n_steps`` their number.
    """

    gram: np.ndarray
    cross: np.ndarray
    energy: float
    weight: float
    n_steps: int

    @classmethod
    def empty(cls, n_components, n_channels, atom_length):
        K, D, L = n_components, n_channels, atom_length
        return cls(np.zeros((K, L, K, L)), np.zeros((K, D, L)), 0.0, 0.0, 0)

    def update(self, batch):
        """Fold in the :class:`BatchStats` of one batch, in place.

        The rule of ``MiniBatchDictionaryLearning``: the past is scaled by
        ``beta`` and the batch added with weight 1, where ``theta`` grows like
        the number of samples seen, then more slowly, so that old batches fade.
        Dividing by the total weight keeps the statistics per-sample averages
        (the minimiser does not change).
        """
        n = batch.n_samples
        if self.n_steps < n - 1:
            theta = (self.n_steps + 1) * n
        else:
            theta = n**2 + self.n_steps + 1 - n
        beta = (theta + 1 - n) / (theta + 1)
        past = beta * self.weight
        self.weight = past + 1.0
        self.gram = (past * self.gram + batch.gram / n) / self.weight
        self.cross = (past * self.cross + batch.cross / n) / self.weight
        self.energy = (past * self.energy + batch.energy / n) / self.weight
        self.n_steps += 1

    def forget(self, components):
        """Drop what the statistics hold of the primitives ``components``."""
        self.gram[components] = 0
        self.gram[:, :, components] = 0
        self.cross[components] = 0

    def surrogate(self, W):
        """The averaged data term ``1/2 ||V - R||^2`` per sample at primitives ``W``."""
        return _surrogate(self, W)[0]


def _surrogate(stats, W):
    """Value and gradient ``(K, D, L)`` of the surrogate at ``W``."""
    K, D, L = W.shape
    C = stats.gram.reshape(K * L, K * L)
    Wm = W.transpose(0, 2, 1).reshape(K * L, D).astype(np.float64)
    CW = C @ Wm
    B = stats.cross.transpose(0, 2, 1).reshape(K * L, D)
    value = 0.5 * float(np.sum(Wm * CW)) - float(np.sum(B * Wm)) + stats.energy
    gradient = (CW - B).reshape(K, L, D).transpose(0, 2, 1)
    return value, gradient


def surrogate_step(stats, W, *, max_iter=50, tol=1e-6):
    """Unit-norm primitives that lower the surrogate of ``stats``, from ``W``.

    Gradient steps along the sphere (the radial part of the gradient removed,
    then renormalised), each halved until the Armijo condition holds, until a
    step lowers the surrogate by less than ``tol`` times its value or
    ``max_iter`` steps. The first step size is the inverse of a bound on the
    surrogate's largest curvature, the largest absolute row sum of ``C``
    (Gershgorin's; an SVD would cost more than all the steps).

    Returns the primitives (of ``W``'s dtype) and the number of steps taken.
    """
    K, _, L = W.shape
    curvature = float(np.abs(stats.gram.reshape(K * L, K * L)).sum(axis=1).max())
    if curvature == 0.0:
        return W, 0
    mu = 1.0 / curvature
    dtype = W.dtype
    W = W.astype(np.float64)
    f, G = _surrogate(stats, W)
    n_iter = 0
    while n_iter < max_iter:
        step = sphere_step(W, tangent(G, W), mu, f, partial(_surrogate, stats))
        if step.W is None:
            break  # no step lowers the surrogate: W is a minimiser to rounding
        n_iter += 1
        decrease = f - step.f
        W, f, G, mu = step.W, step.f, step.extra, step.mu
        if decrease <= tol * abs(f):
            break
    return W.astype(dtype, copy=False), n_iter


def batch_stats(X3, W, terms, **options):
    """The :class:`BatchStats` of trajectories ``X3`` encoded with primitives ``W``.

    The batch is encoded as :func:`~shiftnmf.primitives._encoding.encode`
    does with ``terms`` and ``options`` (its keywords but ``debias``), without
    debiasing, as the fit's codes are; ``terms`` give the end point's weight.
    """
    if terms.data_ends(X3) is not None:
        raise NotImplementedError(
            "partial_fit does not support boundary='open_end' for samples that end "
            "before the others (zero padding, or a list of series of different "
            "lengths): its running summary of the codes' products cuts every "
            "sample at the end of the array. Use fit, or series of one length."
        )
    H = _encoding.encode(X3, W, terms, debias=False, **options)
    return BatchStats.of(X3, find_events(codes_major(H)), W, terms.end_weight)


def learn_batch(stats, batch, W, *, reseed_dead):
    """Learn from one batch: the new primitives and how many were re-seeded.

    With ``reseed_dead``, the primitives of ``W`` without events in ``batch``
    (:class:`BatchStats`) are re-seeded from its largest residual windows and
    their statistics forgotten; the batch is then folded into ``stats``
    (:class:`OnlineStats`, in place) and the primitives moved to lower their
    surrogate (:func:`surrogate_step`).
    """
    dead = batch.counts == 0
    n_reseeded = 0
    if reseed_dead and dead.any():
        W = reseed(W, batch.windows, dead)
        stats.forget(dead)
        n_reseeded = int(dead.sum())
    stats.update(batch)
    return surrogate_step(stats, W)[0], n_reseeded
