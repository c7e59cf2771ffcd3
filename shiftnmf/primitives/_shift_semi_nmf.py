"""The primitive-learning layer: shift-invariant semi-NMF with local competition."""

import warnings
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_array, check_is_fitted, validate_data

from .._sklearn_compat import Interval, StrOptions, _fit_context
from .._validation import (
    _is_trajectory_list,
    check_min_timesteps,
    checked_trajectory_list,
    validate_trajectories,
)
from . import _alpha_max, _dask, _encoding, _online, _restarts, _rows, _solver
from ._convolution import cut_at_ends, dense_codes, reconstruct
from ._movement_ends import end_overhang, movement_ends


class ShiftSemiNMF(TransformerMixin, BaseEstimator):
    r"""Shift-invariant semi-NMF: signed motion primitives, sparse positive codes.

    Each trajectory ``V[n]`` (channels x time) is explained as a sum of a few
    short primitives ``W[k]`` placed at the times and with the amplitudes of
    non-negative activations ``H[n, k, t]``. The objective is

    .. math::

        F = \tfrac12 \lVert V - R \rVert^2 + \alpha \sum H
            + \lambda_h\, h(H), \qquad
        R_{ndt} = \sum_k \sum_{t'} H_{nkt'} \hat W_{kd,t-t'},

    with :math:`\hat W_k = W_k / \lVert W_k \rVert` (unit norm jointly over
    channels and lags) and the local competition penalty

    .. math::

        h(H) = \sum_{n,k,t} H_{nkt} \sum_{k',t'} z(k,k',t-t') H_{nk't'},
        \qquad z(k,k',\Delta) = (1 - |\Delta / w|)\,
        \mathbb{1}(|\Delta / w| < 1),

    where the single term :math:`k = k', \Delta = 0` is excluded. The
    competition makes activations isolated spikes instead of smeared traces.
    Optionally the data term also weighs the residual of the pen, the running
    sum of the velocities: its path and its end point,

    .. math::

        \tfrac{\beta_p}2 \sum_{n,d} \sum_{t < T_n}
            \Bigl(\sum_{s \le t} (V - R)_{nds}\Bigr)^2
        + \tfrac{\beta_e}2 \sum_{n,d} \Bigl(\sum_t (V - R)_{ndt}\Bigr)^2,

    over each sample's own ``T_n`` steps, and ``slow_speed`` may lower
    :math:`\alpha` where a sample moves slowly; with both weights 0 and
    ``slow_speed=None`` (the defaults) the objective is the method's. It is
    minimised by alternating projected
    gradient steps on ``H`` (clipped at 0, per-sample step sizes found by
    backtracking) and gradient steps on
    ``W`` through the normalisation. The primitives being short, the
    convolutions are done directly as matrix products over blocks of samples,
    and from the events alone once the codes are sparse; see
    :ref:`performance`. Long unsegmented recordings need no cutting: ``fit``
    lays a sample longer than ``8 max(L, w)`` steps out as tiles with their
    own step sizes, stepped in two alternating passes, and still minimises
    the objective of the whole recording; ``transform`` encodes it in
    overlapping windows (see :ref:`scaling`).

    Read more in the :ref:`User Guide <user_guide>`.

    Parameters
    ----------
    n_components : int, default=20
        Number of primitives ``K``.
    atom_length : int, default=32
        Length ``L`` of every primitive, in time steps (160 ms at 200 Hz).
    alpha : float, default=0.6
        Weight :math:`\alpha` of the L1 penalty on the activations (the
        paper's :math:`\lambda_g`). It is in
        the units of the data: the default assumes channels scaled to unit
        variance (as in Character Trajectories). For data with standard deviation
        ``s``, either divide the data by ``s`` or multiply ``alpha`` by ``s``,
        or give it relative to the data with ``alpha_scale="max"``.
    alpha_scale : {"absolute", "max"}, default="absolute"
        How ``alpha`` is read. "absolute": it is the weight itself. "max": it
        is a fraction of :math:`\alpha_\text{max}`, the weight above which
        every code is zero (:func:`shiftnmf.model_selection.alpha_max`: the
        largest norm of the data over any window of ``atom_length`` steps),
        of the data passed to :meth:`fit` or to the first :meth:`partial_fit`
        call. Scaling the data by ``c`` scales :math:`\alpha_\text{max}` by
        ``c`` and the objective by ``c^2`` (the competition and pen-space
        weights being scale-free), so the same fraction gives the same
        primitives and codes scaled by ``c``. Fractions of 1 or more leave
        every code zero. The weight used is ``alpha_``.
    competition : float, default=0.2
        Weight :math:`\lambda_h` of the local competition penalty; 0 switches it
        off. It is scale-free (it grows with the square of the data, like the
        reconstruction term). Higher values give fewer, more isolated events
        and a coarser reconstruction; 0 gives smeared traces of many small
        activations.
    competition_width : float or None, default=8.0
        Width ``w`` (in time steps) of the triangular competition kernel (eq. 8
        of the method): two activations compete when they are less than ``w``
        steps apart, the more the closer. A narrow kernel keeps events from
        crowding into smeared traces but lets the successive strokes of a
        movement, a primitive length or more apart, each keep their own event;
        a wide one makes strokes compete too, and the slow, low-energy ones
        lose. None means ``2 * atom_length``, the method's choice.
    path_weight : float, default=0.0
        Weight :math:`\beta_p` of the pen path's residual in the data term. A
        slow stroke left out costs little in the velocities but moves the pen
        far; this term charges for it. It makes codes dense (many small
        events correcting the drift), so it is off by default; see the User
        Guide for the measurements. Not supported by :meth:`partial_fit`.
    end_weight : float, default=0.0
        Weight :math:`\beta_e` of the residual of the pen's end point (the sum
        of the velocities over the sample) in the data term: ``D`` numbers per
        sample, so it asks for few extra events. Both weights are scale-free
        (they grow with the square of the data, like the reconstruction
        term); 0 leaves the method's objective. Samples long enough to be
        fitted as tiles or encoded in windows (see :ref:`scaling`) raise
        ``NotImplementedError`` when either weight is non-zero: the term
        couples the whole sample.
    slow_speed : float or None, default=None
        Lowers the L1 weight where a sample moves slowly, so that slow strokes
        (the final hook of a 'v', a pen slowing into a stop) keep the event
        that draws them: an event starting at step ``t`` pays ``alpha``
        times ``clip(m_t / (slow_speed * m_peak), slow_floor, 1)``, where
        ``m_t`` is the mean norm over channels (the speed, for velocity
        data) of the sample over the ``atom_length`` steps the primitive
        covers and ``m_peak`` the sample's largest norm. 0.3 lowers it
        under 30 % of the peak speed. It applies to :meth:`fit` and
        :meth:`transform` alike, not to debiasing, which drops the L1 term.
        None: the method's uniform weight. Samples long enough to be fitted
        as tiles or encoded in windows (see :ref:`scaling`) are weighed
        against the whole sample's peak speed, as in one piece.
    slow_floor : float, default=0.2
        The lowest fraction of ``alpha`` that ``slow_speed`` leaves, where
        the sample is still or nearly so. Unused with ``slow_speed=None``.
    boundary : {"inside", "open_end", "cut"}, default="inside"
        Where primitives may be placed. "inside": every primitive lies wholly
        within its sample, which ends at its last non-zero step (the zero
        padding of list input, or any still end of a recording, is not data), so
        a reconstruction stops where the movement does. "open_end": a
        primitive may start at any step before a sample's end and run on past
        it, and is cut off there: what it draws past the end is no error, and
        the zero padding of a shorter sample is not taken for data. The rule
        for recordings cut from an ongoing movement, of one length or of
        many. :meth:`inverse_transform` draws the primitives whole; cut each
        reconstruction at its sample's end
        (:func:`~shiftnmf.unpad_trajectories`), and codes that no sample
        gave at :meth:`movement_ends`, as :func:`~shiftnmf.generate` does.
        Samples encoded in windows, and every sample of a fit that holds one
        long enough to be fitted as tiles (see :ref:`scaling`), are cut at
        the end of the array instead;
        :meth:`partial_fit` refuses samples that end before it. "cut": the
        paper's eq. 2, a primitive may start at any step and is cut off at
        the end of the padded array, whose zero padding counts as data: for
        series of one length, the same as "open_end".
    init : {"noise", "subsample"}, default="noise"
        How each initialisation of :meth:`fit` starts. "noise": the method's
        start, Gaussian-noise primitives and small noise codes at every entry
        (zero codes for long samples fitted as tiles, see :ref:`scaling`).
        "subsample": the same start on a random subset of ``init_size``
        samples, fitted to its end; then every other sample is encoded with
        the primitives found there (by the exact solves of
        ``transform_algorithm="active_set"`` where they apply, see
        :ref:`performance`), and the fit of all samples starts from those
        primitives and codes. On Character Trajectories it fits about 3 times
        as fast, at a lower objective: the costly part of a fit, pruning the
        codes from noise to a few events, is done on the subset alone. Long
        samples fitted as tiles, and data of no more than ``init_size``
        samples, start as "noise".
    init_size : int or None, default=None
        Number of samples the "subsample" start fits on; None: a tenth of
        the samples, at least 100. Unused with ``init="noise"``.
    n_init : int, default=1
        Number of initialisations (Gaussian-noise primitives, small positive
        noise codes, as in the method; zero codes for long samples fitted as
        tiles, see :ref:`scaling`); the fit with the lowest final objective
        is kept. The objective is not convex: a few restarts avoid poor local
        optima, at ``n_init`` times the cost.
    max_iter : int, default=500
        Maximum number of outer iterations (one code step and one primitive
        step each) in :meth:`fit`.
    tol : float, default=1e-4
        :meth:`fit` stops when an iteration lowers the objective by less than
        ``tol`` times its value. 0 runs exactly ``max_iter`` iterations.
    transform_algorithm : {"gradient", "active_set"}, default="gradient"
        How :meth:`transform` (and so :meth:`fit_transform`, :meth:`score`
        and :meth:`partial_fit`) encodes a sample with the primitives fixed.
        ``"gradient"``: the accelerated projected-gradient steps of the fit's
        code path, from zero codes. ``"active_set"``: exact solves of the
        amplitudes on the sample's events, by the DC algorithm and Lawson and
        Hanson's active-set method, then single events moved a step earlier
        or later while that lowers the objective (see
        :ref:`performance`). On Character Trajectories it encodes about 5
        times as fast (about 2 times with ``boundary="open_end"``) and ends
        at a lower objective for most letters, at other events than
        ``"gradient"``: codes, and what is built on them, change. Where
        codes may start up to the end (``"open_end"``, ``"cut"``) it holds
        a table of ``n_components**2 * atom_length**2`` numbers (3.3 MB for
        the defaults). It takes the end point's term (``end_weight``) but
        not the pen path's (``path_weight=0``); a sample that needs more
        than 256 events is encoded by ``"gradient"``.
    transform_max_iter : int, default=1000
        Maximum number of code steps per sample in :meth:`transform`
        (with ``"active_set"``: iterations and event moves).
    transform_tol : float, default=1e-7
        A sample's encoding stops when a step lowers its own objective by less
        than ``transform_tol`` times its value.
    debias : bool, default=True
        After encoding, refit the amplitudes of the events found by
        non-negative least squares without the penalties (the events stay where
        they are). The L1 and competition terms shrink amplitudes; debiasing
        undoes that, so reconstructed and generated movements keep their full
        size. The refit minimises the whole data term, pen-space part
        included. It applies to :meth:`transform` (and so
        :meth:`fit_transform` and :meth:`score`), not to the learning of the
        primitives.
    debias_end_weight : float, default=0.0
        Weight added to ``end_weight`` in the debiasing refit alone. The
        encoding finds the events; the refit then sizes them so that the
        pen also ends where the movement does (the sum of the velocities over
        the sample), for a slightly larger velocity error. The events stay
        those the encoding found and the refit is still solved exactly, so it
        costs neither events nor time. Meant for velocities whose running sum
        is a position (a pen, a hand, an end effector), for which 0.03 is a
        good start; on other signals, such as accelerations, the sum is not a
        place to reach and the term only distorts the amplitudes (both
        measured in the User Guide). Like ``end_weight`` it
        is scale-free. Samples long enough to be encoded in windows (see
        :ref:`scaling`) are refitted without it: a window's sum is not the
        sample's end point. Unused when ``debias=False``.
    debias_path_weight : float, default=0.0
        Weight added to ``path_weight`` in the debiasing refit alone: the
        events the encoding found are sized so that the whole pen path (the
        running sum of the velocities) follows the movement's, not only its
        velocities. As with ``debias_end_weight`` the events stay the same and
        the refit is solved exactly, at no cost in time; it is meant for
        velocities whose running sum is a position (1e-3 is a good start for
        letters), and it weighs the path at every step, so its effect grows
        with the samples' length. Samples encoded in windows are refitted
        without it. Unused when ``debias=False``.
    reseed : bool, default=True
        Re-seed a primitive that has lost all its activations from the window
        of largest residual: every 10 iterations in :meth:`fit`, and in every
        :meth:`partial_fit` call. The method's paper does not re-seed; False
        leaves such a primitive unused.
    fit_transform_codes : {"encode", "fit"}, default="encode"
        What :meth:`fit_transform` returns. "encode": the codes of
        :meth:`transform`, every sample encoded afresh with the final
        primitives, so ``fit_transform(X)`` equals ``fit(X).transform(X)``.
        "fit": the codes ``H`` the fit itself ended with (the minimiser of
        eq. 1 of the method, learned together with the primitives), not
        debiased.
    n_jobs : int, default=None
        Threads sharing the samples: in :meth:`transform` each encodes its
        share of them, in :meth:`fit` each steps a share of the codes at
        every iteration. The results do not depend on it. None means 1; -1
        means all cores.
    random_state : int, RandomState instance or None, default=None
        Seeds the initialisations of :meth:`fit` (:meth:`transform` is
        deterministic).
    verbose : int, default=0
        Print the objective every ``verbose`` iterations (0: silent).

    Attributes
    ----------
    components_ : ndarray of shape (n_components, n_channels, atom_length)
        The primitives, each of unit norm jointly over channels and lags.
    alpha_ : float
        The L1 weight used, in the units of the data: ``alpha`` itself, or
        with ``alpha_scale="max"`` ``alpha`` times the
        :math:`\alpha_\text{max}` of the training data (of the first batch
        for :meth:`partial_fit`). :meth:`transform` and :meth:`score` encode
        with it, not with a weight of their own data.
    n_iter_ : int
        Outer iterations run by :meth:`fit` (in the kept initialisation;
        with ``init="subsample"``, those on all samples after the start).
    objective_ : ndarray of shape ``(n_iter_ + 1,)``
        The objective ``F`` at the initialisation and after every iteration
        (of the kept initialisation; with ``init="subsample"``, of all
        samples from the start on).
    reconstruction_err_ : float
        ``||V - R||_F`` for the training data at the end of fitting (set by
        :meth:`fit`, as are ``n_iter_`` and ``objective_``).
    end_overhang_ : ndarray of shape (n_components,)
        With ``boundary="open_end"``, for each primitive, the median number of
        steps it ran past the end of the training samples whose last event it
        was (the median over all samples for a primitive that closed none);
        :meth:`movement_ends` ends new codes with it. Zero for the other
        boundaries, and where every training sample runs to the end of the
        array (series of one length, tiles, :meth:`partial_fit`).
    n_reseeded_ : int
        How often a primitive that had lost all its activations was re-seeded
        from the largest residual window (by :meth:`fit`, or over all
        :meth:`partial_fit` calls).
    n_steps_ : int
        Number of batches seen by :meth:`partial_fit` since the primitives were
        initialised (set by :meth:`partial_fit` only; :meth:`fit` removes it).
    n_features_in_ : int
        Number of channels (3-D input) or of time steps (2-D input) seen in fit.

    See Also
    --------
    sklearn.decomposition.NMF : Non-negative matrix factorisation without shifts.
    sklearn.decomposition.SparseCoder : Sparse coding with a fixed dictionary.

    Notes
    -----
    Input is ``(n_samples, n_channels, n_timesteps)``, a 2-D array
    ``(n_samples, n_timesteps)`` (one channel), or a list of
    ``(n_channels, T_i)`` arrays, zero-padded at the end to the longest (see
    :func:`shiftnmf.pad_trajectories` to get the lengths). Series must be at least
    ``atom_length`` long. A model fitted on 2-D input expects the same number of
    time steps later (scikit-learn's ``n_features`` rule); one fitted on 3-D
    input accepts any length.

    For data larger than memory, :meth:`partial_fit` learns from one batch at a
    time, and dask arrays are transformed chunk by chunk; see :ref:`scaling`.

    References
    ----------
    .. [1] C. Vollmer, J. P. Eggert and H.-M. Gross, "Modeling human motion
       trajectories by sparse activation of motion primitives learned from
       unpartitioned data", KI 2012: Advances in Artificial Intelligence,
       LNCS 7526, Springer, 2012.

    Examples
    --------
    >>> from shiftnmf import ShiftSemiNMF
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> data = make_motion_primitives(n_samples=30, random_state=0)
    >>> model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0)
    >>> codes = model.fit_transform(data.data)
    >>> codes.shape
    (30, 4, 100)
    >>> model.components_.shape
    (4, 2, 16)
    """

    _parameter_constraints: dict = {
        "n_components": [Interval(Integral, 1, None, closed="left")],
        "atom_length": [Interval(Integral, 1, None, closed="left")],
        "alpha": [Interval(Real, 0, None, closed="left")],
        "alpha_scale": [StrOptions({"absolute", "max"})],
        "competition": [Interval(Real, 0, None, closed="left")],
        "competition_width": [Interval(Real, 1, None, closed="left"), None],
        "path_weight": [Interval(Real, 0, None, closed="left")],
        "end_weight": [Interval(Real, 0, None, closed="left")],
        "slow_speed": [Interval(Real, 0, None, closed="neither"), None],
        "slow_floor": [Interval(Real, 0, 1, closed="right")],
        "boundary": [StrOptions({"inside", "open_end", "cut"})],
        "init": [StrOptions({"noise", "subsample"})],
        "init_size": [Interval(Integral, 1, None, closed="left"), None],
        "n_init": [Interval(Integral, 1, None, closed="left")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "tol": [Interval(Real, 0, None, closed="left")],
        "transform_algorithm": [StrOptions({"gradient", "active_set"})],
        "transform_max_iter": [Interval(Integral, 1, None, closed="left")],
        "transform_tol": [Interval(Real, 0, None, closed="left")],
        "debias": ["boolean"],
        "debias_end_weight": [Interval(Real, 0, None, closed="left")],
        "debias_path_weight": [Interval(Real, 0, None, closed="left")],
        "reseed": ["boolean"],
        "fit_transform_codes": [StrOptions({"encode", "fit"})],
        # joblib's convention: 0 threads means nothing, -1 all cores.
        "n_jobs": [
            Interval(Integral, 1, None, closed="left"),
            Interval(Integral, None, -1, closed="right"),
            None,
        ],
        "random_state": ["random_state"],
        "verbose": ["verbose"],
    }

    def __init__(
        self,
        n_components=20,
        *,
        atom_length=32,
        alpha=0.6,
        alpha_scale="absolute",
        competition=0.2,
        competition_width=8.0,
        path_weight=0.0,
        end_weight=0.0,
        slow_speed=None,
        slow_floor=0.2,
        boundary="inside",
        init="noise",
        init_size=None,
        n_init=1,
        max_iter=500,
        tol=1e-4,
        transform_algorithm="gradient",
        transform_max_iter=1000,
        transform_tol=1e-7,
        debias=True,
        debias_end_weight=0.0,
        debias_path_weight=0.0,
        reseed=True,
        fit_transform_codes="encode",
        n_jobs=None,
        random_state=None,
        verbose=0,
    ):
        self.n_components = n_components
        self.atom_length = atom_length
        self.alpha = alpha
        self.alpha_scale = alpha_scale
        self.competition = competition
        self.competition_width = competition_width
        self.path_weight = path_weight
        self.end_weight = end_weight
        self.slow_speed = slow_speed
        self.slow_floor = slow_floor
        self.boundary = boundary
        self.init = init
        self.init_size = init_size
        self.n_init = n_init
        self.max_iter = max_iter
        self.tol = tol
        self.transform_algorithm = transform_algorithm
        self.transform_max_iter = transform_max_iter
        self.transform_tol = transform_tol
        self.debias = debias
        self.debias_end_weight = debias_end_weight
        self.debias_path_weight = debias_path_weight
        self.reseed = reseed
        self.fit_transform_codes = fit_transform_codes
        self.n_jobs = n_jobs
        self.random_state = random_state
        self.verbose = verbose

    def _width(self):
        """Width of the competition kernel in steps."""
        if self.competition_width is None:
            return 2 * self.atom_length
        return self.competition_width

    def _l1_weight(self, samples):
        """The absolute L1 weight for training samples (3-D, list or dask array)."""
        if self.alpha_scale == "absolute":
            return float(self.alpha)
        if _dask.is_dask_array(samples):
            return self.alpha * _dask.alpha_max(samples, self.atom_length)
        return self.alpha * _alpha_max.alpha_max(samples, self.atom_length)

    def _terms(self, X3, alpha=None):
        """The solver's terms for trajectories ``X3``; ``alpha`` None: ``alpha_``.

        The terms take their length from ``X3``'s last axis (3-D arrays, or
        a 2-D dask batch).

        Unfitted (the benchmarks' direct solver calls), an absolute ``alpha``
        is used as it is.
        """
        if alpha is None:
            alpha = getattr(self, "alpha_", None)
        if alpha is None:
            alpha = self._l1_weight(None)
        return _solver.Terms.build(
            n_timesteps=X3.shape[-1],
            atom_length=self.atom_length,
            alpha=alpha,
            competition=self.competition,
            width=self._width(),
            n_jobs=1 if self.n_jobs is None else self.n_jobs,
            path_weight=self.path_weight,
            end_weight=self.end_weight,
            debias_end_weight=self.debias_end_weight,
            debias_path_weight=self.debias_path_weight,
            slow_speed=0.0 if self.slow_speed is None else self.slow_speed,
            slow_floor=self.slow_floor,
            cut_at_end=self.boundary == "open_end",
        )

    def _validate(self, X, *, reset):
        return validate_trajectories(
            self,
            X,
            reset=reset,
            min_timesteps=self.atom_length,
            fitted_layout=None if reset else self._fit_layout,
        )

    def _check_transform_algorithm(self):
        if self.transform_algorithm != "active_set":
            return
        if self.path_weight:
            raise ValueError(
                "transform_algorithm='active_set' does not handle the pen-path "
                f"term; got path_weight={self.path_weight}. Use "
                "transform_algorithm='gradient'."
            )

    def _encoding_options(self):
        """The keywords of :func:`~shiftnmf.primitives._encoding.encode` but debias."""
        self._check_transform_algorithm()
        return dict(
            width=self._width(), inside=self.boundary == "inside",
            max_iter=self.transform_max_iter, tol=self.transform_tol,
            algorithm=self.transform_algorithm,
        )  # fmt: skip

    def _encode(self, X3, debias=None):
        """The codes of X3 with the fitted primitives (``debias`` None: as set)."""
        return _encoding.encode(
            X3, self.components_.astype(X3.dtype, copy=False), self._terms(X3),
            debias=self.debias if debias is None else debias,
            **self._encoding_options(),
        )  # fmt: skip

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        """Learn the primitives from trajectories X.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_channels, n_timesteps) or \
                (n_samples, n_timesteps), or list of (n_channels, T_i) arrays
            Training trajectories (e.g. velocities).
        y : Ignored
            Not used, present for API consistency.

        Returns
        -------
        self : object
            The fitted estimator.
        """
        # Warnings point past _fit_primitives, fit and _fit_context.
        self._fit_primitives(*self._training_rows(X))
        return self

    @_fit_context(prefer_skip_nested_validation=True)
    def fit_transform(self, X, y=None):
        """Learn the primitives and return the codes of X.

        By default the codes come from the same routine as :meth:`transform`,
        run with the final primitives, so ``fit_transform(X)`` equals
        ``fit(X).transform(X)``; with ``fit_transform_codes="fit"`` they are the
        codes the fit ended with.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_channels, n_timesteps) or \
                (n_samples, n_timesteps), or list of (n_channels, T_i) arrays
            Training trajectories.
        y : Ignored
            Not used, present for API consistency.

        Returns
        -------
        H : ndarray of shape (n_samples, n_components, n_timesteps)
            Non-negative activations.
        """
        rows, layout, alpha = self._training_rows(X)
        # Warnings point past _fit_primitives, fit_transform, _fit_context and
        # set_output's wrapper.
        codes = self._fit_primitives(rows, layout, alpha, stacklevel=5)
        X3, _, _ = self._validate(X, reset=False)
        if self.fit_transform_codes == "fit":
            K = self.n_components
            H = dense_codes(codes, K, rows.V.shape[2])
            return _rows.sample_codes(H, rows.tiles, (X3.shape[0], K, X3.shape[2]))
        return self._encode(X3)

    def _solver_rows(self, samples, dtype):
        return _rows.training_rows(
            samples, dtype, self.atom_length, self._width(),
            inside=self.boundary == "inside",
        )  # fmt: skip

    def _training_rows(self, X):
        """The validated training data as the solver's rows (see :meth:`fit`).

        A list with long recordings goes to tiles without being padded to its
        longest entry first.

        Returns the :class:`~shiftnmf.primitives._rows.Rows`, the layout and
        the L1 weight (of the samples, not of their tiles).
        """
        self._check_transform_algorithm()
        if _is_trajectory_list(X):
            arrays, lengths, dtype = checked_trajectory_list(X)
            check_min_timesteps(lengths, self.atom_length, listed=True)
            rows = self._solver_rows(arrays, dtype)
            if rows.tiles is not None:
                V = validate_data(
                    self, rows.V, reset=True, allow_nd=True,
                    dtype=[np.float64, np.float32],
                )  # fmt: skip
                return rows._replace(V=V), "list", self._l1_weight(arrays)
        X3, layout, _ = self._validate(X, reset=True)
        return self._solver_rows(X3, X3.dtype), layout, self._l1_weight(X3)

    def _fit_primitives(self, rows, layout, alpha, stacklevel=4):
        W, codes, objective, n_iter, n_reseeded = _restarts.fit(
            rows, self._terms(rows.V, alpha), self.n_components,
            check_random_state(self.random_state), n_init=self.n_init,
            max_iter=self.max_iter, tol=self.tol, reseed=self.reseed,
            verbose=self.verbose, init=self.init, init_size=self.init_size,
            encoding=dict(max_iter=self.transform_max_iter, tol=self.transform_tol),
        )  # fmt: skip
        converged = len(objective) >= 2 and (
            objective[-2] - objective[-1] <= self.tol * abs(objective[-2])
        )
        if self.tol > 0 and n_iter == self.max_iter and not converged:
            warnings.warn(
                f"ShiftSemiNMF did not converge in max_iter={self.max_iter} "
                "iterations; increase max_iter or tol.",
                ConvergenceWarning,
                stacklevel=stacklevel,
            )
        dead = _solver.dead_primitives(codes, self.n_components)
        if dead.any():
            warnings.warn(
                f"{int(dead.sum())} of {self.n_components} primitives have no "
                "activations in the training data; lower alpha or competition, or "
                "use fewer components.",
                UserWarning,
                stacklevel=stacklevel,
            )
        self.components_ = W
        self.alpha_ = alpha
        self.n_iter_ = n_iter
        self.objective_ = np.asarray(objective)
        self.n_reseeded_ = n_reseeded
        ends = self._terms(rows.V, alpha).data_ends(rows.V)
        self.reconstruction_err_ = _rows.reconstruction_error(rows, codes, W, ends)
        # Tiles end at the array's end, and so does every sample of their fit.
        self.end_overhang_ = (
            np.zeros(self.n_components, dtype=np.int64)
            if ends is None or rows.tiles is not None
            else end_overhang(codes, ends, self.atom_length, self.n_components)
        )
        self._fit_layout = layout
        # A later partial_fit starts afresh from these primitives.
        self.__dict__.pop("n_steps_", None)
        self.__dict__.pop("_online_stats", None)
        return codes

    @_fit_context(prefer_skip_nested_validation=True)
    def partial_fit(self, X, y=None):
        """Update the primitives from one batch of trajectories X.

        Online (mini-batch) learning, for data that do not fit in memory or
        arrive as a stream, after scikit-learn's
        :class:`~sklearn.decomposition.MiniBatchDictionaryLearning`. Each call

        1. encodes the batch with the current primitives, every sample from
           zero codes (long ones in windows) as in :meth:`transform`
           (``transform_max_iter``, ``transform_tol``), without debiasing, as
           in :meth:`fit`;
        2. re-seeds the primitives that have no activation in the batch from
           its largest residual windows, and forgets their statistics;
        3. folds the batch into running averages of two statistics of the
           codes (their Gram matrix at every pair of lags, ``(K, L, K, L)``,
           and their correlation with the data, ``(K, D, L)``), the past
           weighted down as in ``MiniBatchDictionaryLearning``;
        4. moves the primitives to lower the data term of all the batches seen,
           which these statistics give exactly for the codes found, by
           gradient steps on unit-norm primitives until it settles.

        The state kept between calls is these statistics (float64,
        ``8 K^2 L^2`` bytes) and ``n_steps_``; its
        size does not depend on the number of samples seen. The first call
        (or the first after :meth:`fit`, which discards the statistics)
        initialises the primitives like :meth:`fit` (from ``random_state``),
        unless they were fitted already; with ``alpha_scale="max"`` it also
        sets ``alpha_`` from its batch, which later batches keep. Batches may
        have different lengths but the same channels. ``max_iter``, ``tol``,
        ``init``, ``init_size`` and ``n_init`` apply to :meth:`fit` only.

        A dask array is one batch whose chunks (along the samples) are encoded
        and summarised where dask runs them, e.g. on the workers of a
        ``distributed`` cluster; only the statistics of each chunk travel, and
        the result equals that of the same batch in memory (up to the order of
        floating-point sums). Slice a dask array into batches to stream it.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_channels, n_timesteps) or \
                (n_samples, n_timesteps), list of (n_channels, T_i) arrays, \
                or dask array
            One batch of training trajectories.
        y : Ignored
            Not used, present for API consistency.

        Returns
        -------
        self : object
            The updated estimator.

        Examples
        --------
        >>> from shiftnmf import ShiftSemiNMF
        >>> from shiftnmf.datasets import make_motion_primitives
        >>> data = make_motion_primitives(n_samples=60, random_state=0)
        >>> model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0)
        >>> for epoch in range(2):
        ...     for start in range(0, 60, 20):
        ...         model = model.partial_fit(data.data[start : start + 20])
        >>> model.n_steps_
        6
        """
        if self.path_weight:
            raise NotImplementedError(
                "partial_fit does not support path_weight > 0: the pen path's "
                "residual has no running summary of fixed size; use fit, or "
                "end_weight alone."
            )
        first = not hasattr(self, "components_")
        X, layout, n_channels, dtype = self._check_batch(X, first=first)
        if first:
            alpha = self._l1_weight(X)
            self.components_ = _restarts.initial_primitives(
                check_random_state(self.random_state), self.n_components,
                n_channels, self.atom_length, dtype,
            )  # fmt: skip
            self.alpha_ = alpha
            self.n_reseeded_ = 0
            self._fit_layout = layout
        # Batches run to the array's end (ragged ones with boundary="inside",
        # whose primitives end within them).
        self.end_overhang_ = np.zeros(self.n_components, dtype=np.int64)
        stats = getattr(self, "_online_stats", None)
        if stats is None:
            stats = _online.OnlineStats.empty(
                self.n_components, n_channels, self.atom_length
            )
        W = self.components_.astype(dtype, copy=False)
        batch = self._batch_stats(X, W)
        W, n_reseeded = _online.learn_batch(stats, batch, W, reseed_dead=self.reseed)
        if self.verbose and stats.n_steps % self.verbose == 0:
            print(
                f"Batch {stats.n_steps:4d}: data term per sample "
                f"{stats.surrogate(W):.6g}"
            )
        self.components_ = W
        self.n_reseeded_ += n_reseeded
        self._online_stats = stats
        self.n_steps_ = stats.n_steps
        return self

    def _check_batch(self, X, *, first):
        """A batch for partial_fit, checked: ``(X, layout, n_channels, dtype)``.

        ``X`` comes back as a 3-D array, or as the dask array it was (its
        values are checked where its chunks are encoded).
        """
        if not _dask.is_dask_array(X):
            X3, layout, _ = self._validate(X, reset=first)
            return X3, layout, X3.shape[1], X3.dtype
        layout, n_features, n_channels, dtype = _dask.check_batch(
            X, self.atom_length, type(self).__name__,
            fitted=None if first else (self._fit_layout, self.n_features_in_),
        )  # fmt: skip
        if first:
            self.n_features_in_ = n_features
        return X, layout, n_channels, dtype

    def _batch_stats(self, X, W):
        """The statistics of batch ``X`` encoded with primitives ``W``."""
        terms, options = self._terms(X), self._encoding_options()
        if _dask.is_dask_array(X):
            return _dask.batch_stats(X, W, terms, type(self).__name__, **options)
        return _online.batch_stats(X, W, terms, **options)

    def transform(self, X):
        """Encode X with the fitted primitives.

        Every sample is encoded on its own, deterministically (from zero codes),
        so a sample gets the same codes alone, in a batch, or in a permuted batch.
        A sample longer than ``48 (L + w)`` steps (``w`` the competition
        width) is encoded in overlapping windows, in time and
        memory linear in its length; see :ref:`scaling`.

        A dask array is encoded lazily, chunk by chunk along the samples (one
        task per chunk, wherever dask runs it, e.g. on the workers of a
        ``distributed`` cluster), and the codes come back as a dask array with
        the same chunks along the samples; no task holds more than one chunk.
        Invalid values (NaN, infinity) then raise when it is computed.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_channels, n_timesteps) or \
                (n_samples, n_timesteps), list of (n_channels, T_i) arrays, \
                or dask array
            Trajectories with the channels seen in fit.

        Returns
        -------
        H : ndarray or dask array of shape (n_samples, n_components, n_timesteps)
            Non-negative activations (zero-padded length for list input).
        """
        check_is_fitted(self)
        if _dask.is_dask_array(X):
            return _dask.transform(self, X, self._fit_layout)
        X3, _, _ = self._validate(X, reset=False)
        return self._encode(X3)

    def inverse_transform(self, X):
        """Trajectories generated by activations X (eq. 2).

        A dask array is reconstructed lazily, chunk by chunk along the samples,
        into a dask array (see :meth:`transform`).

        Parameters
        ----------
        X : array-like or dask array of shape (n_samples, n_components, \
                n_timesteps)
            Non-negative activations. A 2-D array is accepted when
            ``n_components == 1`` (not as a dask array).

        Returns
        -------
        X_original : ndarray or dask array
            ``(n_samples, n_channels, n_timesteps)``, or ``(n_samples,
            n_timesteps)`` if the model was fitted on 2-D input.
        """
        check_is_fitted(self)
        if _dask.is_dask_array(X):
            return _dask.inverse_transform(self, X, self._fit_layout)
        H = self._check_codes(X)
        R = reconstruct(H, self.components_.astype(H.dtype, copy=False))
        return R[:, 0, :] if self._fit_layout == "2d" else R

    def movement_ends(self, X):
        """The step at which each movement coded by activations X ends.

        With ``boundary="open_end"`` and training samples of different
        lengths, a sample's last primitive may run past its end and be cut
        there, and codes that no sample gave (drawn by a sampler, see
        :func:`~shiftnmf.generate`) carry no end. A movement then ends
        ``end_overhang_[k]`` steps before its last event's primitive ``k``
        does: where the training samples that primitive closed ended, on
        their median. Otherwise ``end_overhang_`` is zero and a movement
        ends with its last primitive, as :meth:`inverse_transform` draws it.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_components, n_timesteps)
            Non-negative activations. A 2-D array is accepted when
            ``n_components == 1``.

        Returns
        -------
        ends : ndarray of shape (n_samples,)
            The first step after each movement (at most ``n_timesteps``; 0
            for codes without events). Zero a trajectory from there on to
            end it.

        Examples
        --------
        >>> from shiftnmf import ShiftSemiNMF
        >>> from shiftnmf.datasets import make_motion_primitives
        >>> data = make_motion_primitives(n_samples=30, random_state=0)
        >>> series = [x[:, : 60 + n] for n, x in enumerate(data.data)]
        >>> model = ShiftSemiNMF(n_components=4, atom_length=16,
        ...                      boundary="open_end", random_state=0)
        >>> codes = model.fit_transform(series)
        >>> model.end_overhang_.shape, model.movement_ends(codes).shape
        ((4,), (30,))
        """
        check_is_fitted(self)
        H = self._check_codes(X)
        return movement_ends(H, self.end_overhang_, self.atom_length)

    def _check_codes(self, X):
        """Activations X as a checked ``(n_samples, n_components, n_timesteps)``
        array."""
        H = check_array(
            X, allow_nd=True, dtype=[np.float64, np.float32], input_name="activations"
        )
        if H.ndim == 2 and self.n_components == 1:
            H = H[:, None, :]
        if H.ndim != 3 or H.shape[1] != self.n_components:
            raise ValueError(
                "Activations must have shape (n_samples, n_components="
                f"{self.n_components}, n_timesteps); got {H.shape}."
            )
        if H.min() < 0:
            raise ValueError(
                f"Activations must be >= 0; smallest value found is {H.min():.3g}."
            )
        return H

    def score(self, X, y=None):
        """Negative mean per-sample squared reconstruction error (higher is better).

        X is encoded with the fitted primitives (:meth:`transform`) and
        reconstructed; the score is ``-mean_n ||V_n - R_n||^2``, summed over
        channels and time steps. Because it ignores the sparsity penalties, it
        keeps improving as ``n_components`` grows: use it to compare models of
        the same size, or with a held-out criterion to choose ``n_components``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_channels, n_timesteps) or \
                (n_samples, n_timesteps), or list of (n_channels, T_i) arrays
            Trajectories with the channels seen in fit.
        y : Ignored
            Not used, present for API consistency.

        Returns
        -------
        score : float
        """
        check_is_fitted(self)
        X3, _, _ = self._validate(X, reset=False)
        residual = self._residual(X3, self._encode(X3))
        return -float(np.mean(np.einsum("ndt,ndt->n", residual, residual)))

    def _residual(self, X3, H):
        """``X3 - R`` of the codes ``H``, zero past each sample's end with
        ``boundary="open_end"`` (what the primitives draw there is no error)."""
        residual = X3 - reconstruct(H, self.components_.astype(X3.dtype, copy=False))
        return cut_at_ends(residual, self._terms(X3).data_ends(X3))

    def __setstate__(self, state):
        # Models saved before these parameters existed encoded by gradient
        # and started from noise.
        state.setdefault("transform_algorithm", "gradient")
        state.setdefault("init", "noise")
        state.setdefault("init_size", None)
        state.setdefault("slow_speed", None)
        state.setdefault("slow_floor", 0.2)
        if "components_" in state:
            state.setdefault(
                "end_overhang_",
                np.zeros(state["components_"].shape[0], dtype=np.int64),
            )
        super().__setstate__(state)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.three_d_array = True
        tags.transformer_tags.preserves_dtype = ["float64", "float32"]
        return tags
