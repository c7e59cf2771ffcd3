"""Can a classifier tell generated letters from real ones, or learn from them?"""

from functools import partial
from numbers import Integral

import numpy as np
from sklearn.base import clone
from sklearn.model_selection import StratifiedKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.utils import check_random_state

from .._sklearn_compat import (
    HasMethods,
    Interval,
    StrOptions,
    _safe_indexing,
    validate_params,
)
from .._validation import check_labels
from ._judges import pen_shape_classifier
from ._pen_space import check_velocities, pen_shapes, speed_profiles


def _time_and_speed(X):
    return np.hstack([pen_shapes(X), speed_profiles(X)])


_FEATURES = {
    "arc": partial(pen_shapes, resample="arc"),
    "time": pen_shapes,
    "time+speed": _time_and_speed,
}


def _features(features, X, name):
    F = np.asarray(_FEATURES.get(features, features)(X), dtype=np.float64)
    if F.ndim != 2 or F.shape[0] != len(X):
        raise ValueError(
            f"features must map the {len(X)} trajectories of {name} to a 2-D array "
            f"with one row each; got shape {F.shape}."
        )
    if not np.all(np.isfinite(F)):
        raise ValueError(f"The features of {name} contain NaN or infinity.")
    return F


def _balanced_halves(y_real, y_generated, paired, rng):
    """Indices of as many real as generated samples, class by class."""
    keep_real, keep_generated = [], []
    for c in np.unique(y_real):
        real = np.flatnonzero(y_real == c)
        generated = np.flatnonzero(y_generated == c)
        if paired:
            # generated[i] stands for real[i]: half the class keeps its real
            # letters, the other half its generated ones, so no real letter
            # meets its own copy.
            order = rng.permutation(real)
            half = len(order) // 2
            keep_real.append(order[:half])
            keep_generated.append(order[half : 2 * half])
        else:
            n = min(len(real), len(generated))
            keep_real.append(rng.choice(real, n, replace=False))
            keep_generated.append(rng.choice(generated, n, replace=False))
    return np.concatenate(keep_real), np.concatenate(keep_generated)


# The parameters of the discriminator that both scores share.
_DISCRIMINATOR_PARAMS = {
    "real": ["array-like", list],
    "generated": ["array-like", list],
    "estimator": [HasMethods(["fit", "predict"]), None],
    "cv": [Interval(Integral, 2, None, closed="left")],
    "paired": ["boolean"],
    "y_real": ["array-like", None],
    "y_generated": ["array-like", None],
    "random_state": ["random_state"],
}


