"""One call from a fitted pipeline to new trajectories of a chosen class."""

import inspect
import warnings
from numbers import Integral

import numpy as np
from sklearn.exceptions import NotFittedError
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.utils.validation import check_is_fitted

from .._sklearn_compat import StrOptions, validate_params
from ..primitives import ShiftSemiNMF
from ..primitives._convolution import cut_at_ends
from ._registry import DEFAULT_GENERATOR, GENERATORS, RENAMED, sampler_names
from ._residual_noise import ResidualNoise

__all__ = ["generate", "make_generator"]

# The paper's model (Sec. 3): the lower layer without re-seeding or
# debiasing, primitives cut at the padded array's end (eq. 2 over t' < T), the
# fit's own codes handed on; one alignment by plain gradient ascent from the
# identity on the unsmoothed intensity, eq. 9 once on the codes it aligned; I&F
# neurons driven by the class's aligned intensity with one threshold per step,
# spikes scaled by the aligned scaling matrix itself (eq. 11). The values the
# paper leaves open (leak, threshold, refractory time) were chosen by a sweep
# of benchmarks/bench_paper.py; see doc/paper.rst.
PAPER_PRIMITIVES = {
    "n_components": 20,
    "competition": 0.07,
    "competition_width": None,
    "debias": False,
    "boundary": "cut",
    "reseed": False,
    "fit_transform_codes": "fit",
}
PAPER_ALIGNER = {
    "grid_size": (1, 1),
    "max_iter": 1,
    "template_smoothing": 0.0,
    "fit_transform_codes": "fit",
}
PAPER_SAMPLER = {
    "n_neighbors": None,
    "threshold_sharing": "shared",
    "leak": 0.05,
    "threshold_mean": 0.35,
    "threshold_std": 0.05,
    "refractory": 8,
    "amplitude_smoothing": 0.0,
    "amplitude_fallback": False,
}


@validate_params(
    {
        "generator": [
            StrOptions(set(GENERATORS) | set(RENAMED), deprecated=set(RENAMED))
        ],
        "primitives": [ShiftSemiNMF, None],
        "random_state": ["random_state"],
    },
    prefer_skip_nested_validation=True,
)
def make_generator(generator=DEFAULT_GENERATOR, *, primitives=None, random_state=None):
    """A generative pipeline: primitives, alignment and a sampler of events.

    Parameters
    ----------
    generator : {"modes", "modes-left-out", "paper", "neighborhoods", \
            "rhythm", "blocks", "blocks-local", "blocks-matched"}, \
            default="modes"
        The timing and generation layers. ``"modes"``: an
        :class:`ActivityAligner` and a :class:`WritingModeSampler` whose
        amplitudes deviate at 0.3 of their spread (``amplitude_scale=0.3``),
        the default. ``"modes-left-out"``: the same with the sampler's spreads
        learnt from every sample's deviations from its centre computed
        without it (``deviations="leave_one_out"``, ``pattern_shrinkage=2``,
        ``amplitude_scale=0.1``): on Character Trajectories far fewer
        near-copies of the training letters, on other movements less faithful
        so far (User Guide). ``"paper"``: the model of the method's paper,
        an :class:`ActivityAligner` configured as its Sec. 3.2 describes and an
        :class:`IntegrateFireSampler` driven by each class's aligned intensity
        (eq. 9-11), and by default its lower layer too. ``"neighborhoods"``:
        the default aligner and :class:`IntegrateFireSampler` with its
        defaults (``"neighbourhoods"``, its former spelling, is deprecated).
        ``"rhythm"``: for rhythmic movements, an
        :class:`ActivityAligner` whose warps are all the identity and a
        :class:`RhythmSampler`, which lays each periodic class's cycles from a
        random phase (and generates the other classes as ``"modes"`` does, on
        unaligned codes). ``"blocks"``: for ongoing activities (standing,
        running), the same identity aligner and a :class:`BlockSampler`,
        which splices blocks of the training codes of a class at the steps
        they fill; ``"blocks-local"``: the same with every block copied
        from within a quarter of a block of its own steps
        (``neighborhood=0.25``, the local block bootstrap), which replays
        recordings locked in time less closely at the cost of some of their
        energy (User Guide); ``"blocks-matched"``: the same with every block
        joined where the codes before it match (``source="matched"``), for
        rhythmic recordings cut at random phases, such as gait.
    primitives : ShiftSemiNMF or None, default=None
        The lower layer, used as given (not copied); None is
        ``ShiftSemiNMF(n_components=20, random_state=random_state)``. For
        ``"modes"`` it is the same with primitives that may run past a
        movement's end, a lower L1 weight on slow strokes and the end point
        weighed in the refit (``boundary="open_end"``, ``slow_speed=0.3``,
        ``debias_end_weight=0.03``), so that generated letters keep their
        slow hooks and end as real ones do. That layer is for velocities of
        a pen, hand or end effector, whose running sum is a position: for
        other recordings (accelerations, joint angles) pass your own, such
        as the one :func:`~shiftnmf.model_selection.select_penalties`
        chooses. For ``"paper"`` it is in the
        paper's configuration (no debiasing, ``boundary="cut"``, no
        re-seeding, ``fit_transform_codes="fit"``).
    random_state : int, RandomState instance or None, default=None
        Seed of the default lower layer and of the sampler.

    Returns
    -------
    pipeline : sklearn.pipeline.Pipeline
        Unfitted; fit it with ``fit(X, y)`` and draw with :func:`generate`.

    Examples
    --------
    >>> from shiftnmf import make_generator
    >>> pipe = make_generator("paper", random_state=0)
    >>> [type(step).__name__ for _, step in pipe.steps]
    ['ShiftSemiNMF', 'ActivityAligner', 'IntegrateFireSampler']
    >>> pipe[-1].threshold_sharing, pipe[-1].n_neighbors
    ('shared', None)
    >>> pipe[0].debias, pipe[0].reseed, pipe[0].fit_transform_codes
    (False, False, 'fit')
    """
    if generator in RENAMED:
        warnings.warn(
            f"generator {generator!r} was renamed {RENAMED[generator]!r} in 0.1 "
            "and will be removed in 0.3.",
            FutureWarning,
            stacklevel=2,
        )
        generator = RENAMED[generator]
    entry = GENERATORS[generator]
    if primitives is None:
        primitives = ShiftSemiNMF(random_state=random_state, **entry.primitives())
    aligner, sampler = entry.build(random_state)
    return make_pipeline(primitives, aligner, sampler)


