"""Where a movement coded by activations ends, for codes that carry no end.

With ``boundary="open_end"`` a sample's last primitive may run past the
sample's end: what it draws there is cut off and is no error. A recording
cut while the movement goes on (a letter of Character Trajectories, cut
where the pen force fell under a threshold, ends with the pen still
moving) thus has its last primitive cut part way. Codes drawn by a sampler
have no sample and no end of their own; drawn whole, their last primitive
adds a stroke the recordings never have. How far each primitive ran past
the end of the training samples it closed says at which point of its
stroke the recordings were cut, so new codes end where their last event's
primitive, less its median overhang, does. The User Guide measures how
far that misses the training samples' own ends.
"""

import numpy as np

from ._convolution import event_samples


def end_overhang(events, ends, atom_length, n_components):
    """Per primitive, the median steps its drawing ran past the samples' ends.

    ``events`` are the training samples' :class:`Events`, ``ends`` ``(N,)``
    their ends. A primitive counts for the samples whose last event (by
    start) it is; one that closed no sample gets the median over all
    samples. Returns ``(n_components,)`` int64, at least 0.
    """
    sample = event_samples(events)
    closed = np.flatnonzero(np.diff(events.start) > 0)
    if closed.size == 0:
        return np.zeros(n_components, dtype=np.int64)
    # Sorted by sample, then by start: each sample's last event ends its run.
    order = np.lexsort((events.t, sample))
    last = order[events.start[closed + 1] - 1]
    overhang = events.t[last] + atom_length - ends[closed]
    medians = np.full(n_components, np.median(overhang))
    for k in np.unique(events.k[last]):
        medians[k] = np.median(overhang[events.k[last] == k])
    return np.maximum(np.rint(medians), 0).astype(np.int64)


def movement_ends(H, overhang, atom_length):
    """The step ``(N,)`` at which each movement coded by ``H`` ``(N, K, T)`` ends.

    A movement ends ``overhang[k]`` steps before its last event's primitive
    ``k`` does (the latest such end where several primitives start last), at
    least one step after that event starts and at most at ``T``; codes
    without events end at 0.
    """
    n_samples, _, n_timesteps = H.shape
    ends = np.zeros(n_samples, dtype=np.int64)
    n, k, t = np.nonzero(H)
    if n.size == 0:
        return ends
    last = np.zeros(n_samples, dtype=np.int64)
    np.maximum.at(last, n, t)
    closing = t == last[n]
    stop = t[closing] + np.maximum(atom_length - overhang[k[closing]], 1)
    np.maximum.at(ends, n[closing], stop)
    return np.minimum(ends, n_timesteps)
