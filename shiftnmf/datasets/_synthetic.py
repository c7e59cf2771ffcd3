"""Synthetic trajectories built from known primitives at known times."""

from numbers import Integral, Real

import numpy as np
from scipy.ndimage import gaussian_filter1d
from sklearn.utils import Bunch, check_random_state

from .._sklearn_compat import Interval, validate_params
from .._unit_norm import unit_normalize
from ..primitives import reconstruct


def _smooth_primitives(rng, n_components, n_channels, atom_length, smoothness):
    W = rng.standard_normal((n_components, n_channels, atom_length))
    W = gaussian_filter1d(W, sigma=smoothness * atom_length, axis=-1, mode="constant")
    # A Hann taper brings every primitive to zero at both ends, like a stroke.
    W *= np.hanning(atom_length + 2)[1:-1]
    return unit_normalize(W)


def _event_times(rng, n_events, first, last, min_separation):
    """``n_events`` sorted times in ``[first, last]``, ``min_separation`` apart."""
    span = last - first - (n_events - 1) * min_separation
    if span < 0:
        raise ValueError(
            f"n_events={n_events} events {min_separation} steps apart do not fit in "
            f"{last - first + 1} time steps; lower n_events or raise n_timesteps."
        )
    gaps = np.sort(rng.randint(0, span + 1, size=n_events))
    return first + gaps + min_separation * np.arange(n_events)


