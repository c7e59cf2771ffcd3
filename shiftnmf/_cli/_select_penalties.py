"""``shiftnmf select-penalties``: alpha, competition, K and L at a target sparsity."""

import argparse
import inspect

from .. import ShiftSemiNMF
from .._files import atomic_write
from ..generation._registry import GENERATORS
from ..metrics import series_classifier, spectrum_classifier
from ..model_selection import select_penalties
from ..model_selection._penalties import (
    _DEFAULT_FOLDS,
    _REPEAT_FOLDS_UP_TO,
    _generator_names,
    default_fold_repeats,
)
from ._common import (
    _fraction_or_none,
    boundary_argument,
    check_output,
    data_arguments,
    log,
    max_iter_argument,
    n_jobs_argument,
    non_negative_int,
    positive_int,
    random_state_argument,
)
from ._files_io import load_data_args

# The table's columns with their meaning (the CSV keeps the plain names).
_HEADERS = {
    "n_components": "K",
    "atom_length": "L",
    "alpha_fraction": "alpha/alpha_max",
    "mean_error": "held-out rel. error",
    "std_error": "error std",
    "share_nonzero": "non-zero share",
    "events_per_series": "events/series",
    "mean_tstr": "TSTR",
    "std_tstr": "TSTR std",
    "mean_trtr": "TRTR",
    "min_energy_ratio": "energy min",
    "max_energy_ratio": "energy max",
    "mean_recognised": "recognised",
    "sparse_enough": "sparse",
}


def _list_of(kind, name):
    def parse(text):
        try:
            values = [kind(part) for part in text.split(",")]
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a comma-separated list of {name}"
            ) from None
        if any(value < 0 for value in values):
            raise argparse.ArgumentTypeError(f"{text!r} must hold no negative value")
        return values

    return parse


# The TSTR classifiers of --classifier.
_CLASSIFIERS = {"series": series_classifier, "spectrum": spectrum_classifier}


def _generators(text):
    try:
        return _generator_names(text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a comma-separated list of distinct generators, "
            f"each one of {', '.join(GENERATORS)}"
        ) from None


def add_parser(commands, parents):
    """Add the ``select-penalties`` command to the sub-parsers ``commands``."""
    defaults = ShiftSemiNMF().get_params()
    select = commands.add_parser(
        "select-penalties",
        parents=parents,
        help="choose alpha, competition, K and L by held-out error at a sparsity",
        description="For each combination of the candidates, fit on "
        "cross-validation training folds and report the held-out relative error "
        "and the sparsity of the codes; choose the lowest error among the "
        "combinations sparse enough (or, with --criterion tstr, the one, with the "
        "generator, whose generated series teach a classifier best, among those "
        "within --max-error and, if any, --max-energy-deviation and "
        "--max-recognition-gap). alpha is "
        "searched as a fraction of "
        "alpha_max, the weight at which all codes vanish, so the same fractions "
        "suit data of any scale.",
    )
    data_arguments(select)
    _candidate_arguments(select, defaults)
    _target_arguments(select)
    _fit_arguments(select, defaults)
    random_state_argument(select)
    select.add_argument("--out", metavar="CSV", help="also write the table here")
    select.set_defaults(run=_cmd_select_penalties)


def _candidate_arguments(select, defaults):
    """The candidate lists, each defaulting to the estimator's or the helper's."""
    helper = inspect.signature(select_penalties).parameters
    select.add_argument(
        "--k",
        type=_list_of(int, "ints"),
        default=[defaults["n_components"]],
        metavar="LIST",
        help="candidate numbers of primitives, e.g. 4,8 (default: %(default)s)",
    )
    select.add_argument(
        "--atom-length",
        type=_list_of(int, "ints"),
        default=[defaults["atom_length"]],
        metavar="LIST",
        help="candidate primitive lengths in time steps (default: %(default)s)",
    )
    select.add_argument(
        "--alpha-fractions",
        type=_list_of(float, "numbers"),
        default=list(helper["alpha_fractions"].default),
        metavar="LIST",
        help="candidate L1 weights as fractions of alpha_max, below 1 "
        "(default: %(default)s)",
    )
    select.add_argument(
        "--competition",
        type=_list_of(float, "numbers"),
        default=list(helper["competition_list"].default),
        metavar="LIST",
        help="candidate competition weights (default: %(default)s)",
    )


