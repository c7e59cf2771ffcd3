"""A classifier of any movement by its series, for data that are not letters."""

from numbers import Integral

import numpy as np
from sklearn.base import clone
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer, StandardScaler
from sklearn.svm import SVC

from .._sklearn_compat import HasMethods, Interval, validate_params
from .._validation import _is_trajectory_list, checked_trajectory_list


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
    series = _series_list(X)
    out = np.empty((len(series), series[0].shape[0], n_points))
    for n, x in enumerate(series):
        # Positions on the series' own steps, so that any length maps onto
        # the same n_points (a series of one step is held constant).
        position = np.linspace(0.0, x.shape[1] - 1, n_points)
        low = np.floor(position).astype(np.intp)
        high = np.minimum(low + 1, x.shape[1] - 1)
        fraction = position - low
        out[n] = x[:, low] * (1.0 - fraction) + x[:, high] * fraction
    return out.reshape(len(series), -1)


def _series_list(X):
    """``X`` as a list of finite float ``(n_channels, T_i)`` arrays."""
    if _is_trajectory_list(X):
        arrays = checked_trajectory_list(X)[0]
        series = [np.asarray(x, dtype=np.float64) for x in arrays]
    else:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim == 2:
            X = X[:, None, :]
        if X.ndim != 3 or len(X) == 0 or X.shape[2] == 0:
            raise ValueError(
                "X must be (n_samples, n_channels, n_timesteps), (n_samples, "
                "n_timesteps) or a list of (n_channels, T_i) arrays; got shape "
                f"{X.shape}."
            )
        series = list(X)
    for i, x in enumerate(series):
        if x.shape[1] == 0:
            raise ValueError(f"Series {i} of X has no time steps.")
        if not np.all(np.isfinite(x)):
            raise ValueError(f"Series {i} of X contains NaN or infinity.")
    return series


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
