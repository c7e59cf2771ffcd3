r"""Choosing the number of primitives and the penalty weights.

Reconstruction error keeps falling as ``n_components`` grows, so the best score
alone always picks the largest candidate. This module gives principled choices:

* :func:`reconstruction_scorer`: the held-out reconstruction score of a
  :class:`~shiftnmf.ShiftSemiNMF`, alone or inside a pipeline, usable as
  ``scoring=`` in :class:`~sklearn.model_selection.GridSearchCV`;
* :func:`elbow_rule`: grow ``K`` until the next candidate lowers the error
  by less than a given fraction of the first error, as a scree plot is read,
  usable as ``refit=``;
* :func:`relative_decrease_rule`: the stopping rule that Vollmer, Eggert and
  Gross suggest in Sec. 4 of the method's paper (stop once adding a primitive
  lowers the error by only a small fraction of the current error), usable as
  ``refit=``;
* :func:`select_n_components`: cross-validated error and the *stability* of the
  learned primitives across data splits and restarts, a held-out criterion that
  drops once ``K`` exceeds the number of primitives the data supports;
* :func:`select_penalties`: ``alpha`` (relative to :func:`alpha_max`, the
  weight at which all codes vanish), ``competition``, ``K`` and ``L`` chosen
  by held-out relative error at a target sparsity, with a
  :class:`PenaltyChoiceWarning` when the result is poor or dense;
* the stability rests on :func:`shiftnmf.metrics.primitive_similarity` and
  :func:`shiftnmf.metrics.match_primitives` (importable from here too).

Every rule warns with :class:`GridEdgeWarning` when it picks the smallest or
largest candidate, where the grid, not the data, may have made the choice.
"""

import logging
import warnings
from numbers import Integral, Real

import numpy as np
import pandas as pd
from joblib import Parallel, delayed
from sklearn.base import clone
from sklearn.model_selection import KFold, check_cv
from sklearn.pipeline import Pipeline
from sklearn.utils import check_random_state

from ._sklearn_compat import Number, StrOptions, _safe_indexing, validate_params
from ._validation import _is_trajectory_list, pad_trajectories

# primitive_similarity is re-exported: it was public here before shiftnmf.metrics.
from .metrics import match_primitives, primitive_similarity  # noqa: F401
from .primitives import ShiftSemiNMF, _alpha_max
from .primitives._convolution import reconstruct

# Progress of the searches, for logs, CI and notebooks (logging.INFO).
_logger = logging.getLogger(__name__)

__all__ = [
    "GridEdgeWarning",
    "PenaltyChoiceWarning",
    "alpha_max",
    "elbow_rule",
    "reconstruction_scorer",
    "relative_decrease_rule",
    "select_n_components",
    "select_penalties",
]


class GridEdgeWarning(UserWarning):
    """A rule chose the smallest or largest candidate ``K`` of the grid.

    At the largest candidate the rule did not find where adding primitives
    stops paying, so a larger ``K`` may be better still; at the smallest (above
    1), a smaller ``K`` may do as well. Widen the grid on that side and search
    again.
    """


def _warn_at_edge(rule, chosen, candidates):
    """Warn with GridEdgeWarning when ``chosen`` is an end of ``candidates``."""
    low, high = min(candidates), max(candidates)
    if chosen == high:
        step = high - sorted(candidates)[-2]
        warnings.warn(
            f"The {rule} rule chose n_components={chosen}, the largest candidate: "
            "it found no point where more primitives stop paying, so a larger K "
            f"may be better still. Add larger values to the grid (e.g. up to "
            f"{high + 2 * step}) and search again.",
            GridEdgeWarning,
            stacklevel=3,
        )
    elif chosen == low and low > 1:
        warnings.warn(
            f"The {rule} rule chose n_components={chosen}, the smallest candidate: "
            "fewer primitives may do as well. Add smaller values to the grid.",
            GridEdgeWarning,
            stacklevel=3,
        )


