"""The compiled inner loop of the accelerated code step, one sample at a time.

Every sample of a block takes its projected-gradient step from the
extrapolated codes ``Y`` with its own backtracking, in one pass that stays in
the CPU cache:

- **Screening.** With unit-norm primitives, Cauchy-Schwarz bounds the data
  term's gradient, ``|G[k, t]| <= ||E_Y[:, t:t+L]||``. Where this window norm
  is below the penalties' gradient ``alpha + 2 competition (z * s)[t]``, no
  zero code at ``t`` can turn positive, so the gradient there is not computed
  (:func:`screen`; the step is exactly the unscreened one). Late in a fit the
  residual is small and most steps are screened out. The gradient at the
  kept steps is one small BLAS product of the gathered residual windows with
  the primitives.
- **Candidates.** Only the entries that can be non-zero after the step are
  visited: those where ``Y`` is non-zero and those where the gradient is
  negative (elsewhere ``max(Y - step * G, 0)`` is zero and contributes
  nothing).
- **Trials.** Each trial spreads its events into the residual (``D * L`` per
  event) and smooths the total activity in ``O(T)``, so it costs in
  proportion to its events, not to ``K * T``.

See :func:`shiftnmf._solver.momentum_codes_step` for the rule.
"""

import numba
import numpy as np

from ._competition import sample_penalty
from ._convolution import sample_residual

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


# Screening keeps a margin for the rounding of the gradient and of the
# primitives' unit norm, far above either in float32 and float64.
_SCREEN_MARGIN = 1e-4


@numba.njit(nogil=True, cache=True)
def screen(E_Y, threshold, atom_length, column):
    """The steps of one sample whose gradient is needed, numbered in ``column``.

    ``E_Y`` ``(D, T)`` is the sample's residual at ``Y`` and ``threshold``
    ``(T,)`` the penalties' gradient at a zero code. ``column[t]`` becomes the
    index of step ``t`` among the kept ones, or -1 where the window norm
    ``||E_Y[:, t:t+L]||`` is below the threshold. Returns the number kept.
    """
    D, T = E_Y.shape
    energy = 0.0  # ||E_Y[:, t:t+L]||^2, slid along t
    for t in range(min(T, atom_length)):
        for d in range(D):
            energy += np.float64(E_Y[d, t]) ** 2
    count = 0
    for t in range(T):
        if np.sqrt(max(energy, 0.0)) * (1 + _SCREEN_MARGIN) >= threshold[t]:
            column[t] = count
            count += 1
        else:
            column[t] = -1
        for d in range(D):
            energy -= np.float64(E_Y[d, t]) ** 2
            if t + atom_length < T:
                energy += np.float64(E_Y[d, t + atom_length]) ** 2
    return count


