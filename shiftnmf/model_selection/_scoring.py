"""The held-out reconstruction score of a ShiftSemiNMF, alone or in a pipeline."""

from sklearn.pipeline import Pipeline

from ..primitives import ShiftSemiNMF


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
