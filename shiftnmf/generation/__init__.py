"""The generation layer: samplers of new activation codes, and the pipelines that
turn them into movements."""

from ._block_sampler import BlockSampler
from ._generate import check_generative_pipeline, generate, make_generator
from ._integrate_fire_sampler import IntegrateFireSampler
from ._mode_sampler import WritingModeSampler
from ._residual_noise import ResidualNoise
from ._rhythm_sampler import RhythmSampler
from ._warnings import CopiesWarning

__all__ = [
    "BlockSampler",
    "CopiesWarning",
    "IntegrateFireSampler",
    "ResidualNoise",
    "RhythmSampler",
    "WritingModeSampler",
    "check_generative_pipeline",
    "generate",
    "make_generator",
]
