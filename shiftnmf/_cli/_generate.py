"""``shiftnmf generate``: new movements of a class from a fitted pipeline."""

import numpy as np
from sklearn.exceptions import NotFittedError

from .. import check_generative_pipeline, generate
from ..datasets import character_trajectories_channels
from ..generation._registry import sampler_names
from ..persistence import load_model
from ..plotting import plot_generated_letters
from ._common import (
    UserError,
    check_output,
    check_plotting,
    positive_int,
    random_state_argument,
    save_figure,
    say,
)
from ._files_io import write_trajectories


def add_parser(commands, parents):
    """Add the ``generate`` command to the sub-parsers ``commands``."""
    generate = commands.add_parser(
        "generate",
        parents=parents,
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
        type=positive_int,
        default=10,
        help="number of samples (default: %(default)s)",
    )
    generate.add_argument(
        "--out", required=True, metavar="FILE", help="output file, .csv or .npz"
    )
    generate.add_argument(
        "--figure",
        metavar="PNG",
        help="also draw the movements here (.png, .pdf or .svg): one per panel, "
        "below a row of real ones of the class when the model holds them "
        "(models of shiftnmf fit --generative do)",
    )
    generate.add_argument(
        "--figure-space",
        choices=("auto", "pen", "velocity"),
        default="auto",
        help="what a panel of --figure shows: the pen path that the first two "
        "channels (x and y velocity) trace, or every channel over time; auto: "
        "the pen path when the model's first two channels are named x and y "
        "velocity (Character Trajectories, or two or three unnamed channels), "
        "else the channels (default: %(default)s)",
    )
    generate.add_argument(
        "--no-noise",
        action="store_true",
        help="leave out the noise of a model fitted with --noise: the movements "
        "as the primitives give them",
    )
    random_state_argument(generate)
    generate.set_defaults(run=_cmd_generate)


def _cmd_generate(args):
    check_output(args.out, (".csv", ".npz"), "--out")
    if args.figure:
        check_output(args.figure, (".png", ".pdf", ".svg"), "--figure")
        check_plotting("--figure")
    try:
        model = load_model(args.model)
    except FileNotFoundError as exc:
        raise UserError(str(exc)) from None
    except TypeError as exc:
        # skops refuses types it was not told to trust.
        raise UserError(f"{args.model}: {exc}") from None
    try:
        sampler = check_generative_pipeline(model)
    except (TypeError, ValueError, NotFittedError):
        raise UserError(
            f"{args.model} holds a {type(model).__name__}; generating needs a fitted "
            f"pipeline ending in a sampler such as a {sampler_names()}, e.g. "
            "shiftnmf.make_generator() fitted with class labels (or the model of "
            "shiftnmf fit --generative)."
        ) from None
    classes = sampler.classes_
    label = _match_label(args.class_label, classes)
    noise = None if args.no_noise else getattr(model, "residual_noise_", None)
    X, y = generate(
        model, y=label, n_samples=args.n, noise=noise, random_state=args.random_state
    )
    write_trajectories(args.out, X, y, getattr(model, "channel_names_", None))
    with_noise = " with the residual's noise" if noise is not None else ""
    say(args, f"wrote {args.n} samples of class {label}{with_noise} to {args.out}")
    if args.figure:
        examples = getattr(model, "example_trajectories_", None)
        if examples is not None:
            examples = examples[np.asarray(model.example_labels_) == label]
        names = getattr(model, "channel_names_", None)
        space = args.figure_space
        if space == "auto":
            space = "pen" if _is_pen(names, X.shape[1]) else "velocity"
        if space == "pen" and X.shape[1] < 2:
            raise UserError(
                "--figure-space pen needs the x and y velocity in the first two "
                f"channels; the model has {X.shape[1]}: use --figure-space velocity."
            )
        figure = plot_generated_letters(
            X, label, examples=examples, space=space, channel_names=names
        )
        save_figure(figure, args.figure)
        real = "" if examples is not None and len(examples) else " (none real in MODEL)"
        what = "pen paths" if space == "pen" else "channels over time"
        say(args, f"figure of their {what}{real}: {args.figure}")


def _is_pen(channel_names, n_channels):
    """Whether the first two channels are the pen's x and y velocity."""
    pen = character_trajectories_channels()[:2]
    if channel_names is None:
        return 2 <= n_channels <= 3
    return [str(name) for name in channel_names[:2]] == pen


def _match_label(text, classes):
    for label in classes:
        if str(label) == text:
            return label
    raise UserError(
        f"Unknown class {text!r}; the model knows {[str(c) for c in classes]}."
    )
