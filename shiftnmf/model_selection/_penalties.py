"""Choosing alpha, competition, K and L by held-out error at a target sparsity."""

import logging
import warnings
from numbers import Integral, Real

import numpy as np
import pandas as pd
from joblib import Parallel, delayed
from sklearn.base import clone
from sklearn.model_selection import RepeatedStratifiedKFold
from sklearn.utils import check_random_state

from .. import primitives
from .._sklearn_compat import (
    HasMethods,
    Number,
    StrOptions,
    _safe_indexing,
    validate_params,
)
from .._validation import _is_trajectory_list, check_trajectories
from ..generation import ResidualNoise, generate, make_generator
from ..generation._registry import DEFAULT_GENERATOR, GENERATORS
from ..metrics import series_classifier, train_synthetic_test_real
from ..primitives import ShiftSemiNMF
from ._fit_warnings import count_into, recorded, warn_once_each
from ._grid import grid_edges, grid_product, widen
from ._n_components import _fit_on, _splits
from ._rules import GridEdgeWarning
from ._scoring import _find_shift_nmf

# Per generator, TSTR, TRTR, the smallest and largest class energy ratio and
# the real-trained classifier's accuracy on generated series.
_PER_GENERATOR = 5
# Series per class drawn for the energy ratios and the recognition.
_ENERGY_DRAWS = 50
# Up to this many series, the default folds for criterion="tstr" are drawn
# twice over: a fold then holds at most 167 held-out series, on which an
# accuracy of 0.85 has a binomial spread of 0.03 or more, the size of the
# gaps between the candidates the helper ranks.
_REPEAT_FOLDS_UP_TO = 500
# Folds of the default cv (drawn once, or twice as above).
_DEFAULT_FOLDS = 3

# Progress of the searches, for logs, CI and notebooks (logging.INFO).
_logger = logging.getLogger("shiftnmf.model_selection")


class PenaltyChoiceWarning(UserWarning):
    """The penalties :func:`select_penalties` chose give a poor or a dense fit.

    *Sparse but poor*: the chosen candidate meets the sparsity target but its
    held-out relative error is above ``max_error``; more primitives, longer
    ones, or a looser sparsity target may help. *Dense*: no candidate meets
    the sparsity target, and the sparsest one is reported; larger alpha
    fractions or competition weights, or fewer primitives, may reach it.
    """


def alpha_max(X, atom_length):
    r"""The L1 weight above which every code of ``X`` is zero, for any primitives.

    For unit-norm primitives the gradient of the reconstruction term at
    ``H = 0`` is the correlation of each primitive with the data, which by the
    Cauchy-Schwarz inequality is at most the norm of the data in a window of
    ``atom_length`` steps (jointly over channels); the competition penalty is
    quadratic and has no gradient at zero. So for

    .. math::

        \alpha \ge \alpha_\text{max} = \max_{n, t}
        \lVert V_{n, :, t:t+L} \rVert_F

    the zero codes are optimal whatever the primitives, and ``alpha`` given as
    a fraction of :math:`\alpha_\text{max}` means the same on data of any
    scale (alphacsc's ``reg`` is such a fraction).

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps)
        Trajectories (or a list of ``(n_channels, T_i)`` arrays, or a 2-D
        array of one channel).
    atom_length : int
        Length ``L`` of the primitives, at most the length of the series.

    Returns
    -------
    alpha_max : float
        In the units of ``X``.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.model_selection import alpha_max
    >>> X = np.zeros((1, 2, 10)); X[0, :, 4] = [3.0, 4.0]
    >>> alpha_max(X, 3)
    5.0
    >>> alpha_max(100 * X, 3)
    500.0
    """
    X = check_trajectories(X)[0]
    if not isinstance(atom_length, Integral) or not 1 <= atom_length <= X.shape[2]:
        raise ValueError(
            f"atom_length must be an int from 1 to the series length "
            f"{X.shape[2]}; got {atom_length!r}."
        )
    return primitives.alpha_max(X, atom_length)


def _seen_by(before, X):
    """``X`` where the ShiftSemiNMF step sees it: through the steps ``before``."""
    for step in before:
        X = step.transform(X)
    X = np.asarray(X, dtype=float)
    return X[:, None, :] if X.ndim == 2 else X


