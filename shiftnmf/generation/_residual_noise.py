"""What the primitives leave out: per class, noise with the residual's spectra."""

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.utils import check_scalar
from sklearn.utils.validation import check_is_fitted

from .._sklearn_compat import Interval, _fit_context
from .._validation import check_labels, validate_trajectories
from . import _stationary_noise
from ._class_sampling import ClassSamplerMixin, requested_classes

# The default segment: long enough to resolve the slow drifts of a residual,
# short enough that a class of few short series still averages many segments.
_DEFAULT_SEGMENT = 64


class ResidualNoise(ClassSamplerMixin, BaseEstimator):
    r"""Class-wise Gaussian noise with the spectra and envelope of given residuals.

    The codes of :class:`ShiftSemiNMF` explain the movement, not the sensor
    noise, tremor or small corrections around it: series generated from codes
    alone are smoother and carry less energy than recordings (on accelerometer
    data such as BasicMotions, a class that holds little movement keeps under
    half of its energy). Fitted on the residuals ``V - R`` of the training
    series and their classes, this model learns per class:

    * the *envelope* :math:`e_c(t)`: each channel's root mean square at each
      step over the class's series (smoothed along time), so that noise is
      large where the residuals are (where a movement is under way as a
      recording starts, say) and absent where the series have ended;
    * the cross-spectral density :math:`S_c(f)` of the residuals divided by
      the envelope (Welch's estimate: half-overlapping Hann-windowed segments
      of ``segment_length`` steps, each channel's level then set to its mean
      square over every step): the correlation over time and between
      channels.

    :meth:`sample` draws stationary Gaussian series with the density
    :math:`S_c` and multiplies them by :math:`e_c`: each channel has the
    residual's mean square at each step, its correlation between channels
    and over time. :func:`generate` adds them to the generated movements
    with ``noise=``.

    Parameters
    ----------
    segment_length : int or None, default=None
        Steps per segment of the spectral estimate: its frequency
        resolution is ``1 / segment_length``. None is the shortest training
        series, at most 64 steps. Every series must be at least this long.
    envelope : bool, default=True
        Whether the noise's size follows the class's residual step by step
        (True), or is the same at every step (False: stationary noise, which
        can be drawn at any length).
    envelope_smoothing : float, default=2.0
        Standard deviation, in steps, of the Gaussian that smooths the mean
        squares of the envelope along time (0: not smoothed). With few series
        per class, the mean square at a single step is itself noisy.
    random_state : int, RandomState instance or None, default=None
        Seed of :meth:`sample` when it is given none.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
        Class labels.
    class_prior_ : ndarray of shape (n_classes,)
        Share of the training series in each class.
    spectra_ : ndarray of shape (n_classes, n_frequencies, n_channels, n_channels)
        Per class, the cross-spectral density (complex) at the
        ``n_frequencies = segment_length_ // 2 + 1`` frequencies
        ``j / segment_length_`` (cycles per step), of the residuals divided
        by the envelope.
    envelope_ : ndarray of shape (n_classes, n_channels, n_timesteps) or None
        Per class, each channel's root mean square residual at each of the
        ``n_timesteps_`` steps; None with ``envelope=False``.
    segment_length_ : int
        The segment length used.
    n_timesteps_ : int
        Length of the training series (of the padded array for a list); the
        default length of :meth:`sample`, and with an envelope its longest.
    n_features_in_ : int
        Number of channels (of time steps for 2-D input).

    See Also
    --------
    generate : Adds the noise to generated movements with ``noise=``.
    ShiftSemiNMF.inverse_transform : The reconstruction whose residual this
        models.

    Notes
    -----
    Every step of an array counts, zero padding included: pass series of
    different lengths as a list, whose entries count up to their own ends
    (the envelope at a step is then the mean over the series that reach it).
    The noise of a class is the same at a given step whatever movement it is
    added to: it suits recordings (accelerometers, gait, joint angles) more
    than movements that start and stop at different steps within a padded
    array, such as the letters of Character Trajectories, where noise goes on
    after a short letter ends for as long as the class's long ones go on. It
    models a residual that looks like noise; where the residual is what the
    primitives miss of each movement, noise drawn with the class's envelope
    lands where a given movement has none, and generated series become
    harder to recognise (the User Guide measures both cases).

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.generation import ResidualNoise
    >>> rng = np.random.RandomState(0)
    >>> residual = rng.normal(scale=[[0.1], [1.0]], size=(40, 2, 100))
    >>> noise = ResidualNoise(random_state=0).fit(residual, np.repeat([0, 1], 20))
    >>> drawn, labels = noise.sample(500, y=1)
    >>> drawn.shape, drawn.std(axis=(0, 2)).round(1).tolist()
    ((500, 2, 100), [0.1, 1.0])
    """

    _parameter_constraints: dict = {
        "segment_length": [Interval(Integral, 2, None, closed="left"), None],
        "envelope": ["boolean"],
        "envelope_smoothing": [Interval(Real, 0, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        segment_length=None,
        envelope=True,
        envelope_smoothing=2.0,
        random_state=None,
    ):
        self.segment_length = segment_length
        self.envelope = envelope
        self.envelope_smoothing = envelope_smoothing
        self.random_state = random_state

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Learn each class's cross-spectral density from its residual series.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_channels, n_timesteps), \
                (n_samples, n_timesteps) or list of (n_channels, T_i) arrays
            Residual series, such as ``V - ShiftSemiNMF.inverse_transform(H)``
            of the training series.
        y : array-like of shape (n_samples,)
            Class of each series (required).

        Returns
        -------
        self : ResidualNoise
            The fitted model.
        """
        self._require_y(y)
        X3, self._layout, lengths = validate_trajectories(self, X, reset=True)
        y = check_labels("y", y, len(X3))
        if lengths is None:
            lengths = np.full(len(X3), X3.shape[2])
        shortest = int(lengths.min())
        m = (
            min(shortest, _DEFAULT_SEGMENT)
            if self.segment_length is None
            else self.segment_length
        )
        if shortest < max(m, 2):
            raise ValueError(
                f"Residual series {int(np.argmin(lengths))} has {shortest} steps "
                f"(n_features = {shortest} for 2-D input), fewer than "
                f"segment_length = {max(m, 2)}."
            )
        class_index, _ = self._set_classes(y)
        n_classes, n_channels, n_timesteps = len(self.classes_), *X3.shape[1:]
        self.envelope_ = (
            np.zeros((n_classes, n_channels, n_timesteps)) if self.envelope else None
        )
        spectra = []
        for c in range(n_classes):
            series = [
                np.asarray(X3[n, :, : lengths[n]], dtype=np.float64)
                for n in np.flatnonzero(class_index == c)
            ]
            if self.envelope:
                self.envelope_[c] = _stationary_noise.envelope(
                    series, n_timesteps, self.envelope_smoothing
                )
                series = _stationary_noise.flattened(series, self.envelope_[c])
            spectra.append(_stationary_noise.cross_spectra(series, m))
        self.spectra_ = np.stack(spectra)
        self.segment_length_ = m
        self.n_timesteps_ = n_timesteps
        self._dtype = X3.dtype.name
        return self

    def sample(self, n_samples=1, y=None, n_timesteps=None, random_state=None):
        """Draw noise series of the requested classes.

        Parameters
        ----------
        n_samples : int, default=1
            Number of series.
        y : label or array-like of shape (n_samples,), default=None
            Class of the noise: one label for all series, or one per series.
            None draws the classes from ``class_prior_``.
        n_timesteps : int or None, default=None
            Length of the series; None is ``n_timesteps_``.
        random_state : int, RandomState instance or None, default=None
            Seed for this call; None uses the estimator's ``random_state``.

        Returns
        -------
        noise : ndarray of shape (n_samples, n_channels, n_timesteps)
            ``(n_samples, n_timesteps)`` if fitted on 2-D input; of the
            training residual's dtype.
        labels : ndarray of shape (n_samples,)
            Class of each series.
        """
        check_is_fitted(self)
        if n_timesteps is None:
            n_timesteps = self.n_timesteps_
        check_scalar(n_timesteps, "n_timesteps", Integral, min_val=1)
        if self.envelope and n_timesteps > self.n_timesteps_:
            raise ValueError(
                f"n_timesteps = {n_timesteps} is longer than the training series "
                f"({self.n_timesteps_} steps), past the envelope; draw at most "
                "that many, or fit with envelope=False."
            )
        rng = self._sampling_rng(random_state)
        class_index = requested_classes(self, n_samples, y, rng)
        noise = np.empty(
            (n_samples, self.spectra_.shape[2], n_timesteps), dtype=self._dtype
        )
        for c in np.unique(class_index):
            members = np.flatnonzero(class_index == c)
            factors = _stationary_noise.noise_factors(
                self.spectra_[c], self.segment_length_, n_timesteps
            )
            noise[members] = _stationary_noise.draw_noise(
                factors, len(members), n_timesteps, rng
            )
            if self.envelope:
                noise[members] *= self.envelope_[c, :, :n_timesteps]
        if self._layout == "2d":
            noise = noise[:, 0, :]
        return noise, self.classes_[class_index]

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = False  # residuals have either sign
        return tags