def _target_arguments(select):
    """The sparsity target and the error above which a choice is poor."""
    helper = inspect.signature(select_penalties).parameters
    select.add_argument(
        "--max-share-nonzero",
        type=float,
        default=helper["max_share_nonzero"].default,
        metavar="SHARE",
        help="largest share of non-zero code entries of a sparse enough fit "
        "(default: %(default)s)",
    )
    select.add_argument(
        "--max-events",
        type=float,
        default=helper["max_events_per_series"].default,
        metavar="N",
        help="largest number of events per series of a sparse enough fit "
        "(default: no limit)",
    )
    select.add_argument(
        "--max-error",
        type=float,
        default=helper["max_error"].default,
        help="held-out relative error above which the chosen fit is called poor "
        "(default: %(default)s)",
    )
    select.add_argument(
        "--grid-extensions",
        type=non_negative_int,
        default=helper["grid_extensions"].default,
        metavar="N",
        help="most times a candidate list is widened past a chosen end, K "
        "doubled or halved, the alpha fraction halved or doubled, the "
        "competition doubled; 0: the grid as given (default: %(default)s)",
    )
    select.add_argument(
        "--criterion",
        choices=("error", "tstr"),
        default=helper["criterion"].default,
        help="what chooses among the sparse enough candidates: the held-out "
        "error, or (tstr, needs class labels in DATA) how well a classifier "
        "trained on their generated series recognises the held-out real ones, "
        "among those within --max-error (default: %(default)s)",
    )
    select.add_argument(
        "--generator",
        type=_generators,
        default=[helper["generator"].default],
        metavar="NAME[,NAME...]",
        help="with --criterion tstr: the generator whose series are judged "
        "(rhythm for periodic movements, blocks for ongoing activities), or "
        "several, comma-separated, among which the helper also chooses; "
        f"one of {', '.join(GENERATORS)} (default: {helper['generator'].default})",
    )
    select.add_argument(
        "--classifier",
        choices=tuple(_CLASSIFIERS),
        default="series",
        help="with --criterion tstr: the TSTR classifier, by the series "
        "resampled in time, or by the power of each channel in frequency bands, "
        "blind to the phase (ongoing and rhythmic movements) (default: "
        "%(default)s)",
    )
    select.add_argument(
        "--max-energy-deviation",
        type=float,
        default=helper["max_energy_deviation"].default,
        metavar="D",
        help="with --criterion tstr: candidates whose generated series' mean "
        "energy lies further than this fraction from the real class's, in some "
        "class, are passed over when others are within it (default: "
        "%(default)s)",
    )
    select.add_argument(
        "--max-recognition-gap",
        type=_fraction_or_none,
        default=helper["max_recognition_gap"].default,
        metavar="G",
        help="with --criterion tstr: candidates whose generated series a "
        "classifier trained on real ones recognises more or less often than "
        "held-out real series, by more than G, are passed over when others "
        "are within it; 'none' compares no recognition (default: "
        "%(default)s)",
    )
    select.add_argument(
        "--noise",
        action="store_true",
        help="with --criterion tstr: add to the generated series the noise of "
        "the training series' residuals, as a model fitted with `fit "
        "--generative --noise` generates them",
    )


def _fit_arguments(select, defaults):
    """How each candidate is fitted: folds, restarts, iterations, parallel fits."""
    helper = inspect.signature(select_penalties).parameters
    select.add_argument(
        "--cv",
        type=positive_int,
        default=helper["cv"].default,
        help=f"folds (default: {_DEFAULT_FOLDS}, drawn twice over with --criterion "
        f"tstr on at most {_REPEAT_FOLDS_UP_TO} samples)",
    )
    select.add_argument(
        "--n-init",
        type=positive_int,
        default=defaults["n_init"],
        help="restarts per fit, best kept (default: %(default)s)",
    )
    boundary_argument(select)
    max_iter_argument(select)
    n_jobs_argument(select)


