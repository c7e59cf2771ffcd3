"""
Activations with and without competition (Fig. 4)
=================================================

Without a competition term, a shift-invariant factorisation smears its
activations: a primitive is switched on over a run of neighbouring time steps,
and several similar primitives share the work. The local competition penalty
of :class:`~shiftnmf.ShiftSemiNMF` (weight ``competition``, 0.2 by default)
makes activations that overlap in time and in primitive expensive, so each part
of a letter is claimed by one spike of one primitive.
"""

# %%
# Two models, one with and one without competition
# ------------------------------------------------
# Both learn ``K = 20`` primitives, as in the paper, from 10 letters of each of
# the 20 classes (a subsample, to keep the example short), in the paper's
# configuration of the lower layer (that of ``make_generator("paper")``); only
# ``competition`` differs: the default 0.2 (the paper gives no value for
# :math:`\lambda_h`) and 0. Without competition the codes are dense and each
# iteration costs more, so both fits run a fixed 150 iterations (``tol=0``)
# instead of running to convergence.
import matplotlib.pyplot as plt
import numpy as np
from sklearn.base import clone
from sklearn.model_selection import train_test_split

from shiftnmf import activations_to_events, make_generator
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.plotting import plot_activations

letters = fetch_character_trajectories(download_if_missing=False)
X, _, y, _ = train_test_split(
    letters.data,
    letters.target,
    train_size=10 * 20,
    stratify=letters.target,
    random_state=0,
)
lower = make_generator("paper", random_state=0)[0]
codes = {}
for competition in (lower.competition, 0.0):
    model = clone(lower).set_params(competition=competition, max_iter=150, tol=0)
    codes[competition] = model.fit_transform(X)
    print(f"competition = {competition}: {model.n_iter_} iterations")

# %%
# The codes of one letter
# -----------------------
# A raster of the activations of one "d": each stem is a non-zero activation,
# on its primitive's row, as tall as its amplitude relative to the largest.
# With competition the letter is a few isolated spikes; without it, runs of
# activity on several rows.
i = np.flatnonzero(y == "d")[0]
fig, axes = plt.subplots(2, 1, figsize=(7, 6), sharex=True, layout="constrained")
for ax, competition in zip(axes, codes, strict=True):
    plot_activations(codes[competition][i], ax=ax)
    ax.set_title(f"competition = {competition}")

# %%
# How many events per letter
# --------------------------
# The events table makes the difference a number: count the non-zero
# activations of every letter with pandas.
for competition, H in codes.items():
    per_letter = activations_to_events(H).groupby("sample").size()
    print(
        f"competition = {competition}: median {per_letter.median():.0f} events "
        f"per letter (from {per_letter.min()} to {per_letter.max()})"
    )
plt.show()
