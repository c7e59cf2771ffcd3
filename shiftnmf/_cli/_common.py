"""What the commands share: the user error, argument types and groups, output.

Progress (what runs, fit iterations, fits of a search) goes to stderr unless
``--quiet`` is given, terminal or not, so that logs and CI show it too.
"""

import argparse
import contextlib
import logging
import sys
from pathlib import Path

from .. import ShiftSemiNMF
from .._files import atomic_write, check_writable_folder

CHARACTER_TRAJECTORIES = "character-trajectories"


class UserError(Exception):
    """A problem with what the user asked for; reported without a traceback."""


def _int_at_least(minimum):
    """An argparse type: an integer of at least ``minimum``."""

    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} must be at least {minimum}")
        return value

    return parse


positive_int = _int_at_least(1)
non_negative_int = _int_at_least(0)


def _number(valid, requirement, *, word=None, noun="a number"):
    """A parser of a number that ``valid`` accepts, or of ``word`` (then None).

    ``requirement`` ends the error "... must be ..." of a refused number.
    """

    def parse(text):
        if word is not None and text == word:
            return None
        try:
            value = float(text)
        except ValueError:
            expected = f"neither {noun} nor {word!r}" if word else f"not {noun}"
            raise argparse.ArgumentTypeError(f"{text!r} is {expected}") from None
        if not valid(value):
            raise argparse.ArgumentTypeError(f"{text!r} must be {requirement}")
        return value

    return parse


_INF = float("inf")
# A width in steps, or None (the method's 2 L) for "method".
_competition_width = _number(
    lambda v: v >= 1, "at least 1", word="method", noun="a number of steps"
)
# A weight of the data term or of the refit.
_weight = _number(lambda v: 0 <= v < _INF, "a finite number >= 0")
# slow_speed, or None (the method's uniform L1 weight) for "none".
_speed_or_none = _number(lambda v: 0 < v < _INF, "a finite number > 0", word="none")
_floor = _number(lambda v: 0 < v <= 1, "in (0, 1]")
# A number, or None for "none" (the option's rule switched off); the
# estimator checks its range.
_fraction_or_none = _number(lambda v: True, "", word="none")


def check_output(path, suffixes, option):
    """Fail before any work when ``path`` cannot be written as one of ``suffixes``."""
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise UserError(
            f"{option} {path}: cannot write {path.suffix or 'files without a suffix'}"
            f"; use {' or '.join(suffixes)}."
        )
    check_writable_folder(path)
    return path


def check_plotting(option):
    """Fail before any work when ``option`` asks for a figure without matplotlib."""
    try:
        import matplotlib.pyplot  # noqa: F401
    except ImportError:
        raise UserError(
            f"{option} needs matplotlib: pip install 'shiftnmf[plot]' (or pip "
            "install matplotlib)."
        ) from None


def save_figure(fig, path):
    """Write ``fig`` to ``path`` atomically, and close it."""
    # pyplot is there: it drew the figure.
    import matplotlib.pyplot as plt

    try:
        with atomic_write(path) as temporary:
            fig.savefig(temporary, dpi=100)
    finally:
        plt.close(fig)


@contextlib.contextmanager
def progress_to_stderr(enabled):
    """While enabled, send the library's verbose prints (on stdout) to stderr."""
    if enabled:
        with contextlib.redirect_stdout(sys.stderr):
            yield
    else:
        yield


#: The commands' progress lines; ``_main`` shows them on stderr.
log = logging.getLogger("shiftnmf.cli")


def shows_progress(args):
    return not args.quiet


def say(args, text):
    if not args.quiet:
        print(text)


def model_from_args(args, n_components, progress):
    return ShiftSemiNMF(
        n_components=n_components,
        atom_length=args.atom_length,
        alpha=args.alpha,
        competition=args.competition,
        competition_width=args.competition_width,
        max_iter=args.max_iter,
        tol=args.tol,
        end_weight=args.end_weight,
        path_weight=args.path_weight,
        debias_end_weight=args.debias_end_weight,
        debias_path_weight=args.debias_path_weight,
        slow_speed=args.slow_speed,
        slow_floor=args.slow_floor,
        boundary=args.boundary,
        transform_algorithm=args.transform_algorithm,
        init=args.init,
        init_size=args.init_size,
        random_state=args.random_state,
        # One progress line every 10 iterations keeps a terminal readable.
        verbose=10 if progress else 0,
    )


def data_arguments(parser):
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


