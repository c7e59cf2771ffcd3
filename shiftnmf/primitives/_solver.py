"""Alternating projected-gradient solver of the shift-invariant semi-NMF.

Minimises (eqs. 1-8 of the method)

``F(H, W) = 1/2 ||V - R||^2 + alpha * sum(H) + competition * h(H)``,  ``H >= 0``,

where ``R`` convolves the codes with the unit-norm primitives and ``h`` is the
local competition penalty of :mod:`shiftnmf.primitives._competition`; the
penalties are :class:`~shiftnmf.primitives._penalties.CodePenalty` objects,
L1 and the competition by default. The data
term may also weigh the residual of the pen path and of its end point
(:mod:`shiftnmf.primitives._pen_term`); with both weights 0 it is eq. 1's.

Step sizes need no tuning: with the primitives fixed the objective separates
over samples, so every sample keeps its own code step size, found by
backtracking on the projected-gradient sufficient-decrease condition. This also
keeps :func:`encode` sample-independent. The primitive step is a backtracking
(Armijo) step along the gradient with its radial part removed, followed by
renormalisation.

Inside the solver the codes exist only as their non-zero entries
(:class:`~shiftnmf.primitives._convolution.Events`): they are a few
percent of the entries or less, and every kernel works from them. :func:`fit`
and :func:`encode` take and return dense codes in the public ``(N, K, T)``
layout. The code step runs over blocks of samples
(:func:`shiftnmf.primitives._code_step.code_step`, compiled): it computes the
data term's gradient only where a code can become non-zero and visits only the
entries that can be non-zero afterwards, so it costs in proportion to the
events.
"""

import mmap
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from scipy import fft as sp_fft
from scipy.optimize import nnls
from threadpoolctl import threadpool_limits

from .._unit_norm import unit_normalize
from .._validation import data_lengths
from ._amplitudes import plain_amplitudes
from ._code_step import (
    Before,
    Constraints,
    NewEvents,
    Now,
    Result,
    Search,
    code_step,
)
from ._convolution import (
    Events,
    block_rows,
    blocks,
    codes_major,
    correlate_codes,
    dense_codes,
    event_samples,
    find_events,
    residual,
    sample_ends,
    slice_events,
    take_events,
)
from ._pen_term import DataTerm, curvature_factor, effective_residual, pen_values
from ._penalties import L1, Competition, combine, values
from ._slow_strokes import row_peaks, slow_field
from ._threads import for_each, shares
from ._tiles import (
    dense_rows_dropped,
    field_term,
    fold,
    pass_data,
    row_penalties,
    share_halos,
    squared_error,
)

# Arrays of events from this many bytes (8 MB) on get their own map (see
# _mapped). From 1 MB on, the faults of fresh maps cost fits of letters 3 %
# per iteration, and the hour's fit held no less.
_MAPPED_BYTES = 1 << 23
# Codes that start at zero give the primitives' first step no curvature to be
# sized by. It then backtracks from this many times the bound at the first
# codes, as it did from the tiny curvature of the method's noise codes: from
# the bound itself it was so short that fits without the competition ended
# 1-2 % higher (see the scaling page).
_FROM_ZERO_REACH = 2.0**20
# Backtracking halves a step at most this often before giving up on a sample for
# this iteration (its codes then stay as they were, which cannot raise F).
_MAX_BACKTRACKS = 40
_GROW = 1.5
_ARMIJO = 1e-4


@dataclass(frozen=True)
class Terms:
    """Hyper-parameters shared by all steps."""

    # The penalties on the codes (:class:`~._penalties.CodePenalty`).
    penalties: tuple
    n_timesteps: int
    atom_length: int
    n_jobs: int | None  # threads over blocks of samples (None: 1, -1: all cores)
    # Weights of the pen path's and the end point's residual in the data term.
    path_weight: float = 0.0
    end_weight: float = 0.0
    # Added to end_weight and path_weight in the debiasing refit only (see
    # debiased()).
    debias_end_weight: float = 0.0
    debias_path_weight: float = 0.0
    # The relative speed below which the L1 weight is lowered, and the lowest
    # fraction of it (see _slow_strokes); 0: a uniform L1 weight.
    slow_speed: float = 0.0
    slow_floor: float = 1.0
    # The peak speed slow_speed is relative to, where the samples are windows
    # of one longer sample; 0: each sample's own.
    slow_peak: float = 0.0
    # Whether each sample's residual is cut at its last non-zero step
    # (boundary="open_end"), rather than at the end of the rows' array.
    cut_at_end: bool = False

    @classmethod
    def build(
        cls, n_timesteps, atom_length, alpha, competition, width, n_jobs,
        path_weight=0.0, end_weight=0.0, debias_end_weight=0.0,
        debias_path_weight=0.0, slow_speed=0.0, slow_floor=1.0, cut_at_end=False,
    ):  # fmt: skip
        """The terms of the model: L1 of weight ``alpha`` and the competition
        of weight ``competition`` and kernel ``width``."""
        return cls(
            penalties=(L1(float(alpha)), Competition(float(competition), float(width))),
            n_timesteps=n_timesteps,
            atom_length=atom_length,
            n_jobs=n_jobs,
            path_weight=float(path_weight),
            end_weight=float(end_weight),
            debias_end_weight=float(debias_end_weight),
            debias_path_weight=float(debias_path_weight),
            slow_speed=float(slow_speed),
            slow_floor=float(slow_floor),
            cut_at_end=bool(cut_at_end),
        )

    def weights(self, field=None):
        """The penalties' :class:`~._penalties.Weights` (``field`` None: none)."""
        return combine(self.penalties, field)

    def slow_field(self, V, tiles=None):
        """The L1 weight's change ``(N, T)`` over the slow parts of ``V``
        (:mod:`~._slow_strokes`), or None with a uniform L1 weight.

        With :class:`~._tiles.Tiles`, ``V`` holds their rows, each measured
        against its whole sample's peak speed.
        """
        if self.slow_speed == 0:
            return None
        peak = None
        if tiles is not None:
            peak = row_peaks(V, tiles.sample)
        elif self.slow_peak:
            peak = np.full(V.shape[0], self.slow_peak)
        alpha = self.weights().linear
        return slow_field(
            V, self.atom_length, alpha, self.slow_speed, self.slow_floor, peak
        )

    def data_ends(self, V):
        """The step ``(N,)`` at which each sample of ``V`` is cut: its last
        non-zero step plus one with ``cut_at_end``; None where every sample
        runs to the end of the array, or without ``cut_at_end``."""
        if not self.cut_at_end:
            return None
        ends = data_lengths(V).astype(np.int64)
        return None if np.all(ends == V.shape[2]) else ends

    @property
    def reach(self):
        """The largest lag at which the penalties couple two codes."""
        return max((penalty.reach for penalty in self.penalties), default=0)

    def debiased(self):
        """The terms debiasing refits under: the penalties it drops left out
        (the L1 weight's change over slow parts with the L1 term), and
        ``debias_end_weight`` and ``debias_path_weight`` added to the end
        point's and the pen path's weights."""
        kept = (penalty.debiased() for penalty in self.penalties)
        return replace(
            self,
            penalties=tuple(p for p in kept if p is not None),
            end_weight=self.end_weight + self.debias_end_weight,
            path_weight=self.path_weight + self.debias_path_weight,
            debias_end_weight=0.0,
            debias_path_weight=0.0,
            slow_speed=0.0,
        )

    @property
    def pen_space(self):
        """Whether the data term weighs the pen path or its end point."""
        return self.path_weight != 0 or self.end_weight != 0

    def data_term(self, V):
        """The pen-space weights with the lengths of the samples of ``V``."""
        lengths = (
            data_lengths(V).astype(np.int64)
            if self.path_weight != 0
            else np.zeros(V.shape[0], np.int64)
        )
        return DataTerm(self.path_weight, self.end_weight, lengths)


