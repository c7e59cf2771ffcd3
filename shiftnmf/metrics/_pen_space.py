"""Movements judged as a user sees them: in pen space.

A velocity trajectory draws the pen path ``P[:, 0] = 0``,
``P[:, t + 1] = P[:, t] + v[:, t]``: the pen starts at the origin just before
the first step. The *moving part* of a trajectory runs from its first to its
last step faster than ``still_speed`` times its peak speed; everything here
is measured over it, on the x and y channels.
"""

from numbers import Integral, Real

import numpy as np

from .._sklearn_compat import Interval, StrOptions, validate_params
from .._validation import check_labels, check_lengths

# Steps below a thousandth of the peak speed move the pen by less than any
# drawing shows; the threshold keeps round-off from counting as movement.
STILL_SPEED = 1e-3

_PEN_PARAMS = {
    "channels": [tuple],
    "still_speed": [Interval(Real, 0, 1, closed="left")],
}


def check_velocities(X, name="X", *, channels=(0, 1)):
    """The x and y velocities of every trajectory, as a list of (2, T_i) arrays.

    Raises a ValueError naming ``name`` for a wrong number of dimensions, too
    few channels, NaN or infinity, or no trajectory at all.
    """
    if len(channels) != 2 or not all(isinstance(c, Integral) for c in channels):
        raise ValueError(f"channels must be two channel indices; got {channels}.")
    if isinstance(X, (list, tuple)):
        V = [np.asarray(x, dtype=np.float64) for x in X]
    else:
        V = np.asarray(X, dtype=np.float64)
        if V.ndim != 3:
            raise ValueError(
                f"{name} must be 3-D (n_samples, n_channels, n_timesteps) or a list "
                f"of (n_channels, T_i) arrays; got ndim={V.ndim}."
            )
    if len(V) == 0:
        raise ValueError(f"{name} holds no trajectory.")
    paths = []
    for i, v in enumerate(V):
        if v.ndim != 2 or max(channels) >= v.shape[0]:
            raise ValueError(
                f"channels={channels} needs trajectories of at least "
                f"{max(channels) + 1} channels; trajectory {i} of {name} has shape "
                f"{v.shape}."
            )
        if not np.all(np.isfinite(v)):
            raise ValueError(f"Trajectory {i} of {name} contains NaN or infinity.")
        paths.append(v[list(channels)])
    return paths


def _moving_steps(v, still_speed):
    """First and last step of the moving part, or None for a still pen."""
    speed = np.hypot(*v)
    peak = speed.max(initial=0.0)
    if peak == 0:
        return None
    moving = np.flatnonzero(speed > still_speed * peak)
    return moving[0], moving[-1]


def _moving_points(v, steps):
    """Pen positions from just before the first moving step to after the last."""
    first, last = steps
    path = np.concatenate([np.zeros((2, 1)), np.cumsum(v, axis=1)], axis=1)
    return path[:, first : last + 2]


def _rms_radius(points):
    """Root-mean-square distance of points (2, n) from their mean point."""
    centred = points - points.mean(axis=1, keepdims=True)
    return float(np.sqrt(np.mean(np.sum(centred**2, axis=0))))


def _arc_lengths(points):
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=1)))])


