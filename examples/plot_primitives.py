"""
Learned motion primitives (Figs. 2 and 7, right)
================================================

:class:`~shiftnmf.ShiftSemiNMF` explains every letter as a sum of ``K`` short
primitives, each placed at the times of its sparse, non-negative activations.
A primitive is a short velocity profile (here 32 steps, 160 ms); integrated, it
is a stroke that the pen makes, whatever letter it is part of.

Here we learn ``K = 20`` primitives from all 20 classes, as in the paper's
Fig. 7 (right).
"""

# %%
# The paper's lower layer on all letters
# --------------------------------------
# ``K = 20`` primitives learned from all 2858 letters, in the configuration of
# ``make_generator("paper")``. The fit stops when an iteration lowers the
# objective by less than ``tol = 1e-4`` of its value, and ``max_iter`` caps
# it.
# ``SHIFTNMF_GALLERY_CACHE`` names a folder where the docs build keeps the
# fitted models (:func:`~shiftnmf.persistence.fit_or_load`: named by a hash
# of their parameters and data), so that the examples that share a
# model fit it once; unset, every example fits its own.
import os

import numpy as np

from shiftnmf import make_generator
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.persistence import fit_or_load
from shiftnmf.plotting import plot_primitives

letters = fetch_character_trajectories(download_if_missing=False)
X, y = letters.data, letters.target
cache = os.environ.get("SHIFTNMF_GALLERY_CACHE")

model = fit_or_load(make_generator("paper", random_state=0), X, y, cache=cache)[0]
start, end = model.objective_[[0, -1]] / len(X)
print(f"objective per letter: {start:.1f} at the start, {end:.1f} at the end")
print(f"{model.n_iter_} iterations (max_iter={model.max_iter})")
relative_error = model.reconstruction_err_ / np.linalg.norm(X)
print(f"relative reconstruction error: {relative_error:.3f}")

# %%
# The primitives in velocity space
# --------------------------------
# Each panel is one primitive: its x velocity (solid) and y velocity (dashed)
# over its 32 lags. They are normalised jointly over channels and lags; their
# amplitude in a letter is carried by the activations.
axes = plot_primitives(model, space="velocity")

# %%
# The primitives in pen space
# ---------------------------
# Integrating the velocities shows the stroke each primitive draws (a dot marks
# its start): mostly simple arcs and straight sweeps in a few directions, the
# building blocks the letters are made of.
axes = plot_primitives(model, space="pen")
