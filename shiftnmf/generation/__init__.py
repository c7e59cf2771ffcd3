"""The generation layer: samplers of new activation codes, and the pipelines that
turn them into movements."""

from ._generate import check_generative_pipeline, generate, make_generator
from ._integrate_fire_sampler import IntegrateFireSampler
from ._mode_sampler import WritingModeSampler

__all__ = [
    "IntegrateFireSampler",
    "WritingModeSampler",
    "check_generative_pipeline",
    "generate",
    "make_generator",
]
