"""The ``shiftnmf`` command line: demo, fit, select-k and generate.

Results go to stdout and files; progress (fit iterations, fits of a search) goes
to stderr, and only when stderr is a terminal and ``--quiet`` is not given. User
errors (bad arguments, missing or unreadable files) end with a one-line message
and a non-zero exit status, never a traceback. Every output file is written to a
temporary file beside it and renamed into place, so a failed or interrupted run
leaves the previous file or the complete new one.
"""

import argparse
import contextlib
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from ._files import atomic_write, check_writable_folder
from ._shift_semi_nmf import ShiftSemiNMF
from ._validation import pad_trajectories

CHARACTER_TRAJECTORIES = "character-trajectories"
_LABEL_COLUMNS = ("letter", "label")
# Status codes: argparse uses 2 for bad arguments; 1 is every other user error.
_EXIT_ERROR = 1
_EXIT_INTERRUPTED = 130
# Real letters per class that `fit --generative` keeps in the model, for the top
# row of `generate --figure`.
_N_EXAMPLES = 5
_DATA_HOME_ADVICE = (
    "Pass --data-home DIR (the folder that holds the files, or the data set "
    "folder with uci_rebuilt/ and uea/ inside) or set SHIFTNMF_DATA."
)


class UserError(Exception):
    """A problem with what the user asked for; reported without a traceback."""


# --------------------------------------------------------------------- data


def _read_npz(path):
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {key: archive[key] for key in archive.files}
    except (OSError, ValueError) as exc:
        raise UserError(f"Cannot read {path} as a .npz file: {exc}") from None
    if "X" in arrays:
        X = arrays["X"]
    elif len(arrays) == 1:
        (X,) = arrays.values()
    else:
        raise UserError(
            f"{path} holds the arrays {sorted(arrays)}; name the trajectories 'X' "
            "(and optional labels 'y')."
        )
    y = arrays.get("y") if "X" in arrays else None
    if X.ndim not in (2, 3) or not np.issubdtype(X.dtype, np.number) or X.size == 0:
        raise UserError(
            f"{path}: the trajectories must be a numeric array of shape (n_samples, "
            f"n_channels, n_timesteps) or (n_samples, n_timesteps); got {X.dtype} "
            f"of shape {X.shape}."
        )
    if y is not None and y.shape != (X.shape[0],):
        raise UserError(
            f"{path}: 'y' must hold one label per sample ({X.shape[0]}); got shape "
            f"{y.shape}."
        )
    X = X.astype(np.float64) if X.ndim == 3 else X[:, None, :].astype(np.float64)
    bad = np.argwhere(~np.isfinite(X))
    if bad.size:
        n, c, t = bad[0]
        raise UserError(
            f"{path}: sample {n}, channel {c}, time step {t} is {X[n, c, t]}; "
            "trajectories must be finite (pad short ones with zeros)."
        )
    return X, y, _channel_names(X.shape[1])


def _channel_names(n_channels):
    """Names for channels that came without names.

    The Character Trajectories names where the count fits them (the plotting
    functions' default too), else numbered.
    """
    from .datasets import character_trajectories_channels

    names = character_trajectories_channels()
    if n_channels <= len(names):
        return names[:n_channels]
    return [f"channel {c}" for c in range(n_channels)]


