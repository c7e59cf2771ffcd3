"""Choosing K by held-out error and the stability of the primitives."""

import logging
from numbers import Integral, Real

import numpy as np
import pandas as pd
from joblib import Parallel, delayed
from sklearn.base import clone
from sklearn.model_selection import KFold, StratifiedKFold, check_cv
from sklearn.utils import check_random_state

from .._sklearn_compat import Number, StrOptions, _safe_indexing, validate_params
from .._validation import _is_trajectory_list, pad_trajectories
from ..metrics import match_primitives
from ..primitives import ShiftSemiNMF
from ._fit_warnings import count_into, recorded, warn_once_each
from ._rules import _REL_TOL, _elbow_choice, _warn_at_edge
from ._scoring import _find_shift_nmf, reconstruction_scorer

# Progress of the searches, for logs, CI and notebooks (logging.INFO).
_logger = logging.getLogger("shiftnmf.model_selection")


_CRITERIA = ("stability", "elbow", "relative_decrease")


def _fit_on(estimator, X, y, train, params):
    """A clone of ``estimator``, its ShiftSemiNMF set to ``params``, fitted."""
    model = clone(estimator)
    _, inner = _find_shift_nmf(model)
    inner.set_params(**params)
    X_train = _safe_indexing(X, train)
    if y is None:
        model.fit(X_train)
    else:
        model.fit(X_train, _safe_indexing(y, train))
    return model


def _fit_and_score(estimator, X, y, train, test, n_components, seed):
    model = _fit_on(
        estimator, X, y, train, {"n_components": n_components, "random_state": seed}
    )
    _, fitted = _find_shift_nmf(model)
    error = -reconstruction_scorer(model, _safe_indexing(X, test))
    return fitted.objective_[-1], error, fitted.components_


def _pairwise_stability(components):
    values = [
        match_primitives(components[i], components[j])[2].mean()
        for i in range(len(components))
        for j in range(i + 1, len(components))
    ]
    return float(np.mean(values)), float(np.std(values))


