"""
Letters in velocity space and in pen space (Fig. 1)
===================================================

Character Trajectories holds 2858 single-stroke letters of 20 classes, written
by one person on a tablet and recorded at 200 Hz as the velocity of the pen tip
(and the pen force, which the model does not use). The velocities were smoothed
and normalised, so each channel has a standard deviation of about 1: the scale
that :class:`~shiftnmf.ShiftSemiNMF`'s default penalties assume.

The model sees only the velocity profiles over time; integrating them gives the
path of the pen, where the letters are recognisable.
"""

# %%
# Load the data
# -------------
# ``data`` is ``(n_samples, n_channels, n_timesteps)``, zero-padded at the end
# to the longest letter; ``lengths`` holds each letter's true length.
import matplotlib.pyplot as plt
import numpy as np

from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.plotting import plot_trajectories

letters = fetch_character_trajectories(download_if_missing=False)
print(letters.data.shape, letters.channel_names)
print("classes:", " ".join(letters.target_names))
print("lengths from", letters.lengths.min(), "to", letters.lengths.max(), "steps")

# %%
# Three letters, two views
# ------------------------
# Left, the x and y velocity of three examples of "a" against time; right, the
# same letters integrated into pen space (a dot marks where the pen starts).
# The velocity profiles of one class share their shape, but stretch and shift
# in time from one example to the next.
a = np.flatnonzero(letters.target == "a")[:3]
fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
plot_trajectories(
    letters.data[a], letters.lengths[a], space="velocity", ax=left, alpha=0.8
)
plot_trajectories(letters.data[a], letters.lengths[a], space="pen", ax=right)
left.set_title('three "a": velocity over time')
right.set_title("the same letters in pen space")

# %%
# One example of every class
# --------------------------
fig, axes = plt.subplots(2, 10, figsize=(12, 3), layout="constrained")
for ax, letter in zip(axes.ravel(), letters.target_names, strict=True):
    i = np.flatnonzero(letters.target == letter)[0]
    plot_trajectories(letters.data[i : i + 1], letters.lengths[i : i + 1], ax=ax)
    ax.set_title(letter)
    ax.set_axis_off()
plt.show()
