"""The debiasing refit of given events' amplitudes with the plain data term.

Without the pen-space terms, refitting the amplitudes of a sample's events is
a non-negative least-squares problem in those few events, whose columns are
the events' primitives, shifted and cut off at the end of the array. It is
solved here by Lawson and Hanson's active-set method on the normal equations,
compiled, sample by sample: at about ten events per sample, building the
events' Gram matrix costs less than the columns themselves, and no Python runs
per sample. :func:`~shiftnmf.primitives._solver.exact_amplitudes` calls it.
"""

import numba
import numpy as np

from ._cholesky import factor_and_solve


@numba.njit(nogil=True, cache=True)
def _gram(V_n, W, k, t, count, G, r):
    """The Gram matrix ``G`` and the data's products ``r`` of the events ``(k, t)``."""
    D, T = V_n.shape
    L = W.shape[2]
    for i in range(count):
        s = 0.0
        for d in range(D):
            for lag in range(min(L, T - t[i])):
                s += W[k[i], d, lag] * V_n[d, t[i] + lag]
        r[i] = s
        for j in range(i + 1):
            lo, hi = max(t[i], t[j]), min(t[i] + L, t[j] + L, T)
            s = 0.0
            for d in range(D):
                for u in range(lo, hi):
                    s += W[k[i], d, u - t[i]] * W[k[j], d, u - t[j]]
            G[i, j] = s
            G[j, i] = s


@numba.njit(nogil=True, cache=True)
def plain_amplitudes(V, W, ks, ts, bounds, values):
    """Non-negative least-squares amplitudes of every sample's events.

    Sample ``n`` of ``V`` ``(N, D, T)`` has the events ``ks[bounds[n] :
    bounds[n + 1]]`` (primitives) at ``ts[...]`` (steps); their amplitudes go
    to ``values[...]``. Returns a boolean mask of the samples solved; a
    sample whose events' columns are linearly dependent is left to the
    caller.
    """
    N = V.shape[0]
    cap = 1
    for n in range(N):
        cap = max(cap, bounds[n + 1] - bounds[n])
    G, matrix = np.zeros((cap, cap)), np.zeros((cap, cap))
    r, x, z, rhs = np.zeros(cap), np.zeros(cap), np.zeros(cap), np.zeros(cap)
    passive = np.zeros(cap, np.int64)
    solved = np.ones(N, np.bool_)
    for n in range(N):
        lo, count = bounds[n], bounds[n + 1] - bounds[n]
        if count == 0:
            continue
        _gram(V[n], W, ks[lo:], ts[lo:], count, G, r)
        scale = 0.0
        for i in range(count):
            scale = max(scale, abs(r[i]))
            x[i] = 0.0
        tolerance = 1e-12 * max(scale, 1e-300)
        size = 0  # the passive set: passive[:size]
        for _ in range(3 * count):
            best, joining = tolerance, -1
            for i in range(count):
                if x[i] > 0.0:
                    continue
                w = r[i]
                for j in range(size):
                    w -= G[i, passive[j]] * x[passive[j]]
                if w > best:
                    best, joining = w, i
            if joining < 0:
                break
            passive[size] = joining
            size += 1
            while True:
                for a in range(size):
                    rhs[a] = r[passive[a]]
                    for b in range(a + 1):
                        matrix[a, b] = G[passive[a], passive[b]]
                if not factor_and_solve(matrix, size, rhs, z, 0):
                    solved[n] = False
                    break
                if passive[size - 1] == joining and z[size - 1] <= 0.0:
                    # Rounding: the code that joined would not turn positive.
                    size -= 1
                    joining = -1
                    break
                step = 1.0
                for a in range(size):
                    if z[a] <= 0.0:
                        xa = x[passive[a]]
                        step = min(step, xa / (xa - z[a]))
                kept = 0
                for a in range(size):
                    value = x[passive[a]] + step * (z[a] - x[passive[a]])
                    if z[a] <= 0.0 and value <= tolerance * 1e-3:
                        value = 0.0
                    x[passive[a]] = value
                    if value > 0.0:
                        passive[kept] = passive[a]
                        kept += 1
                size = kept
                if step == 1.0:
                    break
            if not solved[n] or joining < 0:
                break
        for i in range(count):
            values[lo + i] = x[i]
    return solved
