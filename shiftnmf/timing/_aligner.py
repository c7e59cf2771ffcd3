"""The timing layer: per-class alignment of activation patterns."""

import warnings
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils.validation import check_is_fitted

from .. import _class_statistics
from .._sklearn_compat import Hidden, Interval, StrOptions, _fit_context
from .._validation import validate_activations
from . import _warping


def _check_bounds(offset_bounds, stretch_bounds, grid_size):
    def pair(name, value):
        if len(value) != 2 or not all(isinstance(v, Real) for v in value):
            raise ValueError(f"{name} must be a pair of numbers; got {value!r}.")
        return float(value[0]), float(value[1])

    offset_lo, offset_hi = pair("offset_bounds", offset_bounds)
    if not offset_lo <= 0.0 <= offset_hi:
        raise ValueError(
            f"offset_bounds must satisfy low <= 0 <= high so that the identity warp "
            f"is allowed; got {offset_bounds!r}."
        )
    stretch_lo, stretch_hi = pair("stretch_bounds", stretch_bounds)
    if not 0.0 < stretch_lo <= 1.0 <= stretch_hi:
        raise ValueError(
            f"stretch_bounds must satisfy 0 < low <= 1 <= high; got {stretch_bounds!r}."
        )
    if len(grid_size) != 2 or not all(
        isinstance(v, Integral) and v >= 1 for v in grid_size
    ):
        raise ValueError(
            f"grid_size must be a pair of positive integers; got {grid_size!r}."
        )
    return (offset_lo, offset_hi), (stretch_lo, stretch_hi), tuple(map(int, grid_size))


def _as_input_layout(H3, H):
    """Drop the component axis again when the caller passed 2-D activations."""
    return H3[:, 0, :] if np.asarray(H).ndim == 2 else H3