@validate_params(
    {
        "X": ["array-like", list],
        "n_points": [Interval(Integral, 2, None, closed="left")],
        "resample": [StrOptions({"time", "arc"})],
        **_PEN_PARAMS,
    },
    prefer_skip_nested_validation=True,
)
def pen_shapes(
    X, *, n_points=48, resample="time", channels=(0, 1), still_speed=STILL_SPEED
):
    """Pen paths over their moving part, resampled, centred and scaled.

    The moving part of a trajectory runs from its first to its last step
    faster than ``still_speed`` times its peak speed. The still pen before and
    after a letter (zero padding included) is left out, so that letters of any
    length and timing compare; every step in between is kept, slow ones and
    stops included, and a reconstruction that keeps moving after the letter
    has ended is seen doing so.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps), or list of \
            (n_channels, T_i) arrays
        Velocity trajectories.
    n_points : int, default=48
        Points per path.
    resample : {"time", "arc"}, default="time"
        Where the points lie along the moving part: at evenly spaced times
        (the shape *and* how it was drawn: a slow stretch gets many points) or
        at evenly spaced arc lengths (the drawn shape alone, whatever the
        speed along it).
    channels : tuple of int, default=(0, 1)
        The two channels that are the x and y velocities.
    still_speed : float, default=0.001
        Speed, relative to the peak, at or below which the pen counts as
        still at the ends of the trajectory. A larger value trims the ends of
        the letter, and what it trims is what a model most easily gets wrong:
        at 0.05, the slow final hook of a 'v' is cut off real and
        reconstructed letters alike, so a reconstruction that never draws it
        looks as good as one that does.

    Returns
    -------
    shapes : ndarray of shape (n_samples, 2 * n_points)
        The x then the y coordinates of each resampled path, minus its mean
        point, divided by its root-mean-square distance from that point. A
        trajectory that never moves is all zeros.

    See Also
    --------
    speed_profiles : The speed along the same moving part.
    pen_shape_classifier : A classifier of these shapes.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import pen_shapes
    >>> V = np.zeros((1, 2, 10))
    >>> V[0, 0, :5] = [1.0, 1.0, 1.0, 0.5, 0.5]  # a stroke to the right, slowing
    >>> np.round(pen_shapes(V, n_points=3), 3)
    array([[-1.313,  0.202,  1.111,  0.   ,  0.   ,  0.   ]])
    >>> np.round(pen_shapes(V, n_points=3, resample="arc"), 3)
    array([[-1.225,  0.   ,  1.225,  0.   ,  0.   ,  0.   ]])

    In time, the middle point lies past the middle of the stroke, where the
    pen slows down; in arc length, it is the middle of the stroke.
    """
    paths = check_velocities(X, channels=channels)
    shapes = np.zeros((len(paths), 2, n_points))
    for i, v in enumerate(paths):
        steps = _moving_steps(v, still_speed)
        if steps is None:
            continue
        points = _moving_points(v, steps)
        if resample == "time":
            position = np.arange(points.shape[1], dtype=np.float64)
        else:
            position = _arc_lengths(points)
        grid = np.linspace(0.0, position[-1], n_points)
        resampled = np.stack([np.interp(grid, position, c) for c in points])
        resampled -= resampled.mean(axis=1, keepdims=True)
        size = np.sqrt(np.mean(np.sum(resampled**2, axis=0)))
        shapes[i] = resampled / size if size > 0 else 0.0
    return shapes.reshape(len(paths), -1)


@validate_params(
    {
        "X": ["array-like", list],
        "n_points": [Interval(Integral, 2, None, closed="left")],
        **_PEN_PARAMS,
    },
    prefer_skip_nested_validation=True,
)
def speed_profiles(X, *, n_points=48, channels=(0, 1), still_speed=STILL_SPEED):
    """The pen's speed over the moving part, in letter sizes per step.

    Together with the time-resampled :func:`pen_shapes`, this is how a letter
    was drawn: a letter drawn more slowly, or with a longer pause, has a
    lower or a longer-flat profile, whatever its shape.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps), or list of \
            (n_channels, T_i) arrays
        Velocity trajectories.
    n_points : int, default=48
        Points per profile, evenly spaced in time over the moving part.
    channels : tuple of int, default=(0, 1)
        The two channels that are the x and y velocities.
    still_speed : float, default=0.001
        Speed, relative to the peak, at or below which the pen counts as
        still at the ends (as in :func:`pen_shapes`).

    Returns
    -------
    profiles : ndarray of shape (n_samples, n_points)
        The speed at each point, divided by the rms distance of the pen's
        positions over the moving part from their mean (the letter's rms
        radius). A trajectory that never moves is all zeros.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import speed_profiles
    >>> V = np.zeros((1, 2, 6))
    >>> V[0, 0, :4] = 1.0  # 4 steps of 1 to the right: rms radius sqrt(2)
    >>> np.round(speed_profiles(V, n_points=2), 3)
    array([[0.707, 0.707]])
    """
    paths = check_velocities(X, channels=channels)
    profiles = np.zeros((len(paths), n_points))
    for i, v in enumerate(paths):
        steps = _moving_steps(v, still_speed)
        if steps is None:
            continue
        first, last = steps
        speed = np.hypot(*v[:, first : last + 1])
        grid = np.linspace(0.0, last - first, n_points)
        radius = _rms_radius(_moving_points(v, steps))
        profile = np.interp(grid, np.arange(speed.size), speed)
        profiles[i] = profile / radius if radius > 0 else 0.0
    return profiles


def _duration_and_length(paths, still_speed):
    durations, lengths = np.zeros(len(paths)), np.zeros(len(paths))
    for i, v in enumerate(paths):
        steps = _moving_steps(v, still_speed)
        if steps is not None:
            durations[i] = steps[1] - steps[0] + 1
            lengths[i] = np.hypot(*v[:, steps[0] : steps[1] + 1]).sum()
    return durations, lengths


