"""A classifier of any movement by its series, for data that are not letters."""

from numbers import Integral

import numpy as np
from sklearn.base import clone
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer, StandardScaler
from sklearn.svm import SVC

from .._sklearn_compat import HasMethods, Interval, validate_params
from .._validation import check_trajectories


def _resample_series(X, n_points=64):
    """Every series linearly resampled to ``n_points`` steps, channels side by side.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps)
        Trajectories (or a list of ``(n_channels, T_i)`` arrays, each
        resampled over its own length; a 2-D array is one channel).
    n_points : int, default=64
        Steps per resampled series.

    Returns
    -------
    features : ndarray of shape (n_samples, n_channels * n_points)
        Channel 0's points, then channel 1's, and so on.
    """
    X, lengths = check_trajectories(X)
    if lengths is None:
        lengths = np.full(len(X), X.shape[2])
    if lengths.min() == 0:
        raise ValueError(f"Series {int(lengths.argmin())} of X has no time steps.")
    out = np.empty((len(X), X.shape[1], n_points))
    for n, (x, steps) in enumerate(zip(X, lengths, strict=True)):
        grid = np.linspace(0.0, steps - 1, n_points)
        out[n] = [np.interp(grid, np.arange(steps), c[:steps]) for c in x]
    return out.reshape(len(X), -1)


@validate_params(
    {
        "estimator": [HasMethods(["fit", "predict"]), None],
        "n_points": [Interval(Integral, 2, None, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def series_classifier(estimator=None, *, n_points=64):
    """A classifier of movements by their series, resampled to a fixed length.

    The judge of movements that are not letters (accelerometers, joint
    angles, gait): each series is resampled linearly to ``n_points`` steps,
    its channels are put side by side and standardised, and a classifier
    takes the result. Train it on real series only; its accuracy on held-out
    real ones is the ceiling for generated ones, and it is the default
    classifier of the TSTR criterion of
    :func:`~shiftnmf.model_selection.select_penalties`.

    Parameters
    ----------
    estimator : classifier, default=None
        What classifies the standardised series (cloned); None is a
        support-vector classifier with an RBF kernel, ``SVC()``.
    n_points : int, default=64
        Steps per resampled series.

    Returns
    -------
    classifier : sklearn.pipeline.Pipeline
        The resampling, a ``StandardScaler`` and the classifier; it
        takes trajectories ``(n_samples, n_channels, n_timesteps)`` or lists
        of ``(n_channels, T_i)`` arrays.

    See Also
    --------
    pen_shape_classifier : The judge of letters, by their pen path.

    Examples
    --------
    >>> from shiftnmf.datasets import make_rhythmic_motion
    >>> from shiftnmf.metrics import series_classifier
    >>> data = make_rhythmic_motion(n_per_class=20, random_state=0)
    >>> X, y = data.data, data.target
    >>> judge = series_classifier().fit(X[::2], y[::2])
    >>> float(judge.score(X[1::2], y[1::2])) > 0.5
    True
    """
    classifier = SVC() if estimator is None else clone(estimator)
    return make_pipeline(
        FunctionTransformer(_resample_series, kw_args={"n_points": n_points}),
        StandardScaler(),
        classifier,
    )
