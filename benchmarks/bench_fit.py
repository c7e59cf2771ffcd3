"""Cost of one ShiftSemiNMF fit as the number of letters grows.

Fits K = 20 primitives of length L = 32 (the defaults otherwise) on N = 300, 1000
and 2858 letters of Character Trajectories (the shared copy when present, else
synthetic data of the same shape) and prints seconds per iteration, iterations to
convergence, total fit time, peak memory, final objective, relative
reconstruction error ||V - R||^2 / ||V||^2, events per letter, and the time to
encode 1436 letters (the size of the test split) with the primitives fixed, by
``--transform-algorithm``'s encode.
Peak memory (the NumPy arrays, by tracemalloc) is measured in a second fit,
since tracing slows a fit down about twice.

Run::

    python benchmarks/bench_fit.py                  # all sizes, float64
    python benchmarks/bench_fit.py --sizes 300 --dtype float32
    python benchmarks/bench_fit.py --sizes 2858 --n-jobs 2    # two threads
    python benchmarks/bench_fit.py --sizes 300 --n-components 40 --transform-size 0
    python benchmarks/bench_fit.py --sizes 2858 --competition 0.07 \
        --competition-width method    # the former default kernel
    python benchmarks/bench_fit.py --sizes 2858 --init subsample \
        --transform-algorithm active_set    # the faster options

With ``--init subsample`` the iterations are those of the fit of all letters
after the start, and ``s/iter`` is the whole fit's time over them.
"""

import argparse
import os
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
from sklearn.base import clone
from sklearn.exceptions import ConvergenceWarning

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import fetch_character_trajectories, make_motion_primitives

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data"
SHARED = SHARED / "character_trajectories" / "uea"


def load_letters(n_max, seed):
    folder = Path(os.environ.get("SHIFTNMF_SHARED_DATA", SHARED))
    if (folder / "uea").is_dir():
        folder = folder / "uea"
    try:
        X, _ = fetch_character_trajectories(
            data_home=folder, download_if_missing=False, return_X_y=True
        )
        source = f"Character Trajectories ({folder})"
    except OSError as exc:
        print(f"shared data not found ({exc}); using synthetic data of its shape")
        X = make_motion_primitives(
            n_samples=n_max,
            n_components=20,
            n_timesteps=182,
            atom_length=32,
            n_events=5,
            random_state=seed,
        ).data
        source = "synthetic (make_motion_primitives)"
    order = np.random.default_rng(seed).permutation(len(X))
    return X[order], source


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[300, 1000, 2858])
    parser.add_argument("--n-components", type=int, default=20)
    parser.add_argument("--atom-length", type=int, default=32)
    parser.add_argument("--max-iter", type=int, default=500)
    parser.add_argument("--dtype", choices=["float64", "float32"], default="float64")
    parser.add_argument("--n-jobs", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--init", choices=["noise", "subsample"], default="noise")
    parser.add_argument("--init-size", type=int, default=None)
    parser.add_argument(
        "--transform-algorithm", choices=["gradient", "active_set"], default="gradient"
    )
    parser.add_argument("--competition", type=float, default=None)
    parser.add_argument(
        "--competition-width",
        default=None,
        help="steps, or 'method' for the method's 2 * atom length",
    )
    parser.add_argument(
        "--transform-size", type=int, default=1436, help="0 skips the timing"
    )
    parser.add_argument(
        "--no-memory",
        dest="memory",
        action="store_false",
        help="skip the second, traced fit that measures peak memory",
    )
    args = parser.parse_args()

    kernel = {}
    if args.competition is not None:
        kernel["competition"] = args.competition
    if args.competition_width is not None:
        width = args.competition_width
        kernel["competition_width"] = None if width == "method" else float(width)
    X_all, source = load_letters(max(args.sizes), args.seed)
    X_all = X_all.astype(args.dtype)
    print(f"data: {source}, {X_all.shape}, {args.dtype}")
    header = (
        f"{'N':>5} {'s/iter':>7} {'iters':>5} {'fit s':>7} {'peak MB':>8} "
        f"{'objective':>11} {'F/N':>7} {'rel err':>8} {'events':>6} "
        f"{'transform s':>11}"
    )
    print(header)
    for n in args.sizes:
        X = X_all[:n]
        model = ShiftSemiNMF(
            n_components=args.n_components,
            atom_length=args.atom_length,
            max_iter=args.max_iter,
            n_jobs=args.n_jobs,
            init=args.init,
            init_size=args.init_size,
            transform_algorithm=args.transform_algorithm,
            random_state=args.seed,
            **kernel,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            start = time.perf_counter()
            model.fit(X)
            fit_time = time.perf_counter() - start
            peak = float("nan")
            if args.memory:
                # Tracing every allocation slows the fit down about twice, so
                # the peak is taken from a second, identical fit.
                tracemalloc.start()
                clone(model).fit(X)
                peak = tracemalloc.get_traced_memory()[1] / 2**20
                tracemalloc.stop()

        encode_time = float("nan")
        if args.transform_size:
            start = time.perf_counter()
            model.transform(X_all[: args.transform_size])
            encode_time = time.perf_counter() - start
        events = (model.transform(X) > 0).sum(axis=(1, 2)).mean()
        rel_err = model.reconstruction_err_**2 / float(np.sum(X.astype(float) ** 2))
        objective = model.objective_[-1]
        print(
            f"{n:5d} {fit_time / model.n_iter_:7.3f} {model.n_iter_:5d} "
            f"{fit_time:7.1f} {peak:8.0f} {objective:11.1f} {objective / n:7.2f} "
            f"{rel_err:8.4f} {events:6.2f} {encode_time:11.2f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
