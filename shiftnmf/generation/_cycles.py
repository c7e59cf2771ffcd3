"""Kernels of the rhythm model: periods, phases, slots and cycles of periodic codes.

Codes are ``(n_samples, n_components, n_timesteps)``, unaligned. A periodic
class repeats one *cycle* of events at a period of its own in every series,
from a start phase of its own. The kernels estimate a series' period from the
autocorrelation of its codes, its phase from the circular cross-correlation of
its codes folded at that period with the class's folded template, and then
cut the series into cycles, each event given to the cycle of its *slot* (the
events of one primitive at about one phase), keeping the whole ones; new
series are laid from drawn whole cycles.

Phases are fractions of a cycle in ``[0, 1)``; times are in steps.
"""

import numpy as np
from scipy.ndimage import gaussian_filter1d


def autocorrelations(H, max_lag, width):
    """Normalised overlap correlation of every series' codes with itself, per lag.

    .. math::

        r_n(\\ell) = \\frac{\\sum_{k,t} x_{kt}\\, x_{k,t+\\ell}}
                    {\\sqrt{\\sum_{k,t<T-\\ell} x_{kt}^2
                            \\sum_{k,t\\ge\\ell} x_{kt}^2}},

    with :math:`x` the codes smoothed over time by a Gaussian of standard
    deviation ``width`` steps, so that events a step or two off their period
    still correlate. Each primitive is correlated with itself only: two
    primitives that alternate within a cycle do not make a half period. The
    overlap normalisation keeps long lags, where few events overlap, on the
    scale of short ones; non-negative codes give values in ``[0, 1]``.

    Parameters
    ----------
    H : ndarray of shape (n_samples, n_components, n_timesteps)
    max_lag : int
        Largest lag, below ``n_timesteps``.
    width : float

    Returns
    -------
    r : ndarray of shape (n_samples, max_lag + 1)
        0 where a series has no events in one of the overlapping parts.
    """
    X = H.astype(np.float64)
    if width > 0:
        X = gaussian_filter1d(X, width, axis=-1, mode="constant")
    n_timesteps = X.shape[2]
    power = (X**2).sum(axis=1)
    head = np.cumsum(power, axis=1)  # energy of t < T - lag is head[T - lag - 1]
    tail = np.cumsum(power[:, ::-1], axis=1)  # energy of t >= lag
    r = np.zeros((len(X), max_lag + 1))
    for lag in range(max_lag + 1):
        overlap = (X[:, :, : n_timesteps - lag] * X[:, :, lag:]).sum(axis=(1, 2))
        norm = np.sqrt(head[:, n_timesteps - lag - 1] * tail[:, n_timesteps - lag - 1])
        r[:, lag] = np.where(norm > 0, overlap / np.where(norm > 0, norm, 1.0), 0.0)
    return r


def _parabolic_peak(values, index):
    """Sub-step position of the peak at ``index`` from its two neighbours."""
    if index <= 0 or index >= len(values) - 1:
        return float(index)
    left, centre, right = values[index - 1 : index + 2]
    curvature = left - 2.0 * centre + right
    if curvature >= 0:
        return float(index)
    return index + float(np.clip(0.5 * (left - right) / curvature, -0.5, 0.5))


def class_period(r, min_period, relative_height=0.8):
    """The period of a class from the mean autocorrelation of its series.

    The period is the shortest lag, at least ``min_period``, at a local maximum
    of ``r`` within ``relative_height`` of the highest such maximum: every
    multiple of a period peaks too, and noise may lift a multiple a little
    above the period itself.

    Parameters
    ----------
    r : ndarray of shape (n_lags,)
    min_period : int

    Returns
    -------
    period : float
        Refined between steps; NaN when ``r`` has no local maximum there.
    """
    lags = np.arange(max(min_period, 1), len(r) - 1)
    peaks = lags[(r[lags] > r[lags - 1]) & (r[lags] >= r[lags + 1])]
    if peaks.size == 0:
        return np.nan
    best = r[peaks].max()
    return _parabolic_peak(r, peaks[r[peaks] >= relative_height * best][0])


