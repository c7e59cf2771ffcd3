"""A lower L1 weight where a sample moves slowly, so that slow strokes keep an event.

The L1 term charges an event by its amplitude, whatever it explains. A slow
stroke (the hook that ends a 'v', a pen slowing into a stop) carries little
energy for its length, so the event that would draw it lowers the squared
error by less than it costs and the encoding leaves it out: the pen then
stops short, and the letter resampled in time reads as another one. With
``slow_speed`` the L1 weight of an event of sample ``n`` starting at step
``t`` is scaled by

``g[n, t] = clip(m[n, t] / (slow_speed * peak[n]), slow_floor, 1)``,

``m[n, t]`` the mean over the ``L`` steps the primitive covers (zero past the
end) of the sample's norm over channels (its speed, for velocity data) and
``peak[n]`` the largest such norm of the sample. The change is linear in the
codes: the solver takes it as the penalty's field
(:class:`~shiftnmf.primitives._penalties.Weights`). A long sample fitted as
tiles or encoded in windows is a set of rows, each a part of it: their field
is measured against the whole sample's peak (:func:`row_peaks`, and the
``peak`` of :func:`slow_field`), so that where it is cut changes nothing.
"""

import numpy as np


def speeds(V):
    """The norm over channels ``(N, T)`` of ``V`` ``(N, D, T)``, in float64."""
    return np.sqrt(np.einsum("ndt,ndt->nt", V, V, dtype=np.float64))


def row_peaks(V, sample):
    """The peak speed ``(n_rows,)`` of the sample each row of ``V`` is part of.

    ``sample`` ``(n_rows,)`` numbers the sample of each row.
    """
    peak = np.zeros(int(sample.max()) + 1 if sample.size else 0)
    np.maximum.at(peak, sample, speeds(V).max(axis=1, initial=0.0))
    return peak[sample]


def slow_field(V, atom_length, alpha, slow_speed, slow_floor, peak=None):
    """``alpha * (g - 1)`` ``(N, T)`` of ``V`` ``(N, D, T)``, in float64.

    ``peak`` ``(N,)`` is the speed each row is measured against (None: its
    own largest). Float64 whatever ``V``'s dtype, as the empty field of a
    uniform weight, so that one compiled code step serves both. A sample
    that never moves keeps ``g = 1``.
    """
    speed = speeds(V)
    T = speed.shape[1]
    running = np.zeros((speed.shape[0], T + 1))
    np.cumsum(speed, axis=1, out=running[:, 1:])
    stop = np.minimum(np.arange(T) + atom_length, T)
    mean = (running[:, stop] - running[:, :T]) / atom_length
    peak = speed.max(axis=1) if peak is None else np.asarray(peak, np.float64)
    peak = peak[:, None]
    moving = peak > 0
    ratio = np.divide(mean, slow_speed * peak, out=np.ones_like(mean), where=moving)
    scale = np.clip(ratio, slow_floor, 1.0)
    return alpha * (scale - 1.0)
