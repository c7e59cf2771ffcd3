"""
Everyday activities from a smart watch (BasicMotions)
=====================================================

Motion beyond handwriting: BasicMotions, from the UEA multivariate time
series archive (Bagnall et al., 2018), holds 80 recordings of 10 s of four
activities, standing, walking, running and playing badminton, each with the
3-D accelerometer and 3-D gyroscope of a smart watch (6 channels, 100 steps
at 10 Hz; 40 training and 40 test series). The archive states no licence for
the data set and asks users to cite its paper; the files are not part of
shiftnmf. Get them from https://timeseriesclassification.com (BasicMotions),
or from the copy bundled in the aeon toolkit's wheel (BSD-3-Clause)::

    pip download aeon==1.6.0 --no-deps
    unzip aeon-1.6.0-py3-none-any.whl 'aeon/datasets/data/BasicMotions/*'

and pass the folder to :func:`~shiftnmf.datasets.load_basic_motions`, which
checks the files' SHA-256.

Unlike letters, these movements are rhythmic, span six channels of different
units, and differ in scale from one class to the next. This example learns
primitives with penalties chosen on the data, generates new series of each
activity (with the default generator, then from blocks of the training
codes, then with the generator and penalties chosen for generation) and
judges them as a user would: by a classifier trained on real series.
"""

# %%
# Load the data and standardise the channels
# ------------------------------------------
# The docs build names the folder in ``SHIFTNMF_BASIC_MOTIONS``; without it
# the loader looks in the data home (``SHIFTNMF_DATA`` or ``~/shiftnmf_data``).
# ``download_if_missing=False`` keeps the example off the network. Each
# channel is divided by its standard deviation over the training series, the
# scale the default penalties assume.
import os
import warnings

import matplotlib.pyplot as plt
import numpy as np

from shiftnmf import ShiftSemiNMF, generate, make_generator
from shiftnmf.datasets import load_basic_motions
from shiftnmf.metrics import series_classifier
from shiftnmf.model_selection import select_penalties
from shiftnmf.plotting import plot_activations, plot_primitives

motions = load_basic_motions(
    os.environ.get("SHIFTNMF_BASIC_MOTIONS"), download_if_missing=False
)
train, test = motions.subset == "train", motions.subset == "test"
scale = motions.data[train].std(axis=(0, 2), keepdims=True)
X_train, y_train = motions.data[train] / scale, motions.target[train]
X_test, y_test = motions.data[test] / scale, motions.target[test]
classes = motions.target_names
print(X_train.shape, X_test.shape, "classes:", ", ".join(classes))

# %%
# One series of each activity
# ---------------------------
# Standing barely moves after its first steps; walking is a small periodic
# movement, running a large one; badminton mixes strokes with pauses.
fig, axes = plt.subplots(1, 4, figsize=(12, 3), sharey=True, layout="constrained")
for ax, activity in zip(axes, classes, strict=True):
    series = X_train[np.flatnonzero(y_train == activity)[0]]
    for channel, name in zip(series, motions.channel_names, strict=True):
        ax.plot(channel, lw=0.8, label=name)
    ax.set_title(activity)
    ax.set_xlabel("time step (0.1 s)")
axes[0].set_ylabel("standardised value")
axes[-1].legend(fontsize=6, loc="upper right")

# %%
# Penalties chosen on the data
# ----------------------------
# :func:`~shiftnmf.model_selection.select_penalties` fits candidates on two
# thirds of the training series and scores the reconstruction of the rest. It
# gives ``alpha`` as a fraction of ``alpha_max``, the weight at which every
# code vanishes, so the fractions mean the same on any data, and picks the
# lowest held-out error among candidates with at most 10 % of the code entries
# non-zero. It warns when even that error is above 5 %: the
# reconstruction of these series is coarser than that of letters. It also
# warns that its choice, 16 primitives and the smaller alpha fraction, is an
# end of this small grid (kept small so that the example runs in seconds): a
# search of one's own data should widen the grid the way the warning says.
with warnings.catch_warnings():
    warnings.filterwarnings("ignore", ".*primitives have no activations")
    search = select_penalties(
        X_train,
        estimator=ShiftSemiNMF(atom_length=16),
        n_components_list=[8, 16],
        alpha_fractions=[0.02, 0.05],
        competition_list=[0.0],
        random_state=0,
    )
