"""Long samples fitted as tiles: rows of one array, stepped in two passes.

The solver gives every sample one step size, one momentum and one block of
work, so a long recording fitted in one piece converges slower, and to a worse
objective, than the same data cut into pieces (see :ref:`scaling`). ``fit``
therefore lays a long sample out as *tiles*: consecutive rows of the solver's
``(n_rows, D, T)`` array, tile ``j`` holding the sample's steps
``[j C, j C + T)`` with ``T = C + L - 1``. Tile ``j``'s codes lie in its
*core* ``[0, C)`` (the cores tile the sample), so each of its primitives ends
within the row. Every row holds the whole sample's residual over its span:
its first and last ``L - 1`` steps, shared with the neighbouring tiles, hold
their reconstructions too (:func:`fold`).

Tiles two apart do not interact (the core is at least as long as a primitive
and as the competition's reach), so the code step is a block coordinate
descent in two passes: the even tiles (with the short samples) step while the
odd ones are held fixed, then the odd tiles. In its pass a tile is an
ordinary sample of the solver: its data are the sample less the fixed
neighbours' reconstruction, and its competition with their codes is a
penalty linear in its own codes (the ``field`` of
:class:`~shiftnmf.primitives._penalties.Weights`). So every tile has its own
step size, momentum and restarts, and ``F`` stays exactly the objective of
the whole samples: where the tiles are cut changes the optimiser's path, not
the problem.
"""

import math
from dataclasses import dataclass

import numba
import numpy as np

from ._competition import edge_field, events_competition, kernel_reach
from ._convolution import residual
from ._penalties import value_from_parts

# A sample is tiled once it is longer than this many competition reaches (or
# primitive lengths): shorter ones gain too little from it.
_LONG = 8
# Core of the tiles, in reaches, where no short sample sets the rows' length.
_CORE = 4
# A row whose codes are non-zero at more than this fraction of its core's
# entries takes its next code step without momentum (see dense_rows_dropped).
DENSE = 0.2


@dataclass(frozen=True)
class Tiles:
    """Where each row of the solver's array comes from.

    Short samples are one row each, of the rows' length ``n_timesteps``; a long
    sample is a run of tiles, rows whose codes lie in their first ``core``
    steps. The rows are ordered short samples, even tiles, odd tiles, so that
    each pass is a contiguous range of rows.
    """

    n_timesteps: int
    core: int
    sample: np.ndarray  # (n_rows,) the sample of each row
    offset: np.ndarray  # (n_rows,) the sample's step at the row's first step
    before: np.ndarray  # (n_rows,) the row of the tile before (-1: none)
    after: np.ndarray  # (n_rows,) the row of the tile after (-1: none)
    n_short: int
    n_even: int

    @property
    def tiled(self):
        """Whether each row is a tile."""
        return np.arange(self.sample.size) >= self.n_short

    @property
    def passes(self):
        """The rows stepped together, and the tiles among them, as slices.

        The short samples and the even tiles, then the odd tiles; the second
        slice of each pair counts from the first row of the pass.
        """
        middle = self.n_short + self.n_even
        return (
            (slice(0, middle), slice(self.n_short, middle)),
            (slice(middle, self.sample.size), slice(0, self.sample.size - middle)),
        )


