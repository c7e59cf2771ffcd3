"""The compiled inner loop of the accelerated code step, one sample at a time.

Every sample of a block takes its projected-gradient step from the
extrapolated codes ``Y`` with its own backtracking, in one pass that stays in
the CPU cache:

- **Screening.** With unit-norm primitives, Cauchy-Schwarz bounds the data
  term's gradient, ``|G[k, t]| <= ||E_Y[:, t:t+L]||``. Where this window norm
  is below the penalties' gradient at a zero code (the *threshold* of
  :mod:`shiftnmf.primitives._penalties`), no zero code at ``t`` can turn
  positive, so the gradient there is not computed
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

See :func:`shiftnmf.primitives._solver.momentum_codes_step` for the rule.
"""

from typing import NamedTuple

import numba
import numpy as np

from ._convolution import copy_into, sample_residual
from ._pen_term import sample_effective_term, sample_pen_term
from ._penalties import (
    FAST_SUMS,
    field_value,
    sample_value,
    self_curvature,
    zero_gradient,
)

# The helpers of code_step, with its floating-point rules, are inlined into it
# by numba: typed and optimised once, inside it, rather than each compiled on
# its own first, which cost seconds of a cold start (see doc/performance.rst).
_inlined = numba.njit(nogil=True, cache=True, fastmath=FAST_SUMS, inline="always")


class Search(NamedTuple):
    """The backtracking rule of every sample's step."""

    max_backtracks: int
    grow: float  # factor on a step accepted at the first try
    slack: float  # relative rounding allowance of the decrease condition


class Constraints(NamedTuple):
    """Where codes may be non-zero.

    ``support`` is a ``(K, N, T)`` mask, or a ``(0, 0, 0)`` array for none; no
    code of sample ``n`` may become non-zero after ``last_start[n]``. Sample
    ``n``'s residual is cut at its step ``end[n]`` (``T``: none; see
    :func:`~shiftnmf.primitives._convolution.sample_residual`).
    """

    support: np.ndarray
    last_start: np.ndarray
    end: np.ndarray


class Scratch(NamedTuple):
    """Working arrays of one block, reused sample after sample."""

    # (K T,) each candidate's primitive, step, value at Y, gradient (float64)
    # and value at the trial.
    ks: np.ndarray
    ts: np.ndarray
    ys: np.ndarray
    gs: np.ndarray
    hs: np.ndarray
    Y: np.ndarray  # (K, T) the extrapolated codes
    Y_prev: np.ndarray  # (K, T) the previous codes
    flag: np.ndarray  # (K, T) entries of the union of H's and H_prev's events
    # (K T,) the primitive and step of each entry of the union.
    uk: np.ndarray
    ut: np.ndarray
    total: np.ndarray  # (T,) sum over primitives of the codes (float64)
    smoothed: np.ndarray  # (T,) the competition kernel applied to ``total``
    threshold: np.ndarray  # (T,) the penalties' gradient at a zero code
    column: np.ndarray  # (T,) column of each kept step (-1: screened out)
    windows: np.ndarray  # (T, D L) residual windows of the kept steps
    # Residuals at Y and at the trial, with room for whole windows, (D, T + L).
    E_Y: np.ndarray
    E1: np.ndarray
    pen_path: np.ndarray  # (T,) the pen path of one channel


class Now(NamedTuple):
    """The codes of every sample now: residual, objective's terms and events.

    ``E`` ``(N, D, T)``; ``rec`` and ``pen`` float64 ``(N,)``; the events as in
    :class:`~shiftnmf.primitives._convolution.Events`.
    """

    E: np.ndarray
    rec: np.ndarray
    pen: np.ndarray
    k: np.ndarray
    t: np.ndarray
    value: np.ndarray
    start: np.ndarray


class Before(NamedTuple):
    """The codes before, with their residual for the current primitives."""

    E: np.ndarray
    k: np.ndarray
    t: np.ndarray
    value: np.ndarray
    start: np.ndarray