@dataclass
class State:
    """Codes, as events, with everything derived from them that the next step needs."""

    events: Events  # the non-zero codes, sample by sample
    n_components: int
    E: np.ndarray  # residual R - V, (N, D, T)
    # 1/2 ||E_n||^2, float64 (N,); None for tiles, whose F counts only their
    # cores (see _tiles.squared_error) and whose step computes its own.
    rec: np.ndarray | None
    pen: np.ndarray  # the penalties of each sample's codes, float64 (N,)
    # With tiles: each row's penalty of its own codes alone (pen adds their
    # competition with the neighbours' codes).
    own: np.ndarray | None = None

    @property
    def f(self):
        return self.rec + self.pen

    def take(self, samples):
        """The samples of the index array ``samples``, as copies."""
        return State(
            take_events(self.events, samples), self.n_components, self.E[samples],
            self.rec[samples], self.pen[samples],
        )  # fmt: skip


def half_squared_norms(E):
    return 0.5 * np.einsum("ndt,ndt->n", E, E, dtype=np.float64)


def data_terms(E, V, terms):
    """The data term of every sample (``1/2 ||E_n||^2`` and the pen-space part)."""
    rec = half_squared_norms(E)
    if terms.pen_space:
        rec += pen_values(E, terms.data_term(V))
    return rec


def evaluate(V, Hk, W, terms, tiles=None):
    """The state (and per-sample objective) of codes ``Hk`` ``(K, N, T)``.

    ``Hk`` None stands for codes that are all zero, without the dense array.
    With :class:`~shiftnmf.primitives._tiles.Tiles`, ``V`` and ``Hk`` are their
    rows, ``E`` holds each row's whole span of its sample's residual and the
    rows' ``pen`` sum to the samples' penalties.
    """
    K = W.shape[0]
    events = no_events(V.shape[0], V.dtype) if Hk is None else find_events(Hk)
    E = residual(V, events, W, terms.n_jobs, terms.data_ends(V))
    if tiles is None:
        pen = np.zeros(V.shape[0]) if Hk is None else values(Hk, terms.weights())
        field = None if Hk is None else terms.slow_field(V)
        if field is not None:
            pen += np.einsum("nt,knt->n", field, Hk, dtype=np.float64)
        return State(events, K, E, data_terms(E, V, terms), pen)
    fold(E, V, tiles)
    parts = row_penalties(events, tiles, terms)
    own = parts.own
    field = None if Hk is None else terms.slow_field(V, tiles)
    if field is not None:
        own = own + field_term(events, field)
    return State(events, K, E, None, own + 0.5 * parts.cross, own)


def no_events(n_samples, dtype):
    """The :class:`Events` of ``n_samples`` samples whose codes are all zero."""
    return Events(
        np.empty(0, np.int32), np.empty(0, np.int32), np.empty(0, dtype),
        np.zeros(n_samples + 1, np.int64),
    )  # fmt: skip


def dead_primitives(events, n_components):
    """Boolean mask of the primitives that have no event in ``events``."""
    return np.bincount(events.k, minlength=n_components) == 0


def ordered_events(events):
    """``events`` in :func:`find_events`'s order: by sample, primitive, step.

    The code step writes each sample's events in the order it finds them;
    sums over events in this order equal those over the dense codes' events.
    """
    order = np.lexsort((events.t, events.k, event_samples(events)))
    return Events(events.k[order], events.t[order], events.value[order], events.start)


