"""Encoding with fixed primitives by exact solves on the events' support.

The ``transform_algorithm="active_set"`` of
:class:`~shiftnmf.ShiftSemiNMF`. With the primitives fixed, one sample's
objective is a quadratic in its codes ``h`` (``H_n`` flattened over ``(k,
t)``), ``h >= 0``:

``F(h) = 1/2 ||v||^2 + c0 . h + 1/2 h' Q h``, with ``c0 = linear - A'v``
(the L1 weight ``linear`` of each step lowered where the sample moves slowly,
with ``slow_speed``) and
``Q = A'A + quadratic I + 2 coupling (P - I)``,

where the columns of ``A`` are the primitives at every start, ``P`` the
competition's kernel ``z(t - t')`` between any two codes (the self-term
included) and the ``- I`` takes the self-term out again
(:mod:`shiftnmf.primitives._competition`). With every primitive inside the
sample (``boundary="inside"``), ``A'A`` between two codes depends only on
their primitives and their lag, so ``Q`` is read from one small table
(:func:`hessian_table`). Where codes may start up to the sample's end
(``"open_end"``, ``"cut"``), the end cuts the primitives of the last ``L -
1`` starts: between two of them ``A'A`` loses the products beyond the end,
read from a second table by how far each primitive runs past it
(:func:`cut_tails`).

The end point's term of the data (``end_weight``, see
:mod:`~shiftnmf.primitives._pen_term`) adds ``end_weight sum_d s_d s_d'`` to
``A'A`` and ``- end_weight sum_d s_d sum_t v[d, t]`` to ``c0``, ``s_d`` the
codes' primitives summed over time in channel ``d`` (:func:`column_sums`):
every code couples with every other, through the end point alone.

``P`` is positive semi-definite (the triangular kernel is the
autocorrelation of a box), so ``F`` is a convex function minus ``coupling
||h||^2``. The encode minimises it by the DC algorithm (Pham Dinh and Le
Thi, 1997): each iteration replaces the concave part by its tangent at the
current codes and solves the convex problem under it exactly, by the primal
active-set method of Lawson and Hanson warm-started on the current events,
so ``F`` never increases. Three things make it fast:

- the first iteration, from zero codes (the convex problem in which every
  code also competes with itself), is solved only until no code's gradient
  is below ``FIRST_SOLVE_TOLERANCE`` times the most negative one at the
  start: it has the most events, and solved completely it would take most
  of the time;
- codes join the support in batches (:func:`_convex_solve`);
- each iteration goes on along its step while ``F`` falls (the boosted DC
  algorithm of Aragón Artacho, Fleming and Vuong, 2018), so that events that
  the competition is removing reach zero in one iteration rather than
  decaying over many; where two iterations keep the same events, a Newton
  step on ``F`` itself over them (if ``Q`` is positive definite there) ends
  the iterations.

The result is a point where no single code can lower ``F``; with the
competition such points are not unique, and which one is reached depends on
the path. At convergence single events are moved one step earlier or later,
their amplitudes re-solved exactly, while that lowers ``F``; then the
iterations go on from there. On the 1436 held-out letters this ends at a
lower ``F`` than the projected-gradient encode for most of them (see
doc/performance.rst).

Everything is compiled by numba, in float64, one sample at a time; the
kernels release the GIL, so that threads share the samples.
"""

import numba
import numpy as np

from ._cholesky import factor_and_solve
from ._competition import kernel_at, kernel_reach
from ._threads import for_each_chunk, n_threads

# Codes join the support in batches: every local minimum in time of a
# primitive's gradient that is within this fraction of the most negative.
# Weaker ones are mostly explained away by the strong ones, and would leave
# again at the next solve; after a batch that kept none of its codes, the
# next takes fewer (the next fraction), and after the last, one at a time.
BATCH_FRACTIONS = (0.7, 0.9)
# The boosted step goes on at most this many times the DC step's length:
# far enough for a decaying event to reach zero.
BOOST = 16.0
# See the module docstring. Over the 1436 held-out letters, 0.05 took 0.7
# times the time of 0.01, but ended 0.1 % higher in F, and 8 % higher than
# the gradient encode for one of the 40 samples of the tests' synthetic set;
# a complete first solve (0) took 2.8 times as long.
FIRST_SOLVE_TOLERANCE = 0.01
# The most events of a sample: a solve costs about the cube of them. A
# sample that needs more is left to the projected-gradient encode.
MAX_EVENTS = 256
# Samples per call of the compiled encode, each with MAX_EVENTS entries of
# scratch for its events (200 kB a chunk). Threads take chunks one at a time
# as they finish: the letters come sorted by class, and the second half of
# the 1436 test letters took 1.11 times as long as the first.
_CHUNK = 32