def _penalty_fit(estimator, X, y, train, test, params, generation):
    """Held-out ``(relative error, share of non-zero entries, events per series)``,
    then the TSTR, TRTR and class energy ratios of every generator (see
    :func:`_tstr`) when ``generation`` is ``(generators, classifier, noise)``."""
    model = _fit_on(estimator, X, y, train, params)
    before, fitted = _find_shift_nmf(model)
    X_test = _seen_by(before, _safe_indexing(X, test))
    H = fitted.transform(X_test)
    residual = fitted._residual(X_test, H)
    error = float(np.sum(residual**2) / np.sum(X_test**2))
    nonzero = np.count_nonzero(H)
    measures = (error, nonzero / H.size, nonzero / len(H))
    if generation is None:
        return measures
    X_train = _seen_by(before, _safe_indexing(X, train))
    y_train, y_test = _safe_indexing(y, train), _safe_indexing(y, test)
    return measures + _tstr(
        fitted, generation, X_train, y_train, X_test, y_test, params["random_state"]
    )


def _tstr(fitted, generation, X_train, y_train, X_test, y_test, seed):
    """TSTR, TRTR and energy of generators on ``fitted``'s codes.

    Every generator's aligner and sampler are fitted on the codes of the
    training series, and it draws as many series per class as they hold,
    with a :class:`ResidualNoise` of the training series' residuals when
    ``generation`` asks for noise. Returns, for each generator in turn,
    ``_PER_GENERATOR`` values: TSTR, TRTR, the smallest and largest over
    the classes of the generated series' mean energy over the real training
    series' and the accuracy on generated series of the classifier trained
    on the real training series (both over ``_ENERGY_DRAWS`` series per
    class). All are NaN when the codes leave a class without events (there
    is nothing to draw it from).
    """
    generators, classifier, with_noise = generation
    H = fitted.transform(X_train)
    y_train = np.asarray(y_train)
    classes = np.unique(y_train)
    if any(not H[y_train == c].any() for c in classes):
        return (np.nan,) * _PER_GENERATOR * len(generators)
    noise = None
    if with_noise:
        noise = ResidualNoise(random_state=seed).fit(
            fitted._residual(X_train, H), y_train
        )
    real_energy = np.array([_mean_energy(X_train[y_train == c]) for c in classes])
    classifier = series_classifier() if classifier is None else classifier
    judge = clone(classifier).fit(X_train, y_train)
    many = np.repeat(classes, _ENERGY_DRAWS)
    measures = ()
    for generator in generators:
        pipe = make_generator(generator, primitives=fitted, random_state=seed)
        # The primitives are fitted already: only the steps after them learn.
        pipe[1:].fit(H, y_train)
        generated, y_generated = generate(
            pipe, len(y_train), y=y_train, noise=noise, random_state=seed
        )
        measures += train_synthetic_test_real(
            generated,
            y_generated,
            X_train,
            y_train,
            X_test,
            y_test,
            estimator=classifier,
            random_state=seed,
        )
        # A mean over a class's few training series varies by a tenth from
        # draw to draw: the energy and the recognition are taken over a
        # larger draw.
        drawn, y_drawn = generate(pipe, len(many), y=many, noise=noise,
                                  random_state=seed + 1)  # fmt: skip
        ratio = [
            _mean_energy(drawn[y_drawn == c]) / energy
            for c, energy in zip(classes, real_energy, strict=True)
        ]
        measures += (min(ratio), max(ratio), judge.score(drawn, y_drawn))
    return measures


def _mean_energy(X):
    return float(np.mean(np.sum(np.square(X), axis=tuple(range(1, X.ndim)))))


def _penalty_candidates(estimator, n_components_list, atom_length_list, alphas, comps):
    _, inner = _find_shift_nmf(estimator)
    ks = [inner.n_components] if n_components_list is None else n_components_list
    ls = [inner.atom_length] if atom_length_list is None else atom_length_list
    for name, values in (("n_components_list", ks), ("atom_length_list", ls)):
        if len(values) == 0 or any(
            not isinstance(v, Integral) or isinstance(v, bool) or v < 1 for v in values
        ):
            raise ValueError(f"{name} must hold positive integers; got {values!r}.")
    for name, values, high in (
        ("alpha_fractions", alphas, 1.0),
        ("competition_list", comps, np.inf),
    ):
        if len(values) == 0 or any(
            not isinstance(v, Real) or not 0 <= v < high for v in values
        ):
            raise ValueError(
                f"{name} must hold numbers in [0, {high:g}); got {values!r}."
            )
    return grid_product(ks, ls, alphas, comps)