@validate_params(
    {
        "X": ["array-like", list],
        "n_components_list": "no_validation",  # checked below, with its own words
        "y": ["array-like", None],
        "estimator": "no_validation",  # any ShiftSemiNMF or pipeline holding one
        "criterion": [StrOptions(set(_CRITERIA))],
        "cv": ["cv_object"],
        "n_init": [Number(Integral, 1, None, closed="left")],
        "rel_tol": [_REL_TOL],
        "relative_decrease_tol": [_REL_TOL],
        "stability_tol": [Number(Real, 0, 2, closed="both")],
        "n_jobs": [Integral, None],
        "random_state": ["random_state"],
        "verbose": ["verbose"],
    },
    prefer_skip_nested_validation=True,
)
def select_n_components(
    X,
    n_components_list,
    y=None,
    *,
    estimator=None,
    criterion="stability",
    cv=5,
    n_init=1,
    rel_tol=0.05,
    relative_decrease_tol=0.01,
    stability_tol=0.02,
    n_jobs=None,
    random_state=None,
    verbose=0,
):
    r"""Cross-validated error and primitive stability for several K.

    For every candidate ``K`` and every split of ``cv``, the estimator is fitted
    on the training part (the best of ``n_init`` restarts by final training
    objective) and its reconstruction error is measured on the held-out part.
    The *stability* of ``K`` is the mean, over all pairs of splits, of the mean
    similarity of the two models' primitives when they are paired one to one
    (:func:`match_primitives`). Fits on different data from different starting
    points find the same primitives when the data supports ``K`` of them; once
    ``K`` exceeds that, the extra primitives fit noise or split a true one in
    different ways, and stability drops. Unlike the error, it does not favour
    the largest ``K``.

    Three rules pick ``K`` from these results:

    * ``"stability"``: the largest ``K`` whose stability is within
      ``stability_tol`` of the highest stability of all candidates. Where no
      candidate loses stability, this is the largest one: the data supports at
      least that many reproducible primitives, and a larger grid or the elbow
      rule must decide (on five letters of Character Trajectories stability
      stays at 0.92 to 0.94 from ``K = 5`` to ``30``, while the elbow rule
      picks 10);
    * ``"elbow"``: :func:`elbow_rule` on the held-out errors, i.e. the smallest
      ``K`` after which the next candidate lowers the error by less than
      ``rel_tol`` of the error of the smallest candidate;
    * ``"relative_decrease"``: :func:`relative_decrease_rule` on the held-out
      errors, the stopping rule of the method's paper (Vollmer et al. 2012,
      Sec. 4): the smallest ``K`` after which each further primitive lowers
      the error by less than ``relative_decrease_tol`` of the error so far.

    When the chosen ``K`` is the smallest (above 1) or the largest candidate, a
    :class:`GridEdgeWarning` suggests widening the grid.

    Every fit gets its own seed, drawn from ``random_state``; the seeds of a
    split are the same for every ``K``, so the candidates differ only in ``K``.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps)
        Trajectories (or a list of ``(n_channels, T_i)`` arrays).
    n_components_list : sequence of int
        Candidate numbers of primitives, at least two, all distinct.
    y : array-like of shape (n_samples,), default=None
        Labels, passed to the estimator's ``fit`` (a pipeline with an aligner
        needs them) and to ``cv`` (stratified splitters use them).
    estimator : ShiftSemiNMF or Pipeline, default=None
        Template whose parameters other than ``n_components`` and
        ``random_state`` are used; a pipeline is fitted whole and its
        ShiftSemiNMF step varied. None means ``ShiftSemiNMF()``.
    criterion : {"stability", "elbow", "relative_decrease"}, default="stability"
        Rule that marks the chosen row.
    cv : int or cross-validation splitter, default=5
        An int means that many shuffled folds (:class:`~sklearn.model_selection.KFold`
        seeded from ``random_state``: recordings are often sorted by class).
        Stability needs at least 2 splits.
    n_init : int, default=1
        Restarts per fit; the one with the lowest final training objective is
        kept. A fit stuck in a poor local optimum looks unstable and makes the
        next ``K`` look like a large gain, so restarts make both rules more
        reliable: on 9 synthetic data sets with 3 to 5 true primitives (60
        trajectories, 5 folds), ``n_init=3`` put both rules within 1 of the true
        ``K`` every time (8 of 9 exactly), where with ``n_init=1`` the stability
        rule was within 1 in 6 of 9.
    rel_tol : float, default=0.05
        Tolerance of the elbow rule.
    relative_decrease_tol : float, default=0.01
        Tolerance of the relative decrease rule, per added primitive.
    stability_tol : float, default=0.02
        Tolerance of the stability rule.
    n_jobs : int, default=None
        Fits run in parallel through joblib (None means 1, -1 all cores; a
        ``joblib.parallel_backend`` context, e.g. Dask, is honoured). Leave the
        estimator's own ``n_jobs`` at None so workers use one thread each.
        Whatever the workers, the warnings of the fits are given once each
        when the search ends, with the number of fits that gave them.
    random_state : int, RandomState instance or None, default=None
        Seeds the folds and the fits; an int gives the same table every time.
    verbose : int, default=0
        Print a line per finished fit (0: silent). The same lines go to the
        ``shiftnmf.model_selection`` logger at level INFO in any case, e.g.
        shown by ``logging.basicConfig(level=logging.INFO)``.

    Returns
    -------
    results : pandas.DataFrame
        One row per candidate, sorted by ``K``, with the columns
        ``n_components``; ``mean_error`` and ``std_error``, the mean and
        standard deviation over splits of the held-out error per trajectory,
        :math:`\frac{1}{N}\sum_n \|V_n - R_n\|^2` (squared differences summed
        over channels and time steps, in squared units of ``X``); ``stability``
        and ``std_stability`` (similarity from 0 to 1, over pairs of splits);
        and ``chosen`` (bool, the row the ``criterion`` picks).
        ``results.attrs`` records ``criterion``, ``best_n_components`` and the
        choice of each rule, ``elbow``, ``relative_decrease`` and
        ``stability``.

    See Also
    --------
    elbow_rule : The elbow rule as a ``refit=`` callable for GridSearchCV.

    Examples
    --------
    >>> from shiftnmf import ShiftSemiNMF
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.model_selection import select_n_components
    >>> X = make_motion_primitives(n_samples=30, n_components=2,
    ...                            random_state=0).data
    >>> results = select_n_components(
    ...     X, [1, 2, 3], estimator=ShiftSemiNMF(atom_length=16), cv=3,
    ...     random_state=0)
    >>> results.columns.tolist()  # doctest: +NORMALIZE_WHITESPACE
    ['n_components', 'mean_error', 'std_error', 'stability', 'std_stability',
     'chosen']
    >>> results.attrs["best_n_components"]
    2
    """
    candidates = _check_candidates(n_components_list)
    estimator = ShiftSemiNMF() if estimator is None else estimator
    _find_shift_nmf(estimator)
    if _is_trajectory_list(X):
        X, _ = pad_trajectories(X)
    rng = check_random_state(random_state)
    splits = _splits(X, y, cv, rng)
    seeds = rng.randint(np.iinfo(np.int32).max, size=(len(splits), n_init))
    best, warned = _best_fits(
        estimator, X, y, candidates, splits, seeds, n_jobs, verbose
    )
    # stacklevel 3: past select_n_components and its parameter check.
    warn_once_each(warned, len(candidates) * seeds.size, "select_n_components", 3)
    results = _results_table(best, candidates, len(splits))
    stability = results["stability"].to_numpy()
    errors = results["mean_error"].to_numpy()
    choices = {
        "elbow": candidates[_elbow_choice(errors, rel_tol, "first")],
        "relative_decrease": candidates[
            _elbow_choice(errors, relative_decrease_tol, "per_primitive", candidates)
        ],
        "stability": candidates[
            int(np.flatnonzero(stability >= stability.max() - stability_tol)[-1])
        ],
    }
    results["chosen"] = results["n_components"] == choices[criterion]
    results.attrs.update(
        criterion=criterion, best_n_components=choices[criterion], **choices
    )
    _warn_at_edge(criterion.replace("_", " "), choices[criterion], candidates)
    return results


