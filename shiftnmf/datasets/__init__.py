"""Data sets: synthetic trajectories with ground truth, and real recordings."""

from ._base import DataNotFoundError, DownloadError, trajectories_to_frame
from ._basic_motions import load_basic_motions
from ._character_trajectories import (
    character_trajectories_channels,
    character_trajectories_classes,
    fetch_character_trajectories,
    read_character_trajectories_mat,
)
from ._synthetic import (
    make_activation_timing,
    make_motion_primitives,
    make_rhythmic_motion,
)

__all__ = [
    "DataNotFoundError",
    "DownloadError",
    "character_trajectories_channels",
    "character_trajectories_classes",
    "fetch_character_trajectories",
    "load_basic_motions",
    "make_activation_timing",
    "make_motion_primitives",
    "make_rhythmic_motion",
    "read_character_trajectories_mat",
    "trajectories_to_frame",
]
