"""Kernels of the block model: new event streams as mosaics of training blocks.

An ongoing activity (standing, running, a game of badminton) has no shape that
its recordings share. A new series of such a class is a run of blocks of
geometric length, each copied from a random training series of the class:
from the steps the block fills or a few steps from them (*anchored*, every
event at about its time: the local block bootstrap of Paparoditis and Politis,
2002), from a random start, wrapping round the class's event window (the stationary
bootstrap of Politis and Romano, 1994), or (*matched*) from the start whose
codes before it best match the new series' codes before the join, as motion
graphs join clips where the poses agree (Kovar, Gleicher and Pighin, 2002).
Splicing the codes, not the series, joins the blocks smoothly: a primitive
that starts near the end of a block overlaps the next one, as it would in a
recording.

The training events are kept as :func:`series_events` returns them; times
are steps.
"""

from typing import NamedTuple

import numpy as np
from scipy.signal import correlate

# Standard deviation, in steps, of the half-Gaussian with which matched
# joins smooth the codes they compare, so that events a step or two apart
# still match. Half: each event spreads forward only, so that a source's
# context does not feel the events after it, which the new series' context,
# ending at the join, cannot have; a symmetric kernel chose sources followed
# by silence, and the new series came out with a third fewer events.
MATCH_SMOOTHING = 2.0
# The steps an event's smoothing reaches forward.
_REACH = int(np.ceil(3 * MATCH_SMOOTHING))
# Matched joins draw among the sources whose cosine is within this of the
# best: sparse codes tie often, and always taking the first of the ties
# would copy the same stretch again and again. It is small because a window
# that starts just after an event (its smoothed tail) matches one that holds
# the event at cosine 0.98: at 0.05, every second join of a 10-step rhythm
# came a step early.
MATCH_TOLERANCE = 0.01


def series_events(H):
    """The events of every series, sorted by series and time.

    Parameters
    ----------
    H : ndarray of shape (n_samples, n_components, n_timesteps)

    Returns
    -------
    indptr : ndarray of int of shape (n_samples + 1,)
        The events of series ``n`` are entries ``indptr[n]:indptr[n + 1]``.
    component, time : ndarray of int of shape (n_events,)
    amplitude : ndarray of shape (n_events,)
    """
    series, component, time = np.nonzero(H)
    amplitude = H[series, component, time]
    order = np.lexsort((time, series))
    counts = np.bincount(series, minlength=len(H))
    indptr = np.concatenate([[0], np.cumsum(counts)])
    return indptr, component[order], time[order], amplitude[order]


def block_plan(rng, window, mean_length, anchored=False, reach=0):
    """Where each block of one new series lies and where it is copied from.

    Block lengths are geometric with mean ``mean_length`` (at least 1 step)
    and the last is cut at the window's end. Unless ``anchored``, every
    source start is uniform over the window, so that each step of a source
    is as likely to be copied. Anchored with a ``reach``, every source start
    is the block's own start moved by a uniform draw from ``-reach`` to
    ``reach`` steps, kept where the whole block lies within the window (the
    local block bootstrap of Paparoditis and Politis, 2002), so that a block
    is never wrapped round the window.

    Parameters
    ----------
    rng : RandomState instance
    window : tuple of int
        First and last step of the class's events.
    mean_length : float
        Mean block length in steps, at least 1.
    anchored : bool
        Copy every block from about the steps it fills (within ``reach``)
        instead of from a uniform start.
    reach : int, default=0
        With ``anchored``, the most steps by which a source start may lie
        from the block's own start; 0 copies every block from the steps it
        fills.

    Returns
    -------
    starts, lengths, sources : ndarray of int of shape (n_blocks,)
        Each block's first step in the new series, its length, and the step
        of the source series that it starts copying from.
    """
    first, last = window
    span = last - first + 1
    starts, lengths = [], []
    t = first
    while t <= last:
        length = min(int(rng.geometric(1.0 / mean_length)), last - t + 1)
        starts.append(t)
        lengths.append(length)
        t += length
    starts, lengths = np.array(starts), np.array(lengths)
    if not anchored:
        return starts, lengths, first + rng.randint(span, size=len(starts))
    if reach == 0:
        return starts, lengths, starts
    moved = starts + rng.randint(-reach, reach + 1, size=len(starts))
    return starts, lengths, np.clip(moved, first, last + 1 - lengths)


def copy_blocks(events, members, plan, window):
    """The events of one new series, copied block by block.

    Parameters
    ----------
    events : tuple
        :func:`series_events` of the training codes.
    members : ndarray of int of shape (n_blocks,)
        The training series each block is copied from.
    plan : tuple of ndarray
        :func:`block_plan` of the new series.
    window : tuple of int
        The class's event window, round which the sources wrap.

    Returns
    -------
    component, time : ndarray of int of shape (n_events,)
    amplitude : ndarray of shape (n_events,)
    """
    indptr, component, time, amplitude = events
    first, last = window
    span = last - first + 1
    parts = ([], [], [])
    for member, start, length, source in zip(members, *plan, strict=True):
        own = slice(indptr[member], indptr[member + 1])
        offset = (time[own] - source) % span
        keep = offset < length
        parts[0].append(component[own][keep])
        parts[1].append(start + offset[keep])
        parts[2].append(amplitude[own][keep])
    return tuple(np.concatenate(p) for p in parts)