def _find_shift_nmf(estimator):
    """Return ``(before, model)``: the steps to apply to X first and the model.

    ``before`` is a list of fitted transformers (possibly nested pipelines
    flattened in order); ``model`` is the first :class:`ShiftSemiNMF` found.
    """
    if isinstance(estimator, ShiftSemiNMF):
        return [], estimator
    if isinstance(estimator, Pipeline):
        before = []
        for _, step in estimator.steps:
            if step is None or step == "passthrough":
                continue
            try:
                inner_before, model = _find_shift_nmf(step)
            except TypeError:
                before.append(step)
                continue
            return before + inner_before, model
    raise TypeError(
        "Expected a ShiftSemiNMF or a Pipeline with a ShiftSemiNMF step; got "
        f"{type(estimator).__name__}."
    )


def reconstruction_scorer(estimator, X, y=None):
    """Held-out reconstruction score of the ShiftSemiNMF in ``estimator``.

    For a bare :class:`~shiftnmf.ShiftSemiNMF` this is its
    :meth:`~shiftnmf.ShiftSemiNMF.score`. For a :class:`~sklearn.pipeline.Pipeline`,
    X is passed through the (fitted) steps before the ShiftSemiNMF step and
    scored by that step; the steps after it (aligner, sampler) do not take part,
    since they do not reconstruct X. It has the ``scorer(estimator, X, y)``
    signature that ``scoring=`` accepts, which :func:`~sklearn.metrics.make_scorer`
    cannot express because the score needs ``transform``.

    Parameters
    ----------
    estimator : ShiftSemiNMF or Pipeline
        A fitted ShiftSemiNMF, or a fitted pipeline with a ShiftSemiNMF step
        (possibly inside a nested pipeline).
    X : array-like of shape (n_samples, n_channels, n_timesteps)
        Trajectories to score.
    y : Ignored
        Not used, present for API consistency.

    Returns
    -------
    score : float
        ``-mean_n ||V_n - R_n||^2``: higher is better, 0 is perfect.

    Raises
    ------
    TypeError
        If ``estimator`` holds no ShiftSemiNMF.

    Examples
    --------
    >>> from sklearn.model_selection import GridSearchCV
    >>> from shiftnmf import ShiftSemiNMF
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.model_selection import reconstruction_scorer
    >>> X = make_motion_primitives(n_samples=30, n_components=2,
    ...                            random_state=0).data
    >>> search = GridSearchCV(ShiftSemiNMF(atom_length=16, random_state=0),
    ...                       {"n_components": [1, 2]}, cv=3,
    ...                       scoring=reconstruction_scorer, error_score="raise")
    >>> search.fit(X).best_params_
    {'n_components': 2}
    """
    before, model = _find_shift_nmf(estimator)
    for step in before:
        X = step.transform(X)
    return model.score(X)


def _elbow_choice(errors, rel_tol, relative_to, n_components=None):
    """Index (into the candidates sorted by K) that the elbow rule picks.

    ``relative_to="per_primitive"`` is the relative decrease rule: the
    decrease relative to the current error, divided by the number of
    primitives the step adds (``n_components`` gives them).
    """
    for i in range(len(errors) - 1):
        reference = errors[0] if relative_to == "first" else errors[i]
        if reference <= 0:
            return i
        decrease = (errors[i] - errors[i + 1]) / reference
        if relative_to == "per_primitive":
            decrease /= n_components[i + 1] - n_components[i]
        if decrease < rel_tol:
            return i
    return len(errors) - 1


_REL_TOL = Number(Real, 0, np.inf, closed="left")