def series_periods(r, period, tolerance):
    """Every series' own period: its highest autocorrelation near the class's.

    Parameters
    ----------
    r : ndarray of shape (n_samples, n_lags)
    period : float
        The class's period.
    tolerance : float
        Lags within a factor ``1 + tolerance`` of ``period`` are searched.

    Returns
    -------
    periods : ndarray of shape (n_samples,)
        The class's period for a series without a peak in the window.
    heights : ndarray of shape (n_samples,)
        ``r`` at every series' peak, 0 without one: how periodic the series
        is, whatever the spread of the periods in its class.
    """
    low = max(int(np.floor(period / (1.0 + tolerance))), 1)
    high = min(int(np.ceil(period * (1.0 + tolerance))), r.shape[1] - 2)
    periods = np.full(len(r), period)
    heights = np.zeros(len(r))
    if high < low:
        return periods, heights
    for n, values in enumerate(r):
        lag = low + int(np.argmax(values[low : high + 1]))
        if values[lag] > 0 and values[lag - 1] < values[lag] >= values[lag + 1]:
            periods[n] = _parabolic_peak(values, lag)
            heights[n] = values[lag]
    return periods, heights


def _folds(times, components, weights, series, phase, n_series, shape, width):
    """Events binned by phase per series, circularly smoothed: (n, K, n_bins)."""
    n_components, n_bins = shape
    bins = np.floor(phase * n_bins).astype(np.intp) % n_bins
    folds = np.zeros((n_series, n_components, n_bins))
    np.add.at(folds, (series, components, bins), weights)
    if width > 0:
        folds = gaussian_filter1d(folds, width, axis=-1, mode="wrap")
    return folds


def _circular_lags(template, folds):
    """Shift, in bins, that best matches every fold to the template."""
    spectrum = np.fft.rfft(folds, axis=-1) * np.conj(np.fft.rfft(template, axis=-1))
    score = np.fft.irfft(spectrum.sum(axis=1), n=folds.shape[-1], axis=-1)
    best = np.argmax(score, axis=1)
    n_bins = folds.shape[-1]
    left = score[np.arange(len(score)), (best - 1) % n_bins]
    centre = score[np.arange(len(score)), best]
    right = score[np.arange(len(score)), (best + 1) % n_bins]
    curvature = left - 2.0 * centre + right
    step = np.where(
        curvature < 0,
        np.clip(
            0.5 * (left - right) / np.where(curvature < 0, curvature, -1.0), -0.5, 0.5
        ),  # fmt: skip
        0.0,
    )
    return best + step


def start_phases(times, components, weights, series, periods, n_components, width,
                 n_iter=3):  # fmt: skip
    """Phase offset of every series of a class, on one cycle common to the class.

    Each series' events are folded at its period (binned by the phase
    ``t / P_n mod 1``, weighted by amplitude, circularly smoothed over
    ``width`` steps) and matched to the class's template by circular
    cross-correlation; the template, first the fold of the series with the
    most events, is then the mean of the matched folds, ``n_iter`` times.
    Phase 0 of the common cycle is put where the template is lowest, so that
    a cycle starts between events, not through one.

    Parameters
    ----------
    times, weights : ndarray of shape (n_events,)
    components, series : ndarray of int of shape (n_events,)
        Primitive and series (in ``range(len(periods))``) of every event.
    periods : ndarray of shape (n_series,)
    n_components : int
    width : float

    Returns
    -------
    offsets : ndarray of shape (n_series,)
        In ``[0, 1)``: an event at time ``t`` of series ``n`` lies at the
        phase ``(t / P_n - offsets[n]) mod 1`` of the common cycle, whose
        cycles in the series start at the times ``(m + offsets[n]) P_n``.
    """
    n_series = len(periods)
    n_bins = max(16, int(round(2 * np.median(periods))))
    width_bins = width * n_bins / np.median(periods)
    phase = times / periods[series]
    shape = (n_components, n_bins)
    folds = _folds(times, components, weights, series, phase, n_series, shape,
                   width_bins)  # fmt: skip
    counts = np.bincount(series, minlength=n_series)
    template = folds[np.argmax(counts)]
    lags = np.zeros(n_series)
    for _ in range(n_iter):
        lags = _circular_lags(template, folds)
        aligned = _folds(times, components, weights, series,
                         phase - lags[series] / n_bins, n_series, shape,
                         width_bins)  # fmt: skip
        template = aligned.mean(axis=0)
    lowest = np.argmin(template.sum(axis=0))
    return ((lags + lowest) / n_bins) % 1.0