def _read_csv(path):
    try:
        frame = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        raise UserError(f"{path} holds no table (not even a header).") from None
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        # The parser's messages end in a newline; one line is wanted.
        raise UserError(f"Cannot read {path} as CSV: {str(exc).strip()}") from None
    if frame.empty:
        raise UserError(f"{path} has a header but no rows.")
    missing = [c for c in ("sample", "t") if c not in frame.columns]
    if missing:
        raise UserError(
            f"{path} has no column {missing}; the long format has the columns "
            "sample, t, one per channel, and optionally letter."
        )
    label = next((c for c in _LABEL_COLUMNS if c in frame.columns), None)
    channels = [c for c in frame.columns if c not in ("sample", "t", label)]
    if not channels:
        raise UserError(f"{path} has no channel columns besides sample and t.")
    not_numeric = [
        c for c in channels + ["t"] if not pd.api.types.is_numeric_dtype(frame[c])
    ]
    if not_numeric:
        raise UserError(f"{path}: the columns {not_numeric} must be numeric.")
    values = frame[channels].to_numpy(dtype=np.float64)
    bad = np.argwhere(~np.isfinite(values))
    if bad.size:
        row, column = bad[0]
        raise UserError(
            f"{path}: sample {frame['sample'].iloc[row]!r} has the value "
            f"{values[row, column]} in column {channels[column]!r} at t = "
            f"{frame['t'].iloc[row]} (line {row + 2}); a missing cell, NaN or "
            "inf is not allowed inside a trajectory, and a shorter trajectory "
            "simply has fewer rows."
        )
    if label is not None and frame[label].isna().any():
        row = int(np.flatnonzero(frame[label].isna().to_numpy())[0])
        raise UserError(
            f"{path}: sample {frame['sample'].iloc[row]!r} has no {label} at line "
            f"{row + 2}; give every row its class."
        )
    frame = frame.sort_values(["sample", "t"], kind="stable")
    trajectories, labels = [], []
    for sample, rows in frame.groupby("sample", sort=False):
        if not np.array_equal(rows["t"].to_numpy(), np.arange(len(rows))):
            raise UserError(
                f"{path}: sample {sample!r} must have the time steps t = 0, 1, ..., "
                "each once."
            )
        trajectories.append(rows[channels].to_numpy(dtype=np.float64).T)
        if label is not None:
            values = rows[label].unique()
            if len(values) != 1:
                raise UserError(f"{path}: sample {sample!r} has more than one {label}.")
            labels.append(values[0])
    X, _ = pad_trajectories(trajectories, dtype=np.float64)
    return X, np.asarray(labels) if label is not None else None, channels


def _read_mat(path, channels):
    from .datasets import read_character_trajectories_mat

    try:
        data = read_character_trajectories_mat(path, channels=channels)
    except NotImplementedError as exc:
        # scipy raises this for MATLAB v7.3 (HDF5) files.
        raise UserError(f"Cannot read {path}: {exc}") from None
    return data.data, data.target, data.channel_names


def load_data(spec, *, data_home=None, classes=None, channels=None):
    """Trajectories, labels (or None) and channel names named by ``spec``.

    ``spec`` is ``character-trajectories`` (the loader, with ``data_home`` and
    ``classes``) or a ``.npz``, ``.csv`` or ``.mat`` file.
    """
    from .datasets import character_trajectories_channels

    channels = ("x velocity", "y velocity") if channels is None else channels
    try:
        character_trajectories_channels(channels)
    except ValueError as exc:
        raise UserError(f"--channels: {exc}") from None
    if spec == CHARACTER_TRAJECTORIES:
        return _load_character_trajectories(data_home, classes, channels)
    if classes is not None:
        raise UserError("--classes only applies to character-trajectories.")
    path = Path(spec)
    if path.is_dir():
        raise UserError(
            f"{spec} is a folder, not a data file. For the Character Trajectories "
            f"files in it, run with {CHARACTER_TRAJECTORIES} --data-home {spec}."
        )
    if not path.is_file():
        raise UserError(
            f"No data file {spec!r} (and it is not {CHARACTER_TRAJECTORIES!r})."
        )
    if path.stat().st_size == 0:
        raise UserError(f"{spec} is empty.")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return _read_npz(path)
    if suffix == ".csv":
        return _read_csv(path)
    if suffix == ".mat":
        return _read_mat(path, channels)
    raise UserError(
        f"Unknown data file type {path.suffix!r} of {spec}; use .npz, .csv or .mat."
    )


def _load_character_trajectories(data_home, classes, channels):
    from .datasets import (
        DataNotFoundError,
        DownloadError,
        character_trajectories_classes,
        fetch_character_trajectories,
    )

    letters = character_trajectories_classes()

    # Checked here so that the message names the option, not the argument.
    if isinstance(classes, int) and not 1 <= classes <= len(letters):
        raise UserError(f"--classes {classes}: give a number from 1 to {len(letters)}.")
    if isinstance(classes, list):
        unknown = [c for c in classes if c not in letters]
        if unknown:
            raise UserError(
                f"--classes: unknown letter(s) {','.join(unknown)}; the letters "
                f"are {','.join(letters)}."
            )
    try:
        data = fetch_character_trajectories(
            data_home=data_home, classes=classes, channels=channels
        )
    except (DataNotFoundError, DownloadError) as exc:
        raise UserError(f"{exc.problem} {_DATA_HOME_ADVICE}") from None
    return data.data, data.target, list(data.channel_names)