class _ElbowRule:
    """The callable :func:`elbow_rule` returns (a class, so searches pickle)."""

    def __init__(self, rel_tol, relative_to, score):
        self.rel_tol = rel_tol
        self.relative_to = relative_to
        self.score = score

    def __repr__(self):
        if self.relative_to == "per_primitive":
            return (
                f"relative_decrease_rule(rel_tol={self.rel_tol!r}, "
                f"score={self.score!r})"
            )
        return (
            f"elbow_rule(rel_tol={self.rel_tol!r}, "
            f"relative_to={self.relative_to!r}, score={self.score!r})"
        )

    def __call__(self, cv_results):
        keys = [
            key
            for key in cv_results
            if key.startswith("param_") and key.endswith("n_components")
        ]
        if len(keys) != 1:
            raise ValueError(
                "elbow_rule needs exactly one searched parameter whose name ends "
                f"in 'n_components'; found {keys or 'none'}."
            )
        score_key = f"mean_test_{self.score}"
        if score_key not in cv_results:
            available = [k[10:] for k in cv_results if k.startswith("mean_test_")]
            raise ValueError(
                f"cv_results_ has no {score_key!r}; with several metrics pass "
                f"elbow_rule(score=name) with a name among {available}."
            )
        column = cv_results[keys[0]]
        if np.ma.is_masked(column):
            raise ValueError(
                f"{keys[0][6:]} must be set in every candidate of the search."
            )
        n_components = np.array([int(k) for k in column])
        scores = np.asarray(cv_results[score_key], dtype=float)
        valid = np.isfinite(scores)
        if not valid.any():
            raise ValueError("elbow_rule: every candidate has a NaN score.")
        if np.any(scores[valid] > 0):
            raise ValueError(
                "elbow_rule needs a score that is a negated error (<= 0), such as "
                "reconstruction_scorer or ShiftSemiNMF.score; got positive scores."
            )
        # Several candidates per K (other parameters, restarts): each K counts
        # with its best one.
        candidates = np.unique(n_components[valid])
        best = [
            np.flatnonzero(valid & (n_components == k))[
                np.argmax(scores[valid & (n_components == k)])
            ]
            for k in candidates
        ]
        errors = -scores[best]
        choice = _elbow_choice(errors, self.rel_tol, self.relative_to, candidates)
        rule = "relative decrease" if self.relative_to == "per_primitive" else "elbow"
        _warn_at_edge(rule, int(candidates[choice]), candidates.tolist())
        return int(best[choice])


@validate_params(
    {
        "rel_tol": [_REL_TOL],
        "relative_to": [StrOptions({"first", "previous"})],
        "score": [str],
    },
    prefer_skip_nested_validation=True,
)
def elbow_rule(rel_tol=0.05, *, relative_to="first", score="score"):
    r"""A ``refit=`` rule for searches over ``n_components``: stop growing ``K``.

    The candidates of the search are sorted by their number of primitives
    :math:`K_1 < K_2 < \dots < K_m` (the parameter whose name ends in
    ``n_components``, so ``"n_components"`` for a bare
    :class:`~shiftnmf.ShiftSemiNMF` and e.g. ``"shiftseminmf__n_components"``
    in a pipeline). With :math:`e_i = -\text{mean test score}` the
    cross-validated error of :math:`K_i`, the rule picks the smallest
    :math:`K_i` after which the next candidate lowers the error by less than
    ``rel_tol`` of a reference error :math:`e_\text{ref}`,

    .. math::

        \frac{e_i - e_{i+1}}{e_\text{ref}} < \text{rel\_tol},

    and the largest candidate if every step still pays, with a
    :class:`GridEdgeWarning` (as for the smallest candidate, above 1). An
    error that rises counts as a decrease below ``rel_tol``.

    * ``relative_to="first"``: :math:`e_\text{ref} = e_1`, the error of the
      smallest candidate. Starting the grid at ``K = 1``, this is nearly all of
      the data's energy, and the rule reads "stop when the next primitives
      explain less than ``rel_tol`` of the data", as a scree plot is read.
    * ``relative_to="previous"``: :math:`e_\text{ref} = e_i`, the current
      error. Once the true primitives are found the remaining error is small,
      and extra primitives that fit the last imprecisions of the learned ones
      still lower it by a large fraction: on synthetic data with a known
      number of primitives this variant over-shoots by 1 to 2 at
      ``rel_tol=0.05``, where ``"first"`` is within 1.

    The decrease is per step of the grid, not per primitive: with
    ``n_components=[5, 10, ...]`` 5 more primitives must earn ``rel_tol``.
    When several candidates share a ``K`` (other searched parameters, or
    ``random_state`` restarts, which make the curve less noisy) the best
    scoring one stands for that ``K`` and is the one refitted. Candidates with
    NaN scores (failed fits) are left out.

    Parameters
    ----------
    rel_tol : float, default=0.05
        Smallest relative decrease in error that justifies the next candidate.
    relative_to : {"first", "previous"}, default="first"
        Reference error of the relative decrease (see above).
    score : str, default="score"
        Name of the metric in ``cv_results_``: ``"score"`` for a single
        ``scoring``, the dict key for multi-metric scoring. The metric must be
        a negated error (``<= 0``), such as :func:`reconstruction_scorer`.

    Returns
    -------
    rule : callable
        ``rule(cv_results) -> best_index``, for ``GridSearchCV(refit=rule)``.
        It can be pickled along with the search.

    See Also
    --------
    relative_decrease_rule : The stopping rule of the method's paper.
    select_n_components : Cross-validated error and primitive stability per K.

    References
    ----------
    .. [1] C. Vollmer, J. P. Eggert and H.-M. Gross, "Modeling human motion
       trajectories by sparse activation of motion primitives learned from
       unpartitioned data", KI 2012: Advances in Artificial Intelligence,
       LNCS 7526, Springer, 2012. Sec. 4 and Fig. 7 read the number of
       primitives off the error against ``K``.

    Examples
    --------
    >>> from sklearn.model_selection import GridSearchCV
    >>> from shiftnmf import ShiftSemiNMF
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.model_selection import elbow_rule, reconstruction_scorer
    >>> X = make_motion_primitives(n_samples=30, n_components=2,
    ...                            random_state=0).data
    >>> search = GridSearchCV(ShiftSemiNMF(atom_length=16, random_state=0),
    ...                       {"n_components": [1, 2, 3]}, cv=3,
    ...                       scoring=reconstruction_scorer,
    ...                       refit=elbow_rule(0.05), error_score="raise")
    >>> search.fit(X).best_params_
    {'n_components': 2}
    """
    return _ElbowRule(rel_tol, relative_to, score)