class _Given(argparse.Action):
    """Stores an option's value and adds its name to ``given``: the
    estimator's options typed on the command line, which a preset (such as a
    generator's lower layer) leaves as typed, at their default or not."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        namespace.given = getattr(namespace, "given", frozenset()) | {self.dest}


def model_arguments(parser, *, with_k):
    # The estimator's own defaults, so that the command and the class agree.
    defaults = ShiftSemiNMF().get_params()
    parser.set_defaults(given=frozenset())
    if with_k:
        parser.add_argument(
            "--n-components",
            "-k",
            type=positive_int,
            required=True,
            metavar="K",
            help="number of primitives",
        )
    parser.add_argument(
        "--atom-length",
        action=_Given,
        type=positive_int,
        default=defaults["atom_length"],
        metavar="L",
        help="primitive length in time steps (default: %(default)s)",
    )
    parser.add_argument(
        "--alpha",
        action=_Given,
        type=float,
        default=defaults["alpha"],
        help="L1 weight on the activations (default: %(default)s)",
    )
    parser.add_argument(
        "--competition",
        action=_Given,
        type=float,
        default=defaults["competition"],
        help="weight of the local competition penalty (default: %(default)s)",
    )
    parser.add_argument(
        "--competition-width",
        action=_Given,
        type=_competition_width,
        default=defaults["competition_width"],
        metavar="W",
        help=(
            "width of the competition kernel in steps, or 'method' for the "
            "method's 2 * atom length (default: %(default)s)"
        ),
    )
    for term, what, example in (
        ("end", "the pen's end point", 0.03),
        ("path", "the pen path", 0.001),
    ):
        for name, text in (
            (
                f"{term}_weight",
                f"weight of the residual of {what} in the data term of the fit "
                f"and the encoding, for velocities of a pen or hand, e.g. "
                f"{example}; fits take more iterations",
            ),
            (
                f"debias_{term}_weight",
                f"weight of {what} in the refit of the amplitudes, for velocities "
                f"of a pen or hand, e.g. {example}",
            ),
        ):
            parser.add_argument(
                "--" + name.replace("_", "-"),
                action=_Given,
                type=_weight,
                default=defaults[name],
                metavar="WEIGHT",
                help=text + " (default: %(default)s)",
            )
    parser.add_argument(
        "--slow-speed",
        action=_Given,
        type=_speed_or_none,
        default=defaults["slow_speed"],
        metavar="SPEED",
        help=(
            "lower the L1 weight where a sample moves slower than this fraction "
            "of its peak speed, so that slow strokes keep their events, e.g. "
            "0.3; 'none' for the method's uniform weight (default: none)"
        ),
    )
    parser.add_argument(
        "--slow-floor",
        action=_Given,
        type=_floor,
        default=defaults["slow_floor"],
        metavar="FRACTION",
        help=(
            "the lowest fraction of the L1 weight that --slow-speed leaves "
            "(default: %(default)s)"
        ),
    )
    boundary_argument(parser)
    for name, choices, text in (
        (
            "transform_algorithm",
            ("gradient", "active_set"),
            "how the saved model encodes data: 'gradient' projected-gradient "
            "steps, 'active_set' exact solves on the events, faster, "
            "without --path-weight",
        ),
        (
            "init",
            ("noise", "subsample"),
            "how a fit starts: 'noise' the method's noise primitives and codes; "
            "'subsample' a fit of a random subset of the samples, then every "
            "other sample encoded exactly with its primitives, about 3 times "
            "as fast on many samples",
        ),
    ):
        parser.add_argument(
            "--" + name.replace("_", "-"),
            action=_Given,
            choices=choices,
            default=defaults[name],
            help=text + " (default: %(default)s)",
        )
    parser.add_argument(
        "--init-size",
        action=_Given,
        type=positive_int,
        default=defaults["init_size"],
        metavar="N",
        help=(
            "samples the 'subsample' start fits on (default: a tenth of them, "
            "at least 100)"
        ),
    )
    max_iter_argument(parser)
    parser.add_argument(
        "--tol",
        action=_Given,
        type=float,
        default=defaults["tol"],
        help="relative objective decrease that stops a fit (default: %(default)s)",
    )
    random_state_argument(parser)


def boundary_argument(parser):
    """Add ``--boundary`` with the estimator's default to ``parser``."""
    parser.add_argument(
        "--boundary",
        action=_Given,
        choices=("inside", "open_end", "cut"),
        default=ShiftSemiNMF().boundary,
        help=(
            "where primitives may lie: 'inside' every primitive within its "
            "sample, which ends at its last non-zero step (movements that stop, "
            "such as letters); 'open_end' primitives may run past each "
            "sample's end and are cut there (recordings cut from an ongoing "
            "movement); 'cut' the paper's rule, past the end of the padded "
            "array, whose padding counts as data (default: %(default)s)"
        ),
    )


def max_iter_argument(parser):
    """Add ``--max-iter`` with the estimator's default to ``parser``."""
    parser.add_argument(
        "--max-iter",
        action=_Given,
        type=positive_int,
        default=ShiftSemiNMF().max_iter,
        help="maximum iterations of a fit (default: %(default)s)",
    )


def n_jobs_argument(parser):
    """Add ``--n-jobs N`` (parallel fits) to ``parser``."""
    parser.add_argument(
        "--n-jobs",
        type=int,
        default=None,
        metavar="N",
        help="parallel fits (-1: all cores; default: 1)",
    )


def random_state_argument(parser, help="seed"):
    """Add ``--random-state SEED`` (default 0) to ``parser``."""
    parser.add_argument(
        "--random-state",
        type=int,
        default=0,
        metavar="SEED",
        help=f"{help} (default: %(default)s)",
    )