@validate_params(
    {
        **_DISCRIMINATOR_PARAMS,
        "features": [StrOptions(set(_FEATURES)), callable],
    },
    prefer_skip_nested_validation=True,
)
def discriminative_score(
    real,
    generated,
    *,
    features="arc",
    estimator=None,
    cv=5,
    paired=False,
    y_real=None,
    y_generated=None,
    random_state=0,
):
    """How well a classifier tells generated letters from real ones.

    The post-hoc discriminator of TimeGAN [1]_: a classifier is
    cross-validated on as many real as generated samples, labelled by where
    they come from, and the score is ``|accuracy - 0.5|``. 0 means it cannot
    tell them apart, 0.5 that it always can.

    The two sets must be unpaired. When ``generated[i]`` is a reconstruction
    or a copy of ``real[i]``, a real letter and its own copy would both be in
    the data: a nearest-neighbour discriminator then finds each letter's copy
    and errs, and the score looks better than it is. With ``paired=True``,
    each class is split at random in two halves, one that keeps its real
    letters and one that keeps its generated ones.

    Parameters
    ----------
    real : array-like of shape (n_real, n_channels, n_timesteps), or list of \
            (n_channels, T_i) arrays
        Real velocity trajectories.
    generated : array-like of shape (n_generated, n_channels, n_timesteps), \
            or list of (n_channels, T_i) arrays
        Generated (or reconstructed) trajectories.
    features : {"arc", "time", "time+speed"} or callable, default="arc"
        What the classifier sees: the pen path resampled in arc length (the
        drawn shape, :func:`pen_shapes`), resampled in time, or resampled in
        time followed by :func:`speed_profiles` (how it was drawn). A callable
        maps trajectories to a 2-D array of one row per trajectory.
    estimator : classifier, default=None
        Cloned for each fold; None is ``StandardScaler`` followed by an RBF
        ``SVC``.
    cv : int, default=5
        Folds of the stratified, shuffled cross-validation.
    paired : bool, default=False
        Whether ``generated[i]`` is a copy or reconstruction of ``real[i]``
        (the two sets are then as long, with the same labels); see above.
    y_real, y_generated : array-like of shape (n_real,) and (n_generated,), \
            default=None
        Classes of the samples; give them whenever the samples have classes.
        Both sets are then cut to the same number of samples in each class,
        so that the share of each class does not give the generated ones
        away, and every fold holds as many real as generated samples of each
        class. Without that, a fold that tests more real letters of a class
        trains on more generated ones of it, a discriminator that merely
        recognises the class is wrong more often than chance, and real letters
        against real letters score above 0. Both sets need the same classes.
    random_state : int, RandomState instance or None, default=0
        Seeds the balancing, the halves and the folds; the default makes the
        score reproducible.

    Returns
    -------
    score : float
        ``|accuracy - 0.5|``, in [0, 0.5].

    See Also
    --------
    train_synthetic_test_real : Whether generated letters teach a classifier.

    References
    ----------
    .. [1] J. Yoon, D. Jarrett and M. van der Schaar, "Time-series generative
       adversarial networks", NeurIPS 2019.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.metrics import discriminative_score
    >>> real = make_motion_primitives(n_samples=200, n_classes=4, random_state=0).data
    >>> discriminative_score(real[:100], real[100:]) < 0.1
    True
    >>> discriminative_score(real[:100], real[100:, :, ::-1])
    0.5

    Two halves of the real samples cannot be told apart; samples drawn
    backwards always can.
    """
    F_real = _features(features, real, "real")
    F_generated = _features(features, generated, "generated")
    return _score(
        F_real, F_generated, y_real, y_generated, paired=paired, cv=cv,
        estimator=estimator, random_state=random_state,
    )  # fmt: skip


def _score(F_real, F_generated, y_real, y_generated, *, paired, cv, estimator,
           random_state):  # fmt: skip
    """:func:`discriminative_score` of the feature rows of each set."""
    if F_real.shape[1] != F_generated.shape[1]:
        raise ValueError(
            f"The features of real have {F_real.shape[1]} columns and those of "
            f"generated {F_generated.shape[1]}."
        )
    if (y_real is None) != (y_generated is None):
        raise ValueError("Give both y_real and y_generated, or neither.")
    if y_real is None:
        y_real, y_generated = np.zeros(len(F_real)), np.zeros(len(F_generated))
    y_real = check_labels("y_real", y_real, len(F_real))
    y_generated = check_labels("y_generated", y_generated, len(F_generated))
    if paired and not np.array_equal(y_real, y_generated):
        raise ValueError(
            "With paired=True, generated[i] stands for real[i]: the sets must be "
            f"as long (got {len(y_real)} and {len(y_generated)}) with the same labels."
        )
    if set(y_real.tolist()) != set(y_generated.tolist()):
        raise ValueError(
            "real and generated must hold the same classes; only in real: "
            f"{sorted(set(y_real.tolist()) - set(y_generated.tolist()))}, only in "
            f"generated: {sorted(set(y_generated.tolist()) - set(y_real.tolist()))}."
        )
    rng = check_random_state(random_state)
    keep_real, keep_generated = _balanced_halves(y_real, y_generated, paired, rng)
    if len(keep_real) < cv:
        raise ValueError(
            f"Only {len(keep_real)} samples of each kind are left after balancing; "
            f"{cv}-fold cross-validation needs at least {cv}."
        )
    F = np.vstack([F_real[keep_real], F_generated[keep_generated]])
    source = np.repeat([0, 1], [len(keep_real), len(keep_generated)])
    # Folds balanced in every (class, source) pair: with folds balanced in the
    # source alone, a test fold that takes more real letters of a class leaves
    # more generated ones of it in training, and a classifier that only knows
    # the class is then wrong more often than chance.
    labels = np.concatenate([y_real[keep_real], y_generated[keep_generated]])
    strata = 2 * np.unique(labels, return_inverse=True)[1] + source
    folds = StratifiedKFold(cv, shuffle=True, random_state=rng).split(F, strata)
    if estimator is None:
        estimator = make_pipeline(StandardScaler(), SVC())
    accuracy = cross_val_score(clone(estimator), F, source, cv=list(folds)).mean()
    return float(abs(accuracy - 0.5))