class Result(NamedTuple):
    """What the step writes for every sample of its block.

    ``E``, ``rec`` and ``pen`` of the new codes, whether the sample's codes
    ``moved`` (a step was accepted) and whether its momentum must ``restart``.
    """

    E: np.ndarray
    rec: np.ndarray
    pen: np.ndarray
    moved: np.ndarray
    restart: np.ndarray


class NewEvents(NamedTuple):
    """The block's new events, packed sample after sample (``count`` each)."""

    k: np.ndarray
    t: np.ndarray
    value: np.ndarray
    count: np.ndarray


@numba.njit(nogil=True, cache=True, fastmath=FAST_SUMS)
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


@_inlined
def _scratch(K, T, D, L, E):
    """The :class:`Scratch` of one block (codes and residuals of ``E``'s dtype)."""
    dtype = E.dtype
    return Scratch(
        np.empty(K * T, np.int32), np.empty(K * T, np.int32),
        np.empty(K * T, dtype), np.empty(K * T), np.empty(K * T, dtype),
        np.zeros((K, T), dtype), np.zeros((K, T), dtype), np.zeros((K, T), np.bool_),
        np.empty(K * T, np.int64), np.empty(K * T, np.int64),
        np.empty(T), np.zeros(T), np.empty(T), np.empty(T, np.int64),
        np.empty((T, D * L), dtype),
        np.empty((D, T + L), dtype), np.empty((D, T + L), dtype), np.empty(T),
    )  # fmt: skip


@_inlined
def _extrapolate(n, beta, current, previous, scratch):
    """``Y = H + beta (H - H_prev)`` of sample ``n`` on the union of their events.

    ``Y`` and the union's ``flag`` are written into the scratch arrays, the
    union's entries listed in ``uk, ut``; returns its size.
    """
    Y, Y_prev, flag, uk, ut = (
        scratch.Y, scratch.Y_prev, scratch.flag, scratch.uk, scratch.ut
    )  # fmt: skip
    u = 0
    for e in range(current.start[n], current.start[n + 1]):
        k, t = current.k[e], current.t[e]
        Y[k, t], flag[k, t] = current.value[e], True
        uk[u], ut[u] = k, t
        u += 1
    if beta != 0:
        for e in range(previous.start[n], previous.start[n + 1]):
            k, t = previous.k[e], previous.t[e]
            Y_prev[k, t] = previous.value[e]
            if not flag[k, t]:
                flag[k, t] = True
                uk[u], ut[u] = k, t
                u += 1
        for j in range(u):
            k, t = uk[j], ut[j]
            Y[k, t] = Y[k, t] + beta * (Y[k, t] - Y_prev[k, t])
    return u


@_inlined
def _objective_at_y(E, E_prev, n, beta, u, penalty, data_term, scratch):
    """F of sample ``n`` at ``Y``; fills its residual and the penalties' gradient.

    The residual is linear in the codes, so its value at ``Y`` needs no
    reconstruction. ``threshold`` gets the penalties' gradient at a zero code.
    With a pen-space term the residual is left as the effective one (see
    :mod:`shiftnmf.primitives._pen_term`), whose correlation with the
    primitives is the data term's gradient.
    """
    Y, uk, ut = scratch.Y, scratch.uk, scratch.ut
    total, smoothed, threshold, E_Y = (
        scratch.total, scratch.smoothed, scratch.threshold, scratch.E_Y
    )  # fmt: skip
    D, T = E.shape[1], E.shape[2]
    total[:] = 0.0
    linear, square = 0.0, 0.0
    for j in range(u):
        y = Y[uk[j], ut[j]]
        total[ut[j]] += y
        linear += y
        square += y * y
    for d in range(D):
        for t in range(T):
            E_Y[d, t] = E[n, d, t] + beta * (E[n, d, t] - E_prev[n, d, t])
        for t in range(T, E_Y.shape[1]):
            E_Y[d, t] = 0
    f = _half_square(E_Y[:, :T]) + sample_value(
        penalty, total, linear, square, smoothed
    )
    f += sample_effective_term(data_term, E_Y, n, scratch.pen_path)
    zero_gradient(penalty, n, smoothed, threshold)
    if penalty.field.size:
        f += field_value(penalty.field, n, total)
    return f


