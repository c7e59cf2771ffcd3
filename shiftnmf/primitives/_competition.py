"""The local competition penalty between activations (eqs. 7-8 of the method).

``h(H) = sum_n sum_{k,t} H[n,k,t] sum_{k',t'} z(k,k',t-t') H[n,k',t']`` with a
triangular kernel ``z(k, k', dt) = (1 - |dt| / w) [|dt| < w]`` (eq. 8, with ``w``
twice the primitives' length by default) shared by all pairs of primitives,
except that the self term ``(k = k', dt = 0)`` is zero.

Because the kernel does not depend on ``(k, k')``, the inner sum is one
convolution of the activations summed over primitives, ``s = sum_k H[:, k]``:

``h_n = <s_n, z * s_n> - ||H_n||^2``  and
``dh/dH[n,k,t] = 2 ((z * s_n)[t] - H[n,k,t])``.

The kernel is a ramp on either side, so ``z * s_n`` costs ``O(T)`` per sample
from running sums (:func:`smooth`), however wide the kernel. Codes are
component-major, ``(K, N, T)``, as in :mod:`shiftnmf.primitives._convolution`. The
kernels are compiled by numba and release the GIL, so threads can share the
samples. The penalty as the solver sees it is
:class:`~shiftnmf.primitives._penalties.Competition`.
"""

import math

import numba
import numpy as np


@numba.njit(nogil=True, cache=True)
def kernel_reach(width):
    """The competition's reach: the largest ``|dt|`` at which ``z`` is non-zero.

    Codes further apart than this do not compete. Compiled, so that the
    kernels and Python share this one definition.
    """
    return max(0, int(math.ceil(width)) - 1)


@numba.njit(nogil=True, cache=True)
def kernel_at(lag, width):
    """``z(lag)``: the triangular kernel of ``width`` at one lag."""
    lag = abs(lag)
    return 1.0 - lag / width if lag < width else 0.0


def triangular_kernel(width):
    """Kernel values ``z(dt)`` for ``dt = -m, ..., m`` with ``m = kernel_reach``."""
    m = kernel_reach(width)
    return np.array([kernel_at(lag, width) for lag in range(-m, m + 1)])


@numba.njit(nogil=True, cache=True)
def smooth(total, width, out):
    """``out = z * total`` for one sample's total activity ``total`` ``(T,)``.

    With ``a = width`` and ``m = kernel_reach(width)``, ``z(dt) = (a -
    |dt|) / a`` for ``|dt| <= m``, so ``z * total`` is ``a`` times a moving sum
    minus a moving sum weighted by ``|dt|``: both come from running sums of
    ``total[j]`` and ``j * total[j]``, in ``O(T)`` whatever the width.
    """
    T = total.size
    a = width
    m = kernel_reach(a)
    plain = np.zeros(T + 1)  # plain[j] = sum(total[:j])
    ramp = np.zeros(T + 1)  # ramp[j] = sum(i * total[i] for i < j)
    for j in range(T):
        plain[j + 1] = plain[j] + total[j]
        ramp[j + 1] = ramp[j] + j * total[j]
    for t in range(T):
        lo, hi = max(0, t - m), min(T, t + m + 1)
        # sum over the window of |j - t| * total[j], right then left of t.
        right = (ramp[hi] - ramp[t + 1]) - t * (plain[hi] - plain[t + 1])
        left = t * (plain[t] - plain[lo]) - (ramp[t] - ramp[lo])
        out[t] = (a * (plain[hi] - plain[lo]) - right - left) / a


@numba.njit(nogil=True, cache=True)
def sample_totals(Hk, n, total):
    """Fill ``total`` with ``sum_k H[k, n]``; return ``sum(H_n)`` and ``||H_n||^2``."""
    total[:] = 0.0
    linear, square = 0.0, 0.0
    for k in range(Hk.shape[0]):
        for t in range(Hk.shape[2]):
            value = Hk[k, n, t]
            if value != 0:
                total[t] += value
                linear += value
                square += value * value
    return linear, square


@numba.njit(nogil=True, cache=True)
def competition_of_totals(total, square, width, smoothed):
    """``h_n`` of one sample from its total activity ``total`` ``(T,)`` and
    ``square = ||H_n||^2``; ``smoothed`` receives ``z * total``."""
    smooth(total, width, smoothed)
    return np.dot(total, smoothed) - square


@numba.njit(cache=True)
def events_competition(t, value, a, b, width, total, smoothed):
    """``h`` of the events ``a:b`` of one row (``total``, ``smoothed``: scratch).

    ``h = sum_{i != j} v_i v_j z(t_i - t_j)``: over pairs of events where they
    are few, by smoothing their total activity where they are many.
    """
    n = b - a
    if n * n <= 4 * total.size:
        h = 0.0
        m = kernel_reach(width)
        for i in range(a, b):
            for j in range(i + 1, b):
                lag = t[i] - t[j]
                if abs(lag) <= m:
                    h += value[i] * value[j] * kernel_at(lag, width)
        return 2.0 * h
    total[:] = 0.0
    square = 0.0
    for e in range(a, b):
        total[t[e]] += value[e]
        square += np.float64(value[e]) ** 2
    return competition_of_totals(total, square, width, smoothed)


@numba.njit(cache=True)
def edge_field(t, value, a, b, lo, width, scale, around, smoothed, field, at):
    """Add the competition field of a neighbour's events ``a:b`` near its edge.

    Its events at steps ``lo..lo+m`` (``m``: the competition's reach) are
    summed into the second half of ``around`` ``(2 m,)`` when ``lo`` is 0 (the
    tile after) and into the first half otherwise (the tile before); smoothed,
    they give the field at the tile's steps ``at..at+2m``.
    """
    m = around.size // 2
    around[:] = 0.0
    shift = m - lo if lo == 0 else -lo
    for e in range(a, b):
        if lo <= t[e] < lo + m:
            around[t[e] + shift] += value[e]
    smooth(around, width, smoothed)
    for i in range(max(0, -at), min(2 * m, field.size - at)):
        field[at + i] += scale * smoothed[i]
