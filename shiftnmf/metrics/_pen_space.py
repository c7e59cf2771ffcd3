"""Movements judged as a user sees them: in pen space."""

from numbers import Integral, Real

import numpy as np
from scipy.spatial.distance import cdist, pdist
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from .._sklearn_compat import Interval, validate_params
from .._validation import check_lengths


@validate_params(
    {
        "X": ["array-like", list],
        "n_points": [Interval(Integral, 2, None, closed="left")],
        "channels": [tuple],
        "still_speed": [Interval(Real, 0, 1, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def pen_shapes(X, *, n_points=48, channels=(0, 1), still_speed=0.05):
    """Pen paths over their moving part, resampled, centred and scaled.

    The moving part of a trajectory runs from its first to its last step at a
    speed of at least ``still_speed`` times its peak speed: the still pen
    before and after a letter (zero padding included) is left out, so that
    letters of any length and timing compare, while a reconstruction that
    keeps moving after the letter has ended is still seen doing so.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps), or list of \
            (n_channels, T_i) arrays
        Velocity trajectories.
    n_points : int, default=48
        Points per path, evenly spaced in time over the moving part.
    channels : tuple of int, default=(0, 1)
        The two channels that are the x and y velocities.
    still_speed : float, default=0.05
        Speed, relative to the peak, below which the pen counts as still.

    Returns
    -------
    shapes : ndarray of shape (n_samples, 2 * n_points)
        The x then the y coordinates of each resampled path, minus its mean
        point, divided by its root-mean-square distance from that point. A
        trajectory that never moves is all zeros.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import pen_shapes
    >>> V = np.zeros((1, 2, 10))
    >>> V[0, 0, :5] = 1.0  # a straight stroke to the right, then a still pen
    >>> np.round(pen_shapes(V, n_points=3), 3)
    array([[-1.225,  0.   ,  1.225,  0.   ,  0.   ,  0.   ]])
    """
    if isinstance(X, (list, tuple)):
        V = [np.asarray(x, dtype=np.float64) for x in X]
    else:
        V = np.asarray(X, dtype=np.float64)
        if V.ndim != 3:
            raise ValueError(
                "X must be 3-D (n_samples, n_channels, n_timesteps) or a list of "
                f"(n_channels, T_i) arrays; got ndim={V.ndim}."
            )
    shapes = np.zeros((len(V), 2, n_points))
    for i, v in enumerate(V):
        if v.ndim != 2 or max(channels) >= v.shape[0]:
            raise ValueError(
                f"channels={channels} needs trajectories of at least "
                f"{max(channels) + 1} channels; trajectory {i} has shape {v.shape}."
            )
        if not np.all(np.isfinite(v)):
            raise ValueError(f"Trajectory {i} contains NaN or infinity.")
        v = v[list(channels)]
        speed = np.hypot(*v)
        if speed.max() == 0:
            continue
        moving = np.flatnonzero(speed >= still_speed * speed.max())
        path = np.cumsum(v, axis=1)[:, moving[0] : moving[-1] + 1]
        steps = np.arange(path.shape[1])
        grid = np.linspace(0, steps[-1], n_points)
        resampled = np.stack([np.interp(grid, steps, c) for c in path])
        resampled -= resampled.mean(axis=1, keepdims=True)
        size = np.sqrt(np.mean(np.sum(resampled**2, axis=0)))
        shapes[i] = resampled / size if size > 0 else 0.0
    return shapes.reshape(len(V), -1)


@validate_params(
    {
        "n_neighbors": [Interval(Integral, 1, None, closed="left")],
        "n_points": [Interval(Integral, 2, None, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def pen_shape_classifier(*, n_neighbors=3, n_points=48):
    """A nearest-neighbour classifier of letters by the shape of their pen path.

    Train it on real trajectories only; its accuracy on held-out real ones is
    the ceiling that reconstructed or generated ones can be held to.

    Parameters
    ----------
    n_neighbors : int, default=3
        Neighbours that vote.
    n_points : int, default=48
        Points per resampled path (:func:`pen_shapes`).

    Returns
    -------
    classifier : sklearn.pipeline.Pipeline
        ``pen_shapes`` followed by a ``KNeighborsClassifier``; it takes velocity
        trajectories ``(n_samples, n_channels, n_timesteps)``.

    Examples
    --------
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.metrics import pen_shape_classifier
    >>> data = make_motion_primitives(n_samples=60, n_classes=3, random_state=0)
    >>> judge = pen_shape_classifier().fit(data.data[:40], data.target[:40])
    >>> float(judge.score(data.data[40:], data.target[40:])) > 0.5
    True
    """
    return make_pipeline(
        FunctionTransformer(pen_shapes, kw_args={"n_points": n_points}),
        KNeighborsClassifier(n_neighbors=n_neighbors),
    )


def _check_features(name, A):
    A = np.asarray(A, dtype=np.float64)
    if A.ndim != 2 or A.shape[0] == 0:
        raise ValueError(f"{name} must be a non-empty 2-D array; got {A.shape}.")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{name} contains NaN or infinity.")
    return A


def _inside_manifold(reference, queries, k):
    """Whether each query lies within the k-NN radius of some reference point."""
    within = cdist(reference, reference)
    # Column k of the sorted distances is the k-th neighbour (column 0 is self).
    radius = np.sort(within, axis=1)[:, min(k, len(reference) - 1)]
    return np.any(cdist(queries, reference) <= radius[None, :], axis=1)


@validate_params(
    {
        "real": ["array-like"],
        "generated": ["array-like"],
        "k": [Interval(Integral, 1, None, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def precision_recall(real, generated, *, k=3):
    """Improved precision and recall of generated samples (Kynkäänniemi et al.).

    The manifold of a set is the union of balls around its points, each with
    the radius of the distance to the point's ``k``-th nearest neighbour in the
    set. Precision is the fraction of generated points inside the real
    manifold (are they plausible?), recall the fraction of real points inside
    the generated manifold (is the variety of the real ones covered?).

    Parameters
    ----------
    real : array-like of shape (n_real, n_features)
        Features of real samples, e.g. :func:`pen_shapes` of one class.
    generated : array-like of shape (n_generated, n_features)
        Features of the generated (or reconstructed) samples.
    k : int, default=3
        Neighbour that sets each ball's radius.

    Returns
    -------
    precision : float
    recall : float

    References
    ----------
    .. [1] T. Kynkäänniemi, T. Karras, S. Laine, J. Lehtinen and T. Aila,
       "Improved precision and recall metric for assessing generative models",
       NeurIPS 2019.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import precision_recall
    >>> rng = np.random.RandomState(0)
    >>> real = rng.normal(size=(200, 2))
    >>> precision_recall(real, real + 10.0)
    (0.0, 0.0)
    """
    real = _check_features("real", real)
    generated = _check_features("generated", generated)
    if real.shape[1] != generated.shape[1]:
        raise ValueError(
            f"real has {real.shape[1]} features and generated {generated.shape[1]}."
        )
    precision = float(np.mean(_inside_manifold(real, generated, k)))
    recall = float(np.mean(_inside_manifold(generated, real, k)))
    return precision, recall


@validate_params(
    {
        "generated": ["array-like"],
        "train": ["array-like"],
        "test": ["array-like"],
        "quantile": [Interval(Real, 0, 1, closed="neither")],
    },
    prefer_skip_nested_validation=True,
)
def copy_rate(generated, train, test, *, quantile=0.05):
    """Fraction of generated samples that are near-copies of training samples.

    A generated sample is a near-copy when it is closer to its nearest training
    sample than a fraction ``1 - quantile`` of new real samples (``test``) are
    to theirs. New handwriting itself scores about ``quantile``; a model that
    replays its training letters scores near 1.

    Parameters
    ----------
    generated, train, test : array-like of shape (n, n_features)
        Features (e.g. :func:`pen_shapes`) of one class's generated, training
        and held-out real samples.
    quantile : float, default=0.05
        Quantile of the test samples' distances that sets the threshold.

    Returns
    -------
    rate : float

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import copy_rate
    >>> rng = np.random.RandomState(0)
    >>> train, test = rng.normal(size=(100, 3)), rng.normal(size=(100, 3))
    >>> copy_rate(train[:20], train, test)
    1.0
    """
    generated = _check_features("generated", generated)
    train = _check_features("train", train)
    test = _check_features("test", test)
    threshold = np.quantile(cdist(test, train).min(axis=1), quantile)
    return float(np.mean(cdist(generated, train).min(axis=1) < threshold))


@validate_params(
    {"generated": ["array-like"], "real": ["array-like"]},
    prefer_skip_nested_validation=True,
)
def spread_ratio(generated, real):
    """Mean pairwise distance within ``generated`` over that within ``real``.

    1 means as varied as the real samples, 0 identical samples; well above 1
    usually means malformed ones.

    Parameters
    ----------
    generated, real : array-like of shape (n, n_features), n >= 2
        Features of one class's generated and real samples.

    Returns
    -------
    ratio : float

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import spread_ratio
    >>> real = np.random.RandomState(0).normal(size=(50, 2))
    >>> round(spread_ratio(0.5 * real, real), 6)
    0.5
    """
    generated = _check_features("generated", generated)
    real = _check_features("real", real)
    if len(generated) < 2 or len(real) < 2:
        raise ValueError("spread_ratio needs at least 2 samples in each set.")
    return float(pdist(generated).mean() / pdist(real).mean())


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


@validate_params(
    {"H": ["array-like"], "radius": [Interval(Integral, 0, None, closed="left")]},
    prefer_skip_nested_validation=True,
)
def event_crowding(H, *, radius=4):
    """Share of events with another event (any primitive) at most ``radius`` away.

    Parameters
    ----------
    H : array-like of shape (n_samples, n_components, n_timesteps)
        Non-negative activations; an event is a non-zero entry.
    radius : int, default=4
        Largest distance, in steps, at which two events count as crowded.

    Returns
    -------
    share : float
        0 for isolated spikes, near 1 for smeared traces (0 with no events).

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import event_crowding
    >>> H = np.zeros((1, 2, 30))
    >>> H[0, 0, [3, 20]] = 1.0
    >>> H[0, 1, 5] = 1.0  # two steps from the first event
    >>> round(event_crowding(H), 3)
    0.667
    """
    H = np.asarray(H)
    if H.ndim != 3:
        raise ValueError(
            f"H must be 3-D (n_samples, n_components, n_timesteps); got ndim={H.ndim}."
        )
    active = H != 0
    n, _, t = np.nonzero(active)
    if n.size == 0:
        return 0.0
    per_step = np.pad(active.sum(axis=1), ((0, 0), (radius, radius)))
    window = np.lib.stride_tricks.sliding_window_view(per_step, 2 * radius + 1, axis=1)
    neighbours = window.sum(axis=2)[n, t] - 1
    return float(np.mean(neighbours > 0))