def hessian_table(W, coupling, width):
    """``M``'s entries by primitive pair and lag: ``(K, K, 2R + 1)``, float64.

    ``table[k1, k2, R + dt]`` is the entry between code ``(k1, t)`` and code
    ``(k2, t + dt)`` of ``A'A + 2 coupling P`` (``R`` the largest lag at
    which either couples two codes). The kernels add the diagonal
    themselves: ``quadratic`` for the convex part's ``M``, ``quadratic - 2
    coupling`` for ``Q``.
    """
    W = np.asarray(W, dtype=np.float64)
    K, _, L = W.shape
    reach = max(L - 1, kernel_reach(width) if coupling > 0 else 0)
    table = np.zeros((K, K, 2 * reach + 1))
    for dt in range(-(L - 1), L):
        # sum over channels and u of W[k1, d, u] W[k2, d, u - dt]
        lo, hi = max(0, dt), min(L, L + dt)
        table[:, :, reach + dt] = np.einsum(
            "adu,bdu->ab", W[:, :, lo:hi], W[:, :, lo - dt : hi - dt]
        )
    if coupling > 0:
        for dt in range(-kernel_reach(width), kernel_reach(width) + 1):
            table[:, :, reach + dt] += 2 * coupling * kernel_at(dt, width)
    return table, reach


@numba.njit(nogil=True, cache=True)
def _correlations(v, W, last, end, b):
    """``b[k, t] = (A'v)[k, t]`` for the starts ``t <= last`` of one sample
    whose data end at step ``end``."""
    K, D, L = W.shape
    b[:, :] = 0.0
    for k in range(K):
        for d in range(D):
            for lag in range(L):
                w = W[k, d, lag]
                for t in range(min(last, end - 1 - lag) + 1):
                    b[k, t] += w * v[d, t + lag]


def cut_tails(W):
    """The primitives' products beyond a sample's end: ``(K, K, L, L)``, float64.

    ``tails[k1, k2, u1, u2]`` is the sum over channels and ``j >= 0`` of
    ``W[k1, d, u1 + j] W[k2, d, u2 + j]``: what ``A'A`` between codes ``(k1,
    t1)`` and ``(k2, t2)`` loses where the sample ends at ``t1 + u1 = t2 +
    u2``, both primitives cut there. Suffix sums along the diagonals.
    """
    W = np.asarray(W, dtype=np.float64)
    K, _, L = W.shape
    tails = np.zeros((K, K, L + 1, L + 1))
    for u1 in range(L - 1, -1, -1):
        for u2 in range(L - 1, -1, -1):
            tails[:, :, u1, u2] = (
                W[:, :, u1] @ W[:, :, u2].T + tails[:, :, u1 + 1, u2 + 1]
            )
    return np.ascontiguousarray(tails[:, :, :L, :L])


def column_sums(W):
    """``sums[k, d, u]``: the sum of ``W[k, d, :u]`` for ``u`` in ``0..L``,
    ``(K, D, L + 1)``, float64: what a code of primitive ``k`` that starts
    ``u`` steps before the sample's end adds to the end point (``L``: all)."""
    W = np.asarray(W, dtype=np.float64)
    sums = np.zeros(W.shape[:2] + (W.shape[2] + 1,))
    np.cumsum(W, axis=2, out=sums[:, :, 1:])
    return sums


@numba.njit(nogil=True, cache=True)
def _end_column(gram, k, t, d):
    """Channel ``d`` of what code ``(k, t)``'s primitive adds to the end point."""
    _, _, _, end, sums, _ = gram
    return sums[k, d, min(end - t, sums.shape[2] - 1)]