@validate_params(
    {
        "X": ["array-like", list],
        "y": ["array-like", None],
        "estimator": "no_validation",  # any ShiftSemiNMF or pipeline holding one
        "n_components_list": [list, tuple, None],
        "atom_length_list": [list, tuple, None],
        "alpha_fractions": [list, tuple],
        "competition_list": [list, tuple],
        "max_share_nonzero": [Number(Real, 0, 1, closed="right"), None],
        "max_events_per_series": [Number(Real, 0, None, closed="neither"), None],
        "max_error": [Number(Real, 0, None, closed="neither")],
        "grid_extensions": [Number(Integral, 0, None, closed="left")],
        "criterion": [StrOptions({"error", "tstr"})],
        "generator": [StrOptions(set(GENERATORS)), list, tuple],
        "classifier": [HasMethods(["fit", "predict"]), None],
        "noise": ["boolean"],
        "max_energy_deviation": [Number(Real, 0, None, closed="neither"), None],
        "max_recognition_gap": [Number(Real, 0, 1, closed="right"), None],
        "cv": ["cv_object"],
        "n_jobs": [Integral, None],
        "random_state": ["random_state"],
        "verbose": ["verbose"],
    },
    prefer_skip_nested_validation=True,
)
def select_penalties(
    X,
    y=None,
    *,
    estimator=None,
    n_components_list=None,
    atom_length_list=None,
    alpha_fractions=(0.02, 0.05, 0.1, 0.2),
    competition_list=(0.0, 0.2),
    max_share_nonzero=0.1,
    max_events_per_series=None,
    max_error=0.05,
    grid_extensions=0,
    criterion="error",
    generator=DEFAULT_GENERATOR,
    classifier=None,
    noise=False,
    max_energy_deviation=0.2,
    max_recognition_gap=0.05,
    cv=None,
    n_jobs=None,
    random_state=None,
    verbose=0,
):
    r"""Choose ``alpha``, ``competition``, K and L by held-out error at a sparsity.

    The right L1 weight depends on the data's scale and structure, so this
    helper searches it on the user's data. ``alpha`` is given as a fraction
    of :func:`alpha_max` (the weight at which every code vanishes, computed
    from all of ``X`` for each ``atom_length``), so the same fractions mean the
    same on any data; the absolute value is passed to
    :class:`~shiftnmf.ShiftSemiNMF` and reported. ``competition`` is already
    scale-free and is searched as given.

    Every candidate (the product of the lists) is fitted on the training part
    of each split of ``cv`` and its held-out series are encoded; for these the
    helper measures the *relative error*, :math:`\sum \lVert V - R \rVert^2 /
    \sum \lVert V \rVert^2` (the share of the held-out energy not explained),
    the *share of non-zero entries* of the codes ``H`` and the *events per
    series* (non-zero entries per series). A candidate is *sparse enough*
    when its mean share and events over the splits are at most
    ``max_share_nonzero`` and ``max_events_per_series`` (each None for no
    limit); of these, the one with the lowest mean relative error is chosen.

    With ``criterion="tstr"`` the helper chooses for generation instead. On
    every split it also fits ``make_generator(generator)`` on the candidate's
    codes of the training series, draws as many series per class as these
    hold, trains ``classifier`` on the drawn series alone and scores it on
    the held-out real series (*train on synthetic, test on real*, TSTR; see
    :func:`~shiftnmf.metrics.train_synthetic_test_real`); it is NaN where the
    generator refuses the codes (a class without events). Of the sparse enough
    candidates whose mean relative error is at most ``max_error``, the one
    with the highest mean TSTR is chosen (ties: the lower error); when none
    is that good, the lowest error is chosen, as with ``"error"`` (with the
    generator that the rule below prefers on its codes). The helper
    also compares the energy of the generated series with the real ones':
    per class, the mean energy of series drawn from the training fold's model
    over that of the fold's real series. Candidates whose ratio lies beyond
    ``max_energy_deviation`` of 1 for some class (series that lose the
    movement's energy, or add to it) are passed over for those within it,
    when there are any; otherwise a warning says so. Of those left, the
    helper then prefers the candidates whose
    generated series a classifier trained on the fold's real series
    (``classifier``) recognises about as often as the held-out real series
    (TRTR), within ``max_recognition_gap``: series recognised much more often than real
    ones are prototypes that do not vary as the class does, much less often
    malformed ones (again with a warning when none is). A sparse
    fit that reconstructs the series well can still generate poorly (codes
    whose events only rebuild a movement together, at their exact times),
    which the error does not see. The folds are stratified by class, so that
    every class has training series in every split. Given a list of
    generators, the helper judges each on every candidate's codes (the
    primitives are fitted once for all) and chooses the generator with the
    penalties: which one suits the data (cycles, blocks of ongoing activity,
    writing modes) is then measured too, not guessed.

    A :class:`PenaltyChoiceWarning` is given when the chosen fit is sparse but
    poor (relative error above ``max_error``), or when no candidate is sparse
    enough (then the sparsest is chosen, by share of entries and then by
    events, and the warning says it is dense).

    A sparse enough choice at an end of a candidate list that could go on
    (the largest or smallest K or L, the smallest or largest alpha fraction,
    the largest competition weight) may have been made by the grid, not the
    data. The helper then widens that list one step, up to
    ``grid_extensions`` times: K doubled or halved, the alpha fraction
    halved or doubled (below 1), the competition weight doubled; it fits
    only the new candidates and chooses again. L is not widened. A
    :class:`GridEdgeWarning` is given when the final choice still sits at an
    end, and says which way to widen the grid.

    Every split uses one seed, drawn from ``random_state``, for all
    candidates, so that they differ only in their parameters. Progress goes
    to the ``shiftnmf.model_selection`` logger (INFO), one line per fit.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps)
        Trajectories (or a list of ``(n_channels, T_i)`` arrays, zero-padded).
    y : array-like of shape (n_samples,), default=None
        Labels, passed to the estimator's ``fit`` and to ``cv``.
    estimator : ShiftSemiNMF or Pipeline, default=None
        Template whose other parameters are kept (``n_init``, ``max_iter``,
        ``boundary``...). None means ``ShiftSemiNMF()``. The error is measured
        where its ShiftSemiNMF step sees the data (after a scaler, say), but
        ``alpha_max`` is computed on ``X``: put no scaling step before it.
    n_components_list : list of int, default=None
        Candidate numbers of primitives; None: the estimator's.
    atom_length_list : list of int, default=None
        Candidate primitive lengths; None: the estimator's.
    alpha_fractions : list of float, default=(0.02, 0.05, 0.1, 0.2)
        Candidate L1 weights as fractions of :func:`alpha_max`, in [0, 1).
    competition_list : list of float, default=(0.0, 0.2)
        Candidate competition weights (absolute: they are scale-free).
    max_share_nonzero : float or None, default=0.1
        Largest mean share of non-zero code entries of a sparse enough fit.
    max_events_per_series : float or None, default=None
        Largest mean number of events per series of a sparse enough fit.
    max_error : float, default=0.05
        Held-out relative error above which the chosen fit is called poor;
        with ``criterion="tstr"``, also the largest error of a candidate that
        is chosen by its TSTR.
    grid_extensions : int, default=0
        Most times the candidate lists are widened past a chosen end (see
        above); 0 searches the grid as given. A share of non-zero entries
        is a share of ``K * T``: doubling K halves it for the same codes, so
        a widened grid can reach the sparsity target with denser codes per
        series (see the User Guide).
    criterion : {"error", "tstr"}, default="error"
        What chooses among the sparse enough candidates: the held-out
        relative error, or the TSTR of their generated series (see above;
        needs ``y``).
    generator : str or list of str, default="modes"
        The generator of :func:`~shiftnmf.make_generator` whose series the
        TSTR criterion judges (``"rhythm"`` for periodic movements,
        ``"blocks"`` for ongoing activities), or several, among which it
        chooses too.
    classifier : classifier, default=None
        The TSTR classifier, trained on generated series (cloned); it takes
        trajectories as the ShiftSemiNMF step sees them. None is
        :func:`~shiftnmf.metrics.series_classifier`.
    noise : bool, default=False
        Whether the TSTR criterion's generated series carry the noise of
        the movement that the primitives leave out: a
        :class:`~shiftnmf.ResidualNoise` fitted on the training series'
        residuals, as ``generate(..., noise=...)`` adds it. Series drawn
        without it judge the primitives' part alone; with it, what a user
        who generates with noise gets.
    max_energy_deviation : float or None, default=0.2
        With ``criterion="tstr"``, how far the generated series' mean energy
        may lie from the real class's, as a fraction of it, in every class,
        for a candidate to be preferred (see above); None compares no
        energy.
    max_recognition_gap : float or None, default=0.05
        With ``criterion="tstr"``, how far the accuracy on generated series
        of a classifier trained on the training fold's real series may lie
        from its accuracy on the held-out real series, for a candidate to be
        preferred (see above); None compares no recognition. On a few dozen
        series both accuracies vary by several points from fold to fold, so
        the preference is only as sure as they are (see the User Guide).
    cv : int, cross-validation splitter or None, default=None
        An int means that many shuffled folds (stratified by class with
        ``criterion="tstr"``). None means 3 folds; with ``criterion="tstr"``
        and at most 500 series, these are drawn twice over with new shuffles
        (``RepeatedStratifiedKFold(n_splits=3, n_repeats=2)``), at twice the
        fits: on a few hundred series the generation measures vary from fold
        to fold by more than the gaps between candidates (see the User
        Guide).
    n_jobs : int, default=None
        Fits run in parallel through joblib (None means 1). Whatever the
        workers, the warnings of the fits (one that stopped at ``max_iter``,
        primitives left unused) are given once each when the search ends,
        with the number of fits that gave them.
    random_state : int, RandomState instance or None, default=None
        Seeds the folds and the fits.
    verbose : int, default=0
        Also print the progress lines (0: only the logger).

    Returns
    -------
    results : pandas.DataFrame
        One row per candidate with ``n_components``, ``atom_length``,
        ``alpha_fraction``, ``alpha`` (absolute), ``competition``,
        ``mean_error`` and ``std_error`` (held-out relative error over the
        splits), ``share_nonzero``, ``events_per_series``, with
        ``criterion="tstr"`` ``mean_tstr``, ``std_tstr`` and ``mean_trtr``
        (the same classifier trained on as many real series),
        ``min_energy_ratio`` and ``max_energy_ratio`` (the smallest and the
        largest class's ratio, means over the splits), ``mean_recognised``
        (the accuracy on generated series of the classifier trained on the
        real series, to compare with ``mean_trtr``), then
        ``sparse_enough`` and ``chosen``; the candidates of the widened grid
        follow those given. With ``criterion="tstr"`` there is one row per
        candidate and generator, with a ``generator`` column after
        ``competition``. ``results.attrs["widened"]`` lists, per widening, the
        ``(column, value)`` pairs added, and ``attrs["best_params"]`` the chosen
        parameters to pass to ShiftSemiNMF (``n_components``, ``atom_length``,
        ``alpha``, ``competition``), with ``criterion="tstr"``
        ``attrs["best_generator"]`` the chosen generator's name (for
        :func:`~shiftnmf.make_generator`), ``attrs["alpha_max"]`` the
        :func:`alpha_max` of every ``atom_length``, and ``attrs["n_splits"]``
        the number of splits the means are taken over.

    Raises
    ------
    ValueError
        If a candidate list is empty or holds values out of range, ``X`` is
        not trajectories (or all zeros), ``cv`` gives fewer than 2 splits, or
        ``criterion="tstr"`` is given without ``y``, with a class missing
        from the training part of a split, or with ``generator`` an empty
        list or one holding an unknown name or a name twice.
    TypeError
        If ``estimator`` holds no ShiftSemiNMF.

    See Also
    --------
    select_n_components : Held-out error and primitive stability per K.
    alpha_max : The weight the alpha fractions are relative to.

    Examples
    --------
    >>> from shiftnmf import ShiftSemiNMF
    >>> from shiftnmf.datasets import make_rhythmic_motion
    >>> from shiftnmf.model_selection import select_penalties
    >>> X = make_rhythmic_motion(n_per_class=10, random_state=0).data
    >>> results = select_penalties(
    ...     X, estimator=ShiftSemiNMF(n_components=4, atom_length=16, n_init=3),
    ...     alpha_fractions=[0.0001, 0.02, 0.1], competition_list=[0.07],
    ...     random_state=0)
    >>> sorted(results.attrs["best_params"])
    ['alpha', 'atom_length', 'competition', 'n_components']
    >>> int(results["chosen"].sum())
    1
    """
    estimator = ShiftSemiNMF() if estimator is None else estimator
    candidates = _penalty_candidates(
        estimator,
        n_components_list,
        atom_length_list,
        alpha_fractions,
        competition_list,
    )
    X_checked = check_trajectories(X)[0]
    if _is_trajectory_list(X):
        X = X_checked
    scales = {L: alpha_max(X_checked, L) for L in {c[1] for c in candidates}}
    if min(scales.values()) == 0:
        raise ValueError("X is all zeros: there is nothing to encode.")
    generation = None
    if criterion == "tstr":
        if y is None:
            raise ValueError(
                "criterion='tstr' needs the class labels y: the generated series "
                "are drawn per class."
            )
        generation = (_generator_names(generator), classifier, noise)
    rng = check_random_state(random_state)
    if cv is None:
        repeats = default_fold_repeats(criterion, len(X_checked))
        cv = _DEFAULT_FOLDS
        if repeats > 1:
            seed = rng.randint(np.iinfo(np.int32).max)
            cv = RepeatedStratifiedKFold(
                n_splits=_DEFAULT_FOLDS, n_repeats=repeats, random_state=seed
            )
    splits = _splits(X, y, cv, rng, stratified=generation is not None)
    if generation is not None:
        _check_every_class_trains(y, splits)
    seeds = rng.randint(np.iinfo(np.int32).max, size=len(splits))
    options = (splits, scales, seeds, generation, n_jobs, verbose)
    measured, warned = {}, {}
    _measure_candidates(estimator, X, y, candidates, *options, measured, warned)
    limits = (
        max_share_nonzero,
        max_events_per_series,
        criterion,
        max_error,
        max_energy_deviation,
        max_recognition_gap,
    )
    widened = []
    while True:
        results = _penalty_table(
            candidates,
            measured,
            len(splits),
            scales,
            None if generation is None else generation[0],
        )
        best = _choose(results, *limits)
        row = results.iloc[best]
        if len(widened) == grid_extensions or not results["sparse_enough"].any():
            break
        new, added = widen(row, candidates)
        if not new:
            break
        widened.append(added)
        line = "widened the grid past its chosen end: " + ", ".join(
            f"{column} {value:g}" for column, value in added
        )
        _logger.info("select_penalties: %s", line)
        if verbose:
            print(f"[select_penalties] {line}", flush=True)
        _measure_candidates(estimator, X, y, new, *options, measured, warned)
        candidates = candidates + new
    results.attrs.update(
        widened=widened,
        best_params={
            "n_components": int(row["n_components"]),
            "atom_length": int(row["atom_length"]),
            "alpha": float(row["alpha"]),
            "competition": float(row["competition"]),
        },
        alpha_max=scales,
        n_splits=len(splits),
    )
    if generation is not None:
        results.attrs["best_generator"] = row["generator"]
    # stacklevel 3: past select_penalties and its parameter check.
    warn_once_each(warned, len(candidates) * len(splits), "select_penalties", 3)
    _warn_penalties(
        row,
        results["sparse_enough"].any(),
        max_error,
        max_share_nonzero,
        max_events_per_series,
        max_energy_deviation if generation is not None else None,
        max_recognition_gap if generation is not None else None,
    )
    if results["sparse_enough"].any():
        _warn_at_grid_edges(row, candidates)
    return results