class ActivityAligner(TransformerMixin, BaseEstimator):
    r"""Align activation patterns of each class in time (offset and stretch).

    Per class, the binarised activations give an intensity matrix
    :math:`I_{kt}` (fraction of the class's samples with an event of primitive
    ``k`` at time ``t``) and a scaling matrix :math:`S_{kt}` (mean amplitude of
    those events). Each sample ``n`` gets a warp from its own time ``t`` to the
    aligned time

    .. math::

        \tau = c_n + d_n + b_n (t - c_n),

    with :math:`c_n` its mean event time, offset :math:`d_n` and stretch
    :math:`b_n`, chosen to maximise the normalised cross-correlation of the
    warped event train with the class template,

    .. math::

        \rho_n(d, b) = \frac{\sum_s \tilde I_{k_s}(\tau_s)}
                            {\sqrt{n_{events}}\; \lVert \tilde I \rVert_F},

    where :math:`\tilde I` is the intensity matrix smoothed by a Gaussian of
    width ``template_smoothing`` and linearly interpolated between time steps.
    A coarse grid search within the bounds gives the starting point (ties go to
    the mildest warp); projected gradient ascent with step halving refines it.
    The warps of each class are then normalised so that their mean is the
    identity (the aligned frame is the class's average time frame), the aligned
    matrices :math:`\hat I, \hat S` are recomputed from the aligned codes, and
    the two steps alternate until the aligned event times settle. A class
    whose warps come back to those of an earlier iteration is held from then
    on at the warps of that cycle whose aligned samples agree best with their
    own templates: on periodic codes the alternation can cycle for ever (a
    template matches its samples one period apart, and the next one the other
    way), and more iterations would not end it.

    A warped event is moved, whole, to the grid point nearest its aligned time;
    amplitudes landing on the same point add up, and events warped outside the
    time axis are put on its nearest end, so the total amplitude of every
    primitive is kept: letters start with a primitive at or near ``t = 0``, and
    dropping the events of samples aligned a few steps earlier than their
    recording would take the first stroke from many of them.

    Parameters
    ----------
    offset_bounds : tuple of float, default=(-10.0, 10.0)
        Smallest and largest offset :math:`d_n`, in time steps; must contain 0.
    stretch_bounds : tuple of float, default=(0.8, 1.25)
        Smallest and largest stretch :math:`b_n`; must contain 1.
    grid_size : tuple of int, default=(11, 5)
        Number of offsets (evenly spaced) and stretches (geometrically spaced)
        in the coarse search; the identity is always included.
    step_size : float, default=1.0
        First step of the gradient ascent, in time steps.
    max_warp_iter : int, default=50
        Maximum number of gradient steps per sample and alignment; 0 keeps the
        best grid point.
    max_iter : int, default=20
        Maximum number of align / recompute iterations in :meth:`fit`.
    warp_tol : float, default=0.05
        In time steps. A sample's gradient ascent stops when its step falls
        below ``warp_tol``.
    tol : float, default=0.05
        In time steps. :meth:`fit` stops when the aligned event times moved by
        at most ``tol`` on average in one iteration.
    template_smoothing : float, default=1.0
        Standard deviation, in time steps, of the Gaussian smoothing of the
        templates that the warps are fitted to (not of the stored matrices);
        0 disables it.
    normalize_warps : bool, default=True
        Compose the warps of each class with the inverse of their mean, so that
        the aligned frame is the class's average time frame (the frame
        :meth:`inverse_transform` assumes). False keeps the warps as the
        gradient ascent found them: the aligned frame is then that of the
        templates, after one alignment (``max_iter=1``) the frame of the
        unaligned intensity :math:`I`.
    normalise_warps : bool, default="deprecated"
        Former spelling of ``normalize_warps``; passing it warns.

        .. deprecated:: 0.1
            Use ``normalize_warps``; ``normalise_warps`` will be removed in 0.3.
    fit_transform_codes : {"realign", "fit"}, default="realign"
        What :meth:`fit_transform` returns. "realign": every training sample
        aligned once more, by :meth:`transform`, against the final templates
        (``fit(H, y).transform(H, y)``). "fit": the aligned codes that
        ``aligned_intensity_`` and ``aligned_scaling_`` were computed from, so
        that a sampler after the aligner in a Pipeline learns exactly
        :math:`\hat I` and :math:`\hat S` (the method's eq. 9 applied once
        to the aligned codes).

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
        Class labels.
    intensity_ : ndarray of shape (n_classes, n_components, n_timesteps)
        Intensity matrices of the unaligned training codes.
    aligned_intensity_ : ndarray of shape (n_classes, n_components, n_timesteps)
        Intensity matrices :math:`\hat I` of the aligned training codes.
    aligned_scaling_ : ndarray of shape (n_classes, n_components, n_timesteps)
        Scaling matrices :math:`\hat S` of the aligned training codes (0 where
        no event fell).
    offsets_ : ndarray of shape (n_samples,)
        Offset :math:`d_n` of each training sample.
    stretches_ : ndarray of shape (n_samples,)
        Stretch :math:`b_n` of each training sample.
    n_iter_ : int
        Number of align / recompute iterations run.
    n_features_in_ : int
        Number of primitives (``n_timesteps`` for 2-D input).

    See Also
    --------
    IntegrateFireSampler : Generates new codes from aligned ones.

    Notes
    -----
    ``offsets_`` and ``stretches_`` are the warps that produced
    ``aligned_intensity_``. :meth:`transform` aligns against the final
    templates, so on the training set it reproduces them once :meth:`fit` has
    converged.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf import ActivityAligner
    >>> H = np.zeros((5, 1, 30))
    >>> for n, start in enumerate([8, 9, 10, 11, 12]):
    ...     H[n, 0, [start, start + 8]] = 1.0
    >>> y = ["a"] * 5
    >>> aligner = ActivityAligner(offset_bounds=(-4.0, 4.0)).fit(H, y)
    >>> float(aligner.intensity_.max()), float(aligner.aligned_intensity_.max())
    (0.2, 1.0)
    >>> np.nonzero(aligner.transform(H, y)[:, 0])[1].tolist()
    [10, 18, 10, 18, 10, 18, 10, 18, 10, 18]
    """

    _parameter_constraints: dict = {
        "offset_bounds": [tuple],
        "stretch_bounds": [tuple],
        "grid_size": [tuple],
        "step_size": [Interval(Real, 0, None, closed="neither")],
        "max_warp_iter": [Interval(Integral, 0, None, closed="left")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "warp_tol": [Interval(Real, 0, None, closed="left")],
        "tol": [Interval(Real, 0, None, closed="left")],
        "template_smoothing": [Interval(Real, 0, None, closed="left")],
        "normalize_warps": ["boolean"],
        "normalise_warps": ["boolean", Hidden(StrOptions({"deprecated"}))],
        "fit_transform_codes": [StrOptions({"realign", "fit"})],
    }

    def __init__(
        self,
        offset_bounds=(-10.0, 10.0),
        stretch_bounds=(0.8, 1.25),
        grid_size=(11, 5),
        step_size=1.0,
        max_warp_iter=50,
        max_iter=20,
        warp_tol=0.05,
        tol=0.05,
        template_smoothing=1.0,
        normalize_warps=True,
        normalise_warps="deprecated",
        fit_transform_codes="realign",
    ):
        self.offset_bounds = offset_bounds
        self.stretch_bounds = stretch_bounds
        self.grid_size = grid_size
        self.step_size = step_size
        self.max_warp_iter = max_warp_iter
        self.max_iter = max_iter
        self.warp_tol = warp_tol
        self.tol = tol
        self.template_smoothing = template_smoothing
        self.normalize_warps = normalize_warps
        self.normalise_warps = normalise_warps
        self.fit_transform_codes = fit_transform_codes

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, H, y):
        """Learn per-class aligned intensity and scaling matrices.

        Parameters
        ----------
        H : array-like of shape (n_samples, n_components, n_timesteps)
            Non-negative activations; a 2-D array is one component.
        y : array-like of shape (n_samples,)
            Class labels.

        Returns
        -------
        self : object
            Fitted aligner.
        """
        self._fit(H, y, stacklevel=4)  # past _fit, fit and _fit_context
        return self

    def _fit(self, H, y, stacklevel):
        """Fit, and return the aligned training codes (3-D)."""
        if y is None:
            raise ValueError(
                f"{type(self).__name__} requires y to be passed, but the target y "
                "is None."
            )
        H3, y = validate_activations(self, H, reset=True, y=y)
        self._bounds = _check_bounds(
            self.offset_bounds, self.stretch_bounds, self.grid_size
        )
        self.classes_, class_index = np.unique(y, return_inverse=True)
        n_classes = len(self.classes_)
        self.intensity_, _, _ = _class_statistics.class_event_statistics(
            H3, class_index, n_classes
        )
        (
            self.offsets_,
            self.stretches_,
            self.aligned_intensity_,
            self.aligned_scaling_,
            aligned,
            self.n_iter_,
            moved,
        ) = _warping.fit_alignment(
            H3,
            class_index,
            n_classes,
            offset_bounds=self._bounds[0],
            stretch_bounds=self._bounds[1],
            grid_size=self._bounds[2],
            step_size=self.step_size,
            max_warp_iter=self.max_warp_iter,
            max_iter=self.max_iter,
            warp_tol=self.warp_tol,
            tol=self.tol,
            template_smoothing=self.template_smoothing,
            normalize=self._normalize_warps(stacklevel + 1),
        )
        # One iteration is a single alignment (the method's), not a search for
        # a fixed point that was cut short.
        if moved > self.tol and self.tol > 0 and self.max_iter > 1:
            warnings.warn(
                f"Maximum number of iterations {self.max_iter} reached before the "
                f"aligned event times settled: in the last one they moved by "
                f"{moved:.2g} steps on average, more than tol={self.tol:g}. "
                "Increase max_iter or tol.",
                ConvergenceWarning,
                stacklevel=stacklevel,
            )
        self._templates = _warping.smooth_templates(
            self.aligned_intensity_, self.template_smoothing
        )
        return aligned

    @_fit_context(prefer_skip_nested_validation=True)
    def fit_transform(self, H, y):
        r"""Fit, then return the aligned training codes.

        With ``fit_transform_codes="realign"`` (default) this is
        ``fit(H, y).transform(H, y)``; with ``"fit"`` it returns the codes the
        fit aligned and computed :math:`\hat I, \hat S` from.

        Parameters
        ----------
        H : array-like of shape (n_samples, n_components, n_timesteps)
            Non-negative activations; a 2-D array is one component.
        y : array-like of shape (n_samples,)
            Class labels.

        Returns
        -------
        H_aligned : ndarray of the same shape as H
            Aligned activations.
        """
        # Past _fit, fit_transform, _fit_context and set_output's wrapper.
        aligned = self._fit(H, y, stacklevel=5)
        if self.fit_transform_codes == "fit":
            return _as_input_layout(aligned, H)
        return self.transform(H, y)

    def transform(self, H, y=None):
        """Align activations to the class templates.

        Parameters
        ----------
        H : array-like of shape (n_samples, n_components, n_timesteps)
            Non-negative activations; a 2-D array is one component. For 3-D
            input ``n_timesteps`` may differ from the training data (templates
            are 0 beyond their length).
        y : array-like of shape (n_samples,), default=None
            Class of each sample. None aligns each sample to the class template
            it correlates with best after alignment (ties go to the first class
            in ``classes_``). Labels not seen in :meth:`fit` raise a
            ``ValueError``.

        Returns
        -------
        H_aligned : ndarray of the same shape and dtype as H
            Every event moved to the grid point nearest its aligned time.
        """
        check_is_fitted(self)
        H3, y = validate_activations(self, H, reset=False, y=y)
        events = _warping.event_times(H3)
        settings = self._optimizer_settings()
        if y is None:
            best = np.full(H3.shape[0], -np.inf)
            offsets = np.zeros(H3.shape[0])
            stretches = np.ones(H3.shape[0])
            for c in range(len(self.classes_)):
                class_offsets, class_stretches, score = _warping.optimize_warps(
                    events,
                    self._templates,
                    np.full(H3.shape[0], c),
                    **settings,
                )
                better = score > best
                best[better] = score[better]
                offsets[better] = class_offsets[better]
                stretches[better] = class_stretches[better]
        else:
            offsets, stretches, _ = _warping.optimize_warps(
                events,
                self._templates,
                _class_statistics.encode_labels(self.classes_, y),
                **settings,
            )
        aligned = _warping.warp_codes(events, offsets, stretches, H3.dtype)
        return _as_input_layout(aligned, H)

    def inverse_transform(self, H):
        """Map aligned codes back to the time frame of the trajectories.

        The training warps of every class are normalised to have the identity
        as their mean, so the aligned frame is the training samples' average
        time frame and the mapping is the identity: codes drawn in the aligned
        frame (e.g. by :class:`IntegrateFireSampler`), which carry no
        per-sample timing, sit where real samples of their class do on average.

        Parameters
        ----------
        H : array-like of shape (n_samples, n_components, n_timesteps)
            Non-negative activations in the aligned frame.

        Returns
        -------
        H_original : ndarray of the same shape as H
            A validated copy of H.
        """
        check_is_fitted(self)
        H3, _ = validate_activations(self, H, reset=False)
        return _as_input_layout(H3.copy(), H)

    def _normalize_warps(self, stacklevel):
        if self.normalise_warps == "deprecated":
            return self.normalize_warps
        warnings.warn(
            "normalise_warps was renamed normalize_warps in 0.1 and will be "
            "removed in 0.3; pass normalize_warps instead.",
            FutureWarning,
            stacklevel=stacklevel,
        )
        return self.normalise_warps

    def _optimizer_settings(self):
        offset_bounds, stretch_bounds, grid_size = self._bounds
        return dict(
            offset_bounds=offset_bounds,
            stretch_bounds=stretch_bounds,
            grid_size=grid_size,
            step_size=self.step_size,
            max_iter=self.max_warp_iter,
            tol=self.warp_tol,
        )

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.required = True
        tags.input_tags.positive_only = True
        tags.input_tags.three_d_array = True
        tags.transformer_tags.preserves_dtype = ["float64", "float32"]
        return tags
