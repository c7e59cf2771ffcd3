"""
Primitives from one unsegmented recording
=========================================

The method learns primitives from *unpartitioned* data: nobody has to mark
where one movement ends and the next begins. Here we join 300 letters end to
end into one recording of about three minutes at 200 Hz, learn the primitives
from it in one piece, and compare them with those learned from the same
letters cut apart.

``fit`` lays a long recording out as tiles with their own step sizes and
still minimises the objective of the whole recording, so where the tiles are
cut does not matter; ``transform`` encodes it in overlapping windows (see
:ref:`scaling`).
"""

# %%
# One recording
# -------------
# 15 letters of each class, each cut at its end and joined to the next.
import time

import matplotlib.pyplot as plt
import numpy as np
from sklearn.model_selection import train_test_split

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.metrics import match_primitives
from shiftnmf.plotting import plot_activations

letters = fetch_character_trajectories(download_if_missing=False)
X, _, lengths, _ = train_test_split(
    letters.data,
    letters.lengths,
    train_size=15 * 20,
    stratify=letters.target,
    random_state=0,
)
recording = np.concatenate([x[:, :n] for x, n in zip(X, lengths, strict=True)], axis=1)
ends = np.cumsum(lengths)  # where the letters end: the model is not told
print(f"recording of {recording.shape[1]} steps ({recording.shape[1] / 200:.0f} s)")

# %%
# Fit on the recording, and on the letters
# ----------------------------------------
# The same estimator, the same settings; the recording is one sample of shape
# ``(1, 2, n_steps)``. Its error is a little higher: where letters touch,
# their activations also compete across the boundary, which cut-apart letters
# never do.
fits = {}
for name, data in [("recording", recording[None]), ("letters", X)]:
    start = time.perf_counter()
    fits[name] = ShiftSemiNMF(random_state=0).fit(data)
    seconds = time.perf_counter() - start
    model = fits[name]
    error = model.reconstruction_err_**2 / np.sum(recording**2)
    print(
        f"{name:9}: {model.n_iter_} iterations in {seconds:.1f} s, "
        f"relative error {error:.3f}"
    )

# %%
# The same primitives
# -------------------
# Each primitive learned from the recording is paired with its closest
# partner learned from the letters (the similarity is the largest normalised
# cross-correlation over shifts, 1 for the same shape). The objective is not
# convex, so two fits never agree exactly; for scale, we also pair the
# letters' primitives with those of a second fit of the letters from another
# initialisation.
other = ShiftSemiNMF(random_state=1).fit(X)
for name, components in [
    ("recording", fits["recording"].components_),
    ("letters, seed 1", other.components_),
]:
    _, _, similarity = match_primitives(fits["letters"].components_, components)
    print(
        f"{name:16}: median similarity {np.median(similarity):.2f}, "
        f"{np.sum(similarity > 0.9)} of 20 pairs above 0.9"
    )

# %%
# A few seconds of the recording
# ------------------------------
# Top: the x velocity of 4 s of the recording (black) and its reconstruction
# from the primitives learned on it (orange, dashed); grey lines mark where the
# letters end, which the model was never told. Bottom: the activations, one
# row per primitive: a few isolated events per letter.
model = fits["recording"]
codes = model.transform(recording[None])
reconstruction = model.inverse_transform(codes)[0]
window = slice(2000, 2800)
steps = np.arange(window.stop - window.start)
fig, (top, bottom) = plt.subplots(
    2, 1, figsize=(10, 5), sharex=True, layout="constrained"
)
top.plot(steps, recording[0, window], color="black", lw=1, label="recording")
top.plot(steps, reconstruction[0, window], color="tab:orange", ls="--", label="model")
for end in ends[(ends > window.start) & (ends < window.stop)] - window.start:
    top.axvline(end, color="grey", lw=0.5)
    bottom.axvline(end, color="grey", lw=0.5)
top.set_ylabel("x velocity")
top.legend(loc="upper right")
plot_activations(codes[0][:, window], ax=bottom)
bottom.set_xlabel(f"time step (from {window.start})")
plt.show()