def _check_output(path, suffixes, option):
    """Fail before any work when ``path`` cannot be written as one of ``suffixes``."""
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise UserError(
            f"{option} {path}: cannot write {path.suffix or 'files without a suffix'}"
            f"; use {' or '.join(suffixes)}."
        )
    check_writable_folder(path)
    return path


def write_trajectories(path, X, y, channel_names=None):
    """Write trajectories to ``.csv`` (the loader's long format) or ``.npz``.

    The CSV has the columns ``sample``, ``t``, one per channel (named by
    ``channel_names``, by default as the Character Trajectories channels) and
    ``letter``. Zeros are written as ``0.0``, never ``-0.0``. The file is
    written atomically.
    """
    from .datasets import trajectories_to_frame

    path = Path(path)
    suffix = path.suffix.lower()
    # Adding 0.0 turns -0.0 into 0.0 and leaves every other value as it is.
    X = np.asarray(X, dtype=np.float64) + 0.0
    if suffix == ".npz":
        # The temporary name ends in .npz, so savez adds no second suffix.
        with atomic_write(path) as temporary:
            np.savez(temporary, X=X, y=np.asarray(y))
        return path
    if suffix != ".csv":
        raise UserError(f"Cannot write {path.suffix!r} files; use .csv or .npz.")
    if channel_names is None:
        channel_names = _channel_names(X.shape[1])
    frame = trajectories_to_frame(X, y, channel_names=channel_names)
    with atomic_write(path) as temporary:
        frame.to_csv(temporary, index=False)
    return path


def _parse_k(text):
    """``"5:30:5"`` (start:stop:step, stop included) or ``"3,4,8"``."""
    try:
        if ":" in text:
            parts = [int(p) for p in text.split(":")]
            if len(parts) not in (2, 3):
                raise ValueError
            start, stop, step = (*parts, 1) if len(parts) == 2 else parts
            if step < 1:
                raise ValueError
            values = list(range(start, stop + 1, step))
        else:
            values = [int(p) for p in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not START:STOP[:STEP] or a comma-separated list of ints"
        ) from None
    if len(values) < 2 or min(values) < 1 or len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(
            f"{text!r} must give at least two distinct positive values"
        )
    return values


def _positive_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be at least 1")
    return value


# ----------------------------------------------------------------- progress


@contextlib.contextmanager
def _progress_to_stderr(enabled):
    """While enabled, send the library's verbose prints (on stdout) to stderr."""
    if enabled:
        with contextlib.redirect_stdout(sys.stderr):
            yield
    else:
        yield


def _shows_progress(args):
    return not args.quiet and sys.stderr.isatty()


def _say(args, text):
    if not args.quiet:
        print(text)


# ------------------------------------------------------------------- models


def _model_from_args(args, n_components, progress):
    return ShiftSemiNMF(
        n_components=n_components,
        atom_length=args.atom_length,
        alpha=args.alpha,
        competition=args.competition,
        competition_width=args.competition_width,
        max_iter=args.max_iter,
        tol=args.tol,
        random_state=args.random_state,
        # One progress line every 10 iterations keeps a terminal readable.
        verbose=10 if progress else 0,
    )


def _load_data_args(args):
    return load_data(
        args.data,
        data_home=args.data_home,
        classes=_parse_classes(args.classes),
        channels=args.channels,
    )


def _parse_classes(text):
    if text is None:
        return None
    return int(text) if text.isdigit() else text.split(",")


# ------------------------------------------------------------------- demo


def _demo_data(random_state):
    from .datasets import make_motion_primitives

    return make_motion_primitives(
        n_samples=100, n_components=4, n_classes=3, random_state=random_state
    )


def _demo_learn(data, random_state, progress, n_init=3):
    """Fit the primitives, keeping the best of ``n_init`` restarts."""
    from .metrics import match_primitives

    best = ShiftSemiNMF(
        n_components=data.components.shape[0],
        atom_length=data.components.shape[2],
        n_init=n_init,
        random_state=random_state,
        verbose=10 if progress else 0,
    )
    with _progress_to_stderr(progress):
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
    from sklearn.pipeline import Pipeline

    from .generation import IntegrateFireSampler, generate
    from .metrics import match_primitives
    from .timing import ActivityAligner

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


def _save_figure(fig, path):
    from .plotting._base import import_pyplot

    try:
        with atomic_write(path) as temporary:
            fig.savefig(temporary, dpi=100)
    finally:
        import_pyplot().close(fig)