def _against_reference(name, values, reference, y, y_reference):
    """Each sample's value over its reference: paired, or its class's median."""
    if (y is None) != (y_reference is None):
        raise ValueError(
            "Give both y and y_reference (each sample against the median reference "
            "letter of its class) or neither (sample i against reference i)."
        )
    if y is None:
        if len(values) != len(reference):
            raise ValueError(
                f"X has {len(values)} trajectories and reference {len(reference)}; "
                "paired trajectories must be as many (or give y and y_reference)."
            )
        base = reference
    else:
        y = check_labels("y", y, len(values))
        y_reference = check_labels("y_reference", y_reference, len(reference))
        missing = sorted(set(y.tolist()) - set(y_reference.tolist()))
        if missing:
            raise ValueError(
                f"Classes {missing} of y have no reference letter in y_reference."
            )
        medians = {c: np.median(reference[y_reference == c]) for c in np.unique(y)}
        base = np.array([medians[c] for c in y.tolist()])
    if np.any(base == 0):
        raise ValueError(
            f"A reference has {name} 0 (a pen that never moves); the ratio is "
            "undefined."
        )
    return values / base


_RATIO_PARAMS = {
    "X": ["array-like", list],
    "reference": ["array-like", list],
    "y": ["array-like", None],
    "y_reference": ["array-like", None],
    **_PEN_PARAMS,
}


@validate_params(_RATIO_PARAMS, prefer_skip_nested_validation=True)
def duration_ratio(
    X,
    reference,
    *,
    y=None,
    y_reference=None,
    channels=(0, 1),
    still_speed=STILL_SPEED,
):
    """Moving duration of each trajectory over that of its reference.

    The moving duration is the number of steps of the moving part (see
    :func:`pen_shapes`). A reconstruction that drops a letter's slow strokes
    at its ends scores below 1.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps), or list of \
            (n_channels, T_i) arrays
        Velocity trajectories, e.g. reconstructions or generated letters.
    reference : array-like of shape (n_reference, n_channels, n_timesteps), \
            or list of (n_channels, T_i) arrays
        Real trajectories. Without labels, ``reference[i]`` is the original of
        ``X[i]`` (for reconstructions).
    y, y_reference : array-like of shape (n_samples,) and (n_reference,), \
            default=None
        Classes of ``X`` and of ``reference``: each trajectory is then held
        against the median duration of the reference letters of its class
        (for generated letters, which have no original).
    channels : tuple of int, default=(0, 1)
        The two channels that are the x and y velocities.
    still_speed : float, default=0.001
        Speed, relative to the peak, at or below which the pen counts as
        still at the ends.

    Returns
    -------
    ratios : ndarray of shape (n_samples,)
        0 for a trajectory that never moves.

    See Also
    --------
    path_length_ratio, end_point_error

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import duration_ratio
    >>> real = np.zeros((1, 2, 20)); real[0, 0, :10] = 1.0
    >>> short = real.copy(); short[0, 0, 8:] = 0.0  # stops 2 steps early
    >>> duration_ratio(short, real)
    array([0.8])
    """
    values, _ = _duration_and_length(
        check_velocities(X, channels=channels), still_speed
    )
    reference, _ = _duration_and_length(
        check_velocities(reference, "reference", channels=channels), still_speed
    )
    return _against_reference("duration", values, reference, y, y_reference)


@validate_params(_RATIO_PARAMS, prefer_skip_nested_validation=True)
def path_length_ratio(
    X,
    reference,
    *,
    y=None,
    y_reference=None,
    channels=(0, 1),
    still_speed=STILL_SPEED,
):
    """Length of each pen path over that of its reference.

    The length is the sum of the pen's speeds over the moving part: the ink a
    letter takes. Short strokes and missing parts score below 1, overshoots
    and jitter above.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps), or list of \
            (n_channels, T_i) arrays
        Velocity trajectories, e.g. reconstructions or generated letters.
    reference : array-like of shape (n_reference, n_channels, n_timesteps), \
            or list of (n_channels, T_i) arrays
        Real trajectories. Without labels, ``reference[i]`` is the original of
        ``X[i]``.
    y, y_reference : array-like of shape (n_samples,) and (n_reference,), \
            default=None
        Classes of ``X`` and of ``reference``: each trajectory is then held
        against the median length of the reference letters of its class.
    channels : tuple of int, default=(0, 1)
        The two channels that are the x and y velocities.
    still_speed : float, default=0.001
        Speed, relative to the peak, at or below which the pen counts as
        still at the ends.

    Returns
    -------
    ratios : ndarray of shape (n_samples,)
        0 for a trajectory that never moves.

    See Also
    --------
    duration_ratio, end_point_error

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import path_length_ratio
    >>> real = np.zeros((2, 2, 5)); real[:, 0, :4] = 1.0
    >>> generated = np.zeros((1, 2, 5)); generated[0, 1, :3] = -1.0
    >>> path_length_ratio(generated, real, y=["a"], y_reference=["a", "a"])
    array([0.75])
    """
    _, values = _duration_and_length(
        check_velocities(X, channels=channels), still_speed
    )
    _, reference = _duration_and_length(
        check_velocities(reference, "reference", channels=channels), still_speed
    )
    return _against_reference("path length", values, reference, y, y_reference)


