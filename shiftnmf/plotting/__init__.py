"""Figures for shiftnmf results (needs matplotlib: ``pip install shiftnmf[plot]``).

matplotlib is imported only when a function draws, so ``import shiftnmf`` and
this package work without it.

What a function returns follows one rule, as in matplotlib and pandas: a
function that takes ``ax`` draws on those Axes (a new figure when ``ax`` is
None) and returns the Axes it drew on, one or an array (a tuple for the twin
axes of :func:`plot_model_selection`); a function without ``ax`` lays out a
figure of its own (:func:`plot_alignment`, :func:`plot_generated_letters`,
:func:`plot_primitive_match`) and returns the Figure. ``ax.figure`` gives the
Figure of the first kind, e.g. to save it.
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