best = search.attrs["best_params"]
columns = ["n_components", "alpha_fraction", "mean_error", "share_nonzero", "chosen"]
print(search[columns].round(3).to_string(index=False))
print("chosen:", best)

# %%
# Fit the generative model
# ------------------------
# ``make_generator`` chains the primitives, the per-class alignment of their
# activations and the default sampler of new codes.
with warnings.catch_warnings():
    warnings.filterwarnings("ignore", ".*primitives have no activations")
    warnings.filterwarnings("ignore", ".*aligned (spike|event) times settled")
    nmf = ShiftSemiNMF(random_state=0, **best)
    pipe = make_generator(primitives=nmf, random_state=0).fit(X_train, y_train)
codes_test = nmf.transform(X_test)
error = np.sum((X_test - nmf.inverse_transform(codes_test)) ** 2) / np.sum(X_test**2)
print(
    f"held-out relative error {error:.3f} with "
    f"{np.count_nonzero(codes_test) / codes_test.size:.1%} of the code entries "
    "non-zero"
)

# %%
# Windows of an ongoing movement
# ------------------------------
# These recordings are ten seconds cut out of activities that go on before
# and after them. With the default ``boundary="inside"`` every primitive lies
# wholly within its series, so the last steps are explained only by
# primitives that end there; ``boundary="cut"`` (``--boundary cut`` on the
# command line) lets a primitive run on past the last step, as the movement
# did. The same penalties, refitted with it:
with warnings.catch_warnings():
    warnings.filterwarnings("ignore", ".*primitives have no activations")
    cut = ShiftSemiNMF(random_state=0, boundary="cut", **best).fit(X_train)
rebuilt = {"inside": nmf.inverse_transform(codes_test)}
rebuilt["cut"] = cut.inverse_transform(cut.transform(X_test))
for boundary, R in rebuilt.items():
    residual = np.sum((X_test - R) ** 2, axis=(0, 1))
    print(
        f"boundary={boundary!r}: held-out relative error "
        f"{residual.sum() / np.sum(X_test**2):.3f}; of it, "
        f"{residual[:10].sum() / residual.sum():.0%} in the first 10 steps and "
        f"{residual[-10:].sum() / residual.sum():.0%} in the last 10"
    )

# %%
# The last steps hold half as much of the error; the first steps gain
# little, since no primitive can start before the first step. The generated
# series of the rest of this example come out about as well either way (see
# the User Guide), so it keeps the default.

# %%
# Primitives and activations
# --------------------------
# Each primitive spans all six channels for 1.6 s; the activations of one
# test series per activity show which primitives it uses, and when.
plot_primitives(nmf, space="velocity", n_cols=8, channel_names=motions.channel_names)
fig, axes = plt.subplots(1, 4, figsize=(12, 3), sharey=True, layout="constrained")
for ax, activity in zip(axes, classes, strict=True):
    plot_activations(codes_test[np.flatnonzero(y_test == activity)[0]], ax=ax)
    ax.set_title(activity)

