"""
New letters of every class (Fig. 8)
===================================

The whole model, fitted on all 20 classes: primitives
(:class:`~shiftnmf.ShiftSemiNMF`), the aligned timing of their activations per
class (:class:`~shiftnmf.ActivityAligner`) and a sampler of new activations.
First the library's default generator, the writing-mode sampler
(:class:`~shiftnmf.WritingModeSampler`), then the paper's model
(``make_generator("paper")``, eqs. 1-11). :func:`shiftnmf.generate` draws codes
for the requested classes and turns them into velocity trajectories;
integrated, they are new letters.
"""

# %%
# Fit the pipelines
# -----------------
# Both learn ``K = 20`` primitives from all 2858 letters.
# ``SHIFTNMF_GALLERY_CACHE`` names a folder where the docs build keeps the
# fitted models (:func:`~shiftnmf.persistence.fit_or_load`: named by a hash
# of their parameters and data), so that the examples that share a
# model fit it once; unset, every example fits its own.
import os

import numpy as np

from shiftnmf import generate, make_generator
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.persistence import fit_or_load
from shiftnmf.plotting import plot_letter_grid

letters = fetch_character_trajectories(download_if_missing=False)
X, y = letters.data, letters.target
cache = os.environ.get("SHIFTNMF_GALLERY_CACHE")

pipe = fit_or_load(make_generator(random_state=0), X, y, cache=cache)

# %%
# Five new letters per class
# --------------------------
# One call generates them: ``y`` names the class of every letter to draw.
classes = pipe[-1].classes_
generated, labels = generate(
    pipe, n_samples=5 * len(classes), y=np.repeat(classes, 5), random_state=0
)
print(generated.shape)

# %%
# Beside a real letter
# --------------------
# The top row (black) is a real example of each class; below it, the generated
# ones. They vary from one draw to the next, in the timing and presence of
# events, as handwriting does.
ax = plot_letter_grid(generated, labels, reference=(X, y))
ax.set_title("default generator: real (top) and generated letters", pad=20)

# %%
# The paper's generator
# ---------------------
# ``make_generator("paper")`` learns its own primitives in the paper's
# configuration, aligns once as the paper's Sec. 3.2 describes and drives one
# integrate-and-fire neuron per primitive with the class-wide aligned
# intensity, its spikes scaled by the aligned scaling matrix (eqs. 9-11). A
# class written in several ways gets one blurred intensity, and its letters
# suffer most; a spike where no training letter had an event adds nothing,
# which leaves strokes out. :doc:`/paper` judges both generators.
paper = fit_or_load(make_generator("paper", random_state=0), X, y, cache=cache)
generated, labels = generate(
    paper, n_samples=5 * len(classes), y=np.repeat(classes, 5), random_state=0
)
ax = plot_letter_grid(generated, labels, reference=(X, y))
ax.set_title("paper's generator: real (top) and generated letters", pad=20)