@numba.njit(nogil=True, cache=True, fastmath=_FAST_SUMS)
def code_step(
    V, current, previous, first, last, beta, W, W_cols, width, alpha,
    competition, step, support, last_start, max_backtracks, grow, slack, new,
    new_events,
):  # fmt: skip
    """Step the codes of the samples ``first : last``; ``new`` gets the result.

    ``current`` is ``(E, rec, pen, k, t, value, start)``: the residual ``E``
    ``(N, D, T)`` of all the codes now, their objective's terms and their
    events (see :class:`~shiftnmf._convolution.Events`); ``previous`` is
    ``(E, k, t, value, start)`` of the codes before, with the residual for the
    current primitives. ``Y = H + beta (H - H_prev)``, and ``W_cols`` holds
    the primitives as a contiguous ``(D * L, K)`` matrix. ``support`` is a
    ``(K, N, T)`` mask, or a ``(0, 0, 0)`` array for no constraint, and no
    code of sample ``n`` may become non-zero after ``last_start[n]``. ``step``
    is updated in place; ``new`` is ``(E, rec, pen, moved, restart)`` of all
    samples, filled here for the block, and ``new_events`` ``(k, t, value,
    count)`` receives the block's new events (``count`` per sample, at most
    ``K * T`` each, packed sample after sample). Codes exist only as events:
    a dense ``(K, N, T)`` array would cost a pass over memory, mostly zeros,
    at every step. Whole arrays and an offset, not views, are passed so that
    numba knows the rows to be contiguous.
    """
    E, rec, pen, cur_k, cur_t, cur_v, cur_start = current
    E_prev, prev_k, prev_t, prev_v, prev_start = previous
    E_new, rec_new, pen_new, moved, restart = new
    out_k, out_t, out_v, out_count = new_events
    K, T = W.shape[0], E.shape[2]
    b = last - first
    D, L = W.shape[1], W.shape[2]
    constrained = support.size > 0
    ks, ts = np.empty(K * T, np.int64), np.empty(K * T, np.int64)
    ys, gs = np.empty(K * T, E.dtype), np.empty(K * T)
    hs = np.empty(K * T, E.dtype)
    Y, Y_prev = np.zeros((K, T), E.dtype), np.zeros((K, T), E.dtype)
    flag = np.zeros((K, T), np.bool_)
    uk, ut = np.empty(K * T, np.int64), np.empty(K * T, np.int64)
    total, smoothed, threshold = np.empty(T), np.zeros(T), np.empty(T)
    column = np.empty(T, np.int64)
    windows = np.empty((T, D * L), E.dtype)
    # Residuals at Y and at the trial, with room for whole windows.
    E_Y, E1 = np.empty((D, T + L), E.dtype), np.empty((D, T + L), E.dtype)
    written = 0
    for i in range(b):
        n = first + i
        bn = beta[n]
        # Y on the union of the events of H and H_prev (``flag`` marks it),
        # then the penalties there and their gradient at a zero code.
        u = 0
        for e in range(cur_start[n], cur_start[n + 1]):
            k, t = cur_k[e], cur_t[e]
            Y[k, t], flag[k, t] = cur_v[e], True
            uk[u], ut[u] = k, t
            u += 1
        if bn != 0:
            for e in range(prev_start[n], prev_start[n + 1]):
                k, t = prev_k[e], prev_t[e]
                Y_prev[k, t] = prev_v[e]
                if not flag[k, t]:
                    flag[k, t] = True
                    uk[u], ut[u] = k, t
                    u += 1
            for j in range(u):
                k, t = uk[j], ut[j]
                Y[k, t] = Y[k, t] + bn * (Y[k, t] - Y_prev[k, t])
        total[:] = 0.0
        linear, square = 0.0, 0.0
        for j in range(u):
            y = Y[uk[j], ut[j]]
            total[ut[j]] += y
            linear += y
            square += y * y
        # The residual is linear in the codes, so its value at Y needs no
        # reconstruction.
        for d in range(D):
            for t in range(T):
                E_Y[d, t] = E[n, d, t] + bn * (E[n, d, t] - E_prev[n, d, t])
            for t in range(T, T + L):
                E_Y[d, t] = 0
        f_base = _half_square(E_Y[:, :T]) + sample_penalty(
            total, linear, square, width, alpha, competition, smoothed
        )
        for t in range(T):
            threshold[t] = alpha + 2 * competition * smoothed[t]

        # The data term's gradient at the kept steps: one small BLAS product.
        kept = screen(E_Y[:, :T], threshold, L, column)
        for t in range(T):
            c = column[t]
            if c >= 0:
                for d in range(D):
                    for lag in range(L):
                        windows[c, d * L + lag] = E_Y[d, t + lag]
        G = np.dot(windows[:kept], W_cols)  # (kept, K)

        # The candidates: first the entries of Y's events, then the zero
        # codes at the kept steps.
        count = 0
        for j in range(u):
            k, t = uk[j], ut[j]
            y = Y[k, t]
            c = column[t]
            if c >= 0:
                g = G[c, k]
            else:
                # A screened-out step with a non-zero code: its gradient.
                g = 0.0
                for d in range(D):
                    for lag in range(L):
                        g += W[k, d, lag] * E_Y[d, t + lag]
            g += threshold[t] - 2 * competition * y
            if y != 0 or g < 0:
                ks[count], ts[count], ys[count], gs[count] = k, t, y, g
                count += 1
        for t in range(min(T, last_start[n] + 1)):
            c = column[t]
            if c < 0:
                continue
            for k in range(K):
                if flag[k, t] or (constrained and not support[k, n, t]):
                    continue
                g = G[c, k] + threshold[t]
                if g < 0:
                    ks[count], ts[count], ys[count], gs[count] = k, t, 0.0, g
                    count += 1
        for j in range(u):  # the scratch is all zero again for the next sample
            k, t = uk[j], ut[j]
            Y[k, t], Y_prev[k, t], flag[k, t] = 0, 0, False

        accepted = False
        for attempt in range(max_backtracks + 1):
            eta = step[n]
            total[:] = 0.0
            linear, square, lin_model, quad_model = 0.0, 0.0, 0.0, 0.0
            for c in range(count):
                hs[c] = max(ys[c] - eta * gs[c], 0.0)
                h = hs[c]
                delta = h - ys[c]
                lin_model += gs[c] * delta
                quad_model += delta * delta
                total[ts[c]] += h
                linear += h
                square += h * h
            sample_residual(ks, ts, hs, 0, count, W, V[n], E1)
            rec1 = _half_square(E1[:, :T])
            pen1 = sample_penalty(
                total, linear, square, width, alpha, competition, smoothed
            )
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
            kept_events = 0
            for c in range(count):
                if hs[c] > 0:
                    out_k[written], out_t[written] = ks[c], ts[c]
                    out_v[written] = hs[c]
                    written += 1
                    kept_events += 1
            out_count[i] = kept_events
            E_new[n] = E1[:, :T]
            rec_new[n], pen_new[n] = rec1, pen1
        else:
            # A sample that gave up or would get worse keeps its codes, so F
            # cannot increase.
            for e in range(cur_start[n], cur_start[n + 1]):
                out_k[written], out_t[written] = cur_k[e], cur_t[e]
                out_v[written] = cur_v[e]
                written += 1
            out_count[i] = cur_start[n + 1] - cur_start[n]
            E_new[n] = E[n]
            rec_new[n], pen_new[n] = rec[n], pen[n]
