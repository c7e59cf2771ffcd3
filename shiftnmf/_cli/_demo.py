"""``shiftnmf demo``: learn, align and generate on built-in synthetic data."""

from pathlib import Path

import numpy as np
from sklearn.pipeline import Pipeline

from .. import ActivityAligner, IntegrateFireSampler, ShiftSemiNMF, generate
from .._files import atomic_write
from ..datasets import make_motion_primitives
from ..metrics import match_primitives
from ..plotting import plot_alignment, plot_letter_grid, plot_primitive_match
from ._common import (
    UserError,
    progress_to_stderr,
    random_state_argument,
    save_figure,
    say,
    shows_progress,
)
from ._files_io import write_trajectories


def add_parser(commands, parents):
    """Add the ``demo`` command to the sub-parsers ``commands``."""
    demo = commands.add_parser(
        "demo",
        parents=parents,
        help="learn, align and generate on built-in synthetic data (offline)",
        description="Generate synthetic movements of 3 classes from known "
        "primitives, learn the primitives back, align their timing per class and "
        "generate new movements; write a text summary (summary.txt), the new "
        "movements (generated.npz) and figures of true vs learned primitives, of "
        "the timing per class before and after alignment, and of real vs "
        "generated movements (primitives.png, alignment.png, generated.png; need "
        "matplotlib).",
    )
    demo.add_argument(
        "--out",
        default="shiftnmf-demo",
        metavar="DIR",
        help="output folder (default: %(default)s)",
    )
    random_state_argument(demo, help="seed of the data and the fit")
    demo.set_defaults(run=_cmd_demo)


def _demo_data(random_state):
    return make_motion_primitives(
        n_samples=100, n_components=4, n_classes=3, random_state=random_state
    )


def _demo_learn(data, random_state, progress, n_init=3):
    """Fit the primitives, keeping the best of ``n_init`` restarts."""
    best = ShiftSemiNMF(
        n_components=data.components.shape[0],
        atom_length=data.components.shape[2],
        n_init=n_init,
        random_state=random_state,
        verbose=10 if progress else 0,
    )
    with progress_to_stderr(progress):
        best.fit(data.data)
    codes = best.transform(data.data)
    _, _, similarity = match_primitives(data.components, best.components_)
    relative_error = (best.reconstruction_err_ / np.linalg.norm(data.data)) ** 2
    summary = [
        f"restarts: {n_init}, best after {best.n_iter_} iterations",
        f"relative reconstruction error ||V - R||^2 / ||V||^2: {relative_error:.3f}",
        f"events per sample: {np.count_nonzero(codes) / len(codes):.2f} "
        f"(true: {np.count_nonzero(data.activations) / len(codes):.2f})",
        "recovered vs true primitive similarity: mean "
        f"{similarity.mean():.3f}, min {similarity.min():.3f}",
    ]
    return best, codes, summary


def _demo_generate(data, model, codes, random_state, n_per_class=5):
    """Align the codes per class, fit the sampler and generate new trajectories.

    The fitted steps are joined into the same Pipeline a user would build with
    ``make_pipeline``, without refitting the primitives.
    """
    y = data.target
    aligner = ActivityAligner()
    aligned = aligner.fit_transform(codes, y)
    sampler = IntegrateFireSampler(random_state=random_state).fit(aligned, y)
    pipe = Pipeline([("primitives", model), ("aligner", aligner), ("sampler", sampler)])
    labels = np.repeat(aligner.classes_, n_per_class)
    generated, labels = generate(pipe, len(labels), y=labels, random_state=0)
    new_codes, _ = sampler.sample(len(labels), y=labels, random_state=0)

    # A generated spike is "on time" when its class's template has an event of
    # the matching true primitive within 3 steps.
    index_true, index_learned, _ = match_primitives(data.components, model.components_)
    true_of_learned = dict(zip(index_learned, index_true, strict=True))
    on_time = []
    for n, k, t in np.argwhere(new_codes > 0):
        kinds, times, _ = data.templates[labels[n]].T
        near = np.abs(times[kinds == true_of_learned.get(k, -1)] - t) <= 3
        on_time.append(near.any())
    summary = [
        "alignment: peak intensity per class "
        f"{aligner.intensity_.max(axis=(1, 2)).mean():.2f} unaligned -> "
        f"{aligner.aligned_intensity_.max(axis=(1, 2)).mean():.2f} aligned",
        f"generated: {len(labels)} trajectories ({n_per_class} per class), "
        f"{np.count_nonzero(new_codes) / len(labels):.2f} spikes each, "
        f"{np.mean(on_time) if on_time else 0.0:.0%} of spikes within 3 steps of "
        "a planted event of the right primitive",
    ]
    return pipe, (generated, labels), summary


def _plot_demo_generated(data, generated, labels, path):
    """A real letter of each class above the letters generated for it."""
    # The figures drawn before this one imported pyplot (or raised ImportError).
    import matplotlib.pyplot as plt

    n_rows = 1 + max(np.count_nonzero(labels == c) for c in np.unique(labels))
    fig, ax = plt.subplots(figsize=(4.2, 0.75 * n_rows + 1.2), layout="constrained")
    plot_letter_grid(
        generated, labels, reference=(data.data, data.target), n_per_class=5, ax=ax
    )
    # Row labels: the real letter on top, the generated ones below the line.
    ax.set_yticks([0, -(n_rows) / 2], ["real\n(training)", "generated"], fontsize=9)
    ax.tick_params(axis="y", length=0)
    ax.axhline(-0.5, color="0.8", lw=0.8)
    ax.set_title("class", fontsize=9)
    fig.suptitle(
        "Pen paths per class: a real letter (black)\nand the letters generated "
        "for its class (blue)",
        fontsize=9,
    )
    save_figure(fig, path)


def run_demo(out_dir, *, random_state=0, progress=False):
    """The main job on synthetic data; returns the summary text.

    Each stage returns its fitted parts and summary lines, so that timing and
    generation stages can be appended to the chain of stages.
    """
    data = _demo_data(random_state)
    lines = [
        "shiftnmf demo: synthetic data, "
        f"{data.data.shape[0]} samples x {data.data.shape[1]} channels x "
        f"{data.data.shape[2]} steps, {data.components.shape[0]} true primitives, "
        f"{len(data.templates)} classes"
    ]
    model, codes, learn_lines = _demo_learn(data, random_state, progress)
    lines += learn_lines
    pipe, (generated, labels), generate_lines = _demo_generate(
        data, model, codes, random_state
    )
    lines += generate_lines
    figures = []
    out_dir.mkdir(parents=True, exist_ok=True)
    write_trajectories(out_dir / "generated.npz", generated, labels)
    try:
        save_figure(
            plot_primitive_match(data.components, model), out_dir / "primitives.png"
        )
        save_figure(plot_alignment(pipe["aligner"]), out_dir / "alignment.png")
        _plot_demo_generated(data, generated, labels, out_dir / "generated.png")
        figures += ["primitives.png", "alignment.png", "generated.png"]
    except ImportError:
        lines.append(
            "figures: skipped (matplotlib missing; pip install shiftnmf[plot])"
        )
    if figures:
        lines.append(f"figures: {', '.join(figures)}")
    summary = "\n".join(lines) + "\n"
    with atomic_write(out_dir / "summary.txt") as temporary:
        temporary.write_text(summary)
    return summary


def _cmd_demo(args):
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: it is a file; the demo writes into a folder.")
    summary = run_demo(
        Path(args.out), random_state=args.random_state, progress=shows_progress(args)
    )
    say(args, summary + f"written to {args.out}")
