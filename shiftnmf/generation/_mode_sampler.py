"""The writing-mode model: a direct statistical model of each class's events."""

import warnings
from numbers import Integral, Real

import numpy as np
from scipy import sparse
from sklearn.base import BaseEstimator
from sklearn.utils import check_random_state

from .._sklearn_compat import Interval, StrOptions, _fit_context
from . import _joint_events, _writing_modes
from ._class_sampling import ClassSamplerMixin
from ._psd import psd_factor
from ._warnings import CopiesWarning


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
    which picks a mode with the probability of its share of the class. Patterns
    are kept whole because the stroke parts of a letter come together: one
    primitive or its alternative, rarely both or neither, and drawing each slot
    on its own with probability :math:`p_j` gives malformed letters. Each slot
    of the pattern then fires once. With ``event_model="joint"`` the times
    :math:`t_j` and log amplitudes :math:`a_j` of the pattern's slots are drawn
    together:

    .. math::

        t_j = \bar t_j + \lambda \left(u + v\, (\mu_j - \bar\mu)
              + \sigma_t \varepsilon_j\right), \qquad
        a_j = \bar a_j + \kappa \left(w + \sigma_a \eta_j\right),

    with :math:`\lambda` = ``time_scale`` and :math:`\kappa` =
    ``amplitude_scale``. The *centers* :math:`\bar t_j, \bar a_j` are the
    means over the mode's samples with this pattern, shrunk towards the slot
    means of the mode with ``pattern_shrinkage`` pseudo-samples, so that a
    stroke's amplitude is the one learnt where it is split the same way. The
    letter's shift :math:`u`, stretch :math:`v` (about its mean slot time
    :math:`\bar\mu`) and log size :math:`w` are one draw from a Gaussian whose
    covariance is that of the training samples' least-squares values, learnt
    over the class; :math:`\varepsilon_j, \eta_j` are independent standard
    normal, and :math:`\sigma_t, \sigma_a` the class's pooled residual
    spreads. A late stroke thus moves with the early one it follows, and the
    strokes of a letter grow together. The spreads are learnt from the
    training samples' deviations from their centers. A pattern is mostly one
    sample's, and about a centre that holds the sample its deviations are
    small (for a pattern of one sample, ``s / (1 + s)`` of them with
    :math:`s` = ``pattern_shrinkage``), so that letters drawn from it stay
    close to that sample; ``deviations="leave_one_out"`` learns them about
    each sample's centre computed without it, the spread of a new sample.
    With ``event_model="independent"``
    every slot is drawn on its own, at the time
    :math:`\mathcal N(\mu_j, (\lambda \sigma_j)^2)` with the amplitude
    :math:`\exp \mathcal N(m_j, (\kappa s_j)^2)`. Either way times are rounded
    to the grid. Where nine in ten of a class's samples or more have an
    event on the first step at which the class has events, or on the last,
    the recordings were cut while the movement went on (a position, a
    posture, the pull of gravity), and the lower layer put the cut
    movement's events there: a drawn sample that leaves such an edge empty
    has the events of its step nearest the edge moved onto it, so that its
    first or last steps are not left at zero. The User Guide measures the
    share of near-copies.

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
    time_scale : float, default=1.0
        Factor on the drawn deviations of the events' times: 0 puts every
        event at its center (``"joint"``) or its slot's mean time
        (``"independent"``), 1 draws with the spread of the training events.
    amplitude_scale : float, default=0.5
        Factor on the drawn deviations of the log amplitudes: 0 gives every
        event its center's (or its slot's geometric-mean) amplitude. Drawn
        independently, amplitudes change the relative length of a letter's
        strokes and quickly deform it; drawn jointly, most of their spread is
        the letter's overall size, but what each slot draws on its own still
        changes the relative length of the strokes, hence half of it by
        default (``make_generator()`` takes 0.3, measured on letters from its
        lower layer; with ``deviations="leave_one_out"``, whose spreads are
        larger, a tenth suits letters).
    event_model : {"joint", "independent"}, default="joint"
        How the times and amplitudes of a pattern's slots are drawn: together,
        from the pattern's centers and the class's shared deviations, or each
        slot on its own from the statistics of its events (the earlier
        default, with ``time_scale=0.5`` and ``amplitude_scale=0``).
    pattern_shrinkage : float, default=1.0
        Pseudo-samples at the mode's slot means added to the mean of every
        pattern (``"joint"`` only): 0 keeps the pattern's own mean (for a
        pattern only one sample has, that sample's values, about which the
        shared deviations and residuals are then drawn: near-copies of it),
        large values give every pattern the mode's slot means. With codes of
        many events most patterns are one sample's, so the default moves
        each halfway to the mode's means. Where every pattern of a class is
        one sample's, 0 with ``deviations="in_sample"`` leaves no deviation
        to learn the spreads from (nor, left out, do slots that one sample
        alone has): the class then takes the spreads pooled over the classes
        that have some, and :meth:`fit` warns (:class:`CopiesWarning`) when
        no class has any, since the drawn samples would be copies of
        training samples.
    deviations : {"in_sample", "leave_one_out"}, default="in_sample"
        Where the spreads of the deviations are learnt from (``"joint"``
        only): from the centers themselves, which hold the sample and so
        understate the spread; or from every training sample's deviations
        from its centre computed without it, the spread of a new sample of
        its pattern. Left out, the slots that no other sample of the mode has
        say nothing of the spread and are not counted. On Character
        Trajectories, ``"leave_one_out"`` with ``pattern_shrinkage=2`` and
        ``amplitude_scale=0.1`` (``make_generator("modes-left-out")``) draws
        far fewer near-copies of the training letters (User Guide); on other
        movements it has generated less faithfully, so it is not the default.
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
    window_ : ndarray of int of shape (n_classes, 2)
        First and last step at which a class has events.
    window_held_ : ndarray of bool of shape (n_classes, 2)
        Whether nine in ten of a class's samples or more have an event on
        the window's first step, and on its last (see above).
    patterns_ : scipy.sparse.csr_array of shape (n_samples, n_slots)
        The slots of every training sample.
    centers_ : ndarray of shape (n_entries, 2)
        Centre time and log amplitude of every stored entry of ``patterns_``
        (in its CSR order).
    latent_factor_ : ndarray of shape (n_classes, 3, 3)
        Per class, a factor :math:`L` of the covariance :math:`L L^T` of the
        letters' shift, stretch and log size.
    residual_std_ : ndarray of shape (n_classes, 2)
        Per class, the pooled spread of the times and log amplitudes that the
        shared deviations leave.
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
        "event_model": [StrOptions({"joint", "independent"})],
        "pattern_shrinkage": [Interval(Real, 0, None, closed="left")],
        "deviations": [StrOptions({"in_sample", "leave_one_out"})],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        n_modes=20,
        min_mode_size=3,
        mode_smoothing=8.0,
        slot_width=2.0,
        time_scale=1.0,
        amplitude_scale=0.5,
        event_model="joint",
        pattern_shrinkage=1.0,
        deviations="in_sample",
        random_state=None,
    ):
        self.n_modes = n_modes
        self.min_mode_size = min_mode_size
        self.mode_smoothing = mode_smoothing
        self.slot_width = slot_width
        self.time_scale = time_scale
        self.amplitude_scale = amplitude_scale
        self.event_model = event_model
        self.pattern_shrinkage = pattern_shrinkage
        self.deviations = deviations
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
        rows, columns, values, centers, n_slots = [], [], [], [], 0
        # Per entry, the centre its deviation is measured from, and whether
        # it is measured at all.
        origins, measured = [], []
        self.window_ = np.zeros((n_classes, 2), dtype=np.intp)
        self.window_held_ = np.zeros((n_classes, 2), dtype=bool)
        for c in range(n_classes):
            members = np.flatnonzero(class_index == c)
            self.window_[c], self.window_held_[c] = _writing_modes.window_edges(
                H3, members
            )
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
                slots, pattern, value = _writing_modes.event_slots(
                    H3[in_mode], len(mode_class), self.slot_width
                )
                center = _joint_events.pattern_centers(
                    value, pattern, self.pattern_shrinkage
                )
                origin, known = center, pattern
                if self.deviations == "leave_one_out":
                    origin, known = _joint_events.left_out_centers(
                        value, pattern, self.pattern_shrinkage
                    )
                member, slot = np.nonzero(pattern)
                rows.append(in_mode[member])
                columns.append(n_slots + slot)
                values.append(value[member, slot])
                centers.append(center[member, slot])
                origins.append(origin[member, slot])
                measured.append(known[member, slot])
                n_slots += len(slots.mode)
                parts.append(slots)
                mode_class.append(c)
                mode_weight.append(len(in_mode) / len(members))
        self.mode_class_ = np.asarray(mode_class, dtype=np.intp)
        self.mode_weight_ = np.asarray(mode_weight)
        self.slots_ = _writing_modes.concatenate_slots(parts)
        rows, columns = np.concatenate(rows), np.concatenate(columns)
        # Entries in CSR order, so that centers_ lines up with patterns_.
        order = np.lexsort((columns, rows))
        rows, columns = rows[order], columns[order]
        values, self.centers_, origins, measured = (
            np.concatenate(v)[order] for v in (values, centers, origins, measured)
        )
        indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=len(y)))])
        self.patterns_ = sparse.csr_array(
            (np.ones(len(rows)), columns, indptr), shape=(len(y), n_slots)
        )
        self.latent_factor_ = np.zeros((n_classes, 3, 3))
        self.residual_std_ = np.zeros((n_classes, 2))
        slot_time = self.slots_.time_mean[columns]
        for c in range(n_classes):
            entry = np.flatnonzero((class_index[rows] == c) & measured)
            samples, sample = np.unique(rows[entry], return_inverse=True)
            latents, leftover, n_entries = _joint_events.letter_latents(
                values[entry] - origins[entry],
                slot_time[entry],
                sample,
                len(samples),
            )
            self.latent_factor_[c], self.residual_std_[c] = (
                _joint_events.class_deviation_model(latents, leftover, n_entries)
            )
        self._borrow_deviations(H3, class_index)
        self._shape = H3.shape[1:]
        return self

    def _borrow_deviations(self, H3, class_index):
        """Pooled spreads for the classes whose samples leave none to learn.

        Where every slot or pattern of a class is one sample's, its deviations
        are nil or not measured, and its samples would be drawn as they were:
        such a class takes the spreads pooled over the classes that have some,
        and :meth:`fit` warns when no class has any.
        """
        if self.event_model != "joint":
            return
        active = np.count_nonzero(H3, axis=(1, 2)) > 0
        several = np.bincount(class_index[active], minlength=len(self.classes_)) >= 2
        learnt = self.residual_std_.any(axis=1) | self.latent_factor_.any(axis=(1, 2))
        still = several & ~learnt
        if not still.any():
            return
        if learnt.any():
            covariance = np.mean(
                [factor @ factor.T for factor in self.latent_factor_[learnt]], axis=0
            )
            self.latent_factor_[still] = psd_factor(covariance)
            self.residual_std_[still] = np.sqrt(
                np.mean(self.residual_std_[learnt] ** 2, axis=0)
            )
            return
        warnings.warn(
            "WritingModeSampler learnt no deviation for any class: each slot "
            f"or pattern is one sample's, and with pattern_shrinkage="
            f"{self.pattern_shrinkage:g} and deviations={self.deviations!r} its "
            "drawn samples are copies of training samples. Set "
            "pattern_shrinkage > 0, deviations='leave_one_out', or a larger "
            "slot_width.",
            CopiesWarning,
            stacklevel=4,
        )

    @property
    def centres_(self):
        """Former spelling of ``centers_``.

        .. deprecated:: 0.1
            Use ``centers_``; ``centres_`` will be removed in 0.3.
        """
        warnings.warn(
            "centres_ was renamed centers_ in 0.1 and will be removed in 0.3.",
            FutureWarning,
            stacklevel=2,
        )
        return self.centers_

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
        rng, class_index = self._sampling_request(n_samples, y, random_state)
        members = self._draw_members(class_index, rng)
        # The entries (slots and centers) of every drawn member, in CSR order.
        start = self.patterns_.indptr[members]
        count = self.patterns_.indptr[members + 1] - start
        sample = np.repeat(np.arange(n_samples), count)
        entry = np.arange(len(sample)) + np.repeat(
            start - np.cumsum(count) + count, count
        )
        slot = self.patterns_.indices[entry]
        if self.event_model == "joint":
            deviation = _joint_events.draw_deviations(
                self.latent_factor_[class_index],
                self.residual_std_[class_index],
                self.slots_.time_mean[slot],
                sample,
                n_samples,
                rng,
                (self.time_scale, self.amplitude_scale),
            )
            time, log_amplitude = (self.centers_[entry] + deviation).T
            amplitude = np.exp(log_amplitude)
        else:
            time, amplitude = _writing_modes.independent_events(
                self.slots_, slot, rng, self.time_scale, self.amplitude_scale
            )
        codes = _writing_modes.place_events(
            sample,
            self.slots_.component[slot],
            time,
            amplitude,
            (n_samples,) + self._shape,
            self._dtype,
        )
        _writing_modes.hold_edges(
            codes, self.window_[class_index], self.window_held_[class_index]
        )
        return codes, self.classes_[class_index]