def _objective(state, tiles):
    """F of the samples in ``state`` (laid out as ``tiles``, if given)."""
    if tiles is None:
        return float(state.f.sum())
    return squared_error(state.E, tiles) + float(state.pen.sum())


def _squared_error(E, rec, tiles):
    return float(rec.sum()) if tiles is None else squared_error(E, tiles)


def primitives_gradient(state, terms, V=None):
    """``dF/dW_hat`` of shape ``(K, D, L)``, at the unit-norm primitives.

    ``V`` gives the samples' lengths to a pen-path term (unused without one).
    """
    E = state.E
    if terms.pen_space:
        E = effective_residual(E, terms.data_term(state.E if V is None else V))
    return correlate_codes(
        state.events, E, state.n_components, terms.atom_length, terms.n_jobs
    )


def tangent(G, W_hat):
    """``G`` with its radial part along each unit-norm primitive removed."""
    radial = np.einsum("kdl,kdl->k", G, W_hat)
    return G - radial[:, None, None] * W_hat


def _fft_length(n_timesteps, max_lag):
    return sp_fft.next_fast_len(n_timesteps + max_lag, real=True)


def codes_lipschitz(W, terms):
    """Upper bound on the curvature of F in H, used for the first code step."""
    W_hat = sp_fft.rfft(W, n=_fft_length(terms.n_timesteps, terms.atom_length))
    per_frequency = np.linalg.svd(W_hat.transpose(2, 0, 1), compute_uv=False)
    bound = float(per_frequency.max()) ** 2
    bound *= curvature_factor(terms.path_weight, terms.end_weight, terms.n_timesteps)
    for penalty in terms.penalties:
        bound += penalty.lipschitz(W.shape[0])
    return bound


def _joined_events(found):
    """The :class:`Events` of all samples from the blocks' events
    (:class:`~shiftnmf.primitives._code_step.NewEvents`), which it empties."""
    counts = np.concatenate([part.count for part in found])
    start = np.zeros(counts.size + 1, dtype=np.int64)
    np.cumsum(counts, out=start[1:])
    return Events(*_concatenated_fields(found), start)


def _concatenated_fields(parts):
    """The ``k``, ``t`` and ``value`` arrays of ``parts``, each concatenated.

    ``parts`` (a list of tuples that start with those three) is emptied, and
    each part of a field is let go as soon as it is copied: where the codes
    are dense, as in the first iterations, the events held twice are then
    one part's of one field.
    """
    columns = [[part[i] for part in parts] for i in range(3)]
    parts.clear()
    joined = []
    for column in columns:
        out = _mapped(sum(a.size for a in column), column[0].dtype)
        at = 0
        for j in range(len(column)):
            size = column[j].size
            out[at : at + size] = column[j]
            column[j] = None
            at += size
        joined.append(out)
    return joined


def _mapped(size, dtype):
    """An uninitialised 1-D array, in its own anonymous memory map if large.

    The codes' events are the largest arrays of a fit, made once per step and
    let go a step or two later. From the heap, glibc kept much of their
    memory after they went (it raises its threshold for mapping an
    allocation to the size of the last large one freed, and returns the heap
    only from its top), so a long fit's resident memory ran 50 to 70 MB an
    hour of data above what it held. A private map goes back to the system
    with its array; it is faulted in at once, since every entry is written
    next.
    """
    dtype = np.dtype(dtype)
    nbytes = size * dtype.itemsize
    # No map is empty; Windows has no private anonymous maps.
    if nbytes < max(_MAPPED_BYTES, 1) or not hasattr(mmap, "MAP_PRIVATE"):
        return np.empty(size, dtype)
    flags = mmap.MAP_PRIVATE | getattr(mmap, "MAP_POPULATE", 0)  # Linux only
    return np.frombuffer(mmap.mmap(-1, nbytes, flags=flags), dtype)