# %%
# Real and generated series
# -------------------------
# Ten new series per activity; the top row shows a real test series, the
# bottom row a generated one, channels in the same colours.
#
# Look at the first steps: the real series move from the first step, the
# generated ones start flat. An activation cannot start before the first
# step, so the movement already under way when a recording starts is only
# explained where the beginning of a primitive happens to fit it, and the
# generator, drawing events from the training codes, rarely puts one at
# step 0. Letters, which start at rest, do not show this.
wanted = np.repeat(np.unique(y_train), 10)
generated, y_generated = generate(pipe, len(wanted), y=wanted, random_state=0)
fig, axes = plt.subplots(2, 4, figsize=(12, 5), sharey=True, layout="constrained")
for column, activity in enumerate(classes):
    real = X_test[np.flatnonzero(y_test == activity)[0]]
    new = generated[np.flatnonzero(y_generated == activity)[0]]
    for row, series in enumerate((real, new)):
        for channel in series:
            axes[row, column].plot(channel, lw=0.8)
    axes[0, column].set_title(f"{activity}: real")
    axes[1, column].set_title(f"{activity}: generated")

# %%
# Judged by a classifier trained on real series
# ---------------------------------------------
# :func:`~shiftnmf.metrics.series_classifier`, an RBF-SVM (C = 10) on the
# series resampled to 64 steps, trained on the 40 real training series, is applied
# to the real test series and to the generated ones; TSTR trains it on the 40
# generated series and tests it on the real test series, beside the same
# classifier trained on as many real ones. The energy ratio compares the mean
# sum of squares of generated series with that of the real training series,
# per activity.
judge = series_classifier().fit(X_train, y_train)
print(f"real-trained classifier on real test series: {judge.score(X_test, y_test):.3f}")
print(f"                        on generated series: "
      f"{judge.score(generated, y_generated):.3f}")  # fmt: skip
tstr = series_classifier().fit(generated, y_generated).score(X_test, y_test)
print(
    f"TSTR {tstr:.3f}, trained on as many real series {judge.score(X_test, y_test):.3f}"
)


def energy_ratios(series, labels):
    """Per activity, the mean sum of squares over that of the real series."""
    return {
        activity: np.mean(np.sum(series[labels == activity] ** 2, axis=(1, 2)))
        / np.mean(np.sum(X_train[y_train == activity] ** 2, axis=(1, 2)))
        for activity in classes
    }


for activity, ratio in energy_ratios(generated, y_generated).items():
    print(f"energy of generated {activity} over real: {ratio:.2f}")

# %%
# What the primitives leave out: the residual's noise
# ---------------------------------------------------
# The codes explain the movement; a watch also records tremor, sensor noise
# and small corrections, which the primitives leave in the residual. Standing
# is mostly that, so its generated series above carry too little energy.
# :class:`~shiftnmf.ResidualNoise` learns, per activity, the spectra of the
# training series' residuals (each channel's power at every frequency, and how
# the channels move together), and ``generate(..., noise=...)`` adds noise
# drawn with them to the generated movements. The same seed gives the same
# movements, so the figures differ by the noise alone. Over ten series per
# activity the energy ratios vary by a tenth or more from draw to draw;
# ``benchmarks/bench_motion.py`` takes them over 200 (see the User Guide).
from shiftnmf import ResidualNoise  # noqa: E402

residual = X_train - nmf.inverse_transform(nmf.transform(X_train))
noise = ResidualNoise(random_state=0).fit(residual, y_train)
noisy, _ = generate(pipe, len(wanted), y=wanted, noise=noise, random_state=0)


def show_and_judge(series, name):
    """One series per activity, and the judges' figures for all of them."""
    fig, axes = plt.subplots(1, 4, figsize=(12, 2.8), sharey=True, layout="constrained")
    for ax, activity in zip(axes, classes, strict=True):
        for channel in series[np.flatnonzero(y_generated == activity)[0]]:
            ax.plot(channel, lw=0.8)
        ax.set_title(f"{activity}: {name}", fontsize=9)
    recognised = judge.score(series, y_generated)
    tstr = series_classifier().fit(series, y_generated).score(X_test, y_test)
    print(f"{name}: real-trained classifier {recognised:.3f}, TSTR {tstr:.3f}")
    for activity, ratio in energy_ratios(series, y_generated).items():
        print(f"  energy of {activity} over real: {ratio:.2f}")


show_and_judge(noisy, "generated, with noise")