@numba.njit(nogil=True, cache=True)
def _entry(gram, k1, t1, k2, t2):
    table, reach, tails, end, sums, end_weight = gram
    value = 0.0
    if end_weight != 0.0:
        for d in range(sums.shape[1]):
            value += (
                end_weight * _end_column(gram, k1, t1, d) * _end_column(gram, k2, t2, d)
            )
    dt = t2 - t1
    if dt < -reach or dt > reach:
        return value
    value += table[k1, k2, reach + dt]
    u1, u2 = end - t1, end - t2
    cut = tails.shape[2]
    if u1 < cut and u2 < cut:
        value -= tails[k1, k2, u1, u2]
    return value


@numba.njit(nogil=True, cache=True)
def _end_gradient(gram, sk, st, sv, n, last, g):
    """Add to the gradient ``g`` the end-point term's part from the support's
    codes: every code couples with every other through the end point of
    their reconstruction, one channel at a time."""
    _, _, _, _, sums, end_weight = gram
    if end_weight == 0.0:
        return
    for d in range(sums.shape[1]):
        point = 0.0
        for i in range(n):
            point += sv[i] * _end_column(gram, sk[i], st[i], d)
        for k in range(g.shape[0]):
            for t in range(last + 1):
                g[k, t] += end_weight * _end_column(gram, k, t, d) * point


@numba.njit(nogil=True, cache=True)
def _cut_gradient(gram, sk, st, sv, n, last, g):
    """Take from the gradient ``g`` what the table counts beyond the sample's
    end, for the support's codes whose primitive the end cuts."""
    _, _, tails, end, _, _ = gram
    cut = tails.shape[2]
    first = max(end - cut + 1, 0)
    for i in range(n):
        u1 = end - st[i]
        if u1 >= cut:
            continue
        for k in range(g.shape[0]):
            for t in range(first, last + 1):
                g[k, t] -= sv[i] * tails[sk[i], k, u1, end - t]


@numba.njit(nogil=True, cache=True)
def _solve(gram, sk, st, n, diagonal, rhs, matrix, out, start=0):
    """Solve ``(M_SS + diagonal I) out = rhs``; False if not positive
    definite. ``matrix`` is ``(cap, cap)`` scratch whose first ``start`` rows
    already hold the factor of the support's first ``start`` codes (see
    :func:`~shiftnmf.primitives._cholesky.factor_and_solve`)."""
    for i in range(start, n):
        for j in range(i + 1):
            matrix[i, j] = _entry(gram, sk[i], st[i], sk[j], st[j])
        matrix[i, i] += diagonal
    return factor_and_solve(matrix, n, rhs, out, start)


@numba.njit(nogil=True, cache=True)
def _objective(gram, sk, st, sv, n, c0, quadratic, coupling, half_vv):
    """``F`` of the codes ``sv`` on the support ``(sk, st)``."""
    f = half_vv
    for i in range(n):
        f += c0[sk[i], st[i]] * sv[i]
        f += 0.5 * (quadratic - 2 * coupling) * sv[i] * sv[i]
        for j in range(n):
            f += 0.5 * sv[i] * sv[j] * _entry(gram, sk[i], st[i], sk[j], st[j])
    return f


@numba.njit(nogil=True, cache=True)
def _remove_below(sk, st, sv, n, h, floor):
    """Drop the support's codes at or below ``floor``; returns its new size
    and the position of the first code dropped (``n`` for none)."""
    kept, first = 0, n
    for i in range(n):
        if sv[i] > floor:
            sk[kept], st[kept], sv[kept] = sk[i], st[i], sv[i]
            kept += 1
        else:
            h[sk[i], st[i]] = 0.0
            first = min(first, i)
    return kept, first