@validate_params(
    {
        "n_samples": [Interval(Integral, 1, None, closed="left")],
        "n_components": [Interval(Integral, 1, None, closed="left")],
        "n_channels": [Interval(Integral, 1, None, closed="left")],
        "n_timesteps": [Interval(Integral, 2, None, closed="left")],
        "atom_length": [Interval(Integral, 2, None, closed="left")],
        "n_events": [Interval(Integral, 1, None, closed="left")],
        "min_separation": [Interval(Integral, 0, None, closed="left"), None],
        "amplitude_range": [tuple],
        "noise": [Interval(Real, 0, None, closed="left")],
        "n_classes": [Interval(Integral, 1, None, closed="left"), None],
        "offset_jitter": [Interval(Real, 0, None, closed="left")],
        "stretch_jitter": [Interval(Real, 0, 1, closed="left")],
        "smoothness": [Interval(Real, 0, None, closed="neither")],
        "random_state": ["random_state"],
    },
    prefer_skip_nested_validation=True,
)
def make_motion_primitives(
    n_samples=100,
    *,
    n_components=4,
    n_channels=2,
    n_timesteps=100,
    atom_length=16,
    n_events=4,
    min_separation=None,
    amplitude_range=(0.5, 1.5),
    noise=0.01,
    n_classes=None,
    offset_jitter=3.0,
    stretch_jitter=0.05,
    smoothness=0.12,
    random_state=None,
):
    """Trajectories made of known smooth signed primitives at sparse known times.

    Every sample is ``sum_k H[n, k] * W[k]`` (eq. 2 of the method) plus Gaussian
    noise, with unit-norm primitives ``W`` and ``n_events`` spikes per sample.

    Without classes, the events of a sample use random primitives at random
    times. With ``n_classes``, every class has its own template sequence of
    events (primitive, time, amplitude); a sample of that class plays the
    template with a random start offset (standard deviation ``offset_jitter``
    steps) and speed (stretch ``1 + N(0, stretch_jitter)``) and amplitudes
    jittered by 10 %.

    Parameters
    ----------
    n_samples : int, default=100
        Number of trajectories.
    n_components : int, default=4
        Number of true primitives.
    n_channels : int, default=2
        Channels per trajectory.
    n_timesteps : int, default=100
        Length of every trajectory.
    atom_length : int, default=16
        Length of the primitives.
    n_events : int, default=4
        Events (spikes) per sample.
    min_separation : int, default=None
        Smallest distance between two events of one sample (or one class
        template). None means ``atom_length // 2``.
    amplitude_range : tuple of float, default=(0.5, 1.5)
        Event amplitudes are uniform in this range times
        ``sqrt(n_channels * atom_length)``, which gives the signal about unit
        scale where a primitive is active (the scale the estimator defaults
        assume).
    noise : float, default=0.01
        Standard deviation of the additive Gaussian noise.
    n_classes : int, default=None
        Number of classes with their own event timing; None for no classes.
    offset_jitter : float, default=3.0
        Standard deviation of the per-sample start offset (classes only).
    stretch_jitter : float, default=0.05
        Standard deviation of the per-sample speed change (classes only).
    smoothness : float, default=0.12
        Width of the Gaussian smoothing of the primitives, as a fraction of
        ``atom_length``.
    random_state : int, RandomState instance or None, default=None
        Seed.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        With fields ``data`` ``(n_samples, n_channels, n_timesteps)``,
        ``components`` ``(n_components, n_channels, atom_length)`` (unit norm),
        ``activations`` ``(n_samples, n_components, n_timesteps)``, and with
        classes also ``target`` (int labels), ``offsets`` and ``stretches``
        (the planted per-sample timing jitter) and ``templates`` (list of
        ``(primitive, time, amplitude)`` arrays per class).

    Examples
    --------
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> d = make_motion_primitives(n_samples=5, random_state=0)
    >>> d.data.shape, d.components.shape, d.activations.shape
    ((5, 2, 100), (4, 2, 16), (5, 4, 100))
    >>> int((d.activations > 0).sum())
    20
    """
    rng = check_random_state(random_state)
    if len(amplitude_range) != 2 or not 0 < amplitude_range[0] <= amplitude_range[1]:
        raise ValueError(
            f"amplitude_range must be (low, high) with 0 < low <= high; got "
            f"{amplitude_range!r}."
        )
    if atom_length > n_timesteps:
        raise ValueError(
            f"atom_length={atom_length} is longer than n_timesteps={n_timesteps}."
        )
    if min_separation is None:
        min_separation = atom_length // 2
    W = _smooth_primitives(rng, n_components, n_channels, atom_length, smoothness)
    scale = np.sqrt(n_channels * atom_length)
    low, high = amplitude_range
    last = n_timesteps - atom_length
    H = np.zeros((n_samples, n_components, n_timesteps))
    result = Bunch(components=W, activations=H)

    if n_classes is None:
        for n in range(n_samples):
            times = _event_times(rng, n_events, 0, last, min_separation)
            kinds = rng.randint(0, n_components, size=n_events)
            H[n, kinds, times] += rng.uniform(low, high, size=n_events) * scale
    else:
        # Leave room at both ends for the timing jitter.
        margin = int(np.ceil(3 * offset_jitter + stretch_jitter * n_timesteps))
        templates = []
        for _ in range(n_classes):
            times = _event_times(
                rng, n_events, margin, last - margin, min_separation
            ).astype(float)
            kinds = rng.randint(0, n_components, size=n_events)
            amps = rng.uniform(low, high, size=n_events) * scale
            templates.append(np.column_stack([kinds, times, amps]))
        target = rng.randint(0, n_classes, size=n_samples)
        offsets = rng.normal(0.0, offset_jitter, size=n_samples)
        stretches = 1.0 + rng.normal(0.0, stretch_jitter, size=n_samples)
        for n in range(n_samples):
            kinds, times, amps = templates[target[n]].T
            onset = np.rint(offsets[n] + stretches[n] * times).astype(int)
            onset = np.clip(onset, 0, last)
            jitter = 1.0 + 0.1 * rng.standard_normal(n_events)
            np.add.at(H[n], (kinds.astype(int), onset), amps * np.abs(jitter))
        result.update(
            target=target, offsets=offsets, stretches=stretches, templates=templates
        )

    X = reconstruct(H, W) + noise * rng.standard_normal(
        (n_samples, n_channels, n_timesteps)
    )
    result.data = X
    return result