def momentum_codes_step(
    V, state, previous, momentum, W, step, terms, support=None, last_start=None,
    field=None,
):  # fmt: skip
    """An accelerated (FISTA) projected-gradient step on the codes of every sample.

    The step is taken from ``Y = H + beta (H - H_prev)`` with the per-sample
    momentum ``beta`` of FISTA. Each sample's step size is halved until the
    sufficient-decrease condition
    ``f(H+) <= f(Y) + <G, H+ - Y> + ||H+ - Y||^2 / (2 step)`` holds, and grown for
    the next call where the first try was accepted. Where the result would
    raise a sample's objective, that sample keeps its codes and its momentum
    restarts, so F never increases.

    With a boolean ``support`` (shape of the codes, ``(K, N, T)``), codes outside
    it are held at zero: the projection is onto ``{H >= 0, H = 0 off it}``.
    Likewise the codes of sample ``n`` after ``last_start[n]`` stay zero (None:
    no limit). ``field`` ``(N, T)`` adds a penalty linear in each sample's
    activity (see :class:`~shiftnmf.primitives._penalties.Weights`; None: none),
    which ``state.pen`` must include.

    Returns the new state, momentum, step sizes, and masks of the samples that
    restarted and of those whose codes moved (the others gave up backtracking).
    """
    momentum_next = (1.0 + np.sqrt(1.0 + 4.0 * momentum**2)) / 2.0
    dtype = state.E.dtype
    beta = ((momentum - 1.0) / momentum_next).astype(dtype)
    E_new = np.empty_like(state.E)
    rec_new, pen_new = np.empty_like(state.rec), np.empty_like(state.pen)
    step = step.copy()
    N, _, T = state.E.shape
    K = state.n_components
    moved = np.empty(N, dtype=bool)
    restart = np.empty(N, dtype=bool)
    W = W.astype(dtype, copy=False)
    ends = terms.data_ends(V)
    if last_start is None and ends is not None:
        # A code from a sample's end on draws nothing it is measured on: it
        # only costs, and the step need not look for candidates there.
        last_start = ends - 1
    constraints = Constraints(
        # C order, as every other array, so that one compiled code step serves
        # all calls (a support taken for some samples is in any layout).
        np.zeros((0, 0, 0), dtype=bool)
        if support is None
        else np.ascontiguousarray(support),
        np.full(N, T - 1, dtype=np.int64) if last_start is None else last_start,
        sample_ends(ends, N, T),
    )
    penalty = terms.weights(field)
    search = Search(_MAX_BACKTRACKS, _GROW, 16 * float(np.finfo(dtype).eps))
    data_term = terms.data_term(V) if terms.pen_space else None

    W_cols = np.ascontiguousarray(W.reshape(W.shape[0], -1).T)
    now, before = state.events, previous.events
    current = Now(state.E, state.rec, state.pen, now.k, now.t, now.value, now.start)
    past = Before(previous.E, before.k, before.t, before.value, before.start)
    result = Result(E_new, rec_new, pen_new, moved, restart)
    rows = blocks(N, block_rows(W.shape[1], terms.atom_length, T, V.itemsize))
    found = [None] * len(rows)

    def step_rows(index, room):
        block = rows[index]
        b = block.stop - block.start
        events = NewEvents(*(a[: b * K * T] for a in room), np.empty(b, np.int64))
        code_step(
            V, current, past, (block.start, block.stop), beta, (W, W_cols),
            penalty, data_term, constraints, step, search, result, events,
        )  # fmt: skip
        used = int(events.count.sum())
        found[index] = NewEvents(
            events.k[:used].copy(), events.t[:used].copy(),
            events.value[:used].copy(), events.count,
        )  # fmt: skip

    def step_share(part):
        # Room for every code of a block, reused by the share's blocks: a new
        # one for each block left the heap fragmented, which held on to
        # memory after the step.
        size = max(rows[i].stop - rows[i].start for i in range(*part)) * K * T
        room = (np.empty(size, np.int32), np.empty(size, np.int32))
        room += (np.empty(size, dtype),)
        for index in range(*part):
            step_rows(index, room)

    # One contiguous share of blocks per thread: a task per block cost more
    # in handing out than the threads gained.
    parts = shares(len(rows), terms.n_jobs)
    for_each(step_share, parts, len(parts))
    new = State(_joined_events(found), K, E_new, rec_new, pen_new)
    momentum = np.where(restart, 1.0, momentum_next)
    return new, momentum, step, restart, moved


def tiled_codes_step(
    V, state, previous, momentum, W, step, terms, last_start, tiles, slow=None
):  # fmt: skip
    """A code step of every row of ``tiles``, in their two passes.

    In its pass a tile is stepped as a sample whose data are its span of the
    sample less the fixed neighbours' reconstruction, with its competition
    with their codes as a ``field``; the shared halos of the residual are
    brought up to date after each pass (:mod:`shiftnmf.primitives._tiles`).
    ``slow`` ``(n_rows, T)`` is the rows' own linear penalty
    (:meth:`Terms.slow_field`; None: none), part of each row's own penalty.
    ``previous.E`` is not used: the previous codes' residual is recomputed
    against each pass's data. So ``state.E`` is brought up to date in place
    and becomes the new state's: the codes before it need none.

    Returns the new state, momentum and step sizes.
    """
    K = state.n_components
    E = state.E
    momentum, step = momentum.copy(), step.copy()
    pen, own = state.pen.copy(), state.own.copy()
    stepped = []  # the new events of each pass
    for number, (rows, inner) in enumerate(tiles.passes):
        # The first pass's neighbours keep their codes; the second's are the
        # first pass's rows, just stepped (numbered from row 0, as they are).
        parts = row_penalties(
            state.events, tiles, terms, rows, own=False,
            neighbours=stepped[0] if stepped else None,
        )  # fmt: skip
        now = State(
            slice_events(state.events, rows), K, E[rows], half_squared_norms(E[rows]),
            own[rows] + parts.cross,
        )  # fmt: skip
        field = parts.field if slow is None else parts.field + slow[rows]
        data = pass_data(V[rows], now.E, now.events, W, inner.start)
        before = slice_events(previous.events, rows)
        # Rows that restart their momentum do not read the codes before (the
        # step's extrapolation weighs them by 0), so where all restart, as
        # in the first iterations, their residual is not computed.
        E_before = (
            now.E
            if np.all(momentum[rows] == 1.0)
            else residual(data, before, W, terms.n_jobs)
        )
        new, momentum[rows], step[rows], _, _ = momentum_codes_step(
            data, now, State(before, K, E_before, None, None), momentum[rows], W,
            step[rows], terms, last_start=last_start[rows], field=field,
        )  # fmt: skip
        del now, data, E_before
        E[rows] = new.E
        own[rows] = new.pen - field_term(new.events, parts.field)
        # The competition of two neighbours is counted in the second one's
        # pass only, so that the rows' penalties sum to F's.
        pen[rows] = own[rows] if number == 0 else new.pen
        share_halos(E, rows, tiles)
        stepped.append(new.events)
        del new
    # The passes are the rows in order, each counted from its first row.
    start = np.concatenate(
        [stepped[0].start, stepped[1].start[1:] + stepped[0].start[-1]]
    )
    events = Events(*_concatenated_fields(stepped), start)
    return State(events, K, E, None, pen, own), momentum, step