@numba.njit(nogil=True, cache=True)
def _convex_solve(gram, c, last, quadratic, sk, st, sv, n, h, g, row_min, work, loose):
    """Minimise ``c . h + 1/2 h' M h`` over ``h >= 0`` (Lawson and Hanson),
    warm-started on the support ``(sk, st)`` with values ``sv`` (mirrored in
    the dense ``h``), until no zero code's gradient is below ``loose`` times
    the most negative one at the start (0: below zero, to rounding);
    ``row_min`` ``(K,)`` is scratch. Returns
    the support's new size, -1 when it would outgrow the arrays, -2 when
    ``M`` is not positive definite on it."""
    table, reach = gram[0], gram[1]
    K = c.shape[0]
    cap = sk.size
    matrix, rhs, z = work
    scale = 1.0
    for k in range(K):
        for t in range(last + 1):
            scale = max(scale, abs(c[k, t]))
    newest = -1  # the support's last addition, until a solve keeps it
    before = -1  # the support's size before the last additions (-1: none yet)
    first_best = 0.0
    fails = 0  # batches in a row that kept none of their codes
    factored = 0  # rows of the work matrix that hold the support's factor
    while True:
        while n > 0:
            for i in range(n):
                rhs[i] = -c[sk[i], st[i]]
            if not _solve(gram, sk, st, n, quadratic, rhs, matrix, z, factored):
                return -2
            factored = n
            positive = True
            for i in range(n):
                if z[i] <= 0.0:
                    positive = False
            if positive:
                for i in range(n):
                    sv[i] = z[i]
                    h[sk[i], st[i]] = z[i]
                break
            if newest == n - 1 and z[n - 1] <= 0.0:
                # Rounding: the code that violated the conditions most would
                # not turn positive. Nothing is left to gain.
                h[sk[n - 1], st[n - 1]] = 0.0
                return n - 1
            # Codes that joined at zero and would turn negative leave again;
            # the others step back to where the first of them reaches zero.
            dropped = False
            for i in range(n):
                if sv[i] == 0.0 and z[i] <= 0.0:
                    sv[i] = -1.0
                    dropped = True
            if dropped:
                n, first = _remove_below(sk, st, sv, n, h, 0.0)
                factored = min(factored, first)
                continue
            a = 1.0
            for i in range(n):
                if z[i] <= 0.0:
                    a = min(a, sv[i] / (sv[i] - z[i]))
            for i in range(n):
                sv[i] += a * (z[i] - sv[i])
                if z[i] <= 0.0 and sv[i] <= 1e-14 * scale:
                    sv[i] = 0.0
                h[sk[i], st[i]] = sv[i]
            n, first = _remove_below(sk, st, sv, n, h, 1e-14 * scale)
            factored = min(factored, first)
            newest = -1
        # The gradient c + M h at the codes that are zero.
        for k in range(K):
            for t in range(last + 1):
                g[k, t] = c[k, t] + quadratic * h[k, t]
        for i in range(n):
            lo, hi = max(-reach, -st[i]), min(reach, last - st[i])
            first, offset, size = st[i] + lo, reach + lo, hi - lo + 1
            for k in range(K):
                # Slices and a loop from zero let the compiler vectorise it
                # (7 times as fast as indexing by lag).
                column = table[sk[i], k, offset : offset + size]
                gk = g[k, first : first + size]
                for j in range(size):
                    gk[j] += sv[i] * column[j]
        _cut_gradient(gram, sk, st, sv, n, last, g)
        _end_gradient(gram, sk, st, sv, n, last, g)
        # The support's codes are not candidates: their gradient is zero to
        # rounding, and written as zero it needs no test of h in the scans.
        for i in range(n):
            g[sk[i], st[i]] = 0.0
        # Codes join in a batch (see BATCH_FRACTIONS), one solve for them all;
        # after batches that kept none of them, only the most negative joins,
        # as in Lawson and Hanson's method, which keeps it.
        fails = 0 if n > before else fails + 1
        batch = fails < len(BATCH_FRACTIONS)
        before = n
        # Each primitive's smallest gradient first, in a loop without
        # branches (twice as fast as tracking the position): the batch visits
        # only the primitives whose smallest is strong enough.
        best, best_k = -1e-12 * scale, -1
        for k in range(K):
            gk = g[k, : last + 1]
            smallest = 0.0
            for t in range(last + 1):
                smallest = gk[t] if gk[t] < smallest else smallest
            row_min[k] = smallest
            if smallest < best:
                best, best_k = smallest, k
        best_t = -1
        if best_k >= 0:
            for t in range(last + 1):
                if g[best_k, t] == best:
                    best_t = t
                    break
        if first_best == 0.0:
            first_best = best
        if best_k >= 0 and best > loose * first_best:
            return n
        if batch and best_k >= 0:
            strong = BATCH_FRACTIONS[fails] * best
            for k in range(K):
                if not row_min[k] <= strong:
                    continue
                for t in range(last + 1):
                    gt = g[k, t]
                    if h[k, t] != 0.0 or not gt <= strong:
                        continue
                    if (t > 0 and g[k, t - 1] < gt) or (t < last and g[k, t + 1] <= gt):
                        continue
                    if n == cap:
                        return -1
                    sk[n], st[n], sv[n] = k, t, 0.0
                    n += 1
        if best_k < 0:
            return n
        if not batch:
            if n == cap:
                return -1
            sk[n], st[n], sv[n] = best_k, best_t, 0.0
            n += 1
            newest = n - 1