def _wrapped(phase):
    """Phase differences wrapped to ``[-0.5, 0.5)``."""
    return (phase + 0.5) % 1.0 - 0.5


def _phase_slots(phase, components, n_components, n_bins, width_bins):
    """Slot of every event: the nearest hill of its primitive's phase histogram.

    Returns the slot of every event and the circular mean phase of every
    slot's events.
    """
    slot = np.empty(len(phase), dtype=np.intp)
    slot_phase = []
    bins = np.floor(phase * n_bins).astype(np.intp) % n_bins
    centres = (np.arange(n_bins) + 0.5) / n_bins
    for k in range(n_components):
        on = np.flatnonzero(components == k)
        if on.size == 0:
            continue
        counts = np.bincount(bins[on], minlength=n_bins).astype(np.float64)
        if width_bins > 0:
            counts = gaussian_filter1d(counts, width_bins, mode="wrap")
        peaks = np.flatnonzero(
            (counts > np.roll(counts, 1)) & (counts >= np.roll(counts, -1))
        )
        if peaks.size == 0:  # a flat histogram: one slot
            peaks = np.array([np.argmax(counts)])
        distance = np.abs(_wrapped(phase[on, None] - centres[peaks][None, :]))
        nearest = np.argmin(distance, axis=1)
        for j in np.unique(nearest):
            members = on[nearest == j]
            angle = 2 * np.pi * phase[members]
            mean = np.arctan2(np.sin(angle).mean(), np.cos(angle).mean())
            slot[members] = len(slot_phase)
            slot_phase.append((mean / (2 * np.pi)) % 1.0)
    return slot, np.asarray(slot_phase)


def class_cycles(events, periods, offsets, window, n_components, width):
    """The whole cycles of one class, each as phases and log amplitudes.

    Every event is given to a slot (the nearest hill of its primitive's phase
    histogram) and so to the cycle in which that slot's mean phase lies. A
    cycle keeps its events' phases about their mean offset from their slots
    (its *shift*, drawn afresh when it is laid again) and their log amplitudes
    less their series' mean offset from the slots (its *size*, drawn afresh
    too), so that events that fire together in it, one primitive shaping
    another, still do.

    Parameters
    ----------
    events : tuple of ndarray of shape (n_events,)
        ``(times, components, log_amplitudes, series)`` of the class's events,
        ``series`` in ``range(len(periods))``.
    periods, offsets : ndarray of shape (n_series,)
        Every series' period and phase offset (see :func:`start_phases`).
    window : tuple of float
        First and last time at which the class has events: a cycle is whole
        when it lies within them.
    n_components : int
    width : float
        Smoothing, in steps, of the phase histograms whose hills are slots.

    Returns
    -------
    cycles : tuple
        ``(cycle, components, phases, log_amplitudes, n_cycles)``: for every
        event of a whole cycle, the cycle's number in ``range(n_cycles)``, its
        primitive, its phase within the cycle (about ``[0, 1)``, shift
        removed) and its log amplitude (size removed); a whole cycle without
        events has no entry.
    spreads : ndarray of shape (2,)
        Standard deviations of a cycle's shift (steps) and of a series' log
        size.
    """
    times, components, log_amplitudes, series = events
    median = float(np.median(periods))
    n_bins = max(16, int(round(2 * median)))
    aligned = times / periods[series] - offsets[series]
    slot, slot_phase = _phase_slots(
        aligned % 1.0, components, n_components, n_bins, width * n_bins / median
    )
    offset = _wrapped(aligned - slot_phase[slot])
    cycle = np.rint(aligned - offset - slot_phase[slot]).astype(np.intp)
    # One number per (series, cycle) pair that holds events.
    _, event_cycle = np.unique(np.column_stack([series, cycle]), axis=0,
                               return_inverse=True)  # fmt: skip
    event_cycle = event_cycle.ravel()
    shift = np.bincount(event_cycle, weights=offset) / np.bincount(event_cycle)
    shift_steps = (
        shift
        * np.bincount(event_cycle, weights=periods[series])
        / (np.bincount(event_cycle))
    )
    shift_std = float(np.std(shift_steps, ddof=1)) if len(shift) >= 2 else 0.0

    n_slots, n_series = len(slot_phase), len(periods)
    slot_mean = np.bincount(slot, weights=log_amplitudes, minlength=n_slots)
    slot_mean /= np.bincount(slot, minlength=n_slots)
    # A series' size is weighted by amplitude: the small events that dense
    # codes scatter about vary most in log amplitude and say least about it.
    amplitudes = np.exp(log_amplitudes)
    per_series = np.bincount(series, weights=amplitudes, minlength=n_series)
    size = np.bincount(
        series, weights=amplitudes * (log_amplitudes - slot_mean[slot]),
        minlength=n_series,
    ) / np.where(per_series > 0, per_series, 1.0)  # fmt: skip
    # Sizes about their class mean, which the cycles' amplitudes keep.
    size[per_series > 0] -= size[per_series > 0].mean()
    size_std = float(np.std(size[per_series > 0], ddof=1)) if (
        (per_series > 0).sum() >= 2
    ) else 0.0  # fmt: skip

    # Whole cycles: every cycle of every series that lies within the window,
    # with or without events.
    first, last = window
    low = np.ceil((first - 0.5) / periods - offsets)
    high = np.floor((last + 0.5) / periods - offsets) - 1
    n_whole = np.clip(high - low + 1, 0, None).astype(np.intp)
    number = np.concatenate([[0], np.cumsum(n_whole)])
    whole = (cycle >= low[series]) & (cycle <= high[series])
    return (
        (
            (number[series] + cycle - low[series])[whole].astype(np.intp),
            components[whole],
            (aligned - cycle - shift[event_cycle])[whole],
            (log_amplitudes - size[series])[whole],
            int(number[-1]),
        ),
        np.array([shift_std, size_std]),
    )