def plan(lengths, atom_length, width):
    """The :class:`Tiles` of samples whose data span ``lengths`` steps.

    Returns None when no sample is long enough to be tiled.
    """
    # Steps over which a code reaches: a primitive's length, or the lags at
    # which it competes.
    reach = max(atom_length, kernel_reach(width) + 1)
    long = lengths > _LONG * reach
    if not long.any():
        return None
    if long.all():
        n_timesteps = _CORE * reach + atom_length - 1
    else:
        # Rows as long as the longest short sample pad none of them; the core
        # must still separate tiles two apart.
        n_timesteps = max(int(lengths[~long].max()), 2 * reach + atom_length - 1)
    core = n_timesteps - atom_length + 1
    counts = -(-lengths[long] // core)
    tile_sample = np.repeat(np.flatnonzero(long), counts)
    tile_index = np.arange(tile_sample.size) - np.repeat(
        np.cumsum(counts) - counts, counts
    )
    even = tile_index % 2 == 0
    order = np.concatenate([np.flatnonzero(even), np.flatnonzero(~even)])
    short = np.flatnonzero(~long)
    # row[i]: the row of tile i (tiles numbered sample after sample).
    row = np.empty(tile_sample.size, dtype=np.int64)
    row[order] = short.size + np.arange(tile_sample.size)
    first, last = tile_index == 0, tile_index == np.repeat(counts - 1, counts)
    before = np.full(short.size + tile_sample.size, -1, dtype=np.int64)
    after = before.copy()
    before[row[~first]] = row[np.flatnonzero(~first) - 1]
    after[row[~last]] = row[np.flatnonzero(~last) + 1]
    offset = np.concatenate([np.zeros(short.size, np.int64), core * tile_index[order]])
    return Tiles(
        n_timesteps, core, np.concatenate([short, tile_sample[order]]), offset,
        before, after, short.size, int(even.sum()),
    )  # fmt: skip


def tile_rows(samples, tiles, dtype):
    """The solver's rows ``(n_rows, D, n_timesteps)`` of ``samples``.

    ``samples`` is a 3-D array or a list of ``(D, T_i)`` arrays.
    """
    T = tiles.n_timesteps
    V = np.zeros((tiles.sample.size, samples[0].shape[0], T), dtype=dtype)
    for row, (n, a) in enumerate(zip(tiles.sample, tiles.offset, strict=True)):
        b = min(a + T, samples[n].shape[1])
        V[row, :, : b - a] = samples[n][:, a:b]
    return V


def row_last_starts(tiles, lengths, atom_length, *, inside):
    """Last step of each row at which a primitive may start.

    ``lengths`` are the samples' data spans. With ``inside`` every primitive
    ends within its sample; otherwise a short sample's codes may start up to
    the end of its row, and a long sample's up to its last step.
    """
    tiled = tiles.tiled
    if inside:
        last = lengths[tiles.sample] - atom_length
    else:
        last = np.where(tiled, lengths[tiles.sample] - 1, tiles.n_timesteps - 1)
    last = last - tiles.offset
    return np.where(tiled, np.minimum(last, tiles.core - 1), last).astype(np.int64)


def fold(E, V, tiles):
    """Each row's residual over its whole span, from the rows' own ``R - V``.

    ``E`` holds every row's own ``R - V`` (its codes' reconstruction only) and
    is overwritten: a tile's first and last ``L - 1`` steps get the
    reconstructions of the tiles before and after it.
    """
    _fold(E, V, tiles.before, tiles.after, tiles.core, tiles.n_short)
    return E


@numba.njit(cache=True)
def _fold(E, V, before, after, core, first_tile):
    n_rows, D, T = E.shape
    halo = T - core
    # The neighbours' R is their R - V plus the data, which the rows share.
    heads = np.empty((n_rows, D, halo), E.dtype)
    tails = np.empty((n_rows, D, halo), E.dtype)
    for r in range(first_tile, n_rows):
        heads[r] = E[r, :, :halo]
        tails[r] = E[r, :, core:]
    for r in range(first_tile, n_rows):
        b, a = before[r], after[r]
        for d in range(D):
            for p in range(halo):
                if b >= 0:
                    E[r, d, p] += tails[b, d, p] + V[r, d, p]
                if a >= 0:
                    E[r, d, core + p] += heads[a, d, p] + V[r, d, core + p]


def share_halos(E, rows, tiles):
    """Copy the residual of ``rows`` (a slice, just stepped) into their
    neighbours' halos."""
    first, stop, _ = rows.indices(tiles.sample.size)
    _share_halos(E, first, stop, tiles.before, tiles.after, tiles.core)


@numba.njit(cache=True)
def _share_halos(E, first, stop, before, after, core):
    D, T = E.shape[1], E.shape[2]
    halo = T - core
    for r in range(first, stop):
        b, a = before[r], after[r]
        for d in range(D):
            for p in range(halo):
                if b >= 0:
                    E[b, d, core + p] = E[r, d, p]
                if a >= 0:
                    E[a, d, p] = E[r, d, core + p]


def pass_data(V, E, events, W, first_tile):
    """The data of rows stepped together: a tile's less its neighbours' part.

    ``V``, ``E`` and ``events`` are the pass's rows, the tiles from row
    ``first_tile`` on. Since a tile's residual ``E`` includes its neighbours'
    reconstruction, ``V - R_neighbours = R_own - E``; within the core, away
    from the halos, that is ``V`` itself, so only the halos are computed.
    """
    data = V.copy()
    W = W.astype(V.dtype, copy=False)
    _pass_data(E, events.k, events.t, events.value, events.start, W, first_tile, data)
    return data


@numba.njit(cache=True)
def _pass_data(E, k, t, value, start, W, first_tile, data):
    L = W.shape[2]
    D, T = E.shape[1], E.shape[2]
    core = T - L + 1
    for n in range(first_tile, E.shape[0]):
        for d in range(D):
            for p in range(L - 1):
                data[n, d, p] = -E[n, d, p]
            for p in range(core, T):
                data[n, d, p] = -E[n, d, p]
        for e in range(start[n], start[n + 1]):
            first, v = t[e], value[e]
            # The lags that land in the head (steps < L - 1) and in the tail
            # (steps >= core); most events reach neither.
            head, tail = min(L, L - 1 - first), max(0, core - first)
            for d in range(D):
                primitive, row = W[k[e], d], data[n, d]
                for lag in range(head):
                    row[first + lag] += v * primitive[lag]
                for lag in range(tail, L):
                    row[first + lag] += v * primitive[lag]


def dense_rows_dropped(events, n_components, tiles, fraction=DENSE):
    """``events`` without the rows whose codes are dense, and those rows.

    The previous codes serve only the momentum, so a row that restarts its
    momentum needs none. In the first iterations the codes from random
    primitives are a faint haze at a quarter or more of the entries: a row
    that holds more than ``fraction`` of ``K * core`` entries (the short
    samples' rows of a mixed fit too) restarts, so that the fit does not
    hold three dense sets of codes at once (the codes before, now and after
    a step), whose events set its peak memory.
    """
    counts = np.diff(events.start)
    dense = counts > fraction * n_components * tiles.core
    if not dense.any():
        return events, dense
    keep = np.repeat(~dense, counts)
    start = np.zeros_like(events.start)
    np.cumsum(np.where(dense, 0, counts), out=start[1:])
    kept = type(events)(events.k[keep], events.t[keep], events.value[keep], start)
    return kept, dense


def squared_error(E, tiles):
    """``1/2 ||V - R||^2`` of the samples from the rows' residual ``E``."""
    short, cores = E[: tiles.n_short], E[tiles.n_short :, :, : tiles.core]
    return 0.5 * (
        np.einsum("ndt,ndt->", short, short, dtype=np.float64)
        + np.einsum("ndt,ndt->", cores, cores, dtype=np.float64)
    )


@dataclass(frozen=True)
class RowPenalties:
    """The penalties of every row's codes (float64).

    ``own`` is the penalty of the row's codes alone; ``field`` ``(n_rows, T)``
    the gradient of the competition with the neighbouring tiles' codes,
    and ``cross`` its value ``sum_t field[r, t] sum_k H[r, k, t]``.
    """

    own: np.ndarray
    field: np.ndarray
    cross: np.ndarray


def row_penalties(events, tiles, terms, rows=slice(None), *, own=True, neighbours=None):
    """The :class:`RowPenalties` of the rows ``rows`` (a slice) of the codes.

    ``events`` are the :class:`Events` of all rows: the neighbours'
    activity enters the field. ``neighbours`` (None: ``events``) gives the
    neighbours' events instead, numbered as the rows are; it need not
    hold the rows past the last neighbour. With ``own=False`` only the field
    and the cross terms are computed (``own`` is None): the solver keeps each
    row's own penalty from its last step.
    """
    first, stop, _ = rows.indices(tiles.sample.size)
    n, T = stop - first, tiles.n_timesteps
    own_pen, field, cross = np.zeros(n), np.zeros((n, T)), np.zeros(n)
    around = events if neighbours is None else neighbours
    _row_penalties(
        (events.t, events.value, events.start),
        (around.t, around.value, around.start), first, stop, tiles.before,
        tiles.after, tiles.core, T, terms.weights(), terms.reach, own,
        (own_pen, field, cross),
    )  # fmt: skip
    return RowPenalties(own_pen if own else None, field, cross)


@numba.njit(cache=True)
def _row_penalties(
    events, neighbours, first, stop, before, after, core, T, weights, m, own_too,
    out,
):  # fmt: skip
    """``m``: the lags up to which the penalties couple codes."""
    t, value, start = events
    t_around, value_around, start_around = neighbours
    width, coupling = weights.width, weights.coupling
    own, field, cross = out
    total, smoothed = np.zeros(T), np.empty(T)
    around, around_smoothed = np.empty(2 * m), np.empty(2 * m)
    for r in range(first, stop):
        i = r - first
        a, b = start[r], start[r + 1]
        if own_too:
            linear, square, h = 0.0, 0.0, 0.0
            for e in range(a, b):
                linear += value[e]
                square += np.float64(value[e]) ** 2
            if coupling > 0:
                h = events_competition(t, value, a, b, width, total, smoothed)
            own[i] = value_from_parts(weights, linear, h, square)
        # Only the coupling reaches across tiles: the other penalties are
        # sums over the codes.
        if coupling == 0:
            continue
        scale = 2 * coupling
        # The tile before reaches this one's steps -m..m from its last m
        # steps, the tile after its steps core-m..core+m from its first m.
        if before[r] >= 0:
            n = before[r]
            edge_field(
                t_around, value_around, start_around[n], start_around[n + 1],
                core - m, width, scale, around, around_smoothed, field[i], -m,
            )  # fmt: skip
        if after[r] >= 0:
            n = after[r]
            edge_field(
                t_around, value_around, start_around[n], start_around[n + 1], 0,
                width, scale, around, around_smoothed, field[i], core - m,
            )  # fmt: skip
        for e in range(a, b):
            cross[i] += field[i, t[e]] * value[e]


def field_term(events, field):
    """``sum_t field[n, t] sum_k H[n, k, t]`` of every row ``n`` of the codes."""
    out = np.zeros(field.shape[0])
    _field_term(events.t, events.value, events.start, field, out)
    return out


@numba.njit(cache=True)
def _field_term(t, value, start, field, out):
    for n in range(out.size):
        for e in range(start[n], start[n + 1]):
            out[n] += field[n, t[e]] * value[e]


def reconstruction_error(V, events, W, tiles):
    """``||V - R||`` of the samples from their rows' data ``V`` and the
    :class:`Events` of their codes."""
    E = fold(residual(V, events, W), V, tiles)
    return math.sqrt(2 * squared_error(E, tiles))