def _splits(X, y, cv, rng, *, stratified=False):
    """The ``(train, test)`` index pairs of ``cv``; an int means shuffled KFold
    (StratifiedKFold on ``y`` if ``stratified``)."""
    if isinstance(cv, Integral) and not isinstance(cv, bool):
        folds = StratifiedKFold if stratified else KFold
        cv = folds(cv, shuffle=True, random_state=rng.randint(np.iinfo(np.int32).max))
    splits = list(check_cv(cv, y).split(X, y))
    if len(splits) < 2:
        raise ValueError(f"cv must give at least 2 splits; got {len(splits)}.")
    return splits


def _check_candidates(n_components_list):
    """The candidate ``K`` sorted, after checking they are distinct positive ints."""
    try:
        candidates = [int(k) for k in n_components_list]
    except TypeError:
        raise TypeError(
            "n_components_list must be a sequence of int; got "
            f"{type(n_components_list).__name__}."
        ) from None
    if any(
        not isinstance(k, Integral) or isinstance(k, bool) or k < 1
        for k in n_components_list
    ):
        raise ValueError(
            f"n_components_list must hold positive integers; got {n_components_list!r}."
        )
    if len(candidates) < 2 or len(set(candidates)) != len(candidates):
        raise ValueError(
            "n_components_list must hold at least two distinct values; got "
            f"{n_components_list!r}."
        )
    return sorted(candidates)


def _best_fits(estimator, X, y, candidates, splits, seeds, n_jobs, verbose):
    """``{(K, split): (objective, held-out error, components)}``, best of the inits,
    and the fits' warnings counted (:mod:`._fit_warnings`).

    Every fit of every ``K``, split and initialisation runs as one joblib task.
    """
    n_init = seeds.shape[1]
    tasks = [
        (k, s, i) for k in candidates for s in range(len(splits)) for i in range(n_init)
    ]
    outputs = Parallel(n_jobs=n_jobs, return_as="generator")(
        delayed(recorded)(
            _fit_and_score,
            estimator,
            X,
            y,
            splits[s][0],
            splits[s][1],
            k,
            int(seeds[s, i]),
        )
        for k, s, i in tasks
    )
    best, warned = {}, {}
    for done, ((k, s, _), (output, records)) in enumerate(
        zip(tasks, outputs, strict=True), start=1
    ):
        objective, error, components = output
        count_into(warned, records)
        line = (
            f"fit {done}/{len(tasks)}: K={k}, split {s + 1}/{len(splits)}, "
            f"held-out error {error:.4g}"
        )
        _logger.info("select_n_components: %s", line)
        if verbose:
            print(f"[select_n_components] {line}", flush=True)
        if (k, s) not in best or objective < best[k, s][0]:
            best[k, s] = (objective, error, components)
    return best, warned


def _results_table(best, candidates, n_splits):
    """Mean and spread over splits of the error and stability of every ``K``."""
    rows = []
    for k in candidates:
        errors = [best[k, s][1] for s in range(n_splits)]
        stability, std_stability = _pairwise_stability(
            [best[k, s][2] for s in range(n_splits)]
        )
        rows.append((k, np.mean(errors), np.std(errors), stability, std_stability))
    return pd.DataFrame(
        rows,
        columns=[
            "n_components",
            "mean_error",
            "std_error",
            "stability",
            "std_stability",
        ],
    )
