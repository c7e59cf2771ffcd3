"""
A letter rebuilt from coloured parts (Fig. 3)
=============================================

A letter's velocity profile is reconstructed as a sum of primitives, each
shifted to the onset of one of its activations and scaled by its amplitude.
Because the competition term keeps the activations sparse and spike-like, a
letter is described by a handful of events: which primitive, when, how strongly.
"""

# %%
# The paper's lower layer on all letters
# --------------------------------------
# As in the paper, ``K = 20`` primitives learned from all 2858 letters of the
# 20 classes: the lower layer of ``make_generator("paper")`` (eq. 1 without
# debiasing or re-seeding, primitives cut at the end of the padded array).
# ``SHIFTNMF_GALLERY_CACHE`` names a folder where the docs build keeps the
# fitted models (:func:`~shiftnmf.persistence.fit_or_load`: named by a hash
# of their parameters and data), so that the examples that share a
# model fit it once; unset, every example fits its own.
import copy
import os

import matplotlib.pyplot as plt
import numpy as np

from shiftnmf import ShiftSemiNMF, activations_to_events, make_generator
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.metrics import duration_ratio, end_point_error
from shiftnmf.persistence import fit_or_load
from shiftnmf.plotting import plot_reconstruction

letters = fetch_character_trajectories(download_if_missing=False)
X, y, lengths = letters.data, letters.target, letters.lengths
cache = os.environ.get("SHIFTNMF_GALLERY_CACHE")

paper = fit_or_load(make_generator("paper", random_state=0), X, y, cache=cache)
model = paper[0]

# %%
# The events of one letter
# ------------------------
# We take the first "a", cut off its padding, and encode it with the learned
# primitives (:meth:`~shiftnmf.ShiftSemiNMF.transform` minimises the same
# objective for this letter alone, from zero codes).
# :func:`~shiftnmf.activations_to_events` lists its non-zero activations as a
# table: a few events explain the whole letter.
i = np.flatnonzero(y == "a")[0]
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


def plot_letter(model, codes, title, sample=letter, name="a"):
    fig, (left, right) = plt.subplots(
        1, 2, figsize=(11, 4), width_ratios=(2, 1), layout="constrained"
    )
    plot_reconstruction(model, sample, codes=codes[0], space="velocity", ax=left)
    plot_reconstruction(model, sample, codes=codes[0], space="pen", ax=right)
    events = activations_to_events(codes)
    n_used = events["primitive"].nunique()
    left.set_title(f'{title}: a "{name}" from {len(events)} activations of {n_used}')
    right.set_title("in pen space")


plot_letter(model, codes, "paper")

# %%
# The library's default lower layer
# ---------------------------------
# ``ShiftSemiNMF(n_components=20)`` with its defaults keeps every primitive
# inside its letter and debiases
# the amplitudes of the events it finds (see :doc:`/paper`). Its competition
# kernel is narrow (8 steps against the paper's 64), so successive strokes do
# not compete: the letter takes about twice as many events, two or so per
# stroke, and its pen path, the slow parts included, follows the real one
# more closely.
default = fit_or_load(ShiftSemiNMF(n_components=20, random_state=0), X, cache=cache)
plot_letter(default, default.transform(letter[None]), "default")
plt.show()

# %%
# Pen velocities: the end point in the refit
# ------------------------------------------
# The debiasing refit sizes the events to the velocities alone, so small
# errors add up along the letter and the pen can end a little away from the
# real end. ``debias_end_weight`` also weighs the end point in that refit: the
# events stay those found above, only their amplitudes change. On all test
# letters 0.03 brings the median end-point error from 0.18 to 0.06 of the
# letter's size at the same recognition (see the user guide); it is off by
# default because for signals that are not velocities of a position, such as
# accelerations, their sum is no place to reach.
pen = copy.deepcopy(default).set_params(debias_end_weight=0.03)
plot_letter(pen, pen.transform(letter[None]), "default, debias_end_weight=0.03")
plt.show()

# %%
# Pen velocities: the pen path in the encoding
# --------------------------------------------
# A slow stroke, such as the end of many a 'v', carries little velocity
# energy: an event to draw it costs more in L1 than it saves in squared
# error, so the encoding may leave it out, and the refit cannot bring back
# an event that was never found. ``path_weight`` weighs the residual of the
# pen path itself in the encoding, so the events have to follow the drawing.
# Set on the fitted model, it changes the encoding alone; the primitives stay.
# Here the 'v' whose default reconstruction ends furthest from the real end
# point (in units of the letter's rms radius, over all the 'v's). Encoding
# the held-out test letters of a model fitted on the training ones, 1e-3
# brings the median end-point error from 0.18 to 0.09 of that radius, and the
# 'v's recognised by a time-resampled SVM from 86 to 88 % (at 3e-3: 0.07 and
# 95 %), at half an event more per letter; fitted with it, the primitives
# learn the slow strokes too (see the user guide).
vs = np.flatnonzero(y == "v")
rebuilt = default.inverse_transform(default.transform(X[vs]))
worst = vs[np.argmax(end_point_error(rebuilt, X[vs]))]
v = X[worst, :, : lengths[worst]]
plot_letter(default, default.transform(v[None]), "default", v, "v")
path = copy.deepcopy(default).set_params(path_weight=1e-3)
plot_letter(path, path.transform(v[None]), "default, path_weight=1e-3", v, "v")
plt.show()