def default_fold_repeats(criterion, n_series):
    """How many times the default 3 folds are drawn: twice for
    ``criterion="tstr"`` on small data sets, once otherwise."""
    return 2 if criterion == "tstr" and n_series <= _REPEAT_FOLDS_UP_TO else 1


def _check_every_class_trains(y, splits):
    """A generator draws only the classes it was fitted on: each split's
    training part must hold every class."""
    y = np.asarray(y)
    classes = np.unique(y)
    for s, (train, _) in enumerate(splits):
        missing = np.setdiff1d(classes, y[train])
        if missing.size:
            raise ValueError(
                f"criterion='tstr' needs every class in the training part of every "
                f"split; split {s + 1} has no series of class(es) "
                f"{missing[:10].tolist()}. Give each class at least as many series "
                "as cv has folds, or fewer folds."
            )


def _warn_at_grid_edges(row, candidates):
    """GridEdgeWarning naming every list whose end the chosen ``row`` sits at."""
    edges = [
        f"{name} {row[column]:g} is the {end} candidate: try "
        f"{'larger' if end == 'largest' else 'smaller'}"
        for column, name, end in grid_edges(row, candidates)
    ]
    if edges:
        warnings.warn(
            "select_penalties chose an end of its grid, where the grid rather "
            "than the data may have made the choice: " + "; ".join(edges) + " "
            "(grid_extensions=N widens every list but L's itself).",
            GridEdgeWarning,
            stacklevel=4,  # past select_penalties and its parameter check
        )


