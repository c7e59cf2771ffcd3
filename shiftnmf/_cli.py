"""The ``shiftnmf`` command line: demo, fit, select-k and generate.

Results go to stdout and files; progress (fit iterations, fits of a search) goes
to stderr, and only when stderr is a terminal and ``--quiet`` is not given. User
errors (bad arguments, missing or unreadable files) end with a one-line message
and a non-zero exit status, never a traceback.
"""

import argparse
import contextlib
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from ._shift_semi_nmf import ShiftSemiNMF
from ._validation import pad_trajectories

CHARACTER_TRAJECTORIES = "character-trajectories"
_LABEL_COLUMNS = ("letter", "label")
# Status codes: argparse uses 2 for bad arguments; 1 is every other user error.
_EXIT_ERROR = 1
_EXIT_INTERRUPTED = 130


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
    if X.ndim not in (2, 3) or not np.issubdtype(X.dtype, np.number):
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
    names = [f"channel {c}" for c in range(X.shape[1])]
    return X, y, names


def _read_csv(path):
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise UserError(f"Cannot read {path} as CSV: {exc}") from None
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
    if frame[channels].isna().any().any():
        raise UserError(f"{path} has missing values in the channel columns.")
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
    from .datasets._character_trajectories import (
        CHANNEL_NAMES,
        _core_span,
        _read_uci,
        _resolve_channels,
    )

    index = _resolve_channels(channels)
    try:
        cells, codes, key = _read_uci(path)
    except NotImplementedError as exc:
        # scipy raises this for MATLAB v7.3 (HDF5) files.
        raise UserError(f"Cannot read {path}: {exc}") from None
    trimmed = []
    for cell in cells:
        start, stop = _core_span(cell)
        trimmed.append(cell[index, start:stop])
    X, _ = pad_trajectories(trimmed, dtype=np.float64)
    return X, np.asarray(key)[codes - 1], [CHANNEL_NAMES[c] for c in index]


def load_data(spec, *, data_home=None, classes=None, channels=None):
    """Trajectories, labels (or None) and channel names named by ``spec``.

    ``spec`` is ``character-trajectories`` (the loader, with ``data_home`` and
    ``classes``) or a ``.npz``, ``.csv`` or ``.mat`` file.
    """
    channels = ("x velocity", "y velocity") if channels is None else channels
    if spec == CHARACTER_TRAJECTORIES:
        from .datasets import fetch_character_trajectories

        data = fetch_character_trajectories(
            data_home=data_home, classes=classes, channels=channels
        )
        return data.data, data.target, list(data.channel_names)
    if classes is not None:
        raise UserError("--classes only applies to character-trajectories.")
    path = Path(spec)
    if not path.is_file():
        raise UserError(
            f"No data file {spec!r} (and it is not {CHARACTER_TRAJECTORIES!r})."
        )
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


def write_trajectories(path, X, y, channel_names=None):
    """Write trajectories to ``.csv`` (the loader's long format) or ``.npz``."""
    path = Path(path)
    suffix = path.suffix.lower()
    X = np.asarray(X)
    if suffix == ".npz":
        np.savez(path, X=X, y=np.asarray(y))
        return path
    if suffix != ".csv":
        raise UserError(f"Cannot write {path.suffix!r} files; use .csv or .npz.")
    if channel_names is None:
        channel_names = [f"channel {c}" for c in range(X.shape[1])]
    sample, t = np.divmod(np.arange(X.shape[0] * X.shape[2]), X.shape[2])
    columns = {"sample": sample, "t": t}
    for c, name in enumerate(channel_names):
        columns[name] = X[sample, c, t]
    columns["letter"] = np.asarray(y)[sample]
    pd.DataFrame(columns).to_csv(path, index=False)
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
    from .model_selection import match_primitives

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

    from ._aligner import ActivityAligner
    from ._generate import generate
    from ._sampler import IntegrateFireSampler
    from .model_selection import match_primitives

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
    from .plotting import plot_letter_grid
    from .plotting._base import import_pyplot

    ax = plot_letter_grid(
        generated, labels, reference=(data.data, data.target), n_per_class=5
    )
    ax.figure.savefig(path, dpi=100)
    import_pyplot().close(ax.figure)


def _plot_demo_primitives(true_components, model, path):
    from .model_selection import _similarity_and_lag, match_primitives
    from .plotting._base import import_pyplot

    plt = import_pyplot()
    index_true, index_learned, similarity = match_primitives(
        true_components, model.components_
    )
    _, lag = _similarity_and_lag(true_components, model.components_)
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
    fig.savefig(path, dpi=100)
    plt.close(fig)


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
    _, (generated, labels), generate_lines = _demo_generate(
        data, model, codes, random_state
    )
    lines += generate_lines
    figures = []
    out_dir.mkdir(parents=True, exist_ok=True)
    np.savez(out_dir / "generated.npz", X=generated, y=labels)
    try:
        _plot_demo_primitives(data.components, model, out_dir / "primitives.png")
        _plot_demo_generated(data, generated, labels, out_dir / "generated.png")
        figures += ["primitives.png", "generated.png"]
    except ImportError:
        lines.append(
            "figures: skipped (matplotlib missing; pip install shiftnmf[plot])"
        )
    if figures:
        lines.append(f"figures: {', '.join(figures)}")
    summary = "\n".join(lines) + "\n"
    (out_dir / "summary.txt").write_text(summary)
    return summary


