"""Figures for shiftnmf results (needs matplotlib: ``pip install shiftnmf[plot]``).

matplotlib is imported only when a function draws, so ``import shiftnmf`` and
this package work without it.
"""

from ._model_selection import plot_model_selection

__all__ = ["plot_model_selection"]