def _local_parts(X, n_parts, n_points):
    """Each part's features: its stretch of the time-resampled path, less the
    stretch's own mean point, then the speed along it, as ``(n, columns)``."""
    shapes = pen_shapes(X, n_points=n_points).reshape(len(X), 2, n_points)
    speeds = speed_profiles(X, n_points=n_points)
    parts = []
    for points in np.array_split(np.arange(n_points), n_parts):
        stretch = shapes[:, :, points]
        stretch = stretch - stretch.mean(axis=2, keepdims=True)
        parts.append(np.hstack([stretch.reshape(len(X), -1), speeds[:, points]]))
    return parts


@validate_params(
    {
        **_DISCRIMINATOR_PARAMS,
        "n_parts": [Interval(Integral, 1, None, closed="left")],
        "n_points": [Interval(Integral, 2, None, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def discriminative_score_by_part(
    real,
    generated,
    *,
    n_parts=3,
    n_points=48,
    estimator=None,
    cv=5,
    paired=False,
    y_real=None,
    y_generated=None,
    random_state=0,
):
    """Where in the movement a classifier tells generated letters from real ones.

    :func:`discriminative_score` says *whether* generated letters can be told
    from real ones; this says *when* in the movement they give themselves
    away. The moving part of every letter is cut into ``n_parts`` consecutive
    stretches of equal duration, and each stretch is scored on its own: the
    classifier sees the stretch of the time-resampled pen path
    (:func:`pen_shapes`), less its own mean point, and the speed along it
    (:func:`speed_profiles`). A stretch's score thus depends on how the pen
    moves there, not on where earlier stretches left it. Every stretch is
    scored on the same balanced sets and folds.

    Parameters
    ----------
    real : array-like of shape (n_real, n_channels, n_timesteps), or list of \
            (n_channels, T_i) arrays
        Real velocity trajectories.
    generated : array-like of shape (n_generated, n_channels, n_timesteps), \
            or list of (n_channels, T_i) arrays
        Generated (or reconstructed) trajectories.
    n_parts : int, default=3
        Stretches of the moving part: 3 gives its start, middle and end.
    n_points : int, default=48
        Points of the resampled path and speed over the whole moving part,
        shared out among the stretches. At least two per stretch.
    estimator, cv, paired, y_real, y_generated, random_state
        As in :func:`discriminative_score`.

    Returns
    -------
    scores : ndarray of shape (n_parts,)
        ``|accuracy - 0.5|`` of each stretch, from the first to the last.

    Raises
    ------
    ValueError
        If a stretch would hold fewer than two points, and as
        :func:`discriminative_score`.

    See Also
    --------
    discriminative_score : The score of the whole movement.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.metrics import discriminative_score_by_part
    >>> data = make_motion_primitives(n_samples=200, n_classes=4, random_state=0)
    >>> X, y = data.data, data.target
    >>> shaky = X[100:].copy()
    >>> shaky[:, :, 70:] += 0.2 * np.sin(np.arange(30))  # a tremor at the end
    >>> scores = discriminative_score_by_part(
    ...     X[:100], shaky, y_real=y[:100], y_generated=y[100:]
    ... )
    >>> bool(scores[0] < 0.1 and scores[2] > 0.3)
    True

    The start of the shaky movements is told from the real ones no better
    than chance, their end almost always.
    """
    if n_points < 2 * n_parts:
        raise ValueError(
            f"n_parts={n_parts} stretches of n_points={n_points} points would "
            "hold fewer than two points each; give at least 2 * n_parts points."
        )
    parts_real = _local_parts(check_velocities(real, "real"), n_parts, n_points)
    parts_generated = _local_parts(
        check_velocities(generated, "generated"), n_parts, n_points
    )
    # One seed for every stretch, so that all are scored on the same halves
    # and folds even when random_state is a RandomState that each draw moves.
    seed = (
        random_state
        if isinstance(random_state, Integral)
        else check_random_state(random_state).randint(np.iinfo(np.int32).max)
    )
    options = dict(paired=paired, cv=cv, estimator=estimator, random_state=seed)
    return np.array(
        [
            _score(F_real, F_generated, y_real, y_generated, **options)
            for F_real, F_generated in zip(parts_real, parts_generated, strict=True)
        ]
    )


@validate_params(
    {
        "generated": ["array-like", list],
        "y_generated": ["array-like"],
        "real": ["array-like", list],
        "y_real": ["array-like"],
        "real_test": ["array-like", list],
        "y_real_test": ["array-like"],
        "estimator": [HasMethods(["fit", "predict"]), None],
        "random_state": ["random_state"],
    },
    prefer_skip_nested_validation=True,
)
def train_synthetic_test_real(
    generated,
    y_generated,
    real,
    y_real,
    real_test,
    y_real_test,
    *,
    estimator=None,
    random_state=0,
):
    """Accuracy on real letters of a classifier trained on generated ones only.

    Train on synthetic, test on real (TSTR [1]_, or the classification
    accuracy score of class-conditional generation [2]_): the letters of each
    class must be as varied and as recognisable as real ones for a classifier
    trained on them to recognise real letters. Beside it, the same classifier
    trained on as many real letters (TRTR) gives the score to reach.

    In each class, both training sets hold as many letters: the smaller of
    the generated and real counts, drawn at random.

    Parameters
    ----------
    generated : array-like of shape (n_generated, n_channels, n_timesteps), \
            or list of (n_channels, T_i) arrays
        Generated trajectories.
    y_generated : array-like of shape (n_generated,)
        The class each was generated for.
    real, y_real : array-like
        Real training trajectories and their classes (those the generator was
        fitted on, or others).
    real_test, y_real_test : array-like
        Held-out real trajectories and their classes, which neither
        classifier sees in training. Every class must have generated and
        real training letters.
    estimator : classifier, default=None
        Takes velocity trajectories; cloned for each training set. None is
        ``pen_shape_classifier()`` (3 nearest neighbours on time-resampled
        pen paths).
    random_state : int, RandomState instance or None, default=0
        Seeds which letters make up the training sets.

    Returns
    -------
    tstr : float
        Accuracy on ``real_test`` after training on generated letters.
    trtr : float
        Accuracy on ``real_test`` after training on as many real letters.

    See Also
    --------
    discriminative_score : Whether generated letters can be told from real ones.

    References
    ----------
    .. [1] C. Esteban, S. L. Hyland and G. Rätsch, "Real-valued (medical) time
       series generation with recurrent conditional GANs", arXiv:1706.02633,
       2017.
    .. [2] S. Ravuri and O. Vinyals, "Classification accuracy score for
       conditional generative models", NeurIPS 2019.

    Examples
    --------
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.metrics import train_synthetic_test_real
    >>> data = make_motion_primitives(n_samples=150, n_classes=3, random_state=0)
    >>> X, y = data.data, data.target
    >>> tstr, trtr = train_synthetic_test_real(
    ...     X[:50], y[:50], X[50:100], y[50:100], X[100:], y[100:]
    ... )
    >>> tstr, trtr
    (1.0, 1.0)

    Here the "generated" letters are real ones, and as good to learn from.
    """
    y_generated = check_labels("y_generated", y_generated, len(generated))
    y_real = check_labels("y_real", y_real, len(real))
    y_real_test = check_labels("y_real_test", y_real_test, len(real_test))
    for name, y in (("generated", y_generated), ("real", y_real)):
        missing = sorted(set(y_real_test.tolist()) - set(y.tolist()))
        if missing:
            raise ValueError(
                f"Classes {missing} of y_real_test have no {name} training letters."
            )
    rng = check_random_state(random_state)
    keep_generated, keep_real = [], []
    for c in np.unique(y_generated):
        generated_c = np.flatnonzero(y_generated == c)
        real_c = np.flatnonzero(y_real == c)
        n = min(len(generated_c), len(real_c))
        keep_generated.append(rng.choice(generated_c, n, replace=False))
        keep_real.append(rng.choice(real_c, n, replace=False))
    if estimator is None:
        estimator = pen_shape_classifier()
    scores = []
    for X, y, keep in (
        (generated, y_generated, np.concatenate(keep_generated)),
        (real, y_real, np.concatenate(keep_real)),
    ):
        model = clone(estimator).fit(_safe_indexing(X, keep), y[keep])
        scores.append(float(np.mean(model.predict(real_test) == y_real_test)))
    return scores[0], scores[1]