# --------------------------------------------------------------- commands


def _cmd_demo(args):
    summary = run_demo(
        Path(args.out), random_state=args.random_state, progress=_shows_progress(args)
    )
    _say(args, summary + f"written to {args.out}")


def _cmd_fit(args):
    from .persistence import save_model

    X, y, _ = _load_data_args(args)
    model = _model_from_args(args, args.n_components, _shows_progress(args))
    saved = model
    with _progress_to_stderr(_shows_progress(args)):
        if args.generative:
            if y is None:
                raise UserError(
                    "--generative needs class labels: use character-trajectories, "
                    "a .csv with a letter column, a .mat file, or an .npz with y."
                )
            from sklearn.pipeline import make_pipeline

            from ._aligner import ActivityAligner
            from ._sampler import IntegrateFireSampler

            saved = make_pipeline(
                model,
                ActivityAligner(),
                IntegrateFireSampler(random_state=args.random_state),
            ).fit(X, y)
        else:
            model.fit(X)
    try:
        save_model(saved, args.out)
    except ImportError as exc:
        raise UserError(str(exc)) from None
    relative_error = (model.reconstruction_err_ / np.linalg.norm(X)) ** 2
    kind = "a generative pipeline with " if args.generative else ""
    _say(
        args,
        f"fitted {kind}{model.n_components} primitives of length "
        f"{model.atom_length} on {X.shape[0]} samples in {model.n_iter_} "
        f"iterations; relative reconstruction error ||V - R||^2 / ||V||^2 "
        f"{relative_error:.3f}; saved to {args.out}",
    )


def _cmd_select_k(args):
    from .model_selection import select_n_components

    X, y, _ = _load_data_args(args)
    # n_components is varied by the search; the fits report through its verbose.
    estimator = _model_from_args(args, n_components=1, progress=False)
    progress = _shows_progress(args)
    with _progress_to_stderr(progress):
        results = select_n_components(
            X,
            args.k,
            estimator=estimator,
            criterion=args.criterion,
            cv=args.cv,
            n_init=args.n_init,
            rel_tol=args.rel_tol,
            n_jobs=args.n_jobs,
            random_state=args.random_state,
            verbose=int(progress),
        )
    print(results.to_string(index=False, float_format="{:.4g}".format))
    print(
        f"chosen n_components = {results.attrs['best_n_components']} "
        f"(criterion {args.criterion}; elbow {results.attrs['elbow']}, "
        f"stability {results.attrs['stability']})"
    )
    if args.out:
        results.to_csv(args.out, index=False)


def _cmd_generate(args):
    from sklearn.pipeline import Pipeline

    import shiftnmf

    from ._sampler import IntegrateFireSampler
    from .persistence import load_model

    try:
        model = load_model(args.model)
    except FileNotFoundError as exc:
        raise UserError(str(exc)) from None
    if not isinstance(model, Pipeline) or not isinstance(
        model.steps[-1][1], IntegrateFireSampler
    ):
        raise UserError(
            f"{args.model} holds a {type(model).__name__}; generating needs a fitted "
            "pipeline ending in an IntegrateFireSampler, e.g. make_pipeline("
            "ShiftSemiNMF(), ActivityAligner(), IntegrateFireSampler()) fitted with "
            "class labels."
        )
    classes = model.steps[-1][1].classes_
    label = _match_label(args.class_label, classes)
    X, y = shiftnmf.generate(
        model, y=label, n_samples=args.n, random_state=args.random_state
    )
    write_trajectories(args.out, X, y)
    if args.figure:
        from .plotting import plot_trajectories
        from .plotting._base import import_pyplot

        plt = import_pyplot()
        ax = plot_trajectories(X, space="pen")
        ax.set_title(f"{args.n} generated samples of class {label}")
        ax.figure.savefig(args.figure, dpi=100)
        plt.close(ax.figure)
    _say(args, f"wrote {args.n} samples of class {label} to {args.out}")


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
        help="folder of the Character Trajectories files (default: $SHIFTNMF_DATA "
        "or ~/shiftnmf_data; downloaded there when missing)",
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
        "movements (generated.npz) and figures of true vs learned primitives and "
        "of generated vs real movements (primitives.png, generated.png; need "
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
        help="fit the whole model (primitives, per-class alignment and the "
        "integrate-and-fire sampler) so that `shiftnmf generate MODEL` works; "
        "needs class labels in DATA",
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
        choices=("stability", "elbow"),
        default="stability",
        help="rule for the chosen K (default: %(default)s)",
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
        help="tolerance of the elbow rule (default: %(default)s)",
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
        "pipeline ShiftSemiNMF -> ActivityAligner -> IntegrateFireSampler.",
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
        "--figure", metavar="PNG", help="also plot the pen paths to this image"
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
        # ValueError covers invalid estimator parameters and malformed data,
        # OSError missing or unwritable files and failed downloads.
        print(f"shiftnmf {args.command}: error: {exc}", file=sys.stderr)
        return _EXIT_ERROR
    return 0
