"""The generators of :func:`~shiftnmf.make_generator`, listed once.

Each entry names a generator: the sampler class at the end of its pipeline,
what builds its aligner and sampler, the types its fitted sampler holds (so
that :func:`~shiftnmf.persistence.load_model` can trust them in ``.skops``
files) and a line for help texts. :func:`~shiftnmf.make_generator`, the CLI's
``--generator`` and :data:`~shiftnmf.persistence.TRUSTED_TYPES` read this
registry; adding a generator is a sampler module and one entry here.
"""

from collections.abc import Callable
from typing import NamedTuple

from ..timing import ActivityAligner
from ._block_sampler import BlockSampler
from ._integrate_fire_sampler import IntegrateFireSampler
from ._mode_sampler import WritingModeSampler
from ._rhythm_sampler import RhythmSampler
from ._writing_modes import Slots


class Generator(NamedTuple):
    """One generator: its sampler, its layers and what loading it must trust."""

    #: The class of the pipeline's last step.
    sampler: type
    #: ``build(random_state) -> (aligner, sampler)``, both unfitted.
    build: Callable
    #: One line for ``--help`` and error messages.
    summary: str
    #: Types other than ``sampler`` that its fitted attributes hold and skops
    #: does not trust by itself.
    holds: tuple = ()
    #: ``primitives() -> dict``: the parameters of its default lower layer.
    primitives: Callable = lambda: {"n_components": 20}


#: The lower layer of ``"modes"``: primitives that may run past a letter's
#: end, slow strokes kept and the refit's end point weighed (User Guide,
#: writing modes: every class recognised 0.90 or more by the time judges).
MODES_PRIMITIVES = {
    "n_components": 20,
    "boundary": "open_end",
    "slow_speed": 0.3,
    "debias_end_weight": 0.03,
}

#: The :class:`WritingModeSampler` of ``"modes"``: the amplitudes' own
#: deviations at 0.3 of their spread, measured on that layer.
MODES_SAMPLER = {"amplitude_scale": 0.3}


def _modes(random_state):
    return ActivityAligner(), WritingModeSampler(
        random_state=random_state, **MODES_SAMPLER
    )


#: The :class:`WritingModeSampler` of ``"modes-left-out"``: spreads learnt
#: without each sample, at the shrinkage and amplitude spread measured for
#: Character Trajectories (User Guide, writing modes).
LEFT_OUT_SAMPLER = {
    "deviations": "leave_one_out",
    "pattern_shrinkage": 2.0,
    "amplitude_scale": 0.1,
}


def _modes_left_out(random_state):
    return ActivityAligner(), WritingModeSampler(
        random_state=random_state, **LEFT_OUT_SAMPLER
    )


def _paper(random_state):
    # The preset is documented beside make_generator, which imports this module.
    from ._generate import PAPER_ALIGNER, PAPER_SAMPLER

    return (
        ActivityAligner(**PAPER_ALIGNER),
        IntegrateFireSampler(random_state=random_state, **PAPER_SAMPLER),
    )


def _paper_primitives():
    from ._generate import PAPER_PRIMITIVES

    return dict(PAPER_PRIMITIVES)


# Every warp the identity: the series of a rhythmic class start at random
# phases, and aligning them would stretch their periods.
IDENTITY_ALIGNER = {
    "offset_bounds": (0.0, 0.0),
    "stretch_bounds": (1.0, 1.0),
    "grid_size": (1, 1),
    "max_warp_iter": 0,
    "max_iter": 1,
}


def _rhythm(random_state):
    return (
        ActivityAligner(**IDENTITY_ALIGNER),
        RhythmSampler(random_state=random_state),
    )


def _blocks(random_state):
    return (
        ActivityAligner(**IDENTITY_ALIGNER),
        BlockSampler(random_state=random_state),
    )


# The local block bootstrap's neighbourhood of "blocks-local", measured in the
# User Guide: a quarter of a block.
LOCAL_NEIGHBORHOOD = 0.25


def _blocks_local(random_state):
    return (
        ActivityAligner(**IDENTITY_ALIGNER),
        BlockSampler(neighborhood=LOCAL_NEIGHBORHOOD, random_state=random_state),
    )


def _blocks_matched(random_state):
    return (
        ActivityAligner(**IDENTITY_ALIGNER),
        BlockSampler(source="matched", random_state=random_state),
    )


def _neighborhoods(random_state):
    return ActivityAligner(), IntegrateFireSampler(random_state=random_state)


#: The generators by name; the first is the default.
GENERATORS = {
    "modes": Generator(
        WritingModeSampler,
        _modes,
        "the writing-mode sampler, on a lower layer for pen, hand or "
        "end-effector velocities",
        holds=(Slots,),
        primitives=lambda: dict(MODES_PRIMITIVES),
    ),
    "modes-left-out": Generator(
        WritingModeSampler,
        _modes_left_out,
        "the writing-mode sampler with spreads learnt without each sample "
        "(fewer near-copies of the training samples)",
        holds=(Slots,),
    ),
    "paper": Generator(
        IntegrateFireSampler,
        _paper,
        "the paper's integrate-and-fire model",
        primitives=_paper_primitives,
    ),
    "neighborhoods": Generator(
        IntegrateFireSampler,
        _neighborhoods,
        "integrate-and-fire driven by neighborhoods",
    ),
    "rhythm": Generator(
        RhythmSampler,
        _rhythm,
        "cycles of rhythmic classes from a random phase",
        holds=(WritingModeSampler, Slots),
    ),
    "blocks": Generator(
        BlockSampler,
        _blocks,
        "ongoing activities as mosaics of blocks of the training codes",
    ),
    "blocks-local": Generator(
        BlockSampler,
        _blocks_local,
        "the same, each block copied from within a quarter of a block of its "
        "own steps (recordings locked in time: fewer replays of the training "
        "series, some energy lost at the joins)",
    ),
    "blocks-matched": Generator(
        BlockSampler,
        _blocks_matched,
        "the same, each block joined where the codes before it match (rhythmic "
        "recordings cut at random phases, such as gait)",
    ),
}

DEFAULT_GENERATOR = next(iter(GENERATORS))

#: Former names, still accepted by :func:`~shiftnmf.make_generator` with a
#: ``FutureWarning``.
RENAMED = {"neighbourhoods": "neighborhoods"}


def type_name(cls):
    """The dotted name skops lists a class by."""
    return f"{cls.__module__}.{cls.__qualname__}"


def generator_types():
    """Every sampler class and type they hold, by name, each once and sorted."""
    types = set()
    for entry in GENERATORS.values():
        types.update(type_name(cls) for cls in (entry.sampler, *entry.holds))
    return tuple(sorted(types))


def sampler_names():
    """``"WritingModeSampler or IntegrateFireSampler"``, for messages."""
    names = list(dict.fromkeys(entry.sampler.__name__ for entry in GENERATORS.values()))
    return " or ".join(names)
