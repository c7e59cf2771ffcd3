"""
New letters of every class (Fig. 8)
===================================

The whole model, fitted on all 20 classes: primitives
(:class:`~shiftnmf.ShiftSemiNMF`), the aligned timing of their activations per
class (:class:`~shiftnmf.ActivityAligner`) and the default generator, the
writing-mode sampler (:class:`~shiftnmf.WritingModeSampler`), and below it the
paper's integrate-and-fire model (``make_generator("paper")``) on the same
primitives. :func:`shiftnmf.generate` draws codes for the requested classes and
turns them into velocity trajectories; integrated, they are new letters.
"""

# %%
# Fit the pipeline
# ----------------
# ``K = 20`` primitives, learned from 15 letters of each class (300 of the
# 2858), so that the example runs quickly.
import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import train_test_split

from shiftnmf import ShiftSemiNMF, generate, make_generator
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.plotting import plot_letter_grid

letters = fetch_character_trajectories(download_if_missing=False)
X, _, y, _ = train_test_split(
    letters.data,
    letters.target,
    train_size=15 * 20,
    stratify=letters.target,
    random_state=0,
)
pipe = make_generator(
    primitives=ShiftSemiNMF(n_components=20, max_iter=300, random_state=0),
    random_state=0,
).fit(X, y)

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
# The top row (black) is a real example of each class from the training
# letters; below it, the generated ones. They vary from one draw to the next,
# in the timing and presence of events, as handwriting does.
ax = plot_letter_grid(generated, labels, reference=(X, y))
ax.set_title("default generator: real (top) and generated letters", pad=20)

# %%
# The paper's generator on the same primitives
# --------------------------------------------
# ``make_generator("paper")`` aligns as the paper's Sec. 3.2 describes and
# drives one integrate-and-fire neuron per primitive with the class-wide
# aligned intensity (eqs. 9-11). Its aligner and sampler are fitted on the
# codes of the primitives learned above, so both rows of figures share one
# lower layer. A class written in several ways (``u``, ``n``) gets one
# blurred intensity, and its letters suffer most.
paper = make_generator("paper", primitives=pipe[0], random_state=0)
with warnings.catch_warnings():
    # The paper aligns once; the aligner warns that more passes would move
    # the spikes further.
    warnings.simplefilter("ignore", ConvergenceWarning)
    paper[1:].fit(pipe[0].transform(X), y)
generated, labels = generate(
    paper, n_samples=5 * len(classes), y=np.repeat(classes, 5), random_state=0
)
ax = plot_letter_grid(generated, labels, reference=(X, y))
ax.set_title("paper's generator: real (top) and generated letters", pad=20)