@numba.njit(nogil=True, cache=True)
def _newton(gram, c0, sk, st, n, quadratic, coupling, work, out):
    """The stationary point of ``F`` on the support, if ``Q`` is positive
    definite there and the point is positive; else False."""
    matrix, rhs, _ = work
    for i in range(n):
        rhs[i] = -c0[sk[i], st[i]]
    if not _solve(gram, sk, st, n, quadratic - 2 * coupling, rhs, matrix, out):
        return False
    for i in range(n):
        if out[i] <= 0.0:
            return False
    return True


@numba.njit(nogil=True, cache=True)
def _stationary_value(c0, sk, st, z, n, half_vv):
    # At a stationary point on the support, c0 . z + 1/2 z'Qz = 1/2 c0 . z.
    f = half_vv
    for i in range(n):
        f += 0.5 * c0[sk[i], st[i]] * z[i]
    return f


@numba.njit(nogil=True, cache=True)
def _best_shift(gram, c0, last, sk, st, n, quadratic, coupling, h,
                half_vv, work, ok, ot, z, best_z):  # fmt: skip
    """The event and step (-1 or +1) whose move gives the lowest ``F`` with
    the amplitudes re-solved, with that ``F`` (``inf`` for none). ``ok`` and
    ``ot`` are scratch for a reordered support."""
    matrix, rhs, _ = work
    diagonal = quadratic - 2 * coupling
    best_f, best_i, best_dt = np.inf, -1, 0
    for i in range(n):
        # The moving event last: the factor of the others serves both moves.
        for a in range(n - 1):
            j = a if a < i else a + 1
            ok[a], ot[a], rhs[a] = sk[j], st[j], -c0[sk[j], st[j]]
        factored = False
        for dt in (-1, 1):
            t2 = st[i] + dt
            if t2 < 0 or t2 > last or h[sk[i], t2] != 0.0:
                continue
            if not factored:
                if not _solve(gram, ok, ot, n - 1, diagonal, rhs, matrix, z):
                    break
                factored = True
            for a in range(n - 1):
                matrix[n - 1, a] = _entry(gram, sk[i], t2, ok[a], ot[a])
            matrix[n - 1, n - 1] = _entry(gram, sk[i], t2, sk[i], t2) + diagonal
            rhs[n - 1] = -c0[sk[i], t2]
            if not factor_and_solve(matrix, n, rhs, z, n - 1):
                continue
            # At a stationary point on the support, F = |v|^2/2 + c0 . z / 2.
            f, positive = half_vv, True
            for a in range(n):
                f -= 0.5 * rhs[a] * z[a]
                positive = positive and z[a] > 0.0
            if positive and f < best_f:
                best_f, best_i, best_dt = f, i, dt
                for a in range(n - 1):
                    best_z[a if a < i else a + 1] = z[a]
                best_z[i] = z[n - 1]
    return best_f, best_i, best_dt


