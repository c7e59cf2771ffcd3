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
from the aligned codes.
"""

# %%
# Primitives, then alignment
# --------------------------
# We learn ``K = 10`` primitives from 30 letters of each of five classes (a
# subsample, to keep the example short), then align their codes per class.
import matplotlib.pyplot as plt
from sklearn.model_selection import train_test_split

from shiftnmf import ActivityAligner, ShiftSemiNMF
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.plotting import plot_intensity

letters = fetch_character_trajectories(classes=5, download_if_missing=False)
X, _, y, _ = train_test_split(
    letters.data,
    letters.target,
    train_size=30 * 5,
    stratify=letters.target,
    random_state=0,
)
codes = ShiftSemiNMF(n_components=10, max_iter=300, random_state=0).fit_transform(X)
aligner = ActivityAligner().fit(codes, y)

# %%
# Each letter moved and stretched
# -------------------------------
# The warps cover the whole range that the default bounds allow
# (``offset_bounds=(-10, 10)`` time steps, ``stretch_bounds=(0.8, 1.25)``).
print(f"offsets from {aligner.offsets_.min():.1f} to {aligner.offsets_.max():.1f}")
print(
    f"stretches from {aligner.stretches_.min():.2f} to {aligner.stretches_.max():.2f}"
)

# %%
# Unaligned and aligned intensity, and the scaling matrix, for "a"
# ----------------------------------------------------------------
# Both intensity matrices share one colour scale. After alignment, the events
# that most "a"s share pile up on the same time steps: the peaks are higher and
# narrower, the pattern the integrate-and-fire layer will reproduce. The
# scaling matrix gives the amplitude a generated event gets.
c = list(aligner.classes_).index("a")
vmax = aligner.aligned_intensity_[c].max()
fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True, layout="constrained")
plot_intensity(aligner.intensity_[c], ax=axes[0], vmax=vmax, label="intensity")
plot_intensity(aligner.aligned_intensity_[c], ax=axes[1], vmax=vmax, label="intensity")
plot_intensity(aligner.aligned_scaling_[c], ax=axes[2], label="amplitude")
axes[0].set_title('unaligned intensity of "a"')
axes[1].set_title('aligned intensity of "a"')
axes[2].set_title('aligned scaling matrix of "a"')
for ax in axes[:2]:
    ax.set_xlabel("")

# %%
# The same as numbers: the largest intensity of each class before and after.
for c, letter in enumerate(aligner.classes_):
    before = aligner.intensity_[c].max()
    after = aligner.aligned_intensity_[c].max()
    print(f"{letter}: peak intensity {before:.2f} -> {after:.2f}")
plt.show()
