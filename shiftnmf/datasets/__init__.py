"""Data sets: synthetic trajectories with ground truth, and real recordings."""

from ._character_trajectories import fetch_character_trajectories
from ._synthetic import make_motion_primitives

__all__ = [
    "fetch_character_trajectories",
    "make_motion_primitives",
]
