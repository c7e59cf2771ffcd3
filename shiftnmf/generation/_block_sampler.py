"""The block model: codes of ongoing activities, as mosaics of training blocks."""

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator

from .._sklearn_compat import Interval, StrOptions, _fit_context
from . import _blocks
from ._class_sampling import ClassSamplerMixin
from ._writing_modes import place_events, window_edges


class BlockSampler(ClassSamplerMixin, BaseEstimator):
    r"""Generate activation codes of ongoing activities, block by block.

    A recording of an ongoing activity (standing, running, playing badminton)
    is a window cut from a movement that goes on before and after it, and its
    codes may hold hundreds of events with no shape that the series share.
    :meth:`fit` keeps every class's events and its *event window*, the first
    and last step at which the class has events. A new series of the class is
    filled from the window's first step to its last with blocks of
    consecutive steps, each of a length :math:`\ell \sim
    \operatorname{Geometric}(1 / B)` (mean :math:`B`, the last block cut at
    the window's end) and each copied from a training series of the class
    drawn:

    * by default (``source="anchored"``) a random one, from the steps that the
      block fills, so that every event keeps its time. What happens at a
      given time of a recording then belongs to the class, as in recordings
      locked to a protocol (each one started at the same moment of a task);
      for recordings of a movement that looks alike at every time it costs
      nothing but variety. With a ``neighborhood``, every block is copied
      from a start drawn uniformly within :math:`r = \lfloor`
      ``neighborhood`` :math:`\cdot B \rfloor` steps of its own instead
      (the *local block bootstrap* of Paparoditis and Politis, 2002), moved
      where needed so that the block lies within the window: every event
      stays within :math:`r` steps of its time, and the new series replay
      their training series' time course less closely, at the cost of some
      of the energy that the events of time-locked recordings build
      together (the User Guide measures both);
    * with ``source="random"`` a random one, from a start drawn uniformly
      over the window, wrapping round it: the *stationary bootstrap* of
      Politis and Romano (1994), applied to the codes, for recordings that
      start at any moment of the activity;
    * with ``source="matched"`` (after a first block anchored) a random
      one other than the previous block's, from the start whose codes over
      the ``context_length`` steps before it (and back to the new series'
      latest event) best match those of the new series before the join
      (cosine of the codes smoothed forward over 2 steps), as motion graphs
      join clips where the poses agree (Kovar, Gleicher and Pighin, 2002).
      For rhythmic recordings cut at random phases, whose cycles the other
      two break at every join; joins follow dense stretches with dense
      ones, so where events cluster the series may hold somewhat more of
      them than the training series (up to 14 % in the tests).

    Within a block the events keep their primitives, amplitudes and
    relative times, so that primitives that fire together to shape one
    movement still do, and the density and amplitudes of events, hence the
    series' energy, are those of the class. Each series mixes blocks of
    several training series, so it is not a replay of one. Splicing codes
    rather than series joins blocks without a jump: a primitive that starts
    near a block's end overlaps the next.

    The model is for activities without a shape in time. Discrete movements
    such as letters would have their strokes shuffled (or, anchored, mixed
    from letters written at other speeds): use :class:`WritingModeSampler`.

    Parameters
    ----------
    block_length : int or None, default=None
        Mean block length :math:`B`, in steps. Longer blocks keep more of a
        training series' structure over time, and so copy longer stretches of
        it. None is an eighth of each class's event window (at least 1 step).
    source : {"anchored", "random", "matched"}, default="anchored"
        Where every block is copied from (see above).
    neighborhood : float, default=0.0
        With ``source="anchored"``, the half-width of the steps about its
        own from which every block is copied, as a fraction of the mean block
        length :math:`B` (rounded down to whole steps, :math:`r`). 0 copies
        every block from the steps it fills, every event at its time; larger
        values let the events of a class drift further from the times at
        which they were recorded.
    context_length : int or None, default=None
        Steps compared before every join with ``source="matched"``; None is
        the mean block length (rounded, at least 1 step).
    random_state : int, RandomState instance or None, default=None
        Seed of the draws when :meth:`sample` is not given one. With an int,
        repeated calls return the same samples.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
        Class labels.
    class_prior_ : ndarray of shape (n_classes,)
        Relative frequency of each class in the training data.
    window_ : ndarray of int of shape (n_classes, 2)
        First and last step at which each class has events.
    block_length_ : ndarray of shape (n_classes,)
        Mean block length :math:`B` of every class, in steps.
    reach_ : ndarray of int of shape (n_classes,)
        The most steps :math:`r` by which an anchored block's source start
        lies from its own, for every class (0 for the other sources).
    series_indptr_ : ndarray of int of shape (n_samples + 1,)
        The events of training series ``n`` are entries
        ``series_indptr_[n]:series_indptr_[n + 1]`` of the three arrays below,
        in order of time.
    event_component_, event_time_ : ndarray of int of shape (n_events,)
        Primitive and step of every training event.
    event_amplitude_ : ndarray of shape (n_events,)
        Amplitude of every training event.
    n_features_in_ : int
        Number of primitives (``n_timesteps`` for 2-D input).

    See Also
    --------
    RhythmSampler : Rhythmic movements, cycle by cycle from a random phase.
    WritingModeSampler : Discrete movements such as letters.
    generate : Samples trajectories from a fitted pipeline in one call.

    Notes
    -----
    Fit it on unaligned codes: ``make_generator("blocks")`` puts an
    :class:`ActivityAligner` that keeps every warp the identity before it.
    A generated series copies blocks of :math:`B` steps on average: measure
    how near it lies to the training series (the User Guide does, for every
    source) before using it where copies matter.

    References
    ----------
    D. N. Politis and J. P. Romano, "The stationary bootstrap", Journal of the
    American Statistical Association 89(428), 1303-1313, 1994.

    E. Paparoditis and D. N. Politis, "Local block bootstrap", Comptes Rendus
    Mathematique 335(11), 959-962, 2002.

    L. Kovar, M. Gleicher and F. Pighin, "Motion graphs", ACM Transactions on
    Graphics 21(3), 473-482, 2002 (SIGGRAPH).

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf import BlockSampler
    >>> rng = np.random.RandomState(0)
    >>> H = (rng.random_sample((10, 2, 60)) > 0.9) * rng.random_sample((10, 2, 60))
    >>> sampler = BlockSampler(block_length=10, random_state=0)
    >>> sampler = sampler.fit(H, [0] * 10)
    >>> codes, labels = sampler.sample(300, y=0)
    >>> codes.shape
    (300, 2, 60)
    >>> # As many events per series as the training series have, on average.
    >>> per_series = np.count_nonzero(codes, axis=(1, 2)).mean()
    >>> round(float(per_series), 2), float(np.count_nonzero(H, axis=(1, 2)).mean())
    (13.52, 13.5)
    """

    _parameter_constraints: dict = {
        "block_length": [Interval(Integral, 1, None, closed="left"), None],
        "source": [StrOptions({"anchored", "random", "matched"})],
        "neighborhood": [Interval(Real, 0, None, closed="left")],
        "context_length": [Interval(Integral, 1, None, closed="left"), None],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        block_length=None,
        source="anchored",
        neighborhood=0.0,
        context_length=None,
        random_state=None,
    ):
        self.block_length = block_length
        self.source = source
        self.neighborhood = neighborhood
        self.context_length = context_length
        self.random_state = random_state

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, H, y):
        """Keep every class's events and event window.

        Parameters
        ----------
        H : array-like of shape (n_samples, n_components, n_timesteps)
            Non-negative unaligned activations; a 2-D array is one component.
        y : array-like of shape (n_samples,)
            Class labels.

        Returns
        -------
        self : object
            Fitted sampler.
        """
        H3, class_index = self._validate_classes(H, y)
        (
            self.series_indptr_,
            self.event_component_,
            self.event_time_,
            self.event_amplitude_,
        ) = _blocks.series_events(H3)
        n_classes = len(self.classes_)
        self.window_ = np.zeros((n_classes, 2), dtype=np.intp)
        for c in range(n_classes):
            self.window_[c] = window_edges(H3, np.flatnonzero(class_index == c))[0]
        span = self.window_[:, 1] - self.window_[:, 0] + 1
        self.block_length_ = (
            np.maximum(span / 8.0, 1.0)
            if self.block_length is None
            else np.full(n_classes, float(self.block_length))
        )
        self.reach_ = np.zeros(n_classes, dtype=np.intp)
        if self.source == "anchored":
            self.reach_[:] = np.floor(self.neighborhood * self.block_length_)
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
            Events in the frame of the training codes; feed them to
            ``ShiftSemiNMF.inverse_transform`` to get trajectories.
        labels : ndarray of shape (n_samples,)
            Class of each sample.
        """
        rng, class_index = self._sampling_request(n_samples, y, random_state)
        events = (
            self.series_indptr_,
            self.event_component_,
            self.event_time_,
            self.event_amplitude_,
        )
        classes = {}  # the matched joins' codes of every class drawn
        sample, component, time, amplitude = [], [], [], []
        for n, c in enumerate(class_index):
            window = tuple(self.window_[c])
            length = self.block_length_[c]
            plan = _blocks.block_plan(
                rng, window, length, self.source != "random", self.reach_[c]
            )
            members = self._draw_members(np.full(len(plan[0]), c), rng)
            if self.source == "matched":
                if c not in classes:
                    own = self._members_of(c)
                    classes[c] = own, _blocks.class_codes(events, own, self._shape)
                own, table = classes[c]
                first = int(np.flatnonzero(own == members[0])[0])
                context = self.context_length or max(int(round(length)), 1)
                chosen, sources = _blocks.matched_sources(
                    rng, table, plan, window, context, first
                )
                members, plan = own[chosen], (plan[0], plan[1], sources)
            k, t, a = _blocks.copy_blocks(events, members, plan, window)
            sample.append(np.full(len(k), n))
            component.append(k)
            time.append(t)
            amplitude.append(a)
        codes = place_events(
            np.concatenate(sample),
            np.concatenate(component),
            np.concatenate(time),
            np.concatenate(amplitude),
            (n_samples,) + self._shape,
            self._dtype,
        )
        return codes, self.classes_[class_index]