def _plot_demo_generated(data, generated, labels, path):
    from .plotting import plot_letter_grid
    from .plotting._base import import_pyplot

    n_rows = 1 + max(np.count_nonzero(labels == c) for c in np.unique(labels))
    fig, ax = import_pyplot().subplots(
        figsize=(4.2, 0.75 * n_rows + 1.2), layout="constrained"
    )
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
    _save_figure(fig, path)


def _plot_demo_alignment(aligner, path):
    """Per class, the event intensity before and after aligning the samples."""
    from .plotting import plot_intensity
    from .plotting._base import import_pyplot

    plt = import_pyplot()
    classes = aligner.classes_
    fig, axes = plt.subplots(
        2,
        len(classes),
        figsize=(3.0 * len(classes) + 0.8, 4.6),
        squeeze=False,
        sharex=True,
        sharey=True,
        layout="constrained",
    )
    vmax = max(aligner.intensity_.max(), aligner.aligned_intensity_.max())
    for column, label in enumerate(classes):
        for row, (matrix, name) in enumerate(
            [(aligner.intensity_, "unaligned"), (aligner.aligned_intensity_, "aligned")]
        ):
            ax = plot_intensity(
                matrix[column], ax=axes[row, column], colorbar=False, vmax=vmax
            )
            ax.set_title(f"class {label}, {name}", fontsize=9)
            if column:
                ax.set_ylabel("")
            if row == 0:
                ax.set_xlabel("")
                ax.tick_params(labelbottom=False)
    fig.suptitle(
        "Share of a class's samples with an event of each primitive at each time "
        "step,\nbefore and after aligning their timing",
        fontsize=9,
    )
    fig.colorbar(axes[0, 0].images[0], ax=axes, label="event intensity")
    _save_figure(fig, path)


def _plot_demo_primitives(true_components, model, path):
    from .metrics import match_primitives, primitive_similarity
    from .plotting._base import import_pyplot

    plt = import_pyplot()
    index_true, index_learned, similarity = match_primitives(
        true_components, model.components_
    )
    _, lag = primitive_similarity(true_components, model.components_, return_lags=True)
    n_channels, length = true_components.shape[1:]
    fig, axes = plt.subplots(
        n_channels,
        len(index_true),
        figsize=(2.2 * len(index_true), 1.8 * n_channels),
        squeeze=False,
        sharey=True,
    )
    for column, (i, j, s) in enumerate(
        zip(index_true, index_learned, similarity, strict=True)
    ):
        # The model is shift-invariant: draw each learned primitive at the lag
        # where it matches its true partner best.
        shifted = np.arange(model.components_.shape[2]) + lag[i, j]
        for d in range(n_channels):
            ax = axes[d, column]
            ax.plot(np.arange(length), true_components[i, d], color="0.6", label="true")
            ax.plot(shifted, model.components_[j, d], color="C0", label="learned")
            if d == 0:
                ax.set_title(f"primitive {j} (similarity {s:.2f})", fontsize=9)
    axes[0, 0].legend(fontsize=8)
    for d in range(n_channels):
        axes[d, 0].set_ylabel(f"channel {d}")
    for ax in axes[-1]:
        ax.set_xlabel("time step")
    fig.tight_layout()
    _save_figure(fig, path)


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
        _plot_demo_primitives(data.components, model, out_dir / "primitives.png")
        _plot_demo_alignment(pipe["aligner"], out_dir / "alignment.png")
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


# --------------------------------------------------------------- commands


def _cmd_demo(args):
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: it is a file; the demo writes into a folder.")
    summary = run_demo(
        Path(args.out), random_state=args.random_state, progress=_shows_progress(args)
    )
    _say(args, summary + f"written to {args.out}")


