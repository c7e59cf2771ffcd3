"""The samples as the solver's rows.

Every row of the solver's arrays is one sample, or for :func:`training_rows`
one tile of a long sample (:mod:`shiftnmf.primitives._tiles`). This module says
where each row's codes may start (the ``boundary`` rule), lays training
samples out as rows, and brings the rows' codes and error back to the samples.
"""

from typing import NamedTuple

import numpy as np

from .._validation import data_lengths
from . import _tiles
from ._convolution import convolve, cut_at_ends


class Rows(NamedTuple):
    """Training samples as the solver's rows."""

    V: np.ndarray  # (n_rows, D, T) the rows' data
    last_start: np.ndarray | None  # (n_rows,) see last_starts; None: any step
    tiles: _tiles.Tiles | None  # where the rows come from; None: the samples


def last_starts(samples, atom_length, *, inside):
    """Last step at which each sample may start a primitive (None: any).

    With ``inside`` a primitive must end within its sample's data (up to its
    last non-zero step); a sample that ends, but sooner than ``atom_length``
    steps, is a ValueError. ``samples`` is a 3-D array or a list of
    ``(D, T_i)`` arrays.
    """
    if not inside:
        return None
    lengths = data_lengths(samples)
    short = np.flatnonzero((lengths > 0) & (lengths < atom_length))
    if short.size:
        n = int(short[0])
        raise ValueError(
            f"Trajectory {n} ends (its last non-zero step) after {lengths[n]} "
            f"steps, fewer than atom_length = {atom_length}; with "
            "boundary='inside' each primitive must fit within its sample. Use "
            "a shorter atom_length or boundary='cut'."
        )
    return (lengths - atom_length).astype(np.int64)


def training_rows(samples, dtype, atom_length, width, *, inside):
    """The :class:`Rows` that :func:`~shiftnmf.primitives._solver.fit` learns from.

    ``samples`` is a 3-D array (the rows as it is when no sample is long
    enough to be tiled) or a list of ``(D, T_i)`` arrays; ``width`` is the
    competition kernel's.
    """
    last_start = last_starts(samples, atom_length, inside=inside)
    lengths = data_lengths(samples)
    tiles = _tiles.plan(lengths, atom_length, width)
    if tiles is None:
        return Rows(samples, last_start, None)
    starts = _tiles.row_last_starts(tiles, lengths, atom_length, inside=inside)
    return Rows(_tiles.tile_rows(samples, tiles, dtype), starts, tiles)


def sample_codes(H, tiles, shape):
    """The fit's codes of the solver's rows, on the samples' own time axes."""
    if tiles is None:
        return H
    codes = np.zeros(shape, H.dtype)
    # A tile's codes lie in its core; a short sample's row is the sample.
    spans = np.where(tiles.tiled, tiles.core, H.shape[2])
    for row, (n, start) in enumerate(zip(tiles.sample, tiles.offset, strict=True)):
        stop = min(start + spans[row], shape[2])
        codes[n, :, start:stop] = H[row, :, : stop - start]
    return codes


def reconstruction_error(rows, events, W, ends=None):
    """``||V - R||`` of the samples, from the :class:`Events` of the codes of
    their :class:`Rows` (in :func:`find_events`'s order), each cut at its
    step ``ends[n]`` (None: at the end of the rows)."""
    if rows.tiles is None:
        V = rows.V
        W = np.ascontiguousarray(W, dtype=V.dtype)
        E = cut_at_ends(convolve(events, W, V.shape[0], V.shape[2]) - V, ends)
        return float(np.sqrt(np.sum(E * E)))
    return _tiles.reconstruction_error(rows.V, events, W, rows.tiles)