# %%
# Pen velocities: a lower L1 weight where the pen is slow
# -------------------------------------------------------
# ``slow_speed`` keeps the data term of eq. 1 and lowers the L1 weight
# instead, where the letter moves slower than a fraction of its peak speed
# (here 30 %): a slow stroke is then worth an event. Set on the fitted model,
# it too changes the encoding alone. Here the 'v' whose default
# reconstruction stops moving soonest, against the real letter's moving
# duration (:func:`~shiftnmf.metrics.duration_ratio`): the default leaves
# out its slow ending, after step 70, and the lower weight gives it two small
# events, so that the pen keeps moving as long as the real one. On the held-out
# test letters it brings the 'v's recognised by the time-resampled judges
# from 86-88 % to 99 %, for 0.2 more events per letter, and leaves the end
# point's error as it is (see the user guide).
slow = copy.deepcopy(default).set_params(slow_speed=0.3)
shortest = vs[np.argmin(duration_ratio(rebuilt, X[vs]))]
hook = X[shortest, :, : lengths[shortest]]
plot_letter(default, default.transform(hook[None]), "default", hook, "v")
plot_letter(slow, slow.transform(hook[None]), "default, slow_speed=0.3", hook, "v")
plt.show()

# %%
# The end of a recording: primitives that run on past it
# ------------------------------------------------------
# The letters were cut out of the tablet's stream where the pen force fell
# below a threshold, while the pen was still moving: every one of them ends on
# about ten steps of constant velocity, then drops to zero. Kept inside the
# letter, the last primitives have to come to rest by its last step, and the
# reconstruction slows down too early. ``boundary="open_end"`` lets them run on
# past the letter's end and cuts them there, so the reconstruction keeps the
# real pen's speed to the end; :func:`~shiftnmf.metrics.discriminative_score_by_part`
# finds that the ends are where reconstructed letters are told from real ones,
# and on the held-out letters this lowers the end's score from 0.19 to 0.11 (see
# the user guide). Set on the fitted model, it changes the encoding alone. Here
# the 'a' whose default reconstruction is slowest over its last ten steps,
# against the real letter; it is encoded with its padding, so that what the
# primitives draw past its end can be shown too.
open_end = copy.deepcopy(default).set_params(boundary="open_end")
a_s = np.flatnonzero(y == "a")
rebuilt = default.inverse_transform(default.transform(X[a_s]))
deficit = [
    np.mean(np.hypot(*X[n, :2, lengths[n] - 10 : lengths[n]]))
    - np.mean(np.hypot(*R[:2, lengths[n] - 10 : lengths[n]]))
    for n, R in zip(a_s, rebuilt, strict=True)
]
slowest = a_s[np.argmax(deficit)]
padded = X[slowest][None]
end = lengths[slowest]
drawn = {
    "inside (default)": default.inverse_transform(default.transform(padded)),
    "open_end, past the end": open_end.inverse_transform(open_end.transform(padded)),
}
fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
steps = np.arange(end - 45, min(end + 20, padded.shape[2]))
ax.plot(steps, np.hypot(*padded[0][:2, steps]), "k", lw=2, label="real letter")
for (label, R), style in zip(drawn.items(), ("C0", "C1:"), strict=True):
    ax.plot(steps, np.hypot(*R[0][:2, steps]), style, label=label)
cut = drawn["open_end, past the end"][0][:2, steps] * (steps < end)
ax.plot(steps, np.hypot(*cut), "C1", label="open_end, cut at the end")
ax.axvline(end - 0.5, color="grey", lw=0.8)
ax.set_xlabel("step")
ax.set_ylabel("pen speed")
ax.set_title('the end of the "a": its speed, real and reconstructed')
ax.legend(fontsize=8)
plt.show()

# %%
# The default generator's lower layer
# ------------------------------------
# ``make_generator()`` fits its primitives with three of these options
# together: ``boundary="open_end"``, ``slow_speed=0.3`` and
# ``debias_end_weight=0.03``, each for a part of the letter that the
# defaults lose (its end, its slow strokes, its end point). Its generated
# letters then end as real ones do and keep their slow hooks (see the user
# guide, "Where the letters give themselves away"); ``generate`` cuts each
# one where its codes say the movement ends
# (:meth:`~shiftnmf.ShiftSemiNMF.movement_ends`).
