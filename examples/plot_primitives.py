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
# Fit on a subsample
# ------------------
# To keep this example to under a minute, we fit on 15 letters of each class
# (300 of the 2858); the fit stops when an iteration lowers the objective by
# less than ``tol = 1e-4`` of its value (about 150 iterations here), and
# ``max_iter`` caps it.
import numpy as np
from sklearn.model_selection import train_test_split

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.plotting import plot_primitives

letters = fetch_character_trajectories(download_if_missing=False)
X, _, y, _ = train_test_split(
    letters.data,
    letters.target,
    train_size=15 * 20,
    stratify=letters.target,
    random_state=0,
)
model = ShiftSemiNMF(n_components=20, max_iter=300, random_state=0).fit(X)
start, end = model.objective_[[0, -1]] / len(X)
print(f"objective per letter: {start:.1f} at the start, {end:.1f} at the end")
print(f"{model.n_iter_} iterations")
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