@numba.njit(nogil=True, cache=True)
def encode_samples(V, W, last_start, ends, table, reach, tails, sums, end_weight,
                   linear, field, quadratic, coupling, tol, max_iter, out_k,
                   out_t, out_v, counts):  # fmt: skip
    """Encode every sample of ``V`` ``(N, D, T)`` (see the module docstring).

    Sample ``n``'s codes start at most at ``last_start[n]`` and its data term
    is cut at its step ``ends[n]``; ``table`` and ``reach`` are
    :func:`hessian_table`'s, ``tails`` :func:`cut_tails`' (a ``(K, K, 0, 0)``
    array where no primitive runs past its sample's end), ``sums``
    :func:`column_sums`', which the end point's term of weight
    ``end_weight`` (0: none) reads. ``field`` ``(N, T)`` adds to the L1
    weight ``linear`` of every code at each step (``slow_speed``), or is a
    ``(0, 0)`` array for none.

    Sample ``n``'s events go to ``out_k[n], out_t[n], out_v[n]`` (``(N,
    cap)``) and their number to ``counts[n]``; a negative count marks a
    sample left to the caller: its events outgrew ``cap`` (-1), or its convex
    problem was not positive definite (-2: primitives that repeat one
    another). The iterations stop when one lowers ``F`` by at most ``tol``
    times its value and no move lowers it more, or after ``max_iter`` of
    them (DC steps and moves).
    """
    N, D, T = V.shape
    K = W.shape[0]
    cap = out_k.shape[1]
    b = np.zeros((K, T))
    c0 = np.zeros((K, T))
    c = np.zeros((K, T))
    g = np.zeros((K, T))
    h = np.zeros((K, T))
    row_min = np.zeros(K)
    sk = np.zeros(cap, np.int64)
    st = np.zeros(cap, np.int64)
    sv = np.zeros(cap)
    previous_k = np.zeros(cap, np.int64)
    previous_t = np.zeros(cap, np.int64)
    ok, ot = np.zeros(cap, np.int64), np.zeros(cap, np.int64)
    z, best_z = np.zeros(cap), np.zeros(cap)
    xd = np.zeros((K, T))
    xk, xt = np.zeros(cap, np.int64), np.zeros(cap, np.int64)
    trial_v = np.zeros(cap)
    work = (np.zeros((cap, cap)), np.zeros(cap), np.zeros(cap))
    for s in range(N):
        last = last_start[s]
        gram = (table, reach, tails, ends[s], sums, end_weight)
        v = V[s]
        half_vv = 0.0
        for d in range(D):
            for t in range(T):
                half_vv += 0.5 * v[d, t] * v[d, t]
        _correlations(v, W, last, ends[s], b)
        for k in range(K):
            for t in range(last + 1):
                c0[k, t] = linear - b[k, t]
                if field.shape[0]:
                    c0[k, t] += field[s, t]
        if end_weight != 0.0:
            # The end point's term, end_weight/2 |sum_t (R - V)|^2 per channel.
            for d in range(D):
                point = 0.0
                for t in range(ends[s]):
                    point += v[d, t]
                half_vv += 0.5 * end_weight * point * point
                for k in range(K):
                    for t in range(last + 1):
                        c0[k, t] -= end_weight * _end_column(gram, k, t, d) * point
        h[:, :] = 0.0
        xd[:, :] = 0.0
        n, n_previous = 0, -1
        f_old = half_vv
        iterations = 0
        while iterations < max_iter:
            iterations += 1
            # The concave part's tangent at the current codes.
            for k in range(K):
                for t in range(last + 1):
                    c[k, t] = c0[k, t] - 2 * coupling * h[k, t]
            n_x = n
            for i in range(n):
                xk[i], xt[i] = sk[i], st[i]
                xd[sk[i], st[i]] = sv[i]
            n = _convex_solve(
                gram,
                c,
                last,
                quadratic,
                sk,
                st,
                sv,
                n,
                h,
                g,
                row_min,
                work,
                FIRST_SOLVE_TOLERANCE if iterations == 1 else 0.0,
            )
            if n < 0:
                break
            f = _objective(gram, sk, st, sv, n, c0, quadratic, coupling, half_vv)
            # Boosted DCA: go on along the step while F falls, at most to
            # where a code reaches zero.
            lam = BOOST
            for i in range(n):
                d = sv[i] - xd[sk[i], st[i]]
                if d < 0.0:
                    lam = min(lam, sv[i] / -d)
            if lam > 0.0:
                for i in range(n):
                    trial_v[i] = max(sv[i] + lam * (sv[i] - xd[sk[i], st[i]]), 0.0)
                f_boost = _objective(
                    gram, sk, st, trial_v, n, c0, quadratic, coupling, half_vv
                )
                if f_boost < f:
                    f = f_boost
                    for i in range(n):
                        sv[i] = trial_v[i]
                        h[sk[i], st[i]] = sv[i]
                    n = _remove_below(sk, st, sv, n, h, 0.0)[0]
            for i in range(n_x):
                xd[xk[i], xt[i]] = 0.0
            same = n == n_previous
            for i in range(n):
                if not same:
                    break
                same = sk[i] == previous_k[i] and st[i] == previous_t[i]
            if same and _newton(gram, c0, sk, st, n, quadratic, coupling, work, z):
                f_newton = _stationary_value(c0, sk, st, z, n, half_vv)
                if f_newton <= f:
                    f = f_newton
                    for i in range(n):
                        sv[i] = z[i]
                        h[sk[i], st[i]] = z[i]
            for i in range(n):
                previous_k[i], previous_t[i] = sk[i], st[i]
            n_previous = n
            if f_old - f > tol * abs(f):
                f_old = f
                continue
            f_old = min(f, f_old)
            if coupling == 0.0:
                # Without the competition F is convex and this is its
                # minimum: no move can lower it, and the n solves of a
                # sweep of moves would only confirm that.
                break
            # Converged: move single events by one step while that lowers F,
            # then check the conditions on all codes again.
            moved = False
            while iterations < max_iter:
                iterations += 1
                f_move, i, dt = _best_shift(
                    gram,
                    c0,
                    last,
                    sk,
                    st,
                    n,
                    quadratic,
                    coupling,
                    h,
                    half_vv,
                    work,
                    ok,
                    ot,
                    z,
                    best_z,
                )
                if not f_old - f_move > tol * abs(f_move):
                    break
                h[sk[i], st[i]] = 0.0
                st[i] += dt
                for j in range(n):
                    sv[j] = best_z[j]
                    h[sk[j], st[j]] = sv[j]
                f_old = f_move
                moved = True
            if not moved:
                break
            n_previous = -1
        counts[s] = n
        for i in range(max(n, 0)):
            out_k[s, i], out_t[s, i], out_v[s, i] = sk[i], st[i], sv[i]