def _measure_candidates(estimator, X, y, candidates, splits, scales, seeds,
                        generation, n_jobs, verbose, measured, warned):  # fmt: skip
    """Add ``{(candidate, split): held-out measures}`` to ``measured`` and the
    fits' warnings to the counts ``warned`` (:mod:`._fit_warnings`); split
    ``s`` fits every candidate with the seed ``seeds[s]``.

    Progress goes to the logger, one line per fit, and to stdout with
    ``verbose``.
    """
    tasks = [(c, s) for c in candidates for s in range(len(splits))]

    def params(candidate, s):
        k, L, fraction, competition = candidate
        return {
            "n_components": k,
            "atom_length": L,
            "alpha": fraction * scales[L],
            "competition": competition,
            "random_state": int(seeds[s]),
        }

    outputs = Parallel(n_jobs=n_jobs, return_as="generator")(
        delayed(recorded)(
            _penalty_fit, estimator, X, y, *splits[s], params(c, s), generation
        )
        for c, s in tasks
    )
    for done, ((c, s), (output, records)) in enumerate(
        zip(tasks, outputs, strict=True), 1
    ):
        measured[c, s] = output
        count_into(warned, records)
        line = (
            f"fit {done}/{len(tasks)}: K={c[0]}, L={c[1]}, alpha {c[2]:g} of "
            f"alpha_max, competition {c[3]:g}, split {s + 1}/{len(splits)}: "
            f"held-out relative error {output[0]:.3g}, {output[2]:.1f} events "
            "per series"
        )
        if generation is not None:
            line += ", TSTR " + ", ".join(
                f"{output[3 + _PER_GENERATOR * g]:.3g} ({name})"
                for g, name in enumerate(generation[0])
            )
        _logger.info("select_penalties: %s", line)
        if verbose:
            print(f"[select_penalties] {line}", flush=True)