@validate_params(
    {
        "X": ["array-like", list],
        "reference": ["array-like", list],
        **_PEN_PARAMS,
    },
    prefer_skip_nested_validation=True,
)
def end_point_error(X, reference, *, channels=(0, 1), still_speed=STILL_SPEED):
    """Distance between the pen's end points, in units of the letter's size.

    Both pens start at the origin; the end point is where each stops, the sum
    of all its velocities (movement after a letter's end included). The unit
    is the reference letter's rms radius: the root-mean-square distance of its
    pen positions over the moving part from their mean.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps), or list of \
            (n_channels, T_i) arrays
        Velocity trajectories, e.g. reconstructions.
    reference : array-like of the same number of trajectories
        The originals: ``reference[i]`` is the letter that ``X[i]`` stands for.
    channels : tuple of int, default=(0, 1)
        The two channels that are the x and y velocities.
    still_speed : float, default=0.001
        Speed, relative to the peak, at or below which the pen counts as
        still at the ends (it sets the moving part that the radius is taken
        over).

    Returns
    -------
    errors : ndarray of shape (n_samples,)
        0 where the pen ends where the reference's does.

    See Also
    --------
    duration_ratio, path_length_ratio

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import end_point_error
    >>> real = np.zeros((1, 2, 6)); real[0, 0, :4] = 1.0  # rms radius sqrt(2)
    >>> off = real.copy(); off[0, 1, 0] = np.sqrt(2)  # ends sqrt(2) higher
    >>> np.round(end_point_error(off, real), 6)
    array([1.])
    """
    paths = check_velocities(X, channels=channels)
    references = check_velocities(reference, "reference", channels=channels)
    if len(paths) != len(references):
        raise ValueError(
            f"X has {len(paths)} trajectories and reference {len(references)}; "
            "each trajectory needs its own reference."
        )
    errors = np.zeros(len(paths))
    for i, (v, r) in enumerate(zip(paths, references, strict=True)):
        steps = _moving_steps(r, still_speed)
        radius = 0.0 if steps is None else _rms_radius(_moving_points(r, steps))
        if radius == 0:
            raise ValueError(
                f"Reference trajectory {i} has no extent (the pen never moves or "
                "moves along one point); the end-point error is undefined."
            )
        errors[i] = np.hypot(*(v.sum(axis=1) - r.sum(axis=1))) / radius
    return errors


@validate_params(
    {"X": ["array-like"], "lengths": ["array-like"]},
    prefer_skip_nested_validation=True,
)
def speed_after_end(X, lengths):
    """Largest speed after each trajectory's end, relative to its peak speed.

    For a reconstruction of letters whose true lengths are known: 0 means the
    pen stops where the letter does.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps)
        Velocity trajectories (e.g. reconstructions), longer than the letters.
    lengths : array-like of int of shape (n_samples,)
        The true length of each letter.

    Returns
    -------
    ratios : ndarray of shape (n_samples,)
        ``max_{t >= length} |v_t| / max_t |v_t|`` (0 for a still trajectory).

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import speed_after_end
    >>> V = np.array([[[2.0, 2.0, 0.5, 0.0]]])
    >>> speed_after_end(V, [2])
    array([0.25])
    """
    V = np.asarray(X, dtype=np.float64)
    if V.ndim != 3:
        raise ValueError(
            f"X must be 3-D (n_samples, n_channels, n_timesteps); got ndim={V.ndim}."
        )
    if not np.all(np.isfinite(V)):
        raise ValueError("X contains NaN or infinity.")
    lengths = check_lengths(lengths, V.shape[0], V.shape[2])
    speed = np.sqrt(np.sum(V * V, axis=1))
    after = np.where(np.arange(V.shape[2]) >= lengths[:, None], speed, 0.0)
    peak = speed.max(axis=1)
    return np.divide(after.max(axis=1), peak, out=np.zeros_like(peak), where=peak > 0)