@_inlined
def _kept_gradient(W_cols, atom_length, scratch):
    """The data term's gradient at the steps screening keeps: one BLAS product.

    Returns ``G`` ``(kept, K)``; ``column`` numbers the kept steps.
    """
    threshold, column, windows, E_Y = (
        scratch.threshold, scratch.column, scratch.windows, scratch.E_Y
    )  # fmt: skip
    D, T = E_Y.shape[0], E_Y.shape[1] - atom_length
    kept = screen(E_Y[:, :T], threshold, atom_length, column)
    for t in range(T):
        c = column[t]
        if c >= 0:
            for d in range(D):
                for lag in range(atom_length):
                    windows[c, d * atom_length + lag] = E_Y[d, t + lag]
    return np.dot(windows[:kept], W_cols)


@_inlined
def _candidates(n, u, G, W, penalty, constraints, scratch):
    """List the entries that can be non-zero after the step; returns how many.

    First the entries of ``Y``'s events (their gradient computed on its own
    where screening left the step out), then the zero codes at the kept steps
    whose gradient is negative (elsewhere ``max(Y - step G, 0)`` stays 0).
    """
    ks, ts, ys, gs = scratch.ks, scratch.ts, scratch.ys, scratch.gs
    Y, flag, uk, ut = scratch.Y, scratch.flag, scratch.uk, scratch.ut
    threshold, column, E_Y = scratch.threshold, scratch.column, scratch.E_Y
    K, D, L = W.shape
    T = Y.shape[1]
    support = constraints.support
    constrained = support.size > 0
    curvature = self_curvature(penalty)
    count = np.int64(0)  # not a literal: one compiled sample_residual
    for j in range(u):
        k, t = uk[j], ut[j]
        y = Y[k, t]
        c = column[t]
        if c >= 0:
            g = G[c, k]
        else:
            g = 0.0
            for d in range(D):
                for lag in range(L):
                    g += W[k, d, lag] * E_Y[d, t + lag]
        g += threshold[t] + curvature * y
        if y != 0 or g < 0:
            ks[count], ts[count], ys[count], gs[count] = k, t, y, g
            count += 1
    for t in range(min(T, constraints.last_start[n] + 1)):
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
    return count


@_inlined
def _clear_union(u, scratch):
    """Zero the union's entries of Y, H_prev and flag for the next sample."""
    Y, Y_prev, flag, uk, ut = (
        scratch.Y, scratch.Y_prev, scratch.flag, scratch.uk, scratch.ut
    )  # fmt: skip
    for j in range(u):
        k, t = uk[j], ut[j]
        Y[k, t], Y_prev[k, t], flag[k, t] = 0, 0, False


@_inlined
def _backtrack(
    V_n, end, W, count, f_base, step, n, penalty, data_term, search, scratch
):  # fmt: skip
    """Halve sample ``n``'s step until the sufficient-decrease condition holds.

    ``step[n]`` is updated (grown when the first try is accepted). Returns
    whether a step was accepted, and the trial's ``1/2 ||E||^2`` and penalty;
    ``hs`` and ``E1`` hold the trial's codes and residual.
    """
    ks, ts, ys, gs, hs = scratch.ks, scratch.ts, scratch.ys, scratch.gs, scratch.hs
    total, smoothed, E1 = scratch.total, scratch.smoothed, scratch.E1
    T = total.size
    rec1, pen1 = 0.0, 0.0
    for attempt in range(search.max_backtracks + 1):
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
        sample_residual(ks, ts, hs, np.int64(0), count, W, V_n, E1, end)
        rec1 = _half_square(E1[:, :T])
        rec1 += sample_pen_term(data_term, E1[:, :T], n)
        pen1 = sample_value(penalty, total, linear, square, smoothed)
        if penalty.field.size:
            pen1 += field_value(penalty.field, n, total)
        model = f_base + lin_model + quad_model / (2 * eta)
        if rec1 + pen1 <= model + search.slack * abs(f_base):
            if attempt == 0:
                step[n] = eta * search.grow
            return True, rec1, pen1
        step[n] = eta * 0.5
    return False, rec1, pen1