def _choose(results, max_share_nonzero, max_events_per_series, criterion, max_error,
            max_energy_deviation=None, max_recognition_gap=None):  # fmt: skip
    """Mark the sparse enough candidates and the chosen one; return its index.

    The lowest mean error among the sparse enough candidates (with
    ``criterion="tstr"``, the highest mean TSTR of those within
    ``max_error``, if any, of these of those whose class energy ratios
    lie within ``max_energy_deviation`` of 1, if any, and of these of those
    recognised within ``max_recognition_gap`` of TRTR, if any), or, when none is
    sparse enough, the sparsest (by share of non-zero entries, then by
    events). With ``criterion="tstr"``, a choice made by error or sparsity
    takes the generator of that candidate by the same TSTR and energy rule.
    """
    sparse = np.ones(len(results), dtype=bool)
    if max_share_nonzero is not None:
        sparse &= results["share_nonzero"].to_numpy() <= max_share_nonzero
    if max_events_per_series is not None:
        sparse &= results["events_per_series"].to_numpy() <= max_events_per_series
    results["sparse_enough"] = sparse
    error = results["mean_error"].to_numpy()
    good = sparse & (error <= max_error)
    if criterion == "tstr" and good.any():
        best = _best_generated(results, good, max_energy_deviation, max_recognition_gap)
    else:
        if sparse.any():
            best = int(np.where(sparse, error, np.inf).argmin())
        else:
            best = int(
                np.lexsort((results["events_per_series"], results["share_nonzero"]))[0]
            )
        if criterion == "tstr":
            penalties = ["n_components", "atom_length", "alpha_fraction", "competition"]
            same = (results[penalties] == results.iloc[best][penalties]).all(axis=1)
            best = _best_generated(
                results, same.to_numpy(), max_energy_deviation, max_recognition_gap
            )
    results["chosen"] = np.arange(len(results)) == best
    return best


