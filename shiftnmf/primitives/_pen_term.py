"""The pen-space part of the data term: the residual of the integrated velocities.

A letter is seen as its pen path, the running sum of its velocities, so a
small velocity residual that keeps one sign (a slow stroke left out) moves the
pen far. Beside ``1/2 ||E||^2`` (``E = R - V``, per sample ``(D, T)``) the data
term may weigh

- the pen's end point, ``end/2 sum_d (sum_t E[d, t])^2``: ``D`` linear
  functionals per sample, so it asks for few extra events;
- the whole pen path, ``path/2 sum_d sum_{t < T_n} (sum_{s <= t} E[d, s])^2``,
  over the sample's own ``T_n`` steps (its zero padding would repeat the end
  point's error).

Both are quadratic in ``E``: ``1/2 E^T (I + M) E`` with ``M = path C^T P C +
end 1 1^T`` (``C`` the running sum, ``P`` the sample's steps). The gradient of
the data term in the codes or the primitives is therefore that of ``1/2
||E||^2`` with ``E`` replaced by the *effective residual* ``E + M E``, one
running sum forward and one back, and the curvature grows by at most the norm
of ``M``, ``path T^2 + end T``.
"""

from typing import NamedTuple

import numba
import numpy as np
from numba.core import types
from numba.extending import overload

from ._convolution import copy_into


class DataTerm(NamedTuple):
    """The pen-space weights and each sample's length (for the path part)."""

    path: float
    end: float
    lengths: np.ndarray  # (N,) int64, steps of each sample's own data


@numba.njit(nogil=True, cache=True)
def sample_pen_value(E, length, path, end):
    """The pen-space part of the data term of one sample's residual ``E`` ``(D, T)``."""
    total = 0.0
    for d in range(E.shape[0]):
        running, squares = 0.0, 0.0
        for t in range(E.shape[1]):
            running += np.float64(E[d, t])
            if t < length:
                squares += running * running
        total += path * squares + end * running * running
    return 0.5 * total


@numba.njit(nogil=True, cache=True)
def sample_effective_residual(E, length, path, end, P):
    """Turn ``E`` ``(D, >= T)`` into ``E + M E`` over its first ``T = P.size`` steps.

    ``P`` ``(T,)`` is scratch. Returns the pen-space value at the given ``E``.
    """
    T = P.size
    total = 0.0
    for d in range(E.shape[0]):
        running, squares = 0.0, 0.0
        for t in range(T):
            running += np.float64(E[d, t])
            P[t] = running
            if t < length:
                squares += running * running
        total += path * squares + end * running * running
        back = 0.0  # sum over s >= t (s < length) of the running sums
        for t in range(T - 1, -1, -1):
            if t < length:
                back += P[t]
            E[d, t] += path * back + end * running
    return 0.5 * total


# The code step takes ``term=None`` when the data term has no pen-space part:
# numba then compiles it without the pen-space code, chosen by type below,
# which cut seconds from a first fit's compilation (see doc/performance.rst).


def sample_pen_term(term, E, n):
    """:func:`sample_pen_value` of sample ``n``'s ``E``, or 0 when ``term`` is None."""
    if term is None:
        return 0.0
    return sample_pen_value(E, term.lengths[n], term.path, term.end)


def sample_effective_term(term, E, n, P):
    """:func:`sample_effective_residual` of sample ``n``, or 0 when ``term`` is None."""
    if term is None:
        return 0.0
    return sample_effective_residual(E, term.lengths[n], term.path, term.end, P)


@overload(sample_pen_term)
def _sample_pen_term(term, E, n):
    if isinstance(term, types.NoneType):
        return lambda term, E, n: 0.0
    return lambda term, E, n: sample_pen_value(E, term.lengths[n], term.path, term.end)


@overload(sample_effective_term)
def _sample_effective_term(term, E, n, P):
    if isinstance(term, types.NoneType):
        return lambda term, E, n, P: 0.0

    def effective(term, E, n, P):
        return sample_effective_residual(E, term.lengths[n], term.path, term.end, P)

    return effective


@numba.njit(nogil=True, cache=True)
def _effective_residuals(E, lengths, path, end, out):
    P = np.empty(E.shape[2])
    total = np.empty(E.shape[0])
    for n in range(E.shape[0]):
        copy_into(out[n], E[n])
        total[n] = sample_effective_residual(out[n], lengths[n], path, end, P)
    return total


def pen_values(E, term):
    """The pen-space part of the data term of every sample of ``E`` ``(N, D, T)``."""
    out = np.empty_like(E)
    return _effective_residuals(E, term.lengths, term.path, term.end, out)


def effective_residual(E, term):
    """``E + M E`` for every sample of ``E`` ``(N, D, T)`` (``E`` itself if M = 0)."""
    if term.path == 0 and term.end == 0:
        return E
    out = np.empty_like(E)
    _effective_residuals(E, term.lengths, term.path, term.end, out)
    return out


def curvature_factor(path, end, n_timesteps):
    """Bound on the norm of ``I + M``: ``1 + path T^2 + end T``.

    ``||C^T P C|| <= ||C||_1 ||C||_inf = T^2`` and ``||1 1^T|| = T``.
    """
    return 1.0 + path * n_timesteps**2 + end * n_timesteps