@validate_params(
    {"rel_tol": [_REL_TOL], "score": [str]},
    prefer_skip_nested_validation=True,
)
def relative_decrease_rule(rel_tol=0.01, *, score="score"):
    r"""The paper's stopping rule, as a ``refit=`` rule for searches over ``K``.

    Vollmer, Eggert and Gross [1]_ (Sec. 4) choose the number of primitives by
    fitting with more and more of them and stopping once one more primitive
    lowers the error by only a small fraction of the error so far. With the
    candidates sorted by ``K`` and :math:`e_i` the cross-validated error of
    :math:`K_i` (as in :func:`elbow_rule`), this rule picks the smallest
    :math:`K_i` for which the next candidate's relative decrease, per
    primitive added, is below ``rel_tol``:

    .. math::

        \frac{e_i - e_{i+1}}{e_i \, (K_{i+1} - K_i)} < \text{rel\_tol}.

    Dividing by the number of added primitives makes the rule independent of
    the grid's step: ``[5, 10, 15]`` and ``range(5, 16)`` stop at the same
    place when the error falls smoothly. The largest candidate is picked if
    every step still pays, with a :class:`GridEdgeWarning` (as for the
    smallest candidate, above 1). It is ``elbow_rule(relative_to="previous")``
    per primitive. Relative to the error left, it keeps asking for primitives
    once the true ones are found and that error is small: on synthetic data
    with 3 and 4 known primitives (60 trajectories, 4 folds, noise 0.01) it
    picked 5 at ``rel_tol=0.01``, where :func:`elbow_rule` and the stability
    rule of :func:`select_n_components` picked the true ``K``.

    Parameters
    ----------
    rel_tol : float, default=0.01
        Smallest relative decrease of the error per added primitive that
        justifies the next candidate (0.01: each primitive must remove 1 % of
        the error left).
    score : str, default="score"
        Name of the metric in ``cv_results_``, as in :func:`elbow_rule`; it
        must be a negated error (``<= 0``).

    Returns
    -------
    rule : callable
        ``rule(cv_results) -> best_index``, for ``GridSearchCV(refit=rule)``.

    See Also
    --------
    elbow_rule : Decreases relative to the first candidate's error, per step.
    select_n_components : The same rule as ``criterion="relative_decrease"``.

    References
    ----------
    .. [1] C. Vollmer, J. P. Eggert and H.-M. Gross, "Modeling human motion
       trajectories by sparse activation of motion primitives learned from
       unpartitioned data", KI 2012: Advances in Artificial Intelligence,
       LNCS 7526, Springer, 2012.

    Examples
    --------
    >>> from sklearn.model_selection import GridSearchCV
    >>> from shiftnmf import ShiftSemiNMF
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.model_selection import (reconstruction_scorer,
    ...                                       relative_decrease_rule)
    >>> X = make_motion_primitives(n_samples=30, n_components=2,
    ...                            random_state=0).data
    >>> search = GridSearchCV(ShiftSemiNMF(atom_length=16, random_state=0),
    ...                       {"n_components": [1, 2, 3]}, cv=3,
    ...                       scoring=reconstruction_scorer,
    ...                       refit=relative_decrease_rule(0.05),
    ...                       error_score="raise")
    >>> search.fit(X).best_params_
    {'n_components': 2}
    """
    return _ElbowRule(rel_tol, "per_primitive", score)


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
    best = _best_fits(estimator, X, y, candidates, splits, seeds, n_jobs, verbose)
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