def _best_generated(results, among, max_energy_deviation, max_recognition_gap):
    """Of the rows ``among``, those within the energy band if any, of these
    those recognised within the gap if any, the highest mean TSTR (NaN
    last), ties to the lower error."""
    if max_energy_deviation is not None:
        among = _if_any(among, _energy_within(results, max_energy_deviation))
    if max_recognition_gap is not None:
        among = _if_any(among, _recognised_within(results, max_recognition_gap))
    tstr = np.nan_to_num(results["mean_tstr"].to_numpy(), nan=-np.inf)
    order = np.lexsort((results["mean_error"].to_numpy(), -tstr))
    return int(order[among[order]][0])


def _if_any(among, kept):
    """The rows ``among`` that ``kept`` keeps, or all of them if it keeps none."""
    kept = among & kept
    return kept if kept.any() else among


def _energy_within(measures, deviation):
    """Whether the class energy ratios of a table's rows (or of one row) lie
    within ``deviation`` of 1."""
    low = np.asarray(measures["min_energy_ratio"], dtype=float)
    high = np.asarray(measures["max_energy_ratio"], dtype=float)
    return (low >= 1 - deviation) & (high <= 1 + deviation)


def _recognised_within(measures, gap):
    """Whether generated series are recognised within ``gap`` of held-out real
    ones; NaN (nothing generated) compares False."""
    seen = np.asarray(measures["mean_recognised"], dtype=float)
    return np.abs(seen - np.asarray(measures["mean_trtr"], dtype=float)) <= gap


