"""One call from a fitted pipeline to new trajectories of a chosen class."""

from sklearn.exceptions import NotFittedError
from sklearn.pipeline import Pipeline
from sklearn.utils.validation import check_is_fitted

from ._sampler import IntegrateFireSampler
from ._shift_semi_nmf import ShiftSemiNMF

__all__ = ["generate"]


def generate(pipeline, n_samples=1, *, y=None, random_state=None):
    """Generate new trajectories from a fitted generative pipeline.

    Draws activation codes with the pipeline's final
    :class:`IntegrateFireSampler` and maps them back through every step before
    it, in reverse (``pipeline[:-1].inverse_transform``): the aligner's
    identity map from the aligned frame and the primitives'
    convolution (:meth:`ShiftSemiNMF.inverse_transform`).

    Parameters
    ----------
    pipeline : :class:`~sklearn.pipeline.Pipeline`
        A fitted pipeline that ends in an :class:`IntegrateFireSampler` and has a
        :class:`ShiftSemiNMF` among the steps before it, typically
        ``make_pipeline(ShiftSemiNMF(), ActivityAligner(),
        IntegrateFireSampler())``. Every step before the sampler must have an
        ``inverse_transform`` (or be ``"passthrough"``).
    n_samples : int, default=1
        Number of trajectories.
    y : label or array-like of shape (n_samples,), default=None
        Class to generate: one label for all, or one per trajectory. None draws
        the classes by their frequency in the training data.
    random_state : int, RandomState instance or None, default=None
        Seed of this draw; None uses the sampler's own ``random_state``. The same
        seed gives the same trajectories.

    Returns
    -------
    trajectories : ndarray of shape (n_samples, n_channels, n_timesteps)
        New trajectories, as long as the training codes (``(n_samples,
        n_timesteps)`` if the ShiftSemiNMF was fitted on 2-D input). Velocity
        data trails off to zero after the last primitive; see
        :func:`velocity_to_position` for the pen path.
    labels : ndarray of shape (n_samples,)
        Class of each trajectory.

    Raises
    ------
    TypeError
        If ``pipeline`` is not a Pipeline, or a step before the sampler has no
        ``inverse_transform``.
    ValueError
        If the pipeline does not end in an IntegrateFireSampler or has no
        ShiftSemiNMF, or for an unknown label or a bad ``n_samples``.
    sklearn.exceptions.NotFittedError
        If the pipeline is not fitted.

    See Also
    --------
    IntegrateFireSampler.sample : The codes alone, in the aligned frame.

    Examples
    --------
    >>> from sklearn.pipeline import make_pipeline
    >>> from shiftnmf import (ActivityAligner, IntegrateFireSampler, ShiftSemiNMF,
    ...                       generate)
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> data = make_motion_primitives(n_samples=30, n_classes=2, random_state=0)
    >>> pipe = make_pipeline(
    ...     ShiftSemiNMF(n_components=4, atom_length=16, max_iter=20, tol=0,
    ...                  random_state=0),
    ...     ActivityAligner(),
    ...     IntegrateFireSampler(random_state=0),
    ... ).fit(data.data, data.target)
    >>> trajectories, labels = generate(pipe, 3, y=1, random_state=0)
    >>> trajectories.shape, labels.tolist()
    ((3, 2, 100), [1, 1, 1])
    """
    sampler = _check_generative_pipeline(pipeline)
    codes, labels = sampler.sample(n_samples, y=y, random_state=random_state)
    return pipeline[:-1].inverse_transform(codes), labels


def _check_generative_pipeline(pipeline):
    """The final sampler of ``pipeline``, after checking the pipeline can decode."""
    if not isinstance(pipeline, Pipeline):
        raise TypeError(
            "generate expects a fitted sklearn Pipeline such as make_pipeline("
            "ShiftSemiNMF(), ActivityAligner(), IntegrateFireSampler()); got "
            f"{type(pipeline).__name__}."
        )
    names = [name for name, _ in pipeline.steps]
    sampler = pipeline.steps[-1][1]
    if not isinstance(sampler, IntegrateFireSampler):
        raise ValueError(
            "The pipeline's last step must be an IntegrateFireSampler, which draws "
            f"the codes; got {names[-1]!r} ({type(sampler).__name__})."
        )
    if not any(isinstance(step, ShiftSemiNMF) for _, step in pipeline.steps[:-1]):
        raise ValueError(
            "The pipeline has no ShiftSemiNMF before its sampler, so sampled codes "
            f"cannot become trajectories; its steps are {names}."
        )
    for name, step in pipeline.steps[:-1]:
        passthrough = step is None or (isinstance(step, str) and step == "passthrough")
        if not passthrough and not hasattr(step, "inverse_transform"):
            raise TypeError(
                f"Step {name!r} ({type(step).__name__}) has no inverse_transform, so "
                "sampled codes cannot be mapped back through it."
            )
    try:
        check_is_fitted(pipeline)
    except NotFittedError as error:
        raise NotFittedError(
            "This pipeline is not fitted yet; call fit(X, y) on it before generate."
        ) from error
    return sampler
