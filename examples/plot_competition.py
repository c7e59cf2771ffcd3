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
# Both learn ``K = 10`` primitives from 20 letters of each of five classes (a
# small subsample, to keep the example short); only ``competition`` differs.
import matplotlib.pyplot as plt
import numpy as np
from sklearn.model_selection import train_test_split

from shiftnmf import ShiftSemiNMF, activations_to_events
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.plotting import plot_activations

letters = fetch_character_trajectories(classes=5, download_if_missing=False)
X, _, y, _ = train_test_split(
    letters.data,
    letters.target,
    train_size=20 * 5,
    stratify=letters.target,
    random_state=0,
)
codes = {}
for competition in (0.2, 0.0):
    model = ShiftSemiNMF(
        n_components=10, competition=competition, max_iter=300, random_state=0
    )
    codes[competition] = model.fit_transform(X)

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