def _penalty_table(candidates, measured, n_splits, scales, generators):
    """One row per candidate, or per candidate and generator when the
    measures hold TSTR (``generators`` is then their names)."""
    rows = []
    for c in candidates:
        splits = np.array([measured[c, s] for s in range(n_splits)])
        errors, shares, events = splits[:, :3].T
        k, L, fraction, competition = c
        row = [k, L, fraction, fraction * scales[L], competition]
        measures = [errors.mean(), errors.std(), shares.mean(), events.mean()]
        if generators is None:
            rows.append(row + measures)
            continue
        for g, generator in enumerate(generators):
            first = 3 + _PER_GENERATOR * g
            tstr, trtr, low, high, seen = splits[:, first : first + _PER_GENERATOR].T
            rows.append(
                row
                + [generator]
                + measures
                + [tstr.mean(), tstr.std(), trtr.mean(), low.mean(), high.mean()]
                + [seen.mean()]
            )
    columns = ["n_components", "atom_length", "alpha_fraction", "alpha", "competition"]
    if generators is not None:
        columns += ["generator"]
    columns += ["mean_error", "std_error", "share_nonzero", "events_per_series"]
    if generators is not None:
        columns += [
            "mean_tstr",
            "std_tstr",
            "mean_trtr",
            "min_energy_ratio",
            "max_energy_ratio",
            "mean_recognised",
        ]
    return pd.DataFrame(rows, columns=columns)


def _generator_names(generator):
    """The generators the TSTR criterion compares, as a list of known names."""
    names = [generator] if isinstance(generator, str) else list(generator)
    unknown = [name for name in names if name not in GENERATORS]
    if not names or unknown or len(set(names)) < len(names):
        raise ValueError(
            "generator must be a generator's name or a list of distinct names, "
            f"each one of {sorted(GENERATORS)}; got {generator!r}."
        )
    return names


def _warn_penalties(row, any_sparse, max_error, max_share, max_events,
                    max_energy_deviation, max_recognition_gap):  # fmt: skip
    chosen = (
        f"K={int(row['n_components'])}, L={int(row['atom_length'])}, alpha "
        f"{row['alpha_fraction']:g} of alpha_max, competition {row['competition']:g}"
    )
    if not any_sparse:
        limits = " and ".join(
            text
            for text in (
                None if max_share is None else f"{max_share:g} of the entries",
                None if max_events is None else f"{max_events:g} events per series",
            )
            if text
        )
        warnings.warn(
            f"No candidate is sparse enough (at most {limits} non-zero); the "
            f"sparsest, {chosen}, is dense: {row['share_nonzero']:.3g} of the "
            f"entries, {row['events_per_series']:.1f} events per series. Try "
            "larger alpha fractions or competition weights, or fewer primitives.",
            PenaltyChoiceWarning,
            stacklevel=4,
        )
    if row["mean_error"] > max_error:
        warnings.warn(
            f"The chosen fit, {chosen}, is poor: its held-out relative error "
            f"{row['mean_error']:.3g} is above max_error={max_error:g}. Try more "
            "or longer primitives, or a looser sparsity target.",
            PenaltyChoiceWarning,
            stacklevel=4,
        )
    if "mean_tstr" not in row or np.isnan(row["mean_tstr"]):
        return
    if max_energy_deviation is not None and not _energy_within(
        row, max_energy_deviation
    ):
        warnings.warn(
            f"The chosen fit, {chosen}, generates with the {row['generator']} "
            "generator series whose mean energy per class is "
            f"{row['min_energy_ratio']:.2f} to {row['max_energy_ratio']:.2f} of the "
            f"real class's, off by more than max_energy_deviation="
            f"{max_energy_deviation:g}: no candidate within max_error does "
            "better. Try other generators, noise=True, or sparser codes.",
            PenaltyChoiceWarning,
            stacklevel=4,
        )
    if max_recognition_gap is not None and not _recognised_within(
        row, max_recognition_gap
    ):
        warnings.warn(
            f"The chosen fit, {chosen}, generates with the {row['generator']} "
            "generator series that a classifier trained on real series "
            f"recognises {row['mean_recognised']:.2f} of the time, against "
            f"{row['mean_trtr']:.2f} for held-out real series, off by more than "
            f"max_recognition_gap={max_recognition_gap:g}: no candidate within "
            "max_error and the energy band does better. "
            + (
                "Series recognised more often than real ones vary less than they do"
                if row["mean_recognised"] > row["mean_trtr"]
                else "Series recognised less often than real ones are malformed"
            )
            + ". Try other generators or noise=True.",
            PenaltyChoiceWarning,
            stacklevel=4,
        )
