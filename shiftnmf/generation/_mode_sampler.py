"""The writing-mode model: a direct statistical model of each class's events."""

from numbers import Integral, Real

import numpy as np
from scipy import sparse
from sklearn.base import BaseEstimator
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted

from .._sklearn_compat import Interval, _fit_context
from . import _writing_modes
from ._class_sampling import ClassSamplerMixin, requested_classes


class WritingModeSampler(ClassSamplerMixin, BaseEstimator):
    r"""Generate activation codes of a class from a mixture of writing modes.

    The samples of a class are not all written one way: one stroke may be coded
    by different, similar primitives, or at different times, in different
    letters. :meth:`fit` therefore splits each class into up to ``n_modes``
    *modes*, groups of samples whose (aligned) codes are close, by k-means on
    the codes smoothed over ``mode_smoothing`` steps. Within a mode, the events
    of each primitive are grouped into *slots*, one per hill of their count
    over time (smoothed over ``slot_width`` steps): the stroke parts the mode's
    samples share. A slot :math:`j` holds a presence :math:`p_j` (the fraction
    of the mode's samples with an event in it), the mean :math:`\mu_j` and
    standard deviation :math:`\sigma_j` of its events' times and those of their
    log amplitudes, :math:`m_j` and :math:`s_j`. The mode's intensity is
    :math:`\sum_j p_j\, \mathcal N(t; \mu_j, \sigma_j^2)` on the slot's
    primitive.

    To generate a sample of a class, a *slot pattern* (which stroke parts
    the letter has) is drawn from the patterns of the class's training samples,
    which picks a mode with the probability of its share of the class. Each
    slot :math:`j` of the pattern fires once, at the time
    :math:`\mathcal N(\mu_j, (\lambda \sigma_j)^2)` rounded to the grid
    (:math:`\lambda` = ``time_scale``), with the amplitude
    :math:`\exp \mathcal N(m_j, (\kappa s_j)^2)` (:math:`\kappa` =
    ``amplitude_scale``). A class is thus a mixture, over modes and their
    patterns, of products of independent Gaussians on the events' times.
    Patterns are kept whole because the stroke parts of a letter come
    together: one primitive or its alternative, rarely both or neither, and
    drawing each slot on its own with probability :math:`p_j` gives malformed
    letters. The times and amplitudes are the slots' and not the sample's, so
    a generated letter is not a replay of the sample whose pattern it has.

    Parameters
    ----------
    n_modes : int, default=20
        Largest number of modes per class.
    min_mode_size : int, default=3
        Fewest samples a mode may hold: smaller ones are merged into their
        nearest mode, and a class has at most ``n_samples // min_mode_size``
        modes. Small modes generate near-copies of their few samples.
    mode_smoothing : float, default=8.0
        Standard deviation, in steps, of the Gaussian smoothing of the codes
        before they are clustered, so that samples whose events are a few steps
        apart count as close; 0 compares raw codes.
    slot_width : float, default=2.0
        Standard deviation, in steps, of the smoothing of the event counts
        whose hills are the slots. Larger values merge nearby slots of one
        primitive.
    time_scale : float, default=0.5
        Factor on every slot's time spread when drawing: 0 puts every event at
        its slot's mean time, 1 draws with the spread of the training events.
    amplitude_scale : float, default=0.0
        Factor on every slot's spread of log amplitudes when drawing: 0 gives
        every event its slot's typical (geometric mean) amplitude. Drawn on
        their own, amplitudes change the relative length of a letter's strokes
        and quickly deform it (real letters vary mostly in overall size).
    random_state : int, RandomState instance or None, default=None
        Seed of the k-means in :meth:`fit` and, when :meth:`sample` is not given
        one, of the draws. With an int, repeated calls return the same
        samples.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
        Class labels.
    class_prior_ : ndarray of shape (n_classes,)
        Relative frequency of each class in the training data.
    mode_class_ : ndarray of int of shape (n_modes_total,)
        Index into ``classes_`` of every mode, modes of one class contiguous.
    mode_weight_ : ndarray of shape (n_modes_total,)
        Share of its class's training samples that each mode holds (the
        probability of drawing a pattern of the mode).
    mode_labels_ : ndarray of int of shape (n_samples,)
        Mode of every training sample.
    slots_ : Slots
        Named tuple of arrays of shape (n_slots,): ``mode``, ``component``,
        ``presence``, ``time_mean``, ``time_std``, ``log_amplitude_mean``,
        ``log_amplitude_std``.
    patterns_ : scipy.sparse.csr_array of shape (n_samples, n_slots)
        The slots of every training sample.
    n_features_in_ : int
        Number of primitives (``n_timesteps`` for 2-D input).

    See Also
    --------
    IntegrateFireSampler : The paper's integrate-and-fire model.
    ActivityAligner : Aligns the codes this sampler is fitted on.
    generate : Samples trajectories from a fitted pipeline in one call.

    Notes
    -----
    This is the kind of direct statistical model of the events that the
    paper's conclusion suggests in place of the integrate-and-fire layer. Like
    :class:`IntegrateFireSampler` it is the last step of a Pipeline; draw with
    ``pipe[-1].sample(...)`` or :func:`generate`.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf import WritingModeSampler
    >>> H = np.zeros((20, 2, 30))
    >>> H[:10, 0, 5] = 1.0  # half the class writes its stroke with primitive 0
    >>> H[10:, 1, 5] = 2.0  # the other half with primitive 1, never both
    >>> sampler = WritingModeSampler(n_modes=2, random_state=0).fit(H, [0] * 20)
    >>> codes, labels = sampler.sample(6, y=0)
    >>> (codes > 0).sum(axis=(1, 2)).tolist()
    [1, 1, 1, 1, 1, 1]
    """

    _parameter_constraints: dict = {
        "n_modes": [Interval(Integral, 1, None, closed="left")],
        "min_mode_size": [Interval(Integral, 1, None, closed="left")],
        "mode_smoothing": [Interval(Real, 0, None, closed="left")],
        "slot_width": [Interval(Real, 0, None, closed="left")],
        "time_scale": [Interval(Real, 0, None, closed="left")],
        "amplitude_scale": [Interval(Real, 0, None, closed="left")],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        n_modes=20,
        min_mode_size=3,
        mode_smoothing=8.0,
        slot_width=2.0,
        time_scale=0.5,
        amplitude_scale=0.0,
        random_state=None,
    ):
        self.n_modes = n_modes
        self.min_mode_size = min_mode_size
        self.mode_smoothing = mode_smoothing
        self.slot_width = slot_width
        self.time_scale = time_scale
        self.amplitude_scale = amplitude_scale
        self.random_state = random_state

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, H, y):
        """Learn the writing modes of every class and their event slots.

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
        rng = check_random_state(self.random_state)
        n_classes = len(self.classes_)
        self.mode_labels_ = np.zeros(len(y), dtype=np.intp)
        mode_class, mode_weight, parts = [], [], []
        rows, columns, n_slots = [], [], 0
        for c in range(n_classes):
            members = np.flatnonzero(class_index == c)
            labels = _writing_modes.cluster_modes(
                H3[members],
                self.n_modes,
                self.min_mode_size,
                self.mode_smoothing,
                rng,
            )
            for m in range(labels.max() + 1):
                in_mode = members[labels == m]
                self.mode_labels_[in_mode] = len(mode_class)
                slots, pattern = _writing_modes.event_slots(
                    H3[in_mode], len(mode_class), self.slot_width
                )
                member, slot = np.nonzero(pattern)
                rows.append(in_mode[member])
                columns.append(n_slots + slot)
                n_slots += len(slots.mode)
                parts.append(slots)
                mode_class.append(c)
                mode_weight.append(len(in_mode) / len(members))
        self.mode_class_ = np.asarray(mode_class, dtype=np.intp)
        self.mode_weight_ = np.asarray(mode_weight)
        self.slots_ = _writing_modes.concatenate_slots(parts)
        rows, columns = np.concatenate(rows), np.concatenate(columns)
        self.patterns_ = sparse.csr_array(
            (np.ones(len(rows)), (rows, columns)), shape=(len(y), n_slots)
        )
        self._shape = H3.shape[1:]
        return self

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
            Events in the aligned frame; feed them to
            ``ActivityAligner.inverse_transform`` and
            ``ShiftSemiNMF.inverse_transform`` to get trajectories.
        labels : ndarray of shape (n_samples,)
            Class of each sample.
        """
        check_is_fitted(self)
        rng = self._sampling_rng(random_state)
        class_index = requested_classes(self, n_samples, y, rng)
        codes = _writing_modes.draw_codes(
            self.slots_,
            self.patterns_[self._draw_members(class_index, rng)],
            (n_samples,) + self._shape,
            rng,
            self.time_scale,
            self.amplitude_scale,
            self._dtype,
        )
        return codes, self.classes_[class_index]
