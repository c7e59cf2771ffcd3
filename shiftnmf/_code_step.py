"""The compiled inner loop of the accelerated code step, one sample at a time.

Given the extrapolated codes ``Y`` and the data term's gradient there (one
dense matrix product, done by BLAS beforehand), every sample takes its
projected-gradient step with its own backtracking. Only the entries that can
be non-zero after the step are visited: those where ``Y`` is non-zero and
those where the gradient is negative (elsewhere ``max(Y - step * G, 0)`` is
zero and contributes nothing). Each trial spreads its events into the
residual (``D * L`` per event) and smooths the total activity from its
non-zero steps, so a trial costs in proportion to its events, not to
``K * T``. See :func:`shiftnmf._solver.momentum_codes_step` for the rule.
"""

import numba
import numpy as np

from ._competition import smooth
from ._convolution import spread_sample

# Sums may be reordered (and so vectorised); nothing else of IEEE arithmetic
# is relaxed, so NaN and infinities still propagate.
_FAST_SUMS = {"reassoc", "contract"}


@numba.njit(nogil=True, cache=True, fastmath=_FAST_SUMS)
def _half_square(E):
    """``1/2 ||E||^2`` of a ``(D, T)`` array, summed in float64."""
    total = 0.0
    for d in range(E.shape[0]):
        for t in range(E.shape[1]):
            total += np.float64(E[d, t]) ** 2
    return 0.5 * total


@numba.njit(nogil=True, cache=True, fastmath=_FAST_SUMS)
def code_step(
    V, current, previous, E_Y, G, first, beta, W, width, alpha, competition,
    step, support, max_backtracks, grow, slack, new,
):  # fmt: skip
    """Step the codes of the samples ``first : first + b``; ``new`` gets the result.

    ``current`` and ``previous`` are ``(H, E, rec, pen)`` of all the codes now
    and before (``H`` ``(K, N, T)``, ``E`` ``(N, D, T)``). ``E_Y`` ``(b, D, T)`` is
    the block's residual at ``Y = H + beta (H - H_prev)`` and ``G`` ``(K, b, T)``
    the data term's gradient there. ``support`` is a ``(K, N, T)`` mask, or a
    ``(0, 0, 0)`` array for no constraint. ``step`` is updated in place; ``new``
    is ``(H, E, rec, pen, moved, restart)`` of all samples, filled here for the
    block. Whole arrays and an offset, not views, are passed so that numba
    knows the rows to be contiguous and vectorises the passes over them.
    """
    H, E, rec, pen = current
    H_prev = previous[0]
    H_new, E_new, rec_new, pen_new, moved, restart = new
    K, _, T = H.shape
    b = G.shape[1]
    D, L = W.shape[1], W.shape[2]
    constrained = support.size > 0
    ks, ks_t = np.empty(K * T, np.int64), np.empty(K * T, np.int64)
    ts, ts_t = np.empty(K * T, np.int64), np.empty(K * T, np.int64)
    ys, ys_t = np.empty(K * T, H.dtype), np.empty(K * T, H.dtype)
    gs, gs_t = np.empty(K * T), np.empty(K * T)
    hs = np.empty(K * T, H.dtype)
    Y = np.empty((K, T), H.dtype)
    total, smoothed, threshold = np.empty(T), np.zeros(T), np.empty(T)
    per_step = np.empty(T + 1, np.int64)
    E1 = np.empty((D, T + L), E.dtype)  # the residual, with room for whole windows
    lagged = np.empty((D, L), E.dtype)
    for i in range(b):
        n = first + i
        bn = beta[n]
        # The penalties and their gradient at Y.
        total[:] = 0.0
        linear, square = 0.0, 0.0
        for k in range(K):
            for t in range(T):
                y = H[k, n, t] + bn * (H[k, n, t] - H_prev[k, n, t])
                Y[k, t] = y
                total[t] += y
                linear += y
                square += y * y
        f_base = _half_square(E_Y[i]) + alpha * linear
        if competition > 0:
            smooth(total, width, smoothed)
            f_base += competition * (np.dot(total, smoothed) - square)
        for t in range(T):
            threshold[t] = alpha + 2 * competition * smoothed[t]
        # The candidates, counted by step for a counting sort by step (the
        # order spread_sample wants) without a strided pass over the codes.
        per_step[:] = 0
        count = 0
        for k in range(K):
            for t in range(T):
                if constrained and not support[k, n, t]:
                    continue
                y = Y[k, t]
                g = G[k, i, t] + threshold[t] - 2 * competition * y
                if y != 0 or g < 0:
                    ks[count], ts[count], ys[count], gs[count] = k, t, y, g
                    per_step[t + 1] += 1
                    count += 1
        for t in range(T):
            per_step[t + 1] += per_step[t]
        for c in range(count):
            j = per_step[ts[c]]
            per_step[ts[c]] = j + 1
            ks_t[j], ts_t[j], ys_t[j], gs_t[j] = ks[c], ts[c], ys[c], gs[c]

        accepted = False
        for attempt in range(max_backtracks + 1):
            eta = step[n]
            total[:] = 0.0
            linear, square, lin_model, quad_model = 0.0, 0.0, 0.0, 0.0
            for c in range(count):
                hs[c] = max(ys_t[c] - eta * gs_t[c], 0.0)
                h = hs[c]
                delta = h - ys_t[c]
                lin_model += gs_t[c] * delta
                quad_model += delta * delta
                total[ts_t[c]] += h
                linear += h
                square += h * h
            for d in range(D):
                for t in range(T):
                    E1[d, t] = -V[n, d, t]
                for t in range(T, T + L):
                    E1[d, t] = 0
            spread_sample(ks_t, ts_t, hs, 0, count, W, lagged, E1)
            rec1 = _half_square(E1[:, :T])
            pen1 = alpha * linear
            if competition > 0:
                smooth(total, width, smoothed)
                pen1 += competition * (np.dot(total, smoothed) - square)
            model = f_base + lin_model + quad_model / (2 * eta)
            if rec1 + pen1 <= model + slack * abs(f_base):
                accepted = True
                if attempt == 0:
                    step[n] = eta * grow
                break
            step[n] = eta * 0.5

        moved[n] = accepted
        restart[n] = accepted and rec1 + pen1 > rec[n] + pen[n]
        if accepted and not restart[n]:
            for k in range(K):
                for t in range(T):
                    H_new[k, n, t] = 0
            for c in range(count):
                if hs[c] > 0:
                    H_new[ks_t[c], n, ts_t[c]] = hs[c]
            E_new[n] = E1[:, :T]
            rec_new[n], pen_new[n] = rec1, pen1
        else:
            # A sample that gave up or would get worse keeps its codes, so F
            # cannot increase.
            for k in range(K):
                for t in range(T):
                    H_new[k, n, t] = H[k, n, t]
            E_new[n] = E[n]
            rec_new[n], pen_new[n] = rec[n], pen[n]
