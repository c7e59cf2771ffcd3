"""Rules that choose K from a grid of errors, and the warning at its edges."""

import warnings
from numbers import Real

import numpy as np

from .._sklearn_compat import Number, StrOptions, validate_params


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
    ...                       refit=relative_decrease_rule(0.2),
    ...                       error_score="raise")
    >>> search.fit(X).best_params_
    {'n_components': 2}
    """
    return _ElbowRule(rel_tol, "per_primitive", score)