def _cmd_select_penalties(args):
    if args.out:
        check_output(args.out, (".csv",), "--out")
    X, y, _ = load_data_args(args)
    estimator = ShiftSemiNMF(
        n_init=args.n_init, max_iter=args.max_iter, boundary=args.boundary,
        random_state=args.random_state,
    )  # fmt: skip
    n_candidates = (
        len(args.k) * len(args.atom_length) * len(args.alpha_fractions)
        * len(args.competition)
    )  # fmt: skip
    splits = args.cv or _DEFAULT_FOLDS * default_fold_repeats(args.criterion, len(X))
    log.info(
        f"select-penalties: {n_candidates} candidates x {splits} splits = "
        f"{n_candidates * splits} fits on {len(X)} samples, more if the grid "
        "is widened"
    )
    # A PenaltyChoiceWarning (poor or dense) is printed as a warning line.
    results = select_penalties(
        X,
        y,
        estimator=estimator,
        n_components_list=args.k,
        atom_length_list=args.atom_length,
        alpha_fractions=args.alpha_fractions,
        competition_list=args.competition,
        max_share_nonzero=args.max_share_nonzero,
        max_events_per_series=args.max_events,
        max_error=args.max_error,
        grid_extensions=args.grid_extensions,
        criterion=args.criterion,
        generator=args.generator,
        noise=args.noise,
        max_energy_deviation=args.max_energy_deviation,
        max_recognition_gap=args.max_recognition_gap,
        classifier=_CLASSIFIERS[args.classifier](),
        cv=args.cv,
        n_jobs=args.n_jobs,
        random_state=args.random_state,
    )
    print(
        results.rename(columns=_HEADERS).to_string(
            index=False, float_format="{:.4g}".format
        )
    )
    best = results.attrs["best_params"]
    print(
        "held-out rel. error: share of the held-out data's energy the fit leaves "
        "unexplained, sum ||V - R||^2 / sum ||V||^2, mean and std over the folds; "
        "non-zero share and events/series: of the held-out codes"
    )
    generative, generator = "", None
    if args.criterion == "tstr":
        generators = (
            f"the {args.generator[0]} generator"
            if len(args.generator) == 1
            else f"each generator ({', '.join(args.generator)})"
        )
        print(
            "TSTR: accuracy on the held-out series of a classifier trained on "
            f"series generated by {generators}"
            + (" with the residuals' noise" if args.noise else "")
            + "; TRTR: the same classifier trained on as many real series; "
            "energy min and max: the smallest and largest over the classes of "
            "the generated series' mean energy over the real ones'; recognised: "
            "accuracy on generated series of the classifier trained on the real "
            "series, to compare with TRTR"
        )
        generator = results.attrs["best_generator"]
        generative = f" --generative --generator {generator}"
        generative += " --noise" if args.noise else ""
    kept, unkept = _searched_options(args.boundary, generator)
    print(
        f"chosen: K = {best['n_components']}, L = {best['atom_length']}, alpha = "
        f"{best['alpha']:.4g}, competition = {best['competition']:g}"
        + (
            f", generator {results.attrs['best_generator']}"
            if args.criterion == "tstr"
            else ""
        )
        + f"; fit it with --n-components {best['n_components']} --atom-length "
        f"{best['atom_length']} --alpha {best['alpha']:.4g} --competition "
        f"{best['competition']:g}" + kept + generative
    )
    if unkept:
        print(
            f"note: `shiftnmf fit --generative --generator {generator}` also "
            f"takes {', '.join(unkept)} from that generator's lower layer, which "
            "the search left at the estimator's defaults"
        )
    if args.out:
        with atomic_write(args.out) as temporary:
            results.to_csv(temporary, index=False)


# The options of the generators' lower-layer presets that the suggested fit
# command can type, with how each value is written on the command line.
_TYPED = {
    "boundary": str,
    "slow_speed": lambda value: "none" if value is None else f"{value:g}",
    "debias_end_weight": lambda value: f"{value:g}",
    "competition_width": lambda value: "method" if value is None else f"{value:g}",
}


def _searched_options(boundary, generator):
    """The options that keep the searched lower layer in the suggested fit
    command, as text, and the generator's preset options it cannot type.

    ``fit --generative`` takes the options not typed from the generator's
    preset (``"modes"``: an open-end layer for letters), which the search did
    not use: every option the preset names is typed at the search's value.
    """
    searched = ShiftSemiNMF(boundary=boundary).get_params()
    names = {"boundary"} if boundary != ShiftSemiNMF().boundary else set()
    unkept = []
    if generator is not None:
        preset = GENERATORS[generator].primitives()
        for name in preset:
            if name in ("n_components", "alpha", "competition", "atom_length"):
                continue  # typed with the chosen values
            if name in _TYPED:
                names.add(name)
            else:
                unkept.append(name)
    text = "".join(
        f" --{name.replace('_', '-')} {_TYPED[name](searched[name])}"
        for name in sorted(names)
    )
    return text, unkept
