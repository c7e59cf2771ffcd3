"""``shiftnmf select-k``: cross-validated error and stability for several K."""

import argparse
import warnings

from .._files import atomic_write
from ..model_selection import GridEdgeWarning, select_n_components
from ._common import (
    check_output,
    data_arguments,
    log,
    model_arguments,
    model_from_args,
    n_jobs_argument,
    positive_int,
)
from ._files_io import load_data_args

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


def add_parser(commands, parents):
    """Add the ``select-k`` command to the sub-parsers ``commands``."""
    select = commands.add_parser(
        "select-k",
        parents=parents,
        help="cross-validated error and primitive stability for several K",
        description="For each K, fit on cross-validation training folds and "
        "report the held-out reconstruction error and the stability of the "
        "primitives across folds; print the table and the chosen K.",
    )
    data_arguments(select)
    select.add_argument(
        "--k",
        type=_parse_k,
        required=True,
        metavar="SPEC",
        help="candidates: START:STOP[:STEP] with STOP included (e.g. 5:30:5), or "
        "a list such as 3,4,8",
    )
    model_arguments(select, with_k=False)
    select.add_argument(
        "--criterion",
        choices=("stability", "elbow", "relative-decrease"),
        default="stability",
        help="rule for the chosen K: stability of the primitives across folds, "
        "the elbow of the held-out error, or the paper's relative-decrease "
        "stopping rule (default: %(default)s)",
    )
    select.add_argument(
        "--cv", type=positive_int, default=5, help="folds (default: %(default)s)"
    )
    select.add_argument(
        "--n-init",
        type=positive_int,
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
    n_jobs_argument(select)
    select.add_argument("--out", metavar="CSV", help="also write the table here")
    select.set_defaults(run=_cmd_select_k)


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
    if args.out:
        check_output(args.out, (".csv",), "--out")
    X, y, _ = load_data_args(args)
    # n_components is varied by the search, which logs a line per fit.
    estimator = model_from_args(args, n_components=1, progress=False)
    log.info(
        f"select-k: {len(args.k)} candidates x {args.cv} folds x {args.n_init} "
        f"restart(s) = {len(args.k) * args.cv * args.n_init} fits on "
        f"{len(X)} samples"
    )
    with warnings.catch_warnings(record=True) as caught:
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
