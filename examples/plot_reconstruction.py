"""
A letter rebuilt from coloured parts (Fig. 3)
=============================================

A letter's velocity profile is reconstructed as a sum of primitives, each
shifted to the onset of one of its activations and scaled by its amplitude.
Because the competition term keeps the activations sparse and spike-like, a
letter is described by a handful of events: which primitive, when, how strongly.
"""

# %%
# Fit on five classes
# -------------------
# We learn ``K = 10`` primitives from 20 letters of each of the first five
# classes (a, b, c, d, e: ``classes=5``), which takes seconds.
import matplotlib.pyplot as plt
import numpy as np
from sklearn.model_selection import train_test_split

from shiftnmf import ShiftSemiNMF, activations_to_events
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.plotting import plot_reconstruction

letters = fetch_character_trajectories(classes=5, download_if_missing=False)
X, _, y, _, lengths, _ = train_test_split(
    letters.data,
    letters.target,
    letters.lengths,
    train_size=20 * 5,
    stratify=letters.target,
    random_state=0,
)
model = ShiftSemiNMF(n_components=10, max_iter=300, random_state=0).fit(X)

# %%
# The events of one letter
# ------------------------
# We take one "b", cut off its padding, and encode it with the learned
# primitives. :func:`~shiftnmf.activations_to_events` lists its non-zero
# activations as a table: a few events explain the whole letter.
i = np.flatnonzero(y == "b")[0]
letter = X[i, :, : lengths[i]]
codes = model.transform(letter[None])
events = activations_to_events(codes)
print(events)

# %%
# The parts, in velocity space and in pen space
# ---------------------------------------------
# Left: the x and y velocity of the letter (black), its reconstruction (grey,
# dashed) and the contribution of each primitive in its own colour; the
# vertical lines at the bottom are the activations, at their onsets and as tall
# as their amplitudes. Right: the reconstructed letter in pen space, each step
# coloured by the primitive that contributes most there, over the real letter
# (dashed); dots mark where an activation starts a primitive.
fig, (left, right) = plt.subplots(
    1, 2, figsize=(11, 4), width_ratios=(2, 1), layout="constrained"
)
plot_reconstruction(model, letter, codes=codes[0], space="velocity", ax=left)
plot_reconstruction(model, letter, codes=codes[0], space="pen", ax=right)
n_used = events["primitive"].nunique()
left.set_title(f'a "b" from {len(events)} activations of {n_used} primitives')
right.set_title("in pen space")
plt.show()