def applies(terms):
    """Whether the active-set encode solves the problem of ``terms``: no
    pen-path term (the end point's is taken), and penalties whose convex part
    is convex."""
    weights = terms.weights()
    return terms.path_weight == 0 and weights.quadratic >= 0 and weights.coupling >= 0


def encode(V, W, terms, last_start, *, max_iter, tol):
    """The codes ``(N, K, T)`` of ``V`` ``(N, D, T)`` and a mask of the samples
    left out (all zero in the codes), which need more than ``MAX_EVENTS``
    events or whose primitives repeat one another.

    ``terms.n_jobs`` threads share the samples; each sample's codes depend on
    it alone. With ``last_start`` (``boundary="inside"``) a primitive may not
    run past the end of ``V`` (the windows of a long sample, whose
    ``last_start`` lies beyond them, hold theirs in); without it, codes start
    up to each sample's end (:meth:`~._solver.Terms.data_ends`, else the
    end of ``V``), which cuts their primitives.
    """
    N, _, T = V.shape
    K, _, L = W.shape
    weights = terms.weights()
    table, reach = hessian_table(W, weights.coupling, weights.width)
    V64 = np.ascontiguousarray(V, dtype=np.float64)
    W64 = np.ascontiguousarray(W, dtype=np.float64)
    ends = terms.data_ends(V64)
    ends = np.full(N, T, np.int64) if ends is None else ends
    if last_start is None:
        last_start, tails = ends - 1, cut_tails(W64)
    else:
        last_start = np.minimum(np.asarray(last_start, dtype=np.int64), T - L)
        tails = np.zeros((K, K, 0, 0))
    sums = column_sums(W64)
    cap = min(MAX_EVENTS, K * T)
    H = np.zeros((N, K, T), V.dtype)
    solved = np.ones(N, bool)
    field = terms.slow_field(V64)
    if field is None:
        field = np.zeros((0, 0))

    def encode_chunk(first, stop):
        n = stop - first
        out_k, out_t = np.zeros((n, cap), np.int64), np.zeros((n, cap), np.int64)
        out_v, counts = np.zeros((n, cap)), np.zeros(n, np.int64)
        encode_samples(
            V64[first:stop], W64, last_start[first:stop], ends[first:stop],
            table, reach, tails, sums, terms.end_weight, weights.linear,
            field[first:stop], weights.quadratic, weights.coupling, tol,
            max_iter, out_k, out_t, out_v, counts,
        )  # fmt: skip
        row, slot = np.nonzero(np.arange(cap) < np.maximum(counts, 0)[:, None])
        H[first + row, out_k[row, slot], out_t[row, slot]] = out_v[row, slot]
        solved[first:stop] = counts >= 0

    for_each_chunk(encode_chunk, N, _CHUNK, n_threads(terms.n_jobs))
    return H, ~solved
