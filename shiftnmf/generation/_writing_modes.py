"""Kernels of the writing-mode model: modes of a class, event slots, drawing codes.

Codes are ``(n_samples, n_components, n_timesteps)`` and already aligned. A class
is split into *modes* (groups of samples written the same way), and each mode's
events into *slots*: the events of one primitive at about one time, one slot per
stroke part that the mode's samples share. A slot is summarised by how often a
sample has it and by the spread of its time and (log) amplitude.
"""

from typing import NamedTuple

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.spatial.distance import cdist
from sklearn.cluster import KMeans

from .._codes_grid import summed_codes


class Slots(NamedTuple):
    """The slots of every mode, flattened; slots of one mode are contiguous."""

    mode: np.ndarray
    component: np.ndarray
    presence: np.ndarray
    time_mean: np.ndarray
    time_std: np.ndarray
    log_amplitude_mean: np.ndarray
    log_amplitude_std: np.ndarray


def cluster_modes(H, n_modes, min_mode_size, sigma, random_state):
    """Group the samples of one class into writing modes.

    Samples are compared by their codes smoothed over time with a Gaussian of
    standard deviation ``sigma`` steps, so that events a few steps apart count
    as close, and clustered by k-means. Modes with fewer than
    ``min_mode_size`` samples are dissolved into the nearest remaining mode, one
    at a time, smallest first: a mode of one sample would replay it.

    Parameters
    ----------
    H : ndarray of shape (n_samples, n_components, n_timesteps)
    n_modes, min_mode_size : int
    sigma : float
    random_state : RandomState instance

    Returns
    -------
    labels : ndarray of int of shape (n_samples,)
        Mode of each sample, in ``range(n_found)`` with every mode non-empty.
    """
    features = H.astype(np.float64)
    if sigma > 0:
        features = gaussian_filter1d(features, sigma, axis=-1, mode="constant")
    features = features.reshape(len(H), -1)
    n_clusters = max(1, min(n_modes, len(H) // max(min_mode_size, 1)))
    if n_clusters == 1:
        return np.zeros(len(H), dtype=np.intp)
    kmeans = KMeans(n_clusters, n_init=4, random_state=random_state).fit(features)
    labels = kmeans.labels_
    centers = kmeans.cluster_centers_
    while True:
        sizes = np.bincount(labels, minlength=len(centers))
        if len(centers) == 1 or sizes.min() >= min_mode_size:
            break
        keep = np.delete(np.arange(len(centers)), sizes.argmin())
        centers = centers[keep]
        # Pair by pair in C: the broadcast difference of every sample to
        # every centre took a third of the sampler's fit on the letters.
        labels = cdist(features, centers, "sqeuclidean").argmin(axis=1)
        sizes = np.bincount(labels, minlength=len(centers))
        centers = centers[sizes > 0]
        labels = np.unique(labels, return_inverse=True)[1]
        centers = np.stack(
            [features[labels == m].mean(axis=0) for m in range(len(centers))]
        )
    return labels


def event_slots(H, mode, sigma):
    """The slots of one mode's samples.

    For each primitive, the events' times are counted over the mode's samples
    and smoothed with a Gaussian of standard deviation ``sigma`` steps; every
    hill of that count (between two local minima) is one slot, and its events
    are those whose time lies on the hill.

    Parameters
    ----------
    H : ndarray of shape (n_members, n_components, n_timesteps)
        Codes of the mode's samples.
    mode : int
        Index written into the returned ``Slots.mode``.
    sigma : float

    Returns
    -------
    slots : Slots
        ``presence`` is the fraction of the samples with at least one event in
        the slot; times and log amplitudes are summarised by the mean and
        standard deviation of its events.
    pattern : ndarray of bool of shape (n_members, n_slots)
        Which slots each sample has an event in.
    values : ndarray of shape (n_members, n_slots, 2)
        Each sample's time (amplitude-weighted mean, if it has several events
        in the slot) and log amplitude (of their sum) in each of its slots; 0
        where it has none.
    """
    n_members, n_components, n_timesteps = H.shape
    columns = {name: [] for name in Slots._fields}
    pattern, values = [], []
    for k in range(n_components):
        member, time = np.nonzero(H[:, k, :])
        if time.size == 0:
            continue
        counts = np.bincount(time, minlength=n_timesteps).astype(np.float64)
        if sigma > 0:
            counts = gaussian_filter1d(counts, sigma, mode="constant")
        # A new hill starts at every local minimum and every empty step. A
        # minimum may be flat (two equal steps between two events the same
        # distance away): the slope into a step is the last one that is not 0.
        slope = np.diff(counts)
        last = np.maximum.accumulate(np.where(slope != 0, np.arange(len(slope)), -1))
        falling = np.concatenate([[False], (last >= 0) & (slope[last] < 0)])
        rising = np.concatenate([slope > 0, [False]])
        hill = np.cumsum((falling & rising) | (counts == 0))[time]
        for h in np.unique(hill):
            on = hill == h
            amplitude = H[member[on], k, time[on]]
            log_amplitude = np.log(amplitude)
            total = np.bincount(member[on], weights=amplitude, minlength=n_members)
            has = total > 0
            weighted = np.bincount(
                member[on], weights=amplitude * time[on], minlength=n_members
            )
            values.append(
                np.where(
                    has[:, None],
                    np.column_stack(
                        [
                            weighted / np.where(has, total, 1.0),
                            np.log(np.where(has, total, 1.0)),
                        ]
                    ),
                    0.0,
                )
            )
            pattern.append(has)
            columns["mode"].append(mode)
            columns["component"].append(k)
            columns["presence"].append(len(np.unique(member[on])) / n_members)
            columns["time_mean"].append(time[on].mean())
            columns["time_std"].append(time[on].std())
            columns["log_amplitude_mean"].append(log_amplitude.mean())
            columns["log_amplitude_std"].append(log_amplitude.std())
    slots = Slots(
        **{
            name: np.asarray(values, dtype=np.intp if i < 2 else np.float64)
            for i, (name, values) in enumerate(columns.items())
        }
    )
    pattern = np.array(pattern, dtype=bool).reshape(-1, n_members).T
    values = np.array(values, dtype=np.float64).reshape(-1, n_members, 2)
    return slots, pattern, values.transpose(1, 0, 2)


def concatenate_slots(parts):
    """One Slots holding the slots of all ``parts``, in order."""
    return Slots(*(np.concatenate(column) for column in zip(*parts, strict=True)))


def independent_events(slots, slot, rng, time_scale, amplitude_scale):
    """Time and amplitude of one event in every listed slot, each on its own.

    The time is drawn from a Gaussian with the slot's mean and ``time_scale``
    times its standard deviation, the amplitude from a log-normal with the
    slot's mean log amplitude and ``amplitude_scale`` times its standard
    deviation.

    Parameters
    ----------
    slots : Slots
    slot : ndarray of int of shape (n_events,)
    rng : RandomState instance
    time_scale, amplitude_scale : float

    Returns
    -------
    time, amplitude : ndarray of shape (n_events,)
    """
    time = slots.time_mean[slot] + time_scale * slots.time_std[
        slot
    ] * rng.standard_normal(slot.size)
    amplitude = np.exp(
        slots.log_amplitude_mean[slot]
        + amplitude_scale
        * slots.log_amplitude_std[slot]
        * rng.standard_normal(slot.size)
    )
    return time, amplitude


# Share of a class's samples with an event on an edge of its window above
# which the edge is held: nearly all of them, so that a few recordings that
# happen to start with a movement do not pin the rest.
HELD_SHARE = 0.9


def window_edges(H, members):
    """The first and last step at which the samples ``members`` have events,
    and whether ``HELD_SHARE`` of them or more have one on each of the two.

    Parameters
    ----------
    H : ndarray of shape (n_samples, n_components, n_timesteps)
    members : ndarray of int

    Returns
    -------
    window : ndarray of int of shape (2,)
    held : ndarray of bool of shape (2,)
    """
    active = H[members].any(axis=1)
    steps = np.flatnonzero(active.any(axis=0))
    window = np.array([steps[0], steps[-1]], dtype=np.intp)
    return window, active[:, window].mean(axis=0) >= HELD_SHARE


def hold_edges(codes, window, held):
    """Move, in every sample whose class holds an edge of its window that the
    sample leaves empty, the events of its step nearest that edge onto it.

    Parameters
    ----------
    codes : ndarray of shape (n_samples, n_components, n_timesteps)
        Changed in place.
    window : ndarray of int of shape (n_samples, 2)
    held : ndarray of bool of shape (n_samples, 2)
    """
    active = codes.any(axis=1)
    rows = np.arange(len(codes))
    for side in (0, 1):
        edge = window[:, side]
        for n in np.flatnonzero(
            held[:, side] & ~active[rows, edge] & active.any(axis=1)
        ):
            steps = np.flatnonzero(active[n])
            nearest = steps[np.argmin(np.abs(steps - edge[n]))]
            codes[n, :, edge[n]] += codes[n, :, nearest]
            codes[n, :, nearest] = 0
            active[n, nearest], active[n, edge[n]] = False, True


def place_events(sample, component, time, amplitude, shape, dtype):
    """Codes of the given shape holding the events, times rounded to the grid.

    Times off the time axis are moved to its nearest end.

    Parameters
    ----------
    sample, component : ndarray of int of shape (n_events,)
    time, amplitude : ndarray of shape (n_events,)
    shape : tuple
        ``(n_samples, n_components, n_timesteps)``.
    dtype : dtype

    Returns
    -------
    codes : ndarray of the given shape and dtype
    """
    grid = np.clip(np.floor(time + 0.5), 0, shape[2] - 1).astype(np.intp)
    return summed_codes(sample, component, grid, amplitude, shape, dtype)
