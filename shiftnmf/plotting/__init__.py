"""Figures for shiftnmf results (needs matplotlib: ``pip install shiftnmf[plot]``).

matplotlib is imported only when a function draws, so ``import shiftnmf`` and
this package work without it.
"""

from ._model_selection import plot_model_selection
from ._primitives import (
    plot_activations,
    plot_primitive_match,
    plot_primitives,
    plot_reconstruction,
)
from ._timing import plot_alignment, plot_integrate_fire, plot_intensity
from ._trajectories import plot_generated_letters, plot_letter_grid, plot_trajectories

__all__ = [
    "plot_activations",
    "plot_alignment",
    "plot_generated_letters",
    "plot_integrate_fire",
    "plot_intensity",
    "plot_letter_grid",
    "plot_model_selection",
    "plot_primitive_match",
    "plot_primitives",
    "plot_reconstruction",
    "plot_trajectories",
]
