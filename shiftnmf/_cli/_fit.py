"""``shiftnmf fit``: fit the primitives (or the whole generative model) and save it."""

import numpy as np

from ..generation import ResidualNoise, make_generator
from ..generation._registry import DEFAULT_GENERATOR, GENERATORS
from ..persistence import check_can_save, save_model
from ._common import (
    UserError,
    data_arguments,
    log,
    model_arguments,
    model_from_args,
    progress_to_stderr,
    say,
    shows_progress,
)
from ._files_io import load_data_args

# Real letters per class that `fit --generative` keeps in the model, for the top
# row of `generate --figure`.
_N_EXAMPLES = 5


def add_parser(commands, parents):
    """Add the ``fit`` command to the sub-parsers ``commands``."""
    fit = commands.add_parser(
        "fit",
        parents=parents,
        help="fit a ShiftSemiNMF (or, with --generative, the whole model) and save it",
        description="Fit ShiftSemiNMF to DATA and save it to MODEL (.skops: safe "
        "to load, needs shiftnmf[persist]; any other name: a joblib pickle).",
    )
    data_arguments(fit)
    model_arguments(fit, with_k=True)
    fit.add_argument(
        "--alpha-scale",
        choices=("absolute", "max"),
        default="absolute",
        help="how --alpha is read: the L1 weight itself (absolute), or a fraction "
        "of alpha_max, the weight above which every code of DATA is zero (max: "
        "the same fraction suits data of any scale, e.g. --alpha 0.05; see "
        "ShiftSemiNMF's alpha_scale) (default: %(default)s)",
    )
    fit.add_argument("--out", required=True, metavar="MODEL", help="model file")
    fit.add_argument(
        "--generative",
        action="store_true",
        help="fit the whole model (primitives, per-class alignment and a "
        "sampler of events, see --generator) so that `shiftnmf generate MODEL` "
        "works; needs class labels in DATA",
    )
    generators = ", ".join(
        f"{entry.summary} ({name})" for name, entry in GENERATORS.items()
    )
    fit.add_argument(
        "--generator",
        choices=tuple(GENERATORS),
        default=DEFAULT_GENERATOR,
        help=f"with --generative: {generators} (default: %(default)s; see "
        "shiftnmf.make_generator); the primitives' options not given take the "
        "generator's own",
    )
    fit.add_argument(
        "--noise",
        action="store_true",
        help="with --generative: also learn each class's noise, what the "
        "primitives leave out of DATA (a ResidualNoise), which `shiftnmf "
        "generate` then adds; for recordings such as accelerometers, not for "
        "movements that stop within the series (letters)",
    )
    fit.set_defaults(run=_cmd_fit)


def _cmd_fit(args):
    # Everything that can be checked without the fit is checked first, so that
    # a wrong output path does not cost a fit.
    try:
        check_can_save(args.out)
    except ImportError as exc:
        raise UserError(f"--out {args.out}: {exc}") from None
    if args.noise and not args.generative:
        raise UserError("--noise is part of the generative model: add --generative.")
    X, y, channel_names = load_data_args(args)
    model = model_from_args(args, args.n_components, shows_progress(args))
    model.set_params(alpha_scale=args.alpha_scale)
    taken = {}  # the generator's preset options the fit takes
    if args.generative:
        # The generator's own lower-layer settings (the paper's: no debiasing,
        # no re-seeding, ...) for the options not typed; K and every option
        # typed are the user's.
        preset = GENERATORS[args.generator].primitives()
        preset.pop("n_components", None)
        taken = {k: v for k, v in preset.items() if k not in args.given}
        model.set_params(**taken)
    log.info(
        f"fit: {model.n_components} primitives of length {model.atom_length} on "
        f"{len(X)} samples, at most {model.max_iter} iterations"
        + (f", then the {args.generator} generator" if args.generative else "")
    )
    if taken:
        # Said, not silent: "modes"' layer suits velocities (letters) only.
        log.info(
            f"fit: the {args.generator} generator's lower layer: "
            + ", ".join(f"{k}={v!r}" for k, v in taken.items())
            + " (type an option to set it otherwise)"
        )
    saved = model
    with progress_to_stderr(shows_progress(args)):
        if args.generative:
            if y is None:
                raise UserError(
                    "--generative needs class labels: use character-trajectories, "
                    "a .csv with a letter column, a .mat file, or an .npz with y."
                )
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
            if args.noise:
                residual = model._residual(X, model.transform(X))
                saved.residual_noise_ = ResidualNoise(
                    random_state=args.random_state
                ).fit(residual, y)
        else:
            model.fit(X)
    save_model(saved, args.out)
    relative_error = (model.reconstruction_err_ / np.linalg.norm(X)) ** 2
    kind = "a generative pipeline with " if args.generative else ""
    # A relative alpha is resolved on the data; the user sees the weight used.
    weight = (
        f"; alpha {model.alpha:g} of alpha_max = {model.alpha_:.4g}"
        if args.alpha_scale == "max"
        else ""
    )
    say(
        args,
        f"fitted {kind}{model.n_components} primitives of length "
        f"{model.atom_length} on {X.shape[0]} samples in {model.n_iter_} "
        f"iterations{weight}; relative reconstruction error ||V - R||^2 / "
        f"||V||^2 {relative_error:.3f}; saved to {args.out}",
    )