def generate(pipeline, n_samples=1, *, y=None, noise=None, random_state=None):
    """Generate new trajectories from a fitted generative pipeline.

    Draws activation codes with the pipeline's final sampler (such as a
    :class:`WritingModeSampler` or an :class:`IntegrateFireSampler`) and maps
    them back through every step before
    it, in reverse (``pipeline[:-1].inverse_transform``): the aligner's
    identity map from the aligned frame and the primitives'
    convolution (:meth:`ShiftSemiNMF.inverse_transform`). Each trajectory
    is zero from the step its movement ends at on
    (:meth:`ShiftSemiNMF.movement_ends`): with ``boundary="open_end"``,
    where its last primitive was cut in the training samples it closed, and
    otherwise after its last primitive.

    Parameters
    ----------
    pipeline : :class:`~sklearn.pipeline.Pipeline`
        A fitted pipeline that ends in a sampler (see
        :func:`check_generative_pipeline`) and has a :class:`ShiftSemiNMF`
        among the steps before it, typically :func:`make_generator` fitted. Every step
        before the sampler must have an ``inverse_transform`` (or be
        ``"passthrough"``).
    n_samples : int, default=1
        Number of trajectories.
    y : label or array-like of shape (n_samples,), default=None
        Class to generate: one label for all, or one per trajectory. None draws
        the classes by their frequency in the training data.
    noise : ResidualNoise or None, default=None
        A fitted :class:`ResidualNoise` whose noise of each trajectory's class
        is added to it: what the primitives leave out of a recording (sensor
        noise, tremor). None adds nothing: the movement as the primitives
        give it.
    random_state : int, RandomState instance or None, default=None
        Seed of this draw (of the codes, and of the noise from a seed spawned
        from it); None uses the sampler's and the noise model's own
        ``random_state``. The same seed gives the same trajectories.

    Returns
    -------
    trajectories : ndarray of shape (n_samples, n_channels, n_timesteps)
        New trajectories, as long as the training codes (``(n_samples,
        n_timesteps)`` if the ShiftSemiNMF was fitted on 2-D input), zero
        after the movement's end; see
        :func:`velocity_to_position` for the pen path.
    labels : ndarray of shape (n_samples,)
        Class of each trajectory.

    Raises
    ------
    TypeError
        If ``pipeline`` is not a Pipeline, a step before the sampler has no
        ``inverse_transform``, or ``noise`` is not a ResidualNoise.
    ValueError
        If the pipeline does not end in a sampler or has no ShiftSemiNMF, for
        an unknown label or a bad ``n_samples``, or if ``noise`` has other
        channels or classes than the pipeline.
    sklearn.exceptions.NotFittedError
        If the pipeline is not fitted.

    See Also
    --------
    make_generator : The pipelines this function draws from.
    WritingModeSampler.sample : The codes alone, in the aligned frame.

    Examples
    --------
    >>> from shiftnmf import ShiftSemiNMF, generate, make_generator
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> data = make_motion_primitives(n_samples=30, n_classes=2, random_state=0)
    >>> lower = ShiftSemiNMF(n_components=4, atom_length=16, max_iter=20, tol=0,
    ...                      random_state=0)
    >>> pipe = make_generator(primitives=lower, random_state=0)
    >>> pipe = pipe.fit(data.data, data.target)
    >>> trajectories, labels = generate(pipe, 3, y=1, random_state=0)
    >>> trajectories.shape, labels.tolist()
    ((3, 2, 100), [1, 1, 1])
    """
    sampler = check_generative_pipeline(pipeline)
    if noise is not None and not isinstance(noise, ResidualNoise):
        raise TypeError(
            f"noise must be a fitted ResidualNoise or None; got {type(noise).__name__}."
        )
    codes, labels = sampler.sample(n_samples, y=y, random_state=random_state)
    trajectories = _decode(pipeline.steps[:-1], codes)
    if noise is not None:
        check_is_fitted(noise)
        missing = np.setdiff1d(labels, noise.classes_)
        if len(missing):
            raise ValueError(
                f"noise has no model of class(es) {missing[:10].tolist()}, which "
                "the pipeline generates: fit it on residuals of every class."
            )
        drawn, _ = noise.sample(
            n_samples,
            y=labels,
            n_timesteps=trajectories.shape[-1],
            random_state=_noise_seed(random_state),
        )
        if drawn.shape != trajectories.shape:
            raise ValueError(
                f"noise gives series of shape {drawn.shape[1:]}, the pipeline "
                f"{trajectories.shape[1:]}: fit the ResidualNoise on residuals of "
                "the pipeline's training data."
            )
        trajectories = trajectories + drawn
    return trajectories, labels


