"""The generation layer: integrate-and-fire sampling of new activation codes."""

from numbers import Integral, Real

import numpy as np
from scipy import sparse
from sklearn.base import BaseEstimator
from sklearn.utils import Bunch

from .._class_statistics import class_event_statistics
from .._sklearn_compat import Interval, StrOptions, _fit_context
from . import _integrate_fire
from ._class_sampling import ClassSamplerMixin


class IntegrateFireSampler(ClassSamplerMixin, BaseEstimator):
    r"""Generate activation codes of a class with integrate-and-fire neurons.

    :meth:`fit` computes, per class, the intensity matrix :math:`\hat I_{kt}`
    (fraction of the class's samples with an event of primitive ``k`` at time
    ``t``) and the scaling matrix :math:`\hat S_{kt}` (mean amplitude of those
    events) of the codes it is given, which should be aligned (see
    :class:`ActivityAligner`). To generate a sample of a class, one leaky
    integrate-and-fire neuron per primitive is driven by an intensity matrix
    :math:`I_t`,

    .. math::

        u_t = u_{t-1} - \nu\, u_{t-1} + I_t,

    and spikes when :math:`u_t` exceeds a threshold drawn afresh at every step
    from :math:`\mathcal N(\mu_\theta, \sigma_\theta^2)`, one draw per step for
    all of a sample's neurons or one per neuron (``threshold_sharing``). After a
    spike at :math:`t'` the paper's eq. 10 applies: the next step starts from
    :math:`I_t - \nu u_{t-1}`, and the potential is held at 0 while
    :math:`1 < t - t' <` ``refractory``. A neuron at rest never fires.

    The drive is local to one way of writing the class: a training sample of
    the class is drawn at random (the *anchor*) and :math:`I` is the intensity
    matrix of its neighborhood, the anchor and its ``n_neighbors - 1`` nearest
    neighbors in the class (codes compared after a Gaussian smoothing over
    ``neighbor_smoothing`` steps). With ``n_neighbors=None`` it is the class's
    :math:`\hat I` itself, the model of the method's paper. Real codes need
    the neighborhoods: the letters of a class do not share one pattern of
    events, because one stroke is coded by different, similar primitives, or
    at different times, in different letters. A class-wide intensity drives
    every alternative at once; a neighborhood of 1 would replay single
    training letters. The user guide compares both drives on Character
    Trajectories (``benchmarks/bench_generation.py``).

    Each spike gets the locally smoothed amplitude :math:`\tilde S_{kt}` of the
    same samples (a count-weighted Gaussian average of the amplitudes of
    nearby events), since generated spikes often land a step or two away from
    every training event, where :math:`\hat S` is 0.

    The threshold is absolute, in the units of the intensity: integrated over
    one event's window, :math:`I` sums to the fraction of the samples having
    that event, ``j / n_neighbors`` in a neighborhood, and the leak loses a
    little of it. The default :math:`\mu_\theta = 0.4` fires an event that two
    or three of three neighbors share, and rarely one of a single neighbor.

    Parameters
    ----------
    leak : float, default=0.15
        Leak :math:`\nu` in (0, 1); the neuron integrates over about
        ``1 / leak`` steps.
    refractory : int, default=9
        Absolute refractory time :math:`\delta t_{ref}` of eq. 10, in steps
        (at least 1; the potential is held at 0 for ``refractory - 2`` steps
        after the one following a spike). It should cover the spread of one
        event's times within a neighborhood, or the remainder of a spread
        event fires a second spike.
    threshold_mean : float, default=0.4
        Mean threshold :math:`\mu_\theta`, in units of the intensity. Lower
        fires the rarer events too: more varied samples, fewer recognisable;
        higher keeps only the events all neighbors share.
    threshold_std : float, default=0.05
        Standard deviation :math:`\sigma_\theta` of the threshold: randomness
        in which borderline events fire and when. Above about a quarter of
        ``threshold_mean`` the per-step redraws fire many spurious spikes on
        any low background intensity.
    threshold_sharing : {"shared", "per_neuron"}, default="per_neuron"
        ``"shared"`` draws one threshold per step for all of a sample's neurons
        (the paper's :math:`\theta_t`, which has no neuron index);
        ``"per_neuron"`` draws one per neuron and step, so neurons with the
        same drive fire independently.
    amplitude_smoothing : float, default=2.0
        Standard deviation, in steps, of the Gaussian used for
        :math:`\tilde S`; 0 uses the mean amplitude at the step itself.
    amplitude_fallback : bool, default=True
        Where no training event is within reach of a spike, give it the mean
        amplitude of the neighborhood's (or class's) events of that
        primitive. False gives it 0 there, so that with
        ``amplitude_smoothing=0`` every spike is scaled by :math:`\hat S`
        itself, as in the method's eq. 11 (a spike where no training event
        fell adds nothing to the movement).
    n_neighbors : int or None, default=3
        Size of the neighborhoods that drive the neurons; a class with fewer
        samples uses all of them. The main trade-off between recognisable and
        varied samples: 1 replays the events of single training samples
        (copies), larger values recombine more samples, more varied and less
        coherent, and None uses the whole class.
    neighbor_smoothing : float, default=8.0
        Standard deviation, in steps, of the Gaussian smoothing of the codes
        before neighbors are found, so that samples whose events are a few
        steps apart count as close; about a quarter of the primitives' length
        (which the sampler does not see). 0 compares raw codes.
    random_state : int, RandomState instance or None, default=None
        Seed of :meth:`sample` and :meth:`simulate` when they are not given
        one. Pass an int for reproducible output; with an int, repeated calls
        return the same samples (as in ``GaussianMixture.sample``).

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
        Class labels.
    class_prior_ : ndarray of shape (n_classes,)
        Relative frequency of each class in the training data.
    intensity_ : ndarray of shape (n_classes, n_components, n_timesteps)
        Intensity matrices :math:`\hat I` of the classes (the drive when
        ``n_neighbors=None``).
    scaling_ : ndarray of shape (n_classes, n_components, n_timesteps)
        Scaling matrices :math:`\hat S` (0 where no training event fell).
    smoothed_scaling_ : ndarray of shape (n_classes, n_components, n_timesteps)
        Class-wide amplitudes :math:`\tilde S` (those of the spikes when
        ``n_neighbors=None``).
    n_features_in_ : int
        Number of primitives (``n_timesteps`` for 2-D input).

    See Also
    --------
    ActivityAligner : Aligns the codes this sampler is fitted on.
    generate : Samples trajectories from a fitted pipeline in one call.

    Notes
    -----
    The sampler is a generative model, not a transformer: as the last step of a
    Pipeline, fit the pipeline and draw with ``pipe[-1].sample(...)``; map the
    codes to trajectories with ``pipe[:-1].inverse_transform(codes)``, or use
    :func:`generate`.

    With ``n_neighbors`` set, the sampler keeps the (sparse) training codes, as
    a nearest-neighbor model does.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf import IntegrateFireSampler
    >>> H = np.zeros((10, 2, 30))
    >>> H[:5, 0, 5] = 1.0
    >>> H[:5, 1, 20] = 2.0
    >>> H[5:, 0, 25] = 3.0
    >>> y = ["a"] * 5 + ["b"] * 5
    >>> sampler = IntegrateFireSampler(random_state=0).fit(H, y)
    >>> codes, labels = sampler.sample(2, y="a")
    >>> codes.shape, labels.tolist()
    ((2, 2, 30), ['a', 'a'])
    >>> [np.flatnonzero(c).tolist() for c in codes[0]], float(codes[0].max())
    ([[5], [20]], 2.0)
    """

    _parameter_constraints: dict = {
        "leak": [Interval(Real, 0, 1, closed="neither")],
        "refractory": [Interval(Integral, 1, None, closed="left")],
        "threshold_mean": [Interval(Real, 0, None, closed="neither")],
        "threshold_std": [Interval(Real, 0, None, closed="left")],
        "threshold_sharing": [StrOptions({"shared", "per_neuron"})],
        "amplitude_smoothing": [Interval(Real, 0, None, closed="left")],
        "amplitude_fallback": ["boolean"],
        "n_neighbors": [Interval(Integral, 1, None, closed="left"), None],
        "neighbor_smoothing": [Interval(Real, 0, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        leak=0.15,
        refractory=9,
        threshold_mean=0.4,
        threshold_std=0.05,
        threshold_sharing="per_neuron",
        amplitude_smoothing=2.0,
        amplitude_fallback=True,
        n_neighbors=3,
        neighbor_smoothing=8.0,
        random_state=None,
    ):
        self.leak = leak
        self.refractory = refractory
        self.threshold_mean = threshold_mean
        self.threshold_std = threshold_std
        self.threshold_sharing = threshold_sharing
        self.amplitude_smoothing = amplitude_smoothing
        self.amplitude_fallback = amplitude_fallback
        self.n_neighbors = n_neighbors
        self.neighbor_smoothing = neighbor_smoothing
        self.random_state = random_state

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, H, y):
        """Learn per-class intensity and amplitude matrices.

        Parameters
        ----------
        H : array-like of shape (n_samples, n_components, n_timesteps)
            Non-negative (aligned) activations; a 2-D array is one component.
        y : array-like of shape (n_samples,)
            Class labels.

        Returns
        -------
        self : object
            Fitted sampler.
        """
        H3, class_index = self._validate_classes(H, y)
        n_classes = len(self.classes_)
        self.intensity_, self.scaling_, counts = class_event_statistics(
            H3, class_index, n_classes
        )
        self.smoothed_scaling_ = _integrate_fire.smoothed_amplitudes(
            self.scaling_,
            counts,
            self.amplitude_smoothing,
            fallback=self.amplitude_fallback,
        )
        if self.n_neighbors is not None:
            self._neighborhoods = _integrate_fire.class_neighborhoods(
                H3, class_index, n_classes, self.n_neighbors, self.neighbor_smoothing
            )
            events = H3.reshape(H3.shape[0], -1)
            self._amplitudes = sparse.csr_array(events.astype(np.float64))
            self._events = sparse.csr_array((events > 0).astype(np.float64))
        return self

    def simulate(self, n_samples=1, y=None, random_state=None):
        """Run the neurons and return every stage of the simulation.

        Parameters
        ----------
        n_samples : int, default=1
            Number of samples to generate.
        y : label or array-like of shape (n_samples,), default=None
            Class to generate: one label for all samples, or one per sample.
            None draws the classes from ``class_prior_``.
        random_state : int, RandomState instance or None, default=None
            Seed for this call; None uses the estimator's ``random_state``.

        Returns
        -------
        result : Bunch
            ``drive`` (the intensity each neuron receives), ``threshold``,
            ``potential`` (membrane potential before reset), ``spikes`` (bool),
            ``codes`` (spikes times their amplitudes), all of shape
            (n_samples, n_components, n_timesteps), ``labels`` of shape
            (n_samples,), and ``anchors``, the index of the training sample
            whose neighborhood drove each sample (None when
            ``n_neighbors=None``).
        """
        rng, class_index = self._sampling_request(n_samples, y, random_state)
        if self.n_neighbors is None:
            anchors = None
            drive = self.intensity_[class_index]
            amplitudes = self.smoothed_scaling_[class_index]
        else:
            anchors = self._draw_members(class_index, rng)
            drive, amplitudes = self._neighborhood_drive(anchors)
        shape = drive.shape
        if self.threshold_sharing == "shared":
            shape = (shape[0], 1, shape[2])
        threshold = np.broadcast_to(
            rng.normal(self.threshold_mean, self.threshold_std, shape), drive.shape
        )
        potential, spikes = _integrate_fire.integrate_and_fire(
            drive, threshold, leak=self.leak, refractory=self.refractory
        )
        codes = np.where(spikes, amplitudes, 0.0).astype(self._dtype, copy=False)
        return Bunch(
            drive=drive,
            threshold=threshold,
            potential=potential,
            spikes=spikes,
            codes=codes,
            labels=self.classes_[class_index],
            anchors=anchors,
        )

    def _neighborhood_drive(self, anchors):
        """Intensity and smoothed amplitudes of each anchor's neighborhood."""
        shape = (len(anchors),) + self.intensity_.shape[1:]
        weights = self._neighborhoods[anchors]
        drive = (weights @ self._events).toarray().reshape(shape)
        sums = (weights @ self._amplitudes).toarray().reshape(shape)
        scaling = np.zeros(shape)
        np.divide(sums, drive, out=scaling, where=drive > 0)
        amplitudes = _integrate_fire.smoothed_amplitudes(
            scaling, drive, self.amplitude_smoothing, fallback=self.amplitude_fallback
        )
        return drive, amplitudes

    def sample(self, n_samples=1, y=None, random_state=None):
        """Generate activation codes of the requested classes.

        Parameters
        ----------
        n_samples : int, default=1
            Number of samples to generate.
        y : label or array-like of shape (n_samples,), default=None
            Class to generate: one label for all samples, or one per sample.
            None draws the classes from ``class_prior_``.
        random_state : int, RandomState instance or None, default=None
            Seed for this call; None uses the estimator's ``random_state``.

        Returns
        -------
        codes : ndarray of shape (n_samples, n_components, n_timesteps)
            Spikes scaled by the smoothed amplitudes, in the aligned frame;
            feed them to ``ActivityAligner.inverse_transform`` and
            ``ShiftSemiNMF.inverse_transform`` to get trajectories.
        labels : ndarray of shape (n_samples,)
            Class of each sample.
        """
        result = self.simulate(n_samples, y=y, random_state=random_state)
        return result.codes, result.labels