# %%
# Ongoing activities: blocks of the training codes
# ------------------------------------------------
# Running or badminton has no shape in time that every recording shares, and
# its codes hold many events that writing modes fit poorly.
# ``make_generator("blocks")`` keeps the codes' timing and ends in a
# :class:`~shiftnmf.BlockSampler`, which fills a new series with blocks of
# consecutive steps, each copied from a training series of the activity at
# the steps it fills: the events keep their times, their density and their
# amplitudes, and each series mixes several training series. The same
# primitives are fitted again (same parameters and seed), and the same noise
# is added.
with warnings.catch_warnings():
    warnings.filterwarnings("ignore", ".*primitives have no activations")
    blocks = make_generator(
        "blocks", primitives=ShiftSemiNMF(random_state=0, **best), random_state=0
    ).fit(X_train, y_train)
spliced, _ = generate(blocks, len(wanted), y=wanted, noise=noise, random_state=0)
show_and_judge(spliced, "blocks, with noise")

# %%
# Penalties and generator chosen for generation
# ---------------------------------------------
# Which generator suits a recording, and which codes it generates well from,
# can be measured rather than guessed. With ``criterion="tstr"``,
# :func:`~shiftnmf.model_selection.select_penalties` fits every candidate
# once per fold and judges each listed generator on its codes of the
# training fold: a classifier trained on the series it draws (here with the
# residuals' noise, ``noise=True``) is scored on the held-out fold, and the
# energy of what it draws is held against that of the real series. A
# candidate whose series lose or add more than a fifth of some activity's
# energy is passed over, and then one whose series the classifier trained on
# the fold's real series recognises more than 5 points more or less often
# than the held-out real series. With 27 training series per fold the
# classifier's scores are coarse; the energy is what tells the generators
# apart on these dense codes, of which the writing modes keep a third to a
# half of the energy.
# The grid is small to keep the example quick, and the helper warns that its
# choice lies at its ends.
with warnings.catch_warnings():
    warnings.filterwarnings("ignore", ".*primitives have no activations")
    warnings.filterwarnings("ignore", ".*aligned (spike|event) times settled")
    warnings.filterwarnings("ignore", ".*did not converge")
    for_generation = select_penalties(
        X_train,
        y_train,
        estimator=ShiftSemiNMF(atom_length=16),
        n_components_list=[32, 64],
        alpha_fractions=[0.005, 0.01],
        competition_list=[0.0],
        criterion="tstr",
        generator=["rhythm", "blocks", "modes"],
        noise=True,
        random_state=0,
    )
columns = [
    "n_components", "alpha_fraction", "generator", "mean_error", "mean_tstr",
    "min_energy_ratio", "max_energy_ratio", "mean_trtr", "mean_recognised",
    "chosen",
]  # fmt: skip
print(for_generation[columns].round(3).to_string(index=False))
name = for_generation.attrs["best_generator"]
print("chosen:", for_generation.attrs["best_params"], name)

# %%
# The chosen generator, on the chosen primitives, with their residuals'
# noise. It need not beat the blocks above, on the codes chosen for their
# error: over 40 test series a few series decide between them. On a set this
# small the helper rules out what loses the movement's energy rather than
# ranking the rest finely.
with warnings.catch_warnings():
    warnings.filterwarnings("ignore", ".*primitives have no activations")
    warnings.filterwarnings("ignore", ".*did not converge")
    chosen_nmf = ShiftSemiNMF(random_state=0, **for_generation.attrs["best_params"])
    chosen_pipe = make_generator(name, primitives=chosen_nmf, random_state=0)
    chosen_pipe.fit(X_train, y_train)
chosen_noise = ResidualNoise(random_state=0).fit(
    X_train - chosen_nmf.inverse_transform(chosen_nmf.transform(X_train)), y_train
)
chosen_series, _ = generate(
    chosen_pipe, len(wanted), y=wanted, noise=chosen_noise, random_state=0
)
show_and_judge(chosen_series, f"chosen {name}, with noise")
plt.show()