def _cmd_fit(args):
    from .persistence import _check_can_save, save_model

    # Everything that can be checked without the fit is checked first, so that
    # a wrong output path does not cost a fit.
    try:
        _check_can_save(args.out)
    except ImportError as exc:
        raise UserError(f"--out {args.out}: {exc}") from None
    X, y, channel_names = _load_data_args(args)
    model = _model_from_args(args, args.n_components, _shows_progress(args))
    saved = model
    with _progress_to_stderr(_shows_progress(args)):
        if args.generative:
            if y is None:
                raise UserError(
                    "--generative needs class labels: use character-trajectories, "
                    "a .csv with a letter column, a .mat file, or an .npz with y."
                )
            from .generation import make_generator

            saved = make_generator(
                args.generator, primitives=model, random_state=args.random_state
            ).fit(X, y)
            # For `generate`: the channel names of its CSV and the real letters
            # of the top row of its figure.
            saved.channel_names_ = list(channel_names)
            keep = np.concatenate(
                [np.flatnonzero(y == label)[:_N_EXAMPLES] for label in np.unique(y)]
            )
            saved.example_trajectories_ = X[keep]
            saved.example_labels_ = np.asarray(y)[keep]
        else:
            model.fit(X)
    save_model(saved, args.out)
    relative_error = (model.reconstruction_err_ / np.linalg.norm(X)) ** 2
    kind = "a generative pipeline with " if args.generative else ""
    _say(
        args,
        f"fitted {kind}{model.n_components} primitives of length "
        f"{model.atom_length} on {X.shape[0]} samples in {model.n_iter_} "
        f"iterations; relative reconstruction error ||V - R||^2 / ||V||^2 "
        f"{relative_error:.3f}; saved to {args.out}",
    )


# The table's error columns with their units (the CSV keeps the plain names).
_SELECT_K_HEADERS = {
    "mean_error": "held-out error",
    "std_error": "error std",
    "std_stability": "stability std",
}
# What each rule of select-k measures, for the lines under the table.
_CRITERION_TEXT = {
    "stability": "the largest K whose primitives come out the same on different "
    "folds (mean similarity within {stability_tol} of the most stable K)",
    "elbow": "the smallest K after which the next candidate lowers the held-out "
    "error by less than {rel_tol:.0%} of the error at K = {k_min}",
    "relative-decrease": "the paper's rule (Vollmer et al. 2012, Sec. 4): the "
    "smallest K after which each added primitive lowers the held-out error by "
    "less than {relative_decrease_tol:.0%} of the error so far",
}


def _edge_note(results, args):
    candidates = sorted(results["n_components"])
    chosen = results.attrs["best_n_components"]
    step = candidates[-1] - candidates[-2]
    if chosen == candidates[-1]:
        return (
            f"K = {chosen} is the largest candidate, so a larger K may be better "
            f"still; widen the grid, e.g. --k {candidates[0]}:"
            f"{candidates[-1] + 3 * step}:{step}."
        )
    return (
        f"K = {chosen} is the smallest candidate, so fewer primitives may do as "
        "well; widen the grid downwards, e.g. --k "
        f"{max(1, candidates[0] - 3 * step)}:{candidates[-1]}:{step}."
    )


def _select_k_report(results, args, edge_warnings):
    """The lines under the select-k table: units, the choice, the criteria."""
    k_min = int(results["n_components"].min())
    values = {
        "stability_tol": 0.02,
        "rel_tol": args.rel_tol,
        "relative_decrease_tol": args.relative_decrease_tol,
        "k_min": k_min,
    }
    choices = {
        "stability": results.attrs["stability"],
        "elbow": results.attrs["elbow"],
        "relative-decrease": results.attrs["relative_decrease"],
    }
    lines = [
        "held-out error: squared reconstruction error ||V - R||^2 per held-out "
        "trajectory (summed over channels and time steps, in squared units of "
        "the data), mean and std over the folds; stability: similarity of the "
        "primitives of different folds, 0 to 1",
        f"chosen n_components = {results.attrs['best_n_components']} "
        f"(criterion {args.criterion})",
    ]
    if len(set(choices.values())) > 1:
        lines.append("the criteria disagree:")
    else:
        lines.append("all criteria agree:")
    for name, k in choices.items():
        lines.append(f"  {name} {k}: {_CRITERION_TEXT[name].format(**values)}")
    lines += [f"note: {message}" for message in edge_warnings]
    return lines


def _cmd_select_k(args):
    from .model_selection import GridEdgeWarning, select_n_components

    if args.out:
        _check_output(args.out, (".csv",), "--out")
    X, y, _ = _load_data_args(args)
    # n_components is varied by the search; the fits report through its verbose.
    estimator = _model_from_args(args, n_components=1, progress=False)
    progress = _shows_progress(args)
    with (
        _progress_to_stderr(progress),
        warnings.catch_warnings(record=True) as caught,
    ):
        # The edge of the grid is reported under the table, in CLI terms.
        warnings.simplefilter("always", GridEdgeWarning)
        results = select_n_components(
            X,
            args.k,
            estimator=estimator,
            criterion=args.criterion.replace("-", "_"),
            cv=args.cv,
            n_init=args.n_init,
            rel_tol=args.rel_tol,
            relative_decrease_tol=args.relative_decrease_tol,
            n_jobs=args.n_jobs,
            random_state=args.random_state,
            verbose=int(progress),
        )
    edge_warnings = []
    for warning in caught:
        if issubclass(warning.category, GridEdgeWarning):
            edge_warnings.append(_edge_note(results, args))
        else:
            warnings.showwarning(
                warning.message, warning.category, warning.filename, warning.lineno
            )
    print(
        results.rename(columns=_SELECT_K_HEADERS).to_string(
            index=False, float_format="{:.4g}".format
        )
    )
    for line in _select_k_report(results, args, edge_warnings):
        print(line)
    if args.out:
        with atomic_write(args.out) as temporary:
            results.to_csv(temporary, index=False)