class SphereStep(NamedTuple):
    """The outcome of :func:`sphere_step`."""

    W: np.ndarray | None  # the accepted primitives; None: no step was taken
    f: float | None  # the objective there
    extra: object  # what the objective returned with it
    mu: float  # the step size for the next step


def sphere_step(W, G, mu, f, objective, *, slack=0.0):
    """An Armijo (backtracking) step of unit-norm primitives ``W`` along ``-G``.

    ``G`` is a gradient with its radial part removed (:func:`tangent`), ``f``
    the objective at ``W``, and ``objective(W1)`` returns the objective at
    trial primitives ``W1`` with anything the caller wants to keep of that
    evaluation. The trial ``W - mu G``, renormalised, is accepted once its
    objective is at most ``f - _ARMIJO mu ||G||^2 + slack``; until then ``mu``
    is halved, at most ``_MAX_BACKTRACKS`` times. A first trial accepted
    grows ``mu`` for the next step. The primitives' step of :func:`fit` and
    of ``partial_fit`` (:func:`~shiftnmf.primitives._online.surrogate_step`)
    are both this rule.

    Returns a :class:`SphereStep`; its ``W`` is None where ``G`` is zero or no
    trial was accepted (``mu`` is then the last one tried, halved).
    """
    g2 = float(np.einsum("kdl,kdl->", G, G, dtype=np.float64))
    if g2 == 0.0:
        return SphereStep(None, None, None, mu)
    for attempt in range(_MAX_BACKTRACKS + 1):
        W1 = unit_normalize(W - W.dtype.type(mu) * G)
        f1, extra = objective(W1)
        if f1 <= f - _ARMIJO * mu * g2 + slack:
            return SphereStep(W1, f1, extra, mu * (_GROW if attempt == 0 else 1.0))
        mu *= 0.5
    return SphereStep(None, None, None, mu)


def primitives_step(V, state, W, mu, terms, tiles=None):
    """One gradient step on the unit-norm primitives ``W`` (:func:`sphere_step`).

    The data term is evaluated at the codes of ``state``; a slack of a few
    rounding errors of it keeps a step that only rounding would reject.

    Returns the new primitives, the updated state and step size.
    """
    G = tangent(primitives_gradient(state, terms, V), W)
    rec_old = _squared_error(state.E, state.rec, tiles)
    ends = terms.data_ends(V)  # once, not at every trial of the step

    def data_term(W1):
        E1 = residual(V, state.events, W1, terms.n_jobs, ends)
        if tiles is not None:
            fold(E1, V, tiles)
        rec1 = None if tiles is not None else data_terms(E1, V, terms)
        return _squared_error(E1, rec1, tiles), (E1, rec1)

    slack = 16 * np.finfo(W.dtype).eps * rec_old
    step = sphere_step(W, G, mu, rec_old, data_term, slack=slack)
    if step.W is None:
        return W, state, step.mu
    E1, rec1 = step.extra
    return step.W, replace(state, E=E1, rec=rec1), step.mu