@validate_params(
    {
        "n_per_class": [Interval(Integral, 1, None, closed="left")],
        "n_classes": [Interval(Integral, 1, 26, closed="both")],
        "n_components": [Interval(Integral, 1, None, closed="left")],
        "n_timesteps": [Interval(Integral, 1, None, closed="left")],
        "start_jitter": [Interval(Real, 0, None, closed="left")],
        "speed_jitter": [Interval(Real, 0, 1, closed="left")],
        "event_noise": [Interval(Real, 0, None, closed="left")],
        "random_state": ["random_state"],
    },
    prefer_skip_nested_validation=True,
)
def make_activation_timing(
    n_per_class=30,
    n_classes=3,
    n_components=4,
    n_timesteps=80,
    start_jitter=5.0,
    speed_jitter=0.15,
    event_noise=0.0,
    random_state=None,
):
    """Activation codes with planted class timing and per-sample jitter.

    Ground truth for the timing and generation layers: every primitive fires
    once per sample, at a time that is its class's template time, moved by the
    sample's start delay and stretched by its speed. Sample ``n`` of class
    ``c`` has an event of primitive ``k`` at ``round(8 + delay_n + duration_n
    * tau[c, k] + noise)``, with template times ``tau`` drawn in [0, 40],
    ``delay_n`` uniform in ``±start_jitter`` steps and ``duration_n`` uniform
    in ``1 ± speed_jitter`` (a slower execution is longer). Amplitudes are
    class- and primitive-specific, ±10 % per event.

    Parameters
    ----------
    n_per_class : int, default=30
        Samples of each class.
    n_classes : int, default=3
        Classes, labelled ``'a'``, ``'b'``, ...
    n_components : int, default=4
        Primitives.
    n_timesteps : int, default=80
        Length of the codes; events are clipped to it.
    start_jitter : float, default=5.0
        Largest start delay, in steps.
    speed_jitter : float, default=0.15
        Largest relative change of speed.
    event_noise : float, default=0.0
        Standard deviation, in steps, of each event's own timing noise.
    random_state : int, RandomState instance or None, default=None
        Seed of the draws.

    Returns
    -------
    data : Bunch
        ``data`` (the codes, ``(n_samples, n_components, n_timesteps)``),
        ``target`` (the labels), ``class_index``, the planted ``event_times``
        ``tau`` and ``amplitudes`` ``(n_classes, n_components)``, and each
        sample's ``delay`` and ``duration``.

    Examples
    --------
    >>> from shiftnmf import ActivityAligner
    >>> from shiftnmf.datasets import make_activation_timing
    >>> timing = make_activation_timing(random_state=0)
    >>> timing.data.shape, sorted(set(timing.target.tolist()))
    ((90, 4, 80), ['a', 'b', 'c'])
    >>> aligner = ActivityAligner().fit(timing.data, timing.target)
    >>> bool(aligner.aligned_intensity_.max() > aligner.intensity_.max())
    True
    """
    # An int seeds NumPy's Generator directly; None or a RandomState seed it.
    if isinstance(random_state, Integral):
        seed = random_state
    else:
        seed = check_random_state(random_state).randint(np.iinfo(np.int32).max)
    rng = np.random.default_rng(seed)
    n_samples = n_per_class * n_classes
    event_times = rng.uniform(0.0, 40.0, size=(n_classes, n_components))
    amplitudes = rng.uniform(0.5, 2.0, size=(n_classes, n_components))
    class_index = np.repeat(np.arange(n_classes), n_per_class)
    delay = rng.uniform(-start_jitter, start_jitter, n_samples)
    duration = rng.uniform(1.0 - speed_jitter, 1.0 + speed_jitter, n_samples)
    times = (
        8.0
        + delay[:, None]
        + duration[:, None] * event_times[class_index]
        + rng.normal(0.0, 1.0, (n_samples, n_components)) * event_noise
    )
    times = np.clip(np.floor(times + 0.5).astype(int), 0, n_timesteps - 1)
    H = np.zeros((n_samples, n_components, n_timesteps))
    rows = np.arange(n_samples)[:, None]
    H[rows, np.arange(n_components), times] = amplitudes[class_index] * rng.uniform(
        0.9, 1.1, (n_samples, n_components)
    )
    labels = np.array([chr(ord("a") + c) for c in range(n_classes)])
    return Bunch(
        data=H,
        target=labels[class_index],
        class_index=class_index,
        event_times=event_times,
        amplitudes=amplitudes,
        delay=delay,
        duration=duration,
    )