def _cmd_generate(args):
    from sklearn.pipeline import Pipeline

    import shiftnmf

    from .generation._generate import _SAMPLERS
    from .persistence import load_model

    _check_output(args.out, (".csv", ".npz"), "--out")
    if args.figure:
        _check_output(args.figure, (".png", ".pdf", ".svg"), "--figure")
    try:
        model = load_model(args.model)
    except FileNotFoundError as exc:
        raise UserError(str(exc)) from None
    except TypeError as exc:
        # skops refuses types it was not told to trust.
        raise UserError(f"{args.model}: {exc}") from None
    if not isinstance(model, Pipeline) or not isinstance(model.steps[-1][1], _SAMPLERS):
        raise UserError(
            f"{args.model} holds a {type(model).__name__}; generating needs a fitted "
            "pipeline ending in a WritingModeSampler or an IntegrateFireSampler, "
            "e.g. shiftnmf.make_generator() fitted with class labels (or the "
            "model of shiftnmf fit --generative)."
        )
    classes = model.steps[-1][1].classes_
    label = _match_label(args.class_label, classes)
    X, y = shiftnmf.generate(
        model, y=label, n_samples=args.n, random_state=args.random_state
    )
    write_trajectories(args.out, X, y, getattr(model, "channel_names_", None))
    _say(args, f"wrote {args.n} samples of class {label} to {args.out}")
    if args.figure:
        examples = getattr(model, "example_trajectories_", None)
        if examples is not None:
            examples = examples[np.asarray(model.example_labels_) == label]
        _plot_generated(X, label, examples, args.figure)
        real = (
            ""
            if examples is not None and len(examples)
            else " (no real letters in MODEL)"
        )
        _say(args, f"figure of their pen paths{real}: {args.figure}")


