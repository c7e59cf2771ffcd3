"""Data sets: synthetic trajectories with ground truth, and real recordings."""

from ._synthetic import make_motion_primitives

__all__ = [
    "make_motion_primitives",
]