def primitives_lipschitz(events, n_components, n_timesteps, terms):
    """Upper bound on the curvature of F in W at the codes of ``events``.

    Used for the first primitive step. The codes ``(N, T)`` of one primitive
    at a time are made dense, which bounds the memory of them and their
    spectra.
    """
    n_fft = _fft_length(terms.n_timesteps, terms.atom_length)
    power = np.zeros(n_fft // 2 + 1)
    n_samples = events.start.size - 1
    codes = np.empty((n_samples, n_timesteps), events.value.dtype)
    # Samples of about 2**18 events at a time: index arrays over all events
    # would outgrow the codes when they start dense.
    chunks = blocks(n_samples, max(1, (n_samples << 18) // max(events.k.size, 1)))
    for k in range(n_components):
        codes[:] = 0
        for chunk in chunks:
            part = slice_events(events, chunk)
            mine = part.k == k
            rows = chunk.start + event_samples(part)[mine]
            codes[rows, part.t[mine]] = part.value[mine]
        H_hat = sp_fft.rfft(codes, n=n_fft)
        power += np.einsum("nf,nf->f", H_hat, H_hat.conj()).real
    factor = curvature_factor(terms.path_weight, terms.end_weight, terms.n_timesteps)
    return max(float(power.max()) * factor, np.finfo(np.float64).tiny)


def largest_windows(E, atom_length, count):
    """The ``count`` windows of residual ``E`` ``(N, D, T)`` with the most energy.

    Each window is the most energetic one of its sample, and the samples are
    taken in order of that energy (ties in sample order). Returns the energies
    ``(m,)`` and the windows sign-flipped, ``(m, D, L)``, ``m = min(count, N)``.
    """
    L = atom_length
    energy = np.einsum("ndt,ndt->nt", E, E)
    cumulative = np.concatenate(
        [np.zeros((energy.shape[0], 1), energy.dtype), np.cumsum(energy, axis=1)],
        axis=1,
    )
    window_energy = cumulative[:, L:] - cumulative[:, :-L]
    best_start = window_energy.argmax(axis=1)
    best_energy = window_energy[np.arange(energy.shape[0]), best_start]
    samples = np.argsort(-best_energy, kind="stable")[:count]
    windows = np.empty((samples.size, E.shape[1], L), E.dtype)
    for i, n in enumerate(samples):
        windows[i] = -E[n, :, best_start[n] : best_start[n] + L]
    return best_energy[samples], windows


def reseed(W, windows, dead):
    """``W`` with its ``dead`` primitives replaced, in order, by ``windows``.

    The windows are scaled to unit norm; a primitive whose window has zero norm,
    or for which no window is left, is kept.
    """
    W = W.copy()
    for k, window in zip(np.flatnonzero(dead), windows, strict=False):
        norm = np.sqrt(np.sum(window * window))
        if norm > 0:
            W[k] = window / norm
    return W


def reseed_dead_primitives(W, E, dead):
    """Replace primitives with no activations by the largest windows of ``E``.

    ``E`` is the residual ``R - V`` ``(N, D, T)``. The windows are taken from
    different samples, sign-flipped so that a positive activation explains
    them; F does not change (those codes are zero).
    """
    return reseed(W, largest_windows(E, W.shape[2], int(dead.sum()))[1], dead)


def fit(
    V, W, H, terms, *, max_iter, tol, last_start=None, reseed_interval=10,
    callback=None, tiles=None, dense=True,
):  # fmt: skip
    """Alternate code and primitive steps from ``(W, H)`` until F settles.

    The code steps carry per-sample momentum across primitive steps; the previous
    codes' residual is recomputed with the new primitives so that the
    extrapolation stays exact. Codes of sample ``n`` after ``last_start[n]`` are
    held at zero (None: no limit), those of ``H`` included. With
    :class:`~shiftnmf.primitives._tiles.Tiles`, ``V``, ``H`` and ``last_start``
    are the rows of long samples laid out as tiles, and F is the samples'.

    Parameters
    ----------
    V : ndarray (N, D, T)
    W : ndarray (K, D, L), unit-norm initial primitives
    H : ndarray (N, K, T), non-negative initial codes, or None: all zero. Codes
        that start at zero give the primitives no curvature: the first
        primitive step's size then comes from the first code step's codes.
    dense : bool, return the codes as a dense array or as their
        :class:`~shiftnmf.primitives._convolution.Events` (in the order of
        :func:`~shiftnmf.primitives._convolution.find_events`)

    Returns
    -------
    W : ndarray (K, D, L), unit-norm primitives
    H : ndarray (N, K, T), or Events, the codes at the last iteration
    objective : list of float, F before the first and after every iteration
    n_iter : int
    n_reseeded : int, primitives re-seeded because they had lost all activations
    """
    if tiles is not None and terms.pen_space:
        raise NotImplementedError(
            "The pen-space data term (path_weight, end_weight) is not supported "
            "for samples fitted as tiles; set both to 0 to fit long recordings."
        )
    if tiles is not None:
        # A tile's row may end in a still stretch of its sample, which is
        # data: every row, short samples' too, is cut at the array's end.
        terms = replace(terms, cut_at_end=False)
    V, W, H = _kernel_arrays(V, W, H)
    # Threads share the blocks of samples (see _threads); BLAS in each block
    # stays single-threaded, since its small products gain nothing from more.
    with threadpool_limits(1, user_api="blas"):
        # Handed over in a list that _fit empties, so that no frame holds the
        # first state (and its residual) once the fit has stepped past it.
        first = [_initial_state(V, W, H, terms, last_start, tiles)]
        del H  # the state holds the codes' events; the dense arrays can go
        W, events, objective, n_iter, n_reseeded = _fit(
            V, W, first, terms, max_iter, tol, last_start, reseed_interval,
            callback, tiles,
        )  # fmt: skip
    codes = (
        dense_codes(events, W.shape[0], V.shape[2]) if dense else ordered_events(events)
    )
    return W, codes, objective, n_iter, n_reseeded


def _kernel_arrays(V, *others):
    """``V`` and ``others`` C-contiguous, writable and of ``V``'s dtype.

    The compiled kernels are specialised on layout and writability as well as
    dtype: arrays normalised here let each kernel compile once per dtype,
    whatever the caller passed (read-only memory maps, Fortran order, ...).
    """
    V = np.require(V, requirements=("C", "W", "A"))
    others = [
        None if a is None else np.require(a, V.dtype, requirements=("C", "W", "A"))
        for a in others
    ]
    return (V, *others)


def _initial_state(V, W, H, terms, last_start, tiles):
    """The :class:`State` of the codes ``H`` (None: all zero) cut at ``last_start``."""
    Hk = None if H is None else _cut_codes_major(H, last_start)
    return evaluate(V, Hk, W, terms, tiles)


def _cut_codes_major(H, last_start):
    """:func:`codes_major` of ``H`` ``(N, K, T)`` with the codes after each
    sample's ``last_start`` zeroed."""
    if last_start is None:
        return codes_major(H)
    # One pass into zeroed memory: a cut copy, then its transposed copy, took
    # 0.3 s for the 1422 letters' noise codes, a tenth of that.
    Hk = np.zeros((H.shape[1], H.shape[0], H.shape[2]), H.dtype)
    keep = np.arange(H.shape[2]) <= last_start[:, None]
    np.copyto(Hk, H.transpose(1, 0, 2), where=keep[None])
    return Hk


def _fit(
    V, W, first, terms, max_iter, tol, last_start, reseed_interval, callback, tiles
):  # fmt: skip
    previous = state = first.pop()
    field = terms.slow_field(V, tiles)
    ends = terms.data_ends(V)
    momentum = np.ones(V.shape[0])
    step = np.full(V.shape[0], 1.0 / codes_lipschitz(W, terms))
    # None while the codes are all zero (their primitives' gradient is too).
    mu = _first_primitive_step(state, V.shape[2], terms)
    objective = [_objective(state, tiles)]
    n_reseeded = 0
    n_iter = 0
    for n_iter in range(1, max_iter + 1):
        if tiles is None:
            new, momentum, step, _, _ = momentum_codes_step(
                V, state, previous, momentum, W, step, terms, last_start=last_start,
                field=field,
            )  # fmt: skip
        else:
            new, momentum, step = tiled_codes_step(
                V, state, previous, momentum, W, step, terms, last_start, tiles,
                field,
            )  # fmt: skip
        previous, state = state, new
        del new  # its residual goes once the primitives move
        if tiles is not None:
            # The tiled step recomputes the previous codes' residual pass by
            # pass, and dense rows step on without their previous codes.
            kept, dense = dense_rows_dropped(previous.events, W.shape[0], tiles)
            previous = replace(previous, events=kept, E=None)
            momentum[dense] = 1.0
            del kept
        if mu is None:
            mu = _first_primitive_step(state, V.shape[2], terms, _FROM_ZERO_REACH)
        W, state, mu = primitives_step(V, state, W, mu, terms, tiles)
        if tiles is None:
            previous.E = residual(V, previous.events, W, terms.n_jobs, ends)
        if reseed_interval and n_iter % reseed_interval == 0:
            dead = dead_primitives(state.events, W.shape[0])
            if dead.any():
                W = reseed_dead_primitives(W, state.E, dead)
                n_reseeded += int(dead.sum())
                # The previous codes may use the replaced primitives: restart.
                previous, momentum = state, np.ones_like(momentum)
        objective.append(_objective(state, tiles))
        if callback is not None:
            callback(n_iter, objective[-1])
        last = objective[-2]
        if tol > 0 and last - objective[-1] <= tol * abs(last):
            break
    return W, state.events, objective, n_iter, n_reseeded


def _first_primitive_step(state, n_timesteps, terms, reach=1.0):
    """``reach`` over the primitives' curvature bound at the codes of ``state``
    (None where they are all zero)."""
    if state.events.k.size == 0:
        return None
    return reach / primitives_lipschitz(
        state.events, state.n_components, n_timesteps, terms
    )


def encode(V, W, terms, *, max_iter, tol, H0=None, support=None, last_start=None):
    """Codes of ``V`` for fixed primitives ``W``, every sample solved on its own.

    Accelerated projected gradient (:func:`momentum_codes_step`) from ``H0``
    (default: zero codes); a sample stops once a step lowers its objective by
    less than ``tol`` times its value. A boolean ``support`` holds the codes
    outside it at zero, and so does ``last_start`` after each sample's entry.
    ``H0``, ``support`` and the result are ``(N, K, T)``.

    The samples are independent, so ``terms.n_jobs`` threads each encode
    their own share of them from start to end: the codes are those of one
    thread, and no thread waits for the others at every step.

    Returns
    -------
    H : ndarray (N, K, T)
    n_iter : ndarray of int (N,), code steps used per sample
    """
    V, W, H0 = _kernel_arrays(V, W, H0)
    n_samples = V.shape[0]
    one_thread = replace(terms, n_jobs=1)
    parts = shares(n_samples, terms.n_jobs)
    if len(parts) <= 1:
        with threadpool_limits(1, user_api="blas"):
            return _encode(V, W, one_thread, max_iter, tol, H0, support, last_start)
    H = np.empty((n_samples, W.shape[0], terms.n_timesteps), V.dtype)
    n_iter = np.empty(n_samples, dtype=int)

    def encode_share(part):
        rows = slice(*part)
        H[rows], n_iter[rows] = _encode(
            V[rows], W, one_thread, max_iter, tol,
            *(None if a is None else a[rows] for a in (H0, support, last_start)),
        )  # fmt: skip

    with threadpool_limits(1, user_api="blas"):
        for_each(encode_share, parts, len(parts))
    return H, n_iter


def _encode(V, W, terms, max_iter, tol, H0, support, last_start):
    n_samples = V.shape[0]
    K, T = W.shape[0], terms.n_timesteps
    H_out = np.zeros((n_samples, K, T), dtype=V.dtype)
    support = None if support is None else codes_major(support)
    n_iter = np.zeros(n_samples, dtype=int)
    rows = np.arange(n_samples)  # which samples the working arrays hold
    # Dense initial codes only as a temporary: the state holds their events.
    state = evaluate(
        V,
        np.zeros((K, n_samples, T), V.dtype)
        if H0 is None
        else _cut_codes_major(H0, last_start),
        W,
        terms,
    )
    previous = state
    step = np.full(n_samples, 1.0 / codes_lipschitz(W, terms))
    momentum = np.ones(n_samples)
    # The samples still stepped, taken anew only when some finish.
    field = terms.slow_field(V)
    active = (V, support, last_start, field)
    for _ in range(max_iter):
        plain = momentum == 1.0  # this step has no extrapolation
        new, momentum, step, restart, moved = momentum_codes_step(
            active[0], state, previous, momentum, W, step, terms, *active[1:]
        )
        n_iter[rows] += 1
        decrease = state.f - new.f
        # A plain step that raises f can only do so by rounding: the sample has
        # converged to the precision of its dtype.
        settled = ~moved | (decrease <= tol * np.maximum(np.abs(state.f), 1e-300))
        done = (restart & plain) | (~restart & settled)
        previous, state = state, new
        if done.any():
            finished = np.flatnonzero(done)
            _write_codes(H_out, rows[finished], take_events(state.events, finished))
            keep = np.flatnonzero(~done)
            rows, step, momentum = rows[keep], step[keep], momentum[keep]
            state, previous = state.take(keep), previous.take(keep)
            active = (
                V[rows],
                None if support is None else support[:, rows],
                None if last_start is None else last_start[rows],
                None if field is None else field[rows],
            )
        if rows.size == 0:
            break
    _write_codes(H_out, rows, state.events)
    return H_out, n_iter


def _write_codes(H, rows, events):
    """Write ``events`` into ``H`` ``(N, K, T)``; ``rows`` numbers their samples."""
    H[rows[event_samples(events)], events.k, events.t] = events.value


def debias(V, W, H, terms, *, max_iter, tol):
    """Refit the amplitudes of the events in ``H`` by non-negative least squares.

    The events (non-zero entries) are kept and the penalties dropped (all
    that :meth:`Terms.debiased` leaves out), which undoes the shrinkage of the
    amplitudes by the L1 and competition terms; the end point's weight is
    ``end_weight + debias_end_weight`` and the pen path's ``path_weight +
    debias_path_weight``. Starting from ``H`` the refit's data
    term can only go down.

    With no penalty left, each sample's refit is a least-squares problem in
    its few events (the pen-space terms add rows to it): samples with at most
    ``_EXACT_EVENTS`` of them are solved exactly (:func:`exact_amplitudes`);
    the others, and every sample under a kept penalty, by the
    projected-gradient steps of :func:`encode` on the support (``max_iter``,
    ``tol``).
    """
    V, W, H = _kernel_arrays(V, W, H)
    plain = terms.debiased()
    if plain.penalties:
        return _refit_on_support(V, W, H, plain, max_iter, tol)
    weights = dict(end_weight=plain.end_weight, path_weight=plain.path_weight)
    few = np.count_nonzero(H, axis=(1, 2)) <= _EXACT_EVENTS
    ends = terms.data_ends(V)
    if few.all():  # no copies of the codes where every sample is solved exactly
        return exact_amplitudes(V, W, H, terms.n_jobs, ends=ends, **weights)
    refit = np.empty_like(H)
    refit[few] = exact_amplitudes(
        V[few], W, H[few], terms.n_jobs, ends=None if ends is None else ends[few],
        **weights,
    )  # fmt: skip
    refit[~few] = _refit_on_support(V[~few], W, H[~few], plain, max_iter, tol)
    return refit


# The largest number of events of a sample that debiasing solves exactly. The
# active-set solver's cost grows about with the cube of the events, the
# projected-gradient steps' only linearly; letters have about 5.
_EXACT_EVENTS = 64


def _refit_on_support(V, W, H, plain, max_iter, tol):
    return encode(V, W, plain, max_iter=max_iter, tol=tol, H0=H, support=H > 0)[0]


def exact_amplitudes(
    V, W, H, n_jobs=None, *, end_weight=0.0, path_weight=0.0, ends=None
):  # fmt: skip
    r"""The non-negative least-squares amplitudes of the events of ``H`` ``(N, K, T)``.

    Each sample's columns are its events' primitives, shifted and truncated to
    the series (eq. 2); Lawson and Hanson's active-set method solves the
    sample exactly, in float64: compiled, on the normal equations, for the
    plain data term (:func:`~shiftnmf.primitives._amplitudes.plain_amplitudes`),
    and by :func:`scipy.optimize.nnls` on the columns where the pen-space
    terms add rows or the columns are linearly dependent. The pen-space terms
    of :mod:`~shiftnmf.primitives._pen_term` are more rows of the same
    problem, times the root of their weight: the end-point term
    (``end_weight``) ``D`` rows, each column's sum over time and the data's;
    the pen-path term (``path_weight``) ``D * T_n`` rows, the columns' and the
    data's running sums over the sample's own ``T_n`` steps. ``n_jobs``
    threads share the samples. ``ends`` ``(N,)`` cuts each sample's columns
    and data at its own end (None: at ``T``). Returns the refitted codes, of
    ``V``'s dtype.
    """
    N, D, T = V.shape
    L = W.shape[2]
    refit = np.zeros(H.shape, V.dtype)
    W64 = W.astype(np.float64)
    V64 = np.ascontiguousarray(V, dtype=np.float64)
    channels, lags = np.arange(D)[None, :, None], np.arange(L)[None, None, :]
    samples, ks, ts = np.nonzero(H)  # sample by sample
    bounds = np.searchsorted(samples, np.arange(N + 1))
    lengths = data_lengths(V) if path_weight else None

    def refit_sample(n):
        k, t = ks[bounds[n] : bounds[n + 1]], ts[bounds[n] : bounds[n + 1]]
        if k.size:
            # Room for whole primitives past the end, which the truncation drops.
            columns = np.zeros((k.size, D, T + L))
            columns[
                np.arange(k.size)[:, None, None], channels, t[:, None, None] + lags
            ] = W64[k]
            stop = T if ends is None else ends[n]
            columns = columns[:, :, :stop]
            data = V64[n, :, :stop]
            rows, targets = [columns.reshape(k.size, -1).T], [data.reshape(-1)]
            if end_weight:
                root = np.sqrt(end_weight)
                rows.append(root * columns.sum(axis=2).T)
                targets.append(root * data.sum(axis=1))
            if path_weight:
                root, steps = np.sqrt(path_weight), lengths[n]
                paths = np.cumsum(columns[:, :, :steps], axis=2)
                rows.append(root * paths.reshape(k.size, D * steps).T)
                targets.append(root * np.cumsum(data[:, :steps], axis=1).reshape(-1))
            refit[n, k, t] = nnls(np.vstack(rows), np.concatenate(targets))[0]

    def refit_share(part):
        first, stop = part
        left = range(first, stop)
        if not (end_weight or path_weight or ends is not None):
            lo, hi = bounds[first], bounds[stop]
            values = np.zeros(hi - lo)
            solved = plain_amplitudes(
                V64[first:stop], W64, ks[lo:hi], ts[lo:hi],
                bounds[first : stop + 1] - lo, values,
            )  # fmt: skip
            refit[samples[lo:hi], ks[lo:hi], ts[lo:hi]] = values
            left = first + np.flatnonzero(~solved)
        for n in left:
            refit_sample(n)

    parts = shares(N, n_jobs)
    for_each(refit_share, parts, len(parts))
    return refit
