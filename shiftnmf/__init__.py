"""shiftnmf: motion primitives from unsegmented movement recordings.

Learn short primitives with a shift-invariant semi-NMF (:class:`ShiftSemiNMF`),
model the timing of their activations per class, and generate new movements.
"""

from ._event_table import activations_to_events, events_to_activations
from ._position import velocity_to_position
from ._validation import pad_trajectories, unpad_trajectories
from .generation import (
    BlockSampler,
    CopiesWarning,
    IntegrateFireSampler,
    ResidualNoise,
    RhythmSampler,
    WritingModeSampler,
    check_generative_pipeline,
    generate,
    make_generator,
)
from .primitives import ShiftSemiNMF
from .timing import ActivityAligner

__version__ = "0.1.0.dev0"

__all__ = [
    "ActivityAligner",
    "BlockSampler",
    "CopiesWarning",
    "IntegrateFireSampler",
    "ResidualNoise",
    "RhythmSampler",
    "ShiftSemiNMF",
    "WritingModeSampler",
    "activations_to_events",
    "check_generative_pipeline",
    "events_to_activations",
    "generate",
    "make_generator",
    "pad_trajectories",
    "unpad_trajectories",
    "velocity_to_position",
]