def lay_cycles(rng, period, start, cycles, spreads, window, held=(False, False)):
    """Events of one new series: drawn whole cycles laid from a start phase.

    Parameters
    ----------
    rng : RandomState instance
    period, start : float
        The series' period and the time at which one of its cycles starts,
        in ``[0, period)``.
    cycles : list of tuple of ndarray
        ``(components, phases, log_amplitudes)`` of every whole training
        cycle of the class (see :func:`class_cycles`).
    spreads : ndarray of shape (2,)
        As :func:`class_cycles` returns them: every laid cycle is shifted by
        a fresh draw, and the series scaled by one.
    window : tuple of float
        Events outside the class's window are dropped.
    held : tuple of bool, default=(False, False)
        Whether the window's first and last steps hold an event in the
        class's series: if the laid cycles leave such an edge without one,
        the nearest event beyond it is moved onto it instead of dropped.

    Returns
    -------
    times, log_amplitudes : ndarray of shape (n_events,)
    components : ndarray of int of shape (n_events,)
    """
    shift_std, size_std = spreads
    first, last = window
    # Cycles from the one before the window to the one past it.
    number = np.arange(np.floor((first - start) / period) - 1,
                       np.ceil((last - start) / period) + 1)  # fmt: skip
    drawn = [cycles[d] for d in rng.randint(len(cycles), size=len(number))]
    shift = shift_std * rng.standard_normal(len(number))
    size = size_std * rng.standard_normal()
    count = [len(d[0]) for d in drawn]
    components, phases, log_amplitudes = (
        np.concatenate([d[i] for d in drawn]) for i in range(3)
    )
    owner = np.repeat(np.arange(len(number)), count)
    times = start + (number[owner] + phases) * period + shift[owner]
    keep = (times >= first - 0.5) & (times < last + 0.5)
    for edge, beyond, is_held in (
        (first, times < first - 0.5, held[0]),
        (last, times >= last + 0.5, held[1]),
    ):
        if is_held and beyond.any() and not (keep & (np.abs(times - edge) < 0.5)).any():
            nearest = np.flatnonzero(beyond)[np.argmin(np.abs(times[beyond] - edge))]
            times[nearest], keep[nearest] = edge, True
    return times[keep], components[keep], log_amplitudes[keep] + size