@_inlined
def _store(n, i, keep_new, count, current, new, new_events, written, scratch):
    """Write sample ``n``'s result (the trial, or its codes as they were).

    Returns the number of events written so far in the block.
    """
    out_k, out_t, out_v, out_count = new_events
    ks, ts, hs, E1 = scratch.ks, scratch.ts, scratch.hs, scratch.E1
    if keep_new:
        kept_events = 0
        for c in range(count):
            if hs[c] > 0:
                out_k[written], out_t[written] = ks[c], ts[c]
                out_v[written] = hs[c]
                written += 1
                kept_events += 1
        out_count[i] = kept_events
        copy_into(new.E[n], E1)
        return written
    # A sample that gave up or would get worse keeps its codes, so F cannot
    # increase.
    for e in range(current.start[n], current.start[n + 1]):
        out_k[written], out_t[written] = current.k[e], current.t[e]
        out_v[written] = current.value[e]
        written += 1
    out_count[i] = current.start[n + 1] - current.start[n]
    copy_into(new.E[n], current.E[n])
    new.rec[n], new.pen[n] = current.rec[n], current.pen[n]
    return written


@numba.njit(nogil=True, cache=True, fastmath=FAST_SUMS)
def code_step(
    V, current, previous, block, beta, primitives, penalty, data_term, constraints,
    step, search, new, new_events,
):  # fmt: skip
    """Step the codes of the samples ``block = (first, last)``; ``new`` gets the result.

    ``current`` (:class:`Now`) holds the codes of all samples now,
    ``previous`` (:class:`Before`) the codes before. ``Y = H + beta (H -
    H_prev)``;
    ``primitives`` is ``(W, W_cols)``, the primitives and the same as a contiguous
    ``(D * L, K)`` matrix; ``penalty``, ``constraints`` and ``search`` are
    :class:`~shiftnmf.primitives._penalties.Weights`, :class:`Constraints` and
    :class:`Search`, ``data_term``
    the pen-space weights (:class:`~shiftnmf.primitives._pen_term.DataTerm`;
    ``rec`` includes that part), or None without them. ``step`` is
    updated in place; ``new`` (:class:`Result`, of all samples) is filled
    here for the block, and ``new_events`` (:class:`NewEvents`) receives the
    block's new events (at most ``K * T`` per sample). Codes exist only as events:
    a dense ``(K, N, T)`` array would cost a pass over memory, mostly zeros,
    at every step. Whole arrays and an offset, not views, are passed so that
    numba knows the rows to be contiguous.
    """
    E, rec, pen, E_prev = current.E, current.rec, current.pen, previous.E
    rec_new, pen_new, moved, restart = new.rec, new.pen, new.moved, new.restart
    W, W_cols = primitives
    K, D, L = W.shape
    T = E.shape[2]
    scratch = _scratch(K, T, D, L, E)
    written = np.int64(0)  # not a literal: one compiled _store
    for i in range(block[1] - block[0]):
        n = block[0] + i
        u = _extrapolate(n, beta[n], current, previous, scratch)
        f_base = _objective_at_y(E, E_prev, n, beta[n], u, penalty, data_term, scratch)
        G = _kept_gradient(W_cols, L, scratch)
        count = _candidates(n, u, G, W, penalty, constraints, scratch)
        _clear_union(u, scratch)
        accepted, rec1, pen1 = _backtrack(
            V[n], constraints.end[n], W, count, f_base, step, n, penalty, data_term,
            search, scratch,
        )  # fmt: skip
        moved[n] = accepted
        restart[n] = accepted and rec1 + pen1 > rec[n] + pen[n]
        keep_new = accepted and not restart[n]
        if keep_new:
            rec_new[n], pen_new[n] = rec1, pen1
        written = _store(
            n, i, keep_new, count, current, new, new_events, written, scratch
        )
