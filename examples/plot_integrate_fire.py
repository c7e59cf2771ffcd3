"""
Generating a letter with integrate-and-fire neurons (Fig. 6)
============================================================

To write a new letter of a class, :class:`~shiftnmf.IntegrateFireSampler` runs
one leaky integrate-and-fire neuron per primitive. This figure shows the
paper's model (``make_generator("paper")``, ``K = 20`` primitives learned from
all 20 classes): each neuron integrates its row of the class's aligned
intensity matrix :math:`\\hat I` (eq. 10), with one threshold drawn per step
for all neurons; when its load crosses the noisy threshold it fires, and the
spike becomes an activation of its primitive scaled by the aligned scaling
matrix :math:`\\hat S` at that step (eq. 11). The primitives placed at those
spikes make the new letter.
"""

# %%
# The paper's model as a pipeline
# -------------------------------
# Primitives, alignment and sampler are fitted in one go on all 2858 letters.
# ``SHIFTNMF_GALLERY_CACHE`` names a folder where the docs build keeps the
# fitted models (:func:`~shiftnmf.persistence.fit_or_load`: named by a hash
# of their parameters and data), so that the examples that share a
# model fit it once; unset, every example fits its own.
import os

import matplotlib.pyplot as plt
import numpy as np

from shiftnmf import generate, make_generator
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.persistence import fit_or_load
from shiftnmf.plotting import plot_integrate_fire, plot_trajectories

letters = fetch_character_trajectories(download_if_missing=False)
X, y = letters.data, letters.target
cache = os.environ.get("SHIFTNMF_GALLERY_CACHE")

paper = fit_or_load(make_generator("paper", random_state=0), X, y, cache=cache)

# %%
# One run of the neurons for an "a"
# ---------------------------------
# :meth:`~shiftnmf.IntegrateFireSampler.simulate` returns every stage: the
# drive (the aligned intensity of "a"), the load of every neuron with the
# threshold drawn at each step, and the spikes with their amplitudes. A
# spike where no training "a" had an event gets :math:`\hat S = 0`, as eq. 11
# has it, and adds nothing to the letter.
simulation = paper[-1].simulate(1, y="a", random_state=0)
axes = plot_integrate_fire(simulation)
spikes = simulation.spikes[0]
print(
    f"{spikes.sum()} spikes on {np.count_nonzero(spikes.any(axis=1))} primitives, "
    f"{np.count_nonzero(spikes & (simulation.codes[0] == 0))} of them where "
    "the scaling matrix is 0"
)

# %%
# From spikes to a letter
# -----------------------
# The spikes are codes in the aligned time frame; the steps before the sampler
# map them back to velocities (the aligner's frame is the class's average time
# frame, and :meth:`~shiftnmf.ShiftSemiNMF.inverse_transform` places the
# primitives). Integrated, they draw the new letter, here beside a real one.
#
# Beside it, an "a" from the library's default generator
# (``make_generator()``: its own lower layer, the default aligner and the
# writing-mode sampler), which draws the events of one way of writing the
# class instead of running neurons on the class-wide intensity; its
# primitives may run past a letter's end, and :func:`~shiftnmf.generate`
# ends the letter where its codes say the movement does.
generated = paper[:-1].inverse_transform(simulation.codes)
default = fit_or_load(make_generator(random_state=0), X, y, cache=cache)
from_modes, _ = generate(default, 1, y="a", random_state=0)
real = np.flatnonzero(y == "a")[:1]
fig, axes = plt.subplots(1, 3, figsize=(10, 3.5), layout="constrained")
plot_trajectories(X[real], ax=axes[0], color="black")
plot_trajectories(generated, ax=axes[1])
plot_trajectories(from_modes, ax=axes[2], color="tab:green")
axes[0].set_title('a real "a"')
axes[1].set_title("paper: from the spikes above")
axes[2].set_title("default generator")
plt.show()