def _splits(X, y, cv, rng):
    """The ``(train, test)`` index pairs of ``cv``; an int means shuffled KFold."""
    if isinstance(cv, Integral) and not isinstance(cv, bool):
        cv = KFold(cv, shuffle=True, random_state=rng.randint(np.iinfo(np.int32).max))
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
    """``{(K, split): (objective, held-out error, components)}``, best of the inits.

    Every fit of every ``K``, split and initialisation runs as one joblib task.
    """
    n_init = seeds.shape[1]
    tasks = [
        (k, s, i) for k in candidates for s in range(len(splits)) for i in range(n_init)
    ]
    outputs = Parallel(n_jobs=n_jobs, return_as="generator")(
        delayed(_fit_and_score)(
            estimator, X, y, splits[s][0], splits[s][1], k, int(seeds[s, i])
        )
        for k, s, i in tasks
    )
    best = {}
    for done, ((k, s, _), (objective, error, components)) in enumerate(
        zip(tasks, outputs, strict=True), start=1
    ):
        line = (
            f"fit {done}/{len(tasks)}: K={k}, split {s + 1}/{len(splits)}, "
            f"held-out error {error:.4g}"
        )
        _logger.info("select_n_components: %s", line)
        if verbose:
            print(f"[select_n_components] {line}", flush=True)
        if (k, s) not in best or objective < best[k, s][0]:
            best[k, s] = (objective, error, components)
    return best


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
    X = _as_trajectories(X)
    if not isinstance(atom_length, Integral) or not 1 <= atom_length <= X.shape[2]:
        raise ValueError(
            f"atom_length must be an int from 1 to the series length "
            f"{X.shape[2]}; got {atom_length!r}."
        )
    return _alpha_max.alpha_max(X, atom_length)


def _as_trajectories(X):
    """``X`` as a float 3-D array (lists zero-padded, 2-D as one channel)."""
    if _is_trajectory_list(X):
        X, _ = pad_trajectories(X)
    X = np.asarray(X, dtype=float)
    if X.ndim == 2:
        X = X[:, None, :]
    if X.ndim != 3 or X.shape[0] == 0 or X.shape[2] == 0:
        raise ValueError(
            "X must be (n_samples, n_channels, n_timesteps), (n_samples, "
            f"n_timesteps) or a list of (n_channels, T_i) arrays; got shape {X.shape}."
        )
    if not np.isfinite(X).all():
        raise ValueError("X holds NaN or infinite values.")
    return X