def _forward_smoothed(codes):
    """``codes`` smoothed along time by a half-Gaussian that looks back only."""
    taps = np.arange(_REACH + 1)
    weights = np.exp(-0.5 * (taps / MATCH_SMOOTHING) ** 2)
    smoothed = np.zeros(codes.shape)
    T = codes.shape[-1]
    for lag, weight in zip(taps[taps < T], weights[taps < T], strict=True):
        smoothed[..., lag:] += weight * codes[..., : T - lag]
    return smoothed


class ClassCodes(NamedTuple):
    """A class's training codes as matched joins compare them."""

    codes: np.ndarray  # (n_series, K, T)
    smoothed: np.ndarray  # the codes smoothed forward
    # (n_series, T + 1) running sums of the smoothed energy over time, for the
    # norm of any window.
    energy: np.ndarray


def class_codes(events, members, shape):
    """The :class:`ClassCodes` of the given training series."""
    indptr, component, time, amplitude = events
    codes = np.zeros((len(members),) + tuple(shape))
    for i, member in enumerate(members):
        own = slice(indptr[member], indptr[member + 1])
        codes[i, component[own], time[own]] = amplitude[own]
    smoothed = _forward_smoothed(codes)
    energy = np.concatenate(
        [np.zeros((len(codes), 1)), np.cumsum((smoothed**2).sum(axis=1), axis=1)],
        axis=1,
    )
    return ClassCodes(codes, smoothed, energy)


def matched_sources(rng, table, plan, window, context, first):
    """Which series, and from which step, every block of a new series copies.

    The first block copies series ``first`` at the steps it fills. Every
    later block copies a series drawn uniformly, other than the previous
    block's, from a start ``s`` whose ``context`` steps before it, smoothed
    forward, best match (by cosine) the new series' codes over the
    ``context`` steps before the block: drawn uniformly among the starts
    within :data:`MATCH_TOLERANCE` of the best; ``s`` is such that both
    stretches lie within the class's window. The series is drawn first, and
    only the start matched, because choosing the series by the match too
    favours the series that match many contexts: on codes of independent
    events, 6 % more events than the training series have (1 % with the
    series drawn). The context
    reaches back to the new series' latest event where that lies further.
    Where the new series has no event yet, or no start fits, the block
    continues the previous block's source, or failing that copies it at the
    block's own steps.

    Parameters
    ----------
    rng : RandomState instance
    table : ClassCodes
        The class's training codes (see :func:`class_codes`).
    plan : tuple of ndarray
        The ``starts`` and ``lengths`` of :func:`block_plan` (anchored).
    window : tuple of int
        First and last step of the class's events.
    context : int
        Steps compared before every join.
    first : int
        Series of the first block.

    Returns
    -------
    members, sources : ndarray of int of shape (n_blocks,)
        Each block's series (an index into ``table.codes``) and source start.
    """
    low, high = window
    codes, smoothed, energy = table
    new = np.zeros(codes.shape[1:])
    members, sources = [], []
    follow = None  # the step after the previous block's source
    last_event = None  # the new series' latest event so far
    for start, length in zip(*plan[:2], strict=True):
        member, source = first, start
        if members:
            member = members[-1]
            source = follow if follow + length - 1 <= high else start
            # The context reaches back to the latest event: sparse codes would
            # otherwise often compare two empty stretches and lose the phase.
            span = context if last_event is None else max(context, start - last_event)
            span = min(span, start - low)
            # Window starts w = s - span with both stretches in the window.
            w_low, w_high = low, high - length + 1 - span
            if last_event is not None and span > 0 and w_high >= w_low:
                # Only the context, and the events whose smoothing reaches it.
                lead = max(start - span - _REACH, 0)
                before = _forward_smoothed(new[:, lead:start])[:, start - span - lead :]
                others = np.flatnonzero(np.arange(len(codes)) != members[-1])
                member = int(rng.choice(others)) if others.size else member
                series = smoothed[member, :, w_low : w_high + span]
                norms = np.sqrt(
                    np.maximum(
                        energy[member, w_low + span : w_high + span + 1]
                        - energy[member, w_low : w_high + 1],
                        0.0,
                    )
                )
                # An empty window's norm is rounding noise, not 0: it scores 0.
                full = norms > 1e-9 * norms.max()
                scores = np.where(
                    full,
                    correlate(series, before, mode="valid")[0]
                    / np.where(full, norms * np.linalg.norm(before), 1.0),
                    0.0,
                )
                near = np.flatnonzero(scores >= scores.max() - MATCH_TOLERANCE)
                source = int(w_low + near[rng.randint(len(near))] + span)
        block = codes[member, :, source : source + length]
        new[:, start : start + length] = block
        on = np.flatnonzero(block.any(axis=0))
        if on.size:
            last_event = start + int(on[-1])
        members.append(member)
        sources.append(source)
        follow = source + length
    return np.array(members), np.array(sources)
