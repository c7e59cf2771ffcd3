"""Classifiers of letters by their pen paths, trained on real letters only."""

from numbers import Integral, Real

import numpy as np
from sklearn.base import clone
from sklearn.metrics import recall_score
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer
from sklearn.svm import SVC

from .._sklearn_compat import HasMethods, Interval, StrOptions, validate_params
from .._validation import check_labels
from ._pen_space import STILL_SPEED, pen_shapes


@validate_params(
    {
        "estimator": [StrOptions({"knn", "svm"}), HasMethods(["fit", "predict"])],
        "resample": [StrOptions({"time", "arc"})],
        "n_neighbors": [Interval(Integral, 1, None, closed="left")],
        "n_points": [Interval(Integral, 2, None, closed="left")],
        "still_speed": [Interval(Real, 0, 1, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def pen_shape_classifier(
    estimator="knn",
    *,
    resample="time",
    n_neighbors=3,
    n_points=48,
    still_speed=STILL_SPEED,
):
    """A classifier of letters by the shape of their pen path.

    Train it on real trajectories only; its accuracy on held-out real ones is
    the ceiling that reconstructed or generated ones can be held to.

    Parameters
    ----------
    estimator : {"knn", "svm"} or classifier, default="knn"
        What classifies the shapes: ``n_neighbors`` nearest neighbours, a
        support-vector classifier with an RBF kernel (``SVC(C=10.0)``), or any
        scikit-learn classifier (cloned).
    resample : {"time", "arc"}, default="time"
        Resample the path evenly in time (the shape and how it was drawn) or
        in arc length (the drawn shape alone); see :func:`pen_shapes`.
    n_neighbors : int, default=3
        Neighbours that vote, with ``estimator="knn"``.
    n_points : int, default=48
        Points per resampled path.
    still_speed : float, default=0.001
        Speed, relative to the peak, at or below which the pen counts as
        still at the ends of a trajectory (:func:`pen_shapes`).

    Returns
    -------
    classifier : sklearn.pipeline.Pipeline
        :func:`pen_shapes` followed by the classifier; it takes velocity
        trajectories ``(n_samples, n_channels, n_timesteps)``.

    See Also
    --------
    pen_shape_judges : The four judges of the benchmarks.

    Examples
    --------
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.metrics import pen_shape_classifier
    >>> data = make_motion_primitives(n_samples=60, n_classes=3, random_state=0)
    >>> judge = pen_shape_classifier("svm", resample="arc")
    >>> judge = judge.fit(data.data[:40], data.target[:40])
    >>> float(judge.score(data.data[40:], data.target[40:])) > 0.5
    True
    """
    if estimator == "knn":
        classifier = KNeighborsClassifier(n_neighbors=n_neighbors)
    elif estimator == "svm":
        classifier = SVC(C=10.0)
    else:
        classifier = clone(estimator)
    shapes = {"n_points": n_points, "resample": resample, "still_speed": still_speed}
    return make_pipeline(FunctionTransformer(pen_shapes, kw_args=shapes), classifier)


@validate_params(
    {
        "n_points": [Interval(Integral, 2, None, closed="left")],
        "still_speed": [Interval(Real, 0, 1, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def pen_shape_judges(*, n_points=48, still_speed=STILL_SPEED):
    """The four judges of shiftnmf's benchmarks, unfitted.

    A 3-nearest-neighbour and an RBF support-vector classifier, each on pen
    paths resampled in time and in arc length (:func:`pen_shape_classifier`).
    The time judges see how a letter was drawn, the arc-length judges only
    what was drawn; a model can fool one kind and not the other.

    Parameters
    ----------
    n_points : int, default=48
        Points per resampled path.
    still_speed : float, default=0.001
        Speed, relative to the peak, at or below which the pen counts as
        still at the ends of a trajectory.

    Returns
    -------
    judges : dict of str to sklearn.pipeline.Pipeline
        ``"time 3-NN"``, ``"time SVM"``, ``"arc 3-NN"`` and ``"arc SVM"``.
        Fit each on real letters only; :func:`recognition` scores them all.

    Examples
    --------
    >>> from shiftnmf.metrics import pen_shape_judges
    >>> list(pen_shape_judges())
    ['time 3-NN', 'time SVM', 'arc 3-NN', 'arc SVM']
    """
    return {
        f"{resample} {name}": pen_shape_classifier(
            estimator,
            resample=resample,
            n_points=n_points,
            still_speed=still_speed,
        )
        for resample in ("time", "arc")
        for name, estimator in (("3-NN", "knn"), ("SVM", "svm"))
    }


@validate_params(
    {"judges": [dict], "X": ["array-like", list], "y": ["array-like"]},
    prefer_skip_nested_validation=True,
)
def recognition(judges, X, y):
    """Share of letters that each fitted judge assigns to their class.

    Parameters
    ----------
    judges : dict of str to fitted classifier
        E.g. :func:`pen_shape_judges`, each fitted on real letters.
    X : array-like of shape (n_samples, n_channels, n_timesteps), or list of \
            (n_channels, T_i) arrays
        Velocity trajectories: real test letters, reconstructions or
        generated letters.
    y : array-like of shape (n_samples,)
        The class of each letter (the requested class, for generated ones).

    Returns
    -------
    scores : dict of str to (float, ndarray)
        For each judge, the share recognised overall and that of each class,
        in the order of ``np.unique(y)``.

    Examples
    --------
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.metrics import pen_shape_judges, recognition
    >>> data = make_motion_primitives(n_samples=90, n_classes=3, random_state=0)
    >>> judges = pen_shape_judges()
    >>> for judge in judges.values():
    ...     judge = judge.fit(data.data[:60], data.target[:60])
    >>> overall, per_class = recognition(judges, data.data[60:], data.target[60:])[
    ...     "arc SVM"
    ... ]
    >>> per_class.shape
    (3,)
    """
    y = check_labels("y", y, len(X))
    labels = np.unique(y)
    scores = {}
    for name, judge in judges.items():
        predicted = judge.predict(X)
        per_class = recall_score(y, predicted, labels=labels, average=None)
        scores[name] = (float(np.mean(predicted == y)), per_class)
    return scores
