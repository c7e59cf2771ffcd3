"""
Generating a letter with integrate-and-fire neurons (Fig. 6)
============================================================

To write a new letter of a class, :class:`~shiftnmf.IntegrateFireSampler` runs
one leaky integrate-and-fire neuron per primitive. This figure shows the
paper's configuration (``make_generator("paper")``): each neuron integrates its
row of the class's aligned, class-wide intensity matrix (eq. 10), with one
threshold drawn per step for all neurons; when its membrane potential
crosses a noisy threshold it fires, and the spike becomes an activation of its
primitive, scaled by the class's typical amplitude there. The primitives
placed at those spikes make the new letter.
"""

# %%
# The full model as a pipeline
# ----------------------------
# Primitives, alignment and sampler are fitted in one go on 30 letters of each
# of five classes (a subsample, to keep the example short).
import warnings

import matplotlib.pyplot as plt
import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import train_test_split

from shiftnmf import ShiftSemiNMF, make_generator
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.plotting import plot_integrate_fire, plot_trajectories

letters = fetch_character_trajectories(classes=5, download_if_missing=False)
X, _, y, _ = train_test_split(
    letters.data,
    letters.target,
    train_size=30 * 5,
    stratify=letters.target,
    random_state=0,
)
pipe = make_generator(
    "paper",
    primitives=ShiftSemiNMF(n_components=10, max_iter=300, random_state=0),
    random_state=0,
)
with warnings.catch_warnings():
    # The paper aligns once; the aligner warns that more passes would move
    # the spikes further.
    warnings.simplefilter("ignore", ConvergenceWarning)
    pipe.fit(X, y)

# %%
# One run of the neurons for an "a"
# ---------------------------------
# :meth:`~shiftnmf.IntegrateFireSampler.simulate` returns every stage: the
# drive (the class-wide aligned intensity of "a"), the membrane potentials with the
# threshold drawn at each step, and the spikes with their amplitudes.
simulation = pipe[-1].simulate(1, y="a", random_state=0)
axes = plot_integrate_fire(simulation)
print("spikes per primitive:", simulation.spikes[0].sum(axis=1))

# %%
# From spikes to a letter
# -----------------------
# The spikes are codes in the aligned time frame; the steps before the sampler
# map them back to velocities (the aligner's frame is the class's average time
# frame, and :meth:`~shiftnmf.ShiftSemiNMF.inverse_transform` places the
# primitives). Integrated, they draw the new letter, here beside a real one.
#
# Beside it, an "a" from the default generator, the writing-mode sampler
# (``make_generator()``), fitted on the same primitives: it draws the events
# of one way of writing the class instead of running neurons on the
# class-wide intensity.
generated = pipe[:-1].inverse_transform(simulation.codes)
default = make_generator(primitives=pipe[0], random_state=0)
default[1:].fit(pipe[0].transform(X), y)
default_codes, _ = default[-1].sample(1, y="a", random_state=0)
from_modes = default[:-1].inverse_transform(default_codes)
real = np.flatnonzero(y == "a")[:1]
fig, axes = plt.subplots(1, 3, figsize=(10, 3.5), layout="constrained")
plot_trajectories(X[real], ax=axes[0], color="black")
plot_trajectories(generated, ax=axes[1])
plot_trajectories(from_modes, ax=axes[2], color="tab:green")
axes[0].set_title('a real "a"')
axes[1].set_title("paper: from the spikes above")
axes[2].set_title("default: writing modes")
plt.show()
