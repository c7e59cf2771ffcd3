"""Classifiers of any movement by its series, for data that are not letters."""

from numbers import Integral

import numpy as np
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer, StandardScaler
from sklearn.svm import SVC

from .._sklearn_compat import HasMethods, Interval, validate_params
from .._validation import check_trajectories


def _series_and_lengths(X):
    """Checked trajectories, zero-padded, and every series' own length."""
    X, lengths = check_trajectories(X)
    return X, np.full(len(X), X.shape[2]) if lengths is None else lengths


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
    X, lengths = _series_and_lengths(X)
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
        support-vector classifier with an RBF kernel and ``C=10``,
        ``SVC(C=10)``: at scikit-learn's ``C=1`` it under-fits the few dozen
        series of a small data set (see the User Guide).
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
    spectrum_classifier : The judge of ongoing and rhythmic movements, by
        their power spectrum.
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
    classifier = SVC(C=10.0) if estimator is None else clone(estimator)
    return make_pipeline(
        FunctionTransformer(_resample_series, kw_args={"n_points": n_points}),
        StandardScaler(),
        classifier,
    )


def _band_powers(X, n_bands=8):
    """Log mean power of every channel in ``n_bands`` equal frequency bands.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps)
        Trajectories (or a list of ``(n_channels, T_i)`` arrays, each
        transformed over its own length; a 2-D array is one channel).
    n_bands : int, default=8
        Bands between 0 and the Nyquist frequency, equal in width as a
        fraction of it, so that series of different lengths give the same
        features.

    Returns
    -------
    features : ndarray of shape (n_samples, n_channels * n_bands)
        Channel 0's bands from the lowest, then channel 1's, and so on.
    """
    X, lengths = _series_and_lengths(X)
    # A band needs a frequency bin of its own: T // 2 + 1 >= n_bands.
    too_short = np.flatnonzero(lengths // 2 + 1 < n_bands)
    if too_short.size:
        n = int(too_short[0])
        raise ValueError(
            f"Series {n} of X has {int(lengths[n])} time steps, too few for "
            f"{n_bands} frequency bands (at least {2 * (n_bands - 1)})."
        )
    out = np.empty((len(X), X.shape[1], n_bands))
    for n, (x, steps) in enumerate(zip(X, lengths, strict=True)):
        power = np.abs(np.fft.rfft(x[:, :steps], axis=-1)) ** 2 / steps
        bands = np.array_split(np.arange(power.shape[-1]), n_bands)
        out[n] = np.stack([power[:, band].mean(axis=-1) for band in bands], axis=-1)
    # The floor keeps a silent band finite; real movements lie far above it.
    return np.log(out + 1e-12).reshape(len(X), -1)


@validate_params(
    {
        "estimator": [HasMethods(["fit", "predict"]), None],
        "n_bands": [Interval(Integral, 1, None, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def spectrum_classifier(estimator=None, *, n_bands=8):
    """A classifier of movements by the power spectrum of their channels.

    The judge of ongoing and rhythmic movements (walking, running, tremor),
    whose recordings start at any phase: the log mean power of each channel
    in ``n_bands`` equal bands from 0 to the Nyquist frequency, standardised,
    is what a classifier takes, so that a series shifted in time is the same
    series to it, and what it judges is how much each channel moves at each
    pace. It is blind to the order of events in time, which
    :func:`series_classifier` sees: judge with both. Train it on real series
    only.

    Parameters
    ----------
    estimator : classifier, default=None
        What classifies the standardised band powers (cloned); None is a
        logistic regression, ``LogisticRegression(max_iter=1000)``, which
        learns from few series.
    n_bands : int, default=8
        Frequency bands per channel; every series needs at least
        ``2 * (n_bands - 1)`` steps.

    Returns
    -------
    classifier : sklearn.pipeline.Pipeline
        The band powers, a ``StandardScaler`` and the classifier; it takes
        trajectories ``(n_samples, n_channels, n_timesteps)`` or lists of
        ``(n_channels, T_i)`` arrays.

    See Also
    --------
    series_classifier : The judge of movements by their course in time.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import spectrum_classifier
    >>> rng = np.random.RandomState(0)
    >>> t = np.arange(100)
    >>> def waves(period, n):  # one channel, a random phase each
    ...     return np.sin(2 * np.pi * (t / period + rng.rand(n, 1)))[:, None, :]
    >>> X = np.concatenate([waves(20, 10), waves(5, 10)])
    >>> y = np.repeat(["slow", "fast"], 10)
    >>> judge = spectrum_classifier().fit(X, y)
    >>> judge.predict(np.concatenate([waves(20, 2), waves(5, 2)])).tolist()
    ['slow', 'slow', 'fast', 'fast']
    """
    classifier = (
        LogisticRegression(max_iter=1000) if estimator is None else clone(estimator)
    )
    return make_pipeline(
        FunctionTransformer(_band_powers, kw_args={"n_bands": n_bands}),
        StandardScaler(),
        classifier,
    )
