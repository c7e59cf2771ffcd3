"""
Aligning the timing of activations (Fig. 5)
===========================================

Letters of one class are made of the same primitives in the same order, but
each example starts at a slightly different time and is written a little
faster or slower. Averaged over a class, the activations therefore give a
blurred *intensity matrix* (how often primitive ``k`` fires at time ``t``).
:class:`~shiftnmf.ActivityAligner` gives every letter an offset and a stretch of
its time axis that best match its class's pattern, and recomputes the
intensity matrix and the *scaling matrix* (the mean amplitude of those events)
from the aligned codes (eq. 9).
"""

# %%
# The paper's model on all letters
# --------------------------------
# ``make_generator("paper")`` learns ``K = 20`` primitives from all 2858
# letters and aligns their codes as the paper's Sec. 3.2 does: one alignment,
# by gradient ascent from the identity on the unsmoothed intensity, then eq. 9
# on the aligned codes.
# ``SHIFTNMF_GALLERY_CACHE`` names a folder where the docs build keeps the
# fitted models (:func:`~shiftnmf.persistence.fit_or_load`: named by a hash
# of their parameters and data), so that the examples that share a
# model fit it once; unset, every example fits its own.
import os

import matplotlib.pyplot as plt
import numpy as np

from shiftnmf import make_generator
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.persistence import fit_or_load
from shiftnmf.plotting import plot_intensity

letters = fetch_character_trajectories(download_if_missing=False)
X, y = letters.data, letters.target
cache = os.environ.get("SHIFTNMF_GALLERY_CACHE")

paper = fit_or_load(make_generator("paper", random_state=0), X, y, cache=cache)
aligner = paper[1]
print(f"offsets from {aligner.offsets_.min():.1f} to {aligner.offsets_.max():.1f}")
print(
    f"stretches from {aligner.stretches_.min():.2f} to {aligner.stretches_.max():.2f}"
)

# %%
# Unaligned and aligned intensity, and the scaling matrix, for "a"
# ----------------------------------------------------------------
# As in the paper's figure: the ten primitives with the highest aligned
# intensity in "a", each matrix divided by its largest value (printed in the
# titles). After alignment, the events that most "a"s share pile up on the
# same time steps: the peaks are higher and narrower, the pattern the
# integrate-and-fire layer will reproduce. The scaling matrix gives the
# amplitude a generated event gets there.
c = list(aligner.classes_).index("a")
top = np.sort(np.argsort(aligner.aligned_intensity_[c].max(axis=1))[::-1][:10])


def plot_class(aligner, title):
    peak = aligner.aligned_intensity_[c, top].max()
    largest = aligner.aligned_scaling_[c, top].max()
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True, layout="constrained")
    for ax, matrix, scale, name in (
        (axes[0], aligner.intensity_, peak, "unaligned intensity"),
        (axes[1], aligner.aligned_intensity_, peak, "aligned intensity"),
        (axes[2], aligner.aligned_scaling_, largest, "aligned scaling"),
    ):
        plot_intensity(matrix[c, top] / scale, ax=ax, vmin=0, vmax=1, label=name)
        ax.set_yticks(range(len(top)), top)
        ax.set_title(f'{title}: {name} of "a" / {scale:.3g}')
    for ax in axes[:2]:
        ax.set_xlabel("")


plot_class(aligner, "paper")

# %%
# The library's default aligner
# -----------------------------
# ``ActivityAligner()`` (used by ``make_generator()``) searches a coarse grid
# of warps first, fits them to smoothed templates and repeats the alignment
# until the warps settle. Here it aligns the codes of the default lower layer
# (its own ``K = 20`` primitives), for the same ten primitive indices of the
# paper's model, which are different primitives.
default = fit_or_load(make_generator(random_state=0), X, y, cache=cache)
plot_class(default[1], "default")

# %%
# The same as numbers: the largest intensity of each class before and after
# the paper's alignment, and after the default one.
for c, letter in enumerate(aligner.classes_):
    before = aligner.intensity_[c].max()
    after = aligner.aligned_intensity_[c].max()
    other = default[1].aligned_intensity_[c].max()
    print(f"{letter}: peak intensity {before:.2f} -> {after:.2f} (default {other:.2f})")
plt.show()