def _decode(steps, codes):
    """Trajectories of sampled ``codes`` through ``steps`` in reverse, each
    ended where its movement does (:meth:`ShiftSemiNMF.movement_ends`)."""
    nmf = max(i for i, (_, step) in enumerate(steps) if isinstance(step, ShiftSemiNMF))
    for _, step in reversed(steps[nmf + 1 :]):
        codes = _inverse(step, codes)
    lower = steps[nmf][1]
    ends = lower.movement_ends(codes)
    trajectories = cut_at_ends(lower.inverse_transform(codes), ends)
    for _, step in reversed(steps[:nmf]):
        trajectories = _inverse(step, trajectories)
    return trajectories


def _inverse(step, X):
    if step is None or (isinstance(step, str) and step == "passthrough"):
        return X
    return step.inverse_transform(X)


def _noise_seed(random_state):
    """The noise's seed for a draw seeded ``random_state``.

    A generator seeded alike to the sampler's would draw the same numbers,
    so an integer seed gives the noise a seed spawned from it; a RandomState
    goes on after the sampler's draws.
    """
    if isinstance(random_state, Integral) and not isinstance(random_state, bool):
        return int(
            np.random.SeedSequence(random_state).spawn(1)[0].generate_state(1)[0]
        )
    return random_state


def check_generative_pipeline(pipeline):
    """Check that ``pipeline`` can generate, and return its sampler.

    A generative pipeline is a fitted :class:`~sklearn.pipeline.Pipeline` whose
    last step is a sampler of codes (such as a :class:`WritingModeSampler` or
    an :class:`IntegrateFireSampler`: any estimator with ``fit(H, y)`` and
    ``sample(n_samples, y=..., random_state=...)``), with a
    :class:`ShiftSemiNMF` before it and an ``inverse_transform`` on every step
    between (what :func:`generate` needs to turn sampled codes into
    trajectories).

    Parameters
    ----------
    pipeline : object
        The candidate, e.g. a model loaded from a file.

    Returns
    -------
    sampler : estimator
        The pipeline's last step, e.g. a WritingModeSampler.

    Raises
    ------
    TypeError
        If ``pipeline`` is not a Pipeline, or a step before the sampler has no
        ``inverse_transform``.
    ValueError
        If the pipeline does not end in a sampler or has no ShiftSemiNMF.
    sklearn.exceptions.NotFittedError
        If the pipeline is not fitted.

    Examples
    --------
    >>> from shiftnmf import ShiftSemiNMF, check_generative_pipeline
    >>> check_generative_pipeline(ShiftSemiNMF())
    Traceback (most recent call last):
        ...
    TypeError: generate expects a fitted sklearn Pipeline such as ...
    """
    if not isinstance(pipeline, Pipeline):
        raise TypeError(
            "generate expects a fitted sklearn Pipeline such as make_generator() "
            "or make_pipeline(ShiftSemiNMF(), ActivityAligner(), "
            "WritingModeSampler()); got "
            f"{type(pipeline).__name__}."
        )
    names = [name for name, _ in pipeline.steps]
    sampler = pipeline.steps[-1][1]
    if not is_sampler(sampler):
        raise ValueError(
            "The pipeline's last step must be a sampler of codes, with fit(H, y) "
            f"and sample(n_samples, y=..., random_state=...), such as a "
            f"{sampler_names()}; got {names[-1]!r} ({type(sampler).__name__})."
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


def is_sampler(step):
    """Whether ``step`` keeps the samplers' contract, as :func:`generate` calls it.

    It must take ``fit(H, y)`` and ``sample(n_samples, y=..., random_state=...)``.
    """
    try:
        inspect.signature(step.fit).bind(None, None)
        inspect.signature(step.sample).bind(1, y=None, random_state=None)
    except (AttributeError, TypeError, ValueError):
        return False
    return True
