"""Kernels of the block model: new event streams as mosaics of training blocks.

An ongoing activity (standing, running, a game of badminton) has no shape that
its recordings share. A new series of such a class is a run of blocks of
geometric length, each copied from a random training series of the class:
from the steps the block fills (*anchored*, every event at its time), or from
a random start, wrapping round the class's event window (the stationary
bootstrap of Politis and Romano, 1994). Splicing the codes, not the series,
joins the blocks smoothly: a primitive that starts near the end of a block
overlaps the next one, as it would in a recording.

The training events are kept as :func:`series_events` returns them; times
are steps.
"""

import numpy as np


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


def block_plan(rng, window, mean_length, anchored=False):
    """Where each block of one new series lies and where it is copied from.

    Block lengths are geometric with mean ``mean_length`` (at least 1 step)
    and the last is cut at the window's end. Unless ``anchored``, every
    source start is uniform over the window, so that each step of a source
    is as likely to be copied.

    Parameters
    ----------
    rng : RandomState instance
    window : tuple of int
        First and last step of the class's events.
    mean_length : float
        Mean block length in steps, at least 1.
    anchored : bool
        Copy every block from the steps it fills (sources equal to starts)
        instead of from a uniform start.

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
    starts = np.array(starts)
    sources = starts if anchored else first + rng.randint(span, size=len(starts))
    return starts, np.array(lengths), sources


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
