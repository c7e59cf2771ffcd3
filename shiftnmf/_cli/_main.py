"""The ``shiftnmf`` parser and entry point; each command adds its own sub-parser."""

import argparse
import contextlib
import logging
import sys
import warnings

from .. import __version__
from . import _demo, _fit, _generate, _select_k, _select_penalties
from ._common import UserError

# Status codes: argparse uses 2 for bad arguments; 1 is every other user error.
_EXIT_ERROR = 1
_EXIT_INTERRUPTED = 130


def build_parser():
    """The argument parser of the ``shiftnmf`` command."""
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
    for command in (_demo, _fit, _select_k, _select_penalties, _generate):
        command.add_parser(commands, parents=[common])
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    print(f"shiftnmf: warning: {message}", file=sys.stderr if file is None else file)


@contextlib.contextmanager
def _progress_log(quiet):
    """The package's INFO records (progress) on stderr, unless ``quiet``."""
    logger = logging.getLogger("shiftnmf")
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("shiftnmf: %(message)s"))
    level = logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.WARNING if quiet else logging.INFO)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)


def main(argv=None):
    """Run the ``shiftnmf`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings(), _progress_log(args.quiet):
            # One line per warning (e.g. no convergence), not the source line.
            warnings.showwarning = _show_warning
            args.run(args)
    except KeyboardInterrupt:
        print("shiftnmf: interrupted", file=sys.stderr)
        return _EXIT_INTERRUPTED
    except (UserError, ValueError, NotImplementedError, OSError, ImportError) as exc:
        # ValueError covers invalid estimator parameters and malformed data
        # (ModelFileError included), NotImplementedError options that the data
        # cannot take (the pen-space term on long recordings), OSError missing
        # or unwritable files and failed downloads. Messages from below
        # (parsers, scipy) may span lines.
        message = " ".join(str(exc).split())
        print(f"shiftnmf {args.command}: error: {message}", file=sys.stderr)
        return _EXIT_ERROR
    return 0