def _plot_generated(X, label, examples, path, n_cols=5):
    """One letter per panel: real examples in the top row, then generated ones."""
    from .plotting._base import import_pyplot, pen_path

    plt = import_pyplot()
    real = [] if examples is None else list(examples[:n_cols])
    n_cols = min(n_cols, max(len(X), len(real)))
    n_rows = int(np.ceil(len(X) / n_cols)) + bool(real)
    fig, axes = plt.subplots(
        n_rows,
        n_cols,
        figsize=(1.6 * n_cols + 0.6, 1.6 * n_rows + 0.5),
        squeeze=False,
    )
    cells = [(ax, None, False) for ax in axes.ravel()]
    if real:
        cells[: len(real)] = [(axes[0, i], x, True) for i, x in enumerate(real)]
    first = n_cols if real else 0
    for i, x in enumerate(X):
        cells[first + i] = (axes.ravel()[first + i], x, False)
    pens = [pen_path(x) for _, x, _ in cells if x is not None]
    # One scale for every panel, so that sizes can be compared.
    half = max(np.ptp(pen, axis=1).max() for pen in pens) / 2 * 1.1 or 1.0
    for ax, x, is_real in cells:
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_aspect("equal")
        if x is None:
            ax.axis("off")
            continue
        pen = pen_path(x)
        centre = (pen.max(axis=1) + pen.min(axis=1)) / 2
        ax.plot(*pen, color="black" if is_real else "C0", lw=1.2)
        ax.plot(*pen[:, :1], "o", color="C3", ms=3)
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
    if real:
        axes[0, 0].set_ylabel("real", fontsize=10)
    axes[first // n_cols, 0].set_ylabel("generated", fontsize=10)
    fig.suptitle(
        f"Class {label}: pen paths"
        + (" of real letters (top row) and" if real else " of")
        + f" {len(X)} generated letters; the red dot is where the pen starts",
        fontsize=9,
    )
    fig.tight_layout()
    _save_figure(fig, path)


def _match_label(text, classes):
    for label in classes:
        if str(label) == text:
            return label
    raise UserError(
        f"Unknown class {text!r}; the model knows {[str(c) for c in classes]}."
    )


# ----------------------------------------------------------------- parser


def _data_arguments(parser):
    parser.add_argument(
        "data",
        metavar="DATA",
        help=f"{CHARACTER_TRAJECTORIES!r} (the UCI handwriting data set) or a "
        ".npz (array 'X', optional labels 'y'), .csv (columns sample, t, one per "
        "channel, optional letter) or .mat (UCI mixoutALL_shifted layout) file",
    )
    parser.add_argument(
        "--data-home",
        metavar="DIR",
        help="folder of the Character Trajectories files, directly or in its "
        "uci_rebuilt/ and uea/ sub-folders (default: $SHIFTNMF_DATA or "
        "~/shiftnmf_data; downloaded there when missing)",
    )
    parser.add_argument(
        "--classes",
        metavar="CLASSES",
        help="character-trajectories only: the first N letters (e.g. 5) or a list "
        "such as a,b,c",
    )
    parser.add_argument(
        "--channels",
        metavar="NAMES",
        type=lambda text: text.split(","),
        help="character-trajectories and .mat: channels to use, e.g. x,y,force "
        "(default x,y)",
    )


def _model_arguments(parser, *, with_k):
    # The estimator's own defaults, so that the command and the class agree.
    defaults = ShiftSemiNMF().get_params()
    if with_k:
        parser.add_argument(
            "--n-components",
            "-k",
            type=_positive_int,
            required=True,
            metavar="K",
            help="number of primitives",
        )
    parser.add_argument(
        "--atom-length",
        type=_positive_int,
        default=defaults["atom_length"],
        metavar="L",
        help="primitive length in time steps (default: %(default)s)",
    )
    parser.add_argument(
        "--alpha",
        type=float,
        default=defaults["alpha"],
        help="L1 weight on the activations (default: %(default)s)",
    )
    parser.add_argument(
        "--competition",
        type=float,
        default=defaults["competition"],
        help="weight of the local competition penalty (default: %(default)s)",
    )
    parser.add_argument(
        "--competition-width",
        type=float,
        default=None,
        metavar="W",
        help="width of the competition kernel (default: 2 * atom length)",
    )
    parser.add_argument(
        "--max-iter",
        type=_positive_int,
        default=defaults["max_iter"],
        help="maximum iterations of a fit (default: %(default)s)",
    )
    parser.add_argument(
        "--tol",
        type=float,
        default=defaults["tol"],
        help="relative objective decrease that stops a fit (default: %(default)s)",
    )
    parser.add_argument(
        "--random-state",
        type=int,
        default=0,
        metavar="SEED",
        help="seed (default: %(default)s)",
    )


def build_parser():
    """The argument parser of the ``shiftnmf`` command."""
    from . import __version__

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="no progress and no messages (results and files are still written)",
    )
    parser = argparse.ArgumentParser(
        prog="shiftnmf",
        description="Learn motion primitives from movement recordings, choose "
        "their number, and generate new movements.",
        epilog="Run 'shiftnmf COMMAND --help' for the options of a command.",
    )
    parser.add_argument("--version", action="version", version=__version__)
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    demo = commands.add_parser(
        "demo",
        parents=[common],
        help="learn, align and generate on built-in synthetic data (offline, ~5 s)",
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
    demo.add_argument(
        "--random-state",
        type=int,
        default=0,
        metavar="SEED",
        help="seed of the data and the fit (default: %(default)s)",
    )
    demo.set_defaults(run=_cmd_demo)

    fit = commands.add_parser(
        "fit",
        parents=[common],
        help="fit a ShiftSemiNMF (or, with --generative, the whole model) and save it",
        description="Fit ShiftSemiNMF to DATA and save it to MODEL (.skops: safe "
        "to load, needs shiftnmf[persist]; any other name: a joblib pickle).",
    )
    _data_arguments(fit)
    _model_arguments(fit, with_k=True)
    fit.add_argument("--out", required=True, metavar="MODEL", help="model file")
    fit.add_argument(
        "--generative",
        action="store_true",
        help="fit the whole model (primitives, per-class alignment and a "
        "sampler of events, see --generator) so that `shiftnmf generate MODEL` "
        "works; needs class labels in DATA",
    )
    fit.add_argument(
        "--generator",
        choices=("modes", "paper", "neighbourhoods"),
        default="modes",
        help="with --generative: the writing-mode sampler (modes), the paper's "
        "integrate-and-fire model (paper) or integrate-and-fire driven by "
        "neighbourhoods (default: %(default)s; see shiftnmf.make_generator)",
    )
    fit.set_defaults(run=_cmd_fit)

    select = commands.add_parser(
        "select-k",
        parents=[common],
        help="cross-validated error and primitive stability for several K",
        description="For each K, fit on cross-validation training folds and "
        "report the held-out reconstruction error and the stability of the "
        "primitives across folds; print the table and the chosen K.",
    )
    _data_arguments(select)
    select.add_argument(
        "--k",
        type=_parse_k,
        required=True,
        metavar="SPEC",
        help="candidates: START:STOP[:STEP] with STOP included (e.g. 5:30:5), or "
        "a list such as 3,4,8",
    )
    _model_arguments(select, with_k=False)
    select.add_argument(
        "--criterion",
        choices=("stability", "elbow", "relative-decrease"),
        default="stability",
        help="rule for the chosen K: stability of the primitives across folds, "
        "the elbow of the held-out error, or the paper's relative-decrease "
        "stopping rule (default: %(default)s)",
    )
    select.add_argument(
        "--cv", type=_positive_int, default=5, help="folds (default: %(default)s)"
    )
    select.add_argument(
        "--n-init",
        type=_positive_int,
        default=1,
        help="restarts per fit, best kept (default: %(default)s)",
    )
    select.add_argument(
        "--rel-tol",
        type=float,
        default=0.05,
        help="tolerance of the elbow rule: smallest decrease of the held-out "
        "error per grid step, as a fraction of the error at the smallest K "
        "(default: %(default)s)",
    )
    select.add_argument(
        "--relative-decrease-tol",
        type=float,
        default=0.01,
        metavar="TOL",
        help="tolerance of the relative-decrease rule: smallest decrease of the "
        "held-out error per added primitive, as a fraction of the current error "
        "(default: %(default)s)",
    )
    select.add_argument(
        "--n-jobs",
        type=int,
        default=None,
        metavar="N",
        help="parallel fits (-1: all cores; default: 1)",
    )
    select.add_argument("--out", metavar="CSV", help="also write the table here")
    select.set_defaults(run=_cmd_select_k)

    generate = commands.add_parser(
        "generate",
        parents=[common],
        help="generate new movements of a class from a fitted pipeline",
        description="Generate N trajectories of a class from MODEL, a fitted "
        "pipeline ShiftSemiNMF -> ActivityAligner -> sampler (from `shiftnmf fit "
        "--generative`, or shiftnmf.make_generator() saved with "
        "shiftnmf.persistence.save_model).",
    )
    generate.add_argument("model", metavar="MODEL", help="model file")
    generate.add_argument(
        "--class",
        dest="class_label",
        required=True,
        metavar="LABEL",
        help="class to generate, e.g. a",
    )
    generate.add_argument(
        "--n",
        type=_positive_int,
        default=10,
        help="number of samples (default: %(default)s)",
    )
    generate.add_argument(
        "--out", required=True, metavar="FILE", help="output file, .csv or .npz"
    )
    generate.add_argument(
        "--figure",
        metavar="PNG",
        help="also draw the pen paths here (.png, .pdf or .svg): one letter per "
        "panel, below a row of real letters of the class when the model holds "
        "them (models of shiftnmf fit --generative do)",
    )
    generate.add_argument(
        "--random-state",
        type=int,
        default=0,
        metavar="SEED",
        help="seed (default: %(default)s)",
    )
    generate.set_defaults(run=_cmd_generate)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    print(f"shiftnmf: warning: {message}", file=sys.stderr if file is None else file)


def main(argv=None):
    """Run the ``shiftnmf`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            # One line per warning (e.g. no convergence), not the source line.
            warnings.showwarning = _show_warning
            args.run(args)
    except KeyboardInterrupt:
        print("shiftnmf: interrupted", file=sys.stderr)
        return _EXIT_INTERRUPTED
    except (UserError, ValueError, OSError, ImportError) as exc:
        # ValueError covers invalid estimator parameters and malformed data
        # (ModelFileError included), OSError missing or unwritable files and
        # failed downloads. Messages from below (parsers, scipy) may span lines.
        message = " ".join(str(exc).split())
        print(f"shiftnmf {args.command}: error: {message}", file=sys.stderr)
        return _EXIT_ERROR
    return 0