def _class_rhythms(rng, n_classes, n_components, primitives_per_class, period_range):
    """Per class: its primitives, its period and each primitive's phase."""
    low, high = period_range
    # Periods spread evenly over the range, so that classes differ in rhythm.
    periods = rng.permutation(np.linspace(low, high, n_classes))
    used = np.zeros((n_classes, n_components), dtype=bool)
    phases = np.full((n_classes, n_components), np.nan)
    # The classes take the primitives in turn from one random order, so that
    # every primitive is used whenever the classes use enough of them.
    order = rng.permutation(n_components)
    for c in range(n_classes):
        kinds = order[
            (c * primitives_per_class + np.arange(primitives_per_class)) % n_components
        ]
        used[c, kinds] = True
        # Evenly spaced phases moved by up to a fifth of a slot: the events of a
        # cycle stay at least 0.6 slot apart, a gait-like alternation.
        slots = np.arange(primitives_per_class) + rng.uniform(
            -0.2, 0.2, size=primitives_per_class
        )
        slots[0] = 0.0
        phases[c, kinds] = slots / primitives_per_class
    return periods, used, phases


@validate_params(
    {
        "n_per_class": [Interval(Integral, 1, None, closed="left")],
        "n_classes": [Interval(Integral, 1, None, closed="left")],
        "n_components": [Interval(Integral, 1, None, closed="left")],
        "primitives_per_class": [Interval(Integral, 1, None, closed="left")],
        "n_channels": [Interval(Integral, 1, None, closed="left")],
        "n_timesteps": [Interval(Integral, 2, None, closed="left")],
        "atom_length": [Interval(Integral, 2, None, closed="left")],
        "period_range": [tuple],
        "period_jitter": [Interval(Real, 0, 0.5, closed="left")],
        "noise": [Interval(Real, 0, None, closed="left")],
        "smoothness": [Interval(Real, 0, None, closed="neither")],
        "random_state": ["random_state"],
    },
    prefer_skip_nested_validation=True,
)
def make_rhythmic_motion(
    n_per_class=20,
    *,
    n_classes=3,
    n_components=4,
    primitives_per_class=2,
    n_channels=6,
    n_timesteps=120,
    atom_length=16,
    period_range=(32.0, 48.0),
    period_jitter=0.03,
    noise=0.01,
    smoothness=0.12,
    random_state=None,
):
    """Rhythmic many-channel movements: known primitives repeated at a period.

    A gait-like counterpart of :func:`make_motion_primitives`. Every class has
    its own rhythm: which ``primitives_per_class`` of the ``n_components``
    primitives it uses (taken in turn from a random order, so that every
    primitive is used when ``n_classes * primitives_per_class >=
    n_components``), its period (the class periods are spread evenly over
    ``period_range``) and the phase of each primitive within a cycle (evenly
    spaced, moved by up to a fifth of the spacing). A sample of class ``c``
    repeats the cycle at its own period ``P_n = P_c (1 + N(0,
    period_jitter))`` from a random start ``s_n`` in ``[0, P_n)``: every used
    primitive ``k`` fires at ``round(((s_n + phase[c, k] P_n) mod P_n) + m
    P_n)`` for every whole ``m >= 0`` that keeps the primitive inside the
    sample.
    Amplitudes are class- and primitive-specific, ±10 % per event. The sample
    is ``sum_k H[n, k] * W[k]`` (eq. 2 of the method) plus Gaussian noise.

    Parameters
    ----------
    n_per_class : int, default=20
        Samples of every class.
    n_classes : int, default=3
        Classes, each with its own rhythm; labels are ``0 .. n_classes - 1``.
    n_components : int, default=4
        Number of true primitives, shared by the classes.
    primitives_per_class : int, default=2
        Primitives each class uses, at most ``n_components``.
    n_channels : int, default=6
        Channels per sample (six, like a wrist accelerometer and gyroscope).
    n_timesteps : int, default=120
        Length of every sample.
    atom_length : int, default=16
        Length of the primitives; at most the shortest period.
    period_range : tuple of float, default=(32.0, 48.0)
        Shortest and longest class period, in steps.
    period_jitter : float, default=0.03
        Standard deviation of a sample's relative change of period.
    noise : float, default=0.01
        Standard deviation of the additive Gaussian noise.
    smoothness : float, default=0.12
        Width of the Gaussian smoothing of the primitives, as a fraction of
        ``atom_length``.
    random_state : int, RandomState instance or None, default=None
        Seed.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        With fields ``data`` ``(n_samples, n_channels, n_timesteps)`` (the
        classes in turn, ``n_per_class`` each), ``target`` (int labels),
        ``components`` ``(n_components, n_channels, atom_length)`` (unit norm),
        ``activations`` ``(n_samples, n_components, n_timesteps)``, the planted
        per-sample ``periods`` and ``starts``, and per class
        ``class_periods`` ``(n_classes,)``, ``class_primitives`` (bool,
        ``(n_classes, n_components)``), ``class_phases`` (fraction of a period,
        NaN for unused primitives) and ``class_amplitudes``.

    Raises
    ------
    ValueError
        If ``primitives_per_class`` exceeds ``n_components``, if
        ``period_range`` is not ``(low, high)`` with ``atom_length <= low <=
        high``, or if a sample is shorter than two of its class's periods plus
        a primitive.

    See Also
    --------
    make_motion_primitives : Discrete movements, a few events per sample.

    Examples
    --------
    >>> from shiftnmf.datasets import make_rhythmic_motion
    >>> d = make_rhythmic_motion(n_per_class=4, random_state=0)
    >>> d.data.shape, d.components.shape, d.activations.shape
    ((12, 6, 120), (4, 6, 16), (12, 4, 120))
    >>> sorted(set(d.target.tolist()))
    [0, 1, 2]
    >>> d.class_primitives.sum(axis=1).tolist()
    [2, 2, 2]
    """
    if primitives_per_class > n_components:
        raise ValueError(
            f"primitives_per_class={primitives_per_class} exceeds "
            f"n_components={n_components}."
        )
    if (
        len(period_range) != 2
        or not all(isinstance(p, Real) for p in period_range)
        or not atom_length <= period_range[0] <= period_range[1]
    ):
        raise ValueError(
            "period_range must be (low, high) with atom_length <= low <= high "
            f"(atom_length={atom_length}); got {period_range!r}."
        )
    if n_timesteps < 2 * period_range[1] + atom_length:
        raise ValueError(
            f"n_timesteps={n_timesteps} is too short for two periods of "
            f"{period_range[1]} steps and a primitive of {atom_length}; raise "
            "n_timesteps or lower period_range."
        )
    rng = check_random_state(random_state)
    W = _smooth_primitives(rng, n_components, n_channels, atom_length, smoothness)
    periods_c, used, phases = _class_rhythms(
        rng, n_classes, n_components, primitives_per_class, period_range
    )
    scale = np.sqrt(n_channels * atom_length)
    amplitudes = np.where(used, rng.uniform(0.5, 1.5, used.shape) * scale, 0.0)
    target = np.repeat(np.arange(n_classes), n_per_class)
    n_samples = target.size
    periods = periods_c[target] * (1.0 + period_jitter * rng.standard_normal(n_samples))
    starts = rng.uniform(0.0, 1.0, n_samples) * periods
    last = n_timesteps - atom_length
    H = np.zeros((n_samples, n_components, n_timesteps))
    for n, c in enumerate(target):
        for k in np.flatnonzero(used[c]):
            # Every primitive first fires within the first period, so a
            # sample two class periods long holds at least two of its cycles.
            first = (starts[n] + phases[c, k] * periods[n]) % periods[n]
            cycles = np.arange(int(np.ceil(n_timesteps / periods[n])) + 1)
            times = np.rint(first + cycles * periods[n])
            times = times[times <= last].astype(int)
            jitter = 1.0 + 0.1 * rng.standard_normal(times.size)
            H[n, k, times] = amplitudes[c, k] * np.abs(jitter)
    X = reconstruct(H, W) + noise * rng.standard_normal(
        (n_samples, n_channels, n_timesteps)
    )
    return Bunch(
        data=X,
        target=target,
        components=W,
        activations=H,
        periods=periods,
        starts=starts,
        class_periods=periods_c,
        class_primitives=used,
        class_phases=phases,
        class_amplitudes=amplitudes,
    )