def _penalty_fit(estimator, X, y, train, test, params):
    """Held-out ``(relative error, share of non-zero entries, events per series)``."""
    model = _fit_on(estimator, X, y, train, params)
    before, fitted = _find_shift_nmf(model)
    X_test = _safe_indexing(X, test)
    for step in before:
        X_test = step.transform(X_test)
    X_test = np.asarray(X_test, dtype=float)
    if X_test.ndim == 2:
        X_test = X_test[:, None, :]
    H = fitted.transform(X_test)
    residual = X_test - reconstruct(H, fitted.components_)
    error = float(np.sum(residual**2) / np.sum(X_test**2))
    nonzero = np.count_nonzero(H)
    return error, nonzero / H.size, nonzero / len(H)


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
    return [
        (int(k), int(L), float(a), float(c))
        for k in ks
        for L in ls
        for a in alphas
        for c in comps
    ]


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
    competition_list=(0.0, 0.07),
    max_share_nonzero=0.1,
    max_events_per_series=None,
    max_error=0.05,
    cv=3,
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

    A :class:`PenaltyChoiceWarning` is given when the chosen fit is sparse but
    poor (relative error above ``max_error``), or when no candidate is sparse
    enough (then the sparsest is chosen, by share of entries and then by
    events, and the warning says it is dense).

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
    competition_list : list of float, default=(0.0, 0.07)
        Candidate competition weights (absolute: they are scale-free).
    max_share_nonzero : float or None, default=0.1
        Largest mean share of non-zero code entries of a sparse enough fit.
    max_events_per_series : float or None, default=None
        Largest mean number of events per series of a sparse enough fit.
    max_error : float, default=0.05
        Held-out relative error above which the chosen fit is called poor.
    cv : int or cross-validation splitter, default=3
        An int means that many shuffled folds.
    n_jobs : int, default=None
        Fits run in parallel through joblib (None means 1).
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
        splits), ``share_nonzero``, ``events_per_series``, ``sparse_enough``
        and ``chosen``. ``results.attrs["best_params"]`` holds the chosen
        parameters to pass to ShiftSemiNMF (``n_components``, ``atom_length``,
        ``alpha``, ``competition``), and ``attrs["alpha_max"]`` the
        :func:`alpha_max` of every ``atom_length``.

    Raises
    ------
    ValueError
        If a candidate list is empty or holds values out of range, ``X`` is
        not trajectories (or all zeros), or ``cv`` gives fewer than 2 splits.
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
    ...     alpha_fractions=[0.02, 0.1], competition_list=[0.07],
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
    X_checked = _as_trajectories(X)
    if _is_trajectory_list(X):
        X = X_checked
    scales = {L: alpha_max(X_checked, L) for L in {c[1] for c in candidates}}
    if min(scales.values()) == 0:
        raise ValueError("X is all zeros: there is nothing to encode.")
    rng = check_random_state(random_state)
    splits = _splits(X, y, cv, rng)
    seeds = rng.randint(np.iinfo(np.int32).max, size=len(splits))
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
        delayed(_penalty_fit)(estimator, X, y, splits[s][0], splits[s][1], params(c, s))
        for c, s in tasks
    )
    measured = {}
    for done, ((c, s), output) in enumerate(zip(tasks, outputs, strict=True), 1):
        measured[c, s] = output
        line = (
            f"fit {done}/{len(tasks)}: K={c[0]}, L={c[1]}, alpha {c[2]:g} of "
            f"alpha_max, competition {c[3]:g}, split {s + 1}/{len(splits)}: "
            f"held-out relative error {output[0]:.3g}, {output[2]:.1f} events "
            "per series"
        )
        _logger.info("select_penalties: %s", line)
        if verbose:
            print(f"[select_penalties] {line}", flush=True)
    results = _penalty_table(candidates, measured, len(splits), scales)
    sparse = np.ones(len(results), dtype=bool)
    if max_share_nonzero is not None:
        sparse &= results["share_nonzero"].to_numpy() <= max_share_nonzero
    if max_events_per_series is not None:
        sparse &= results["events_per_series"].to_numpy() <= max_events_per_series
    results["sparse_enough"] = sparse
    if sparse.any():
        best = int(results["mean_error"].where(sparse, np.inf).to_numpy().argmin())
    else:
        best = int(
            np.lexsort((results["events_per_series"], results["share_nonzero"]))[0]
        )
    results["chosen"] = np.arange(len(results)) == best
    row = results.iloc[best]
    results.attrs.update(
        best_params={
            "n_components": int(row["n_components"]),
            "atom_length": int(row["atom_length"]),
            "alpha": float(row["alpha"]),
            "competition": float(row["competition"]),
        },
        alpha_max=scales,
    )
    _warn_penalties(
        row, sparse.any(), max_error, max_share_nonzero, max_events_per_series
    )
    return results


def _penalty_table(candidates, measured, n_splits, scales):
    rows = []
    for c in candidates:
        errors, shares, events = np.array([measured[c, s] for s in range(n_splits)]).T
        k, L, fraction, competition = c
        rows.append(
            (
                k,
                L,
                fraction,
                fraction * scales[L],
                competition,
                errors.mean(),
                errors.std(),
                shares.mean(),
                events.mean(),
            )
        )
    return pd.DataFrame(
        rows,
        columns=[
            "n_components",
            "atom_length",
            "alpha_fraction",
            "alpha",
            "competition",
            "mean_error",
            "std_error",
            "share_nonzero",
            "events_per_series",
        ],
    )


def _warn_penalties(row, any_sparse, max_error, max_share, max_events):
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
