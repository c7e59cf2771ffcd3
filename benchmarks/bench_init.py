"""The fit's two starts side by side: ``init="noise"`` against ``"subsample"``.

Fits the default model (K = 20, one thread unless ``--n-jobs``; with
``--end-weight``, the end point's term added) on the letters of Character
Trajectories (all 2858 unless ``--n-samples``), from
each start in turn in one process, for ``--rounds`` rounds, after a warm-up
that compiles (or loads) every kernel both starts use. Prints each fit's
time, iterations (for the subsample start: those on all letters after the
start) and final objective per letter, then the median of the rounds' time
ratios (noise over subsample) and the relative difference of the objectives.
The recognition of held-out reconstructions is ``bench_reconstruction.py``'s
(configuration "init subsample").

Run::

    OMP_NUM_THREADS=1 python benchmarks/bench_init.py \\
        --data-home ../shared/data/character_trajectories/uea --rounds 3
"""

import argparse
import time
import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import fetch_character_trajectories

STARTS = ("noise", "subsample")


def fit(X, init, args, seed):
    model = ShiftSemiNMF(
        init=init, init_size=args.init_size, n_jobs=args.n_jobs,
        end_weight=args.end_weight, random_state=seed,
    )  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        start = time.perf_counter()
        model.fit(X)
    return time.perf_counter() - start, model


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-home", required=True)
    parser.add_argument("--n-samples", type=int, default=None)
    parser.add_argument("--init-size", type=int, default=None)
    parser.add_argument("--n-jobs", type=int, default=None)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--end-weight", type=float, default=0.0)
    parser.add_argument(
        "--seeds", action="store_true", help="a new random_state every round"
    )
    args = parser.parse_args(argv)

    X, _ = fetch_character_trajectories(
        data_home=args.data_home, download_if_missing=False, return_X_y=True
    )
    X = X[np.random.default_rng(0).permutation(len(X))][: args.n_samples]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        for init in STARTS:
            ShiftSemiNMF(
                max_iter=3, init=init, init_size=20, end_weight=args.end_weight,
                random_state=0,
            ).fit(X[:60])  # fmt: skip
    end = f", end_weight={args.end_weight}" if args.end_weight else ""
    print(f"{len(X)} letters{end}, one fit from each start per round")
    print(f"{'round':>5} {'init':>9} {'fit s':>7} {'iters':>5} {'F/N':>9}")
    times = {init: [] for init in STARTS}
    finals = {init: [] for init in STARTS}
    for round_ in range(args.rounds):
        seed = round_ if args.seeds else 0
        # Alternate which start goes first, so that neither always runs on
        # a machine warmed by the other.
        for init in STARTS if round_ % 2 == 0 else STARTS[::-1]:
            seconds, model = fit(X, init, args, seed)
            times[init].append(seconds)
            finals[init].append(model.objective_[-1] / len(X))
            print(
                f"{round_ + 1:5d} {init:>9} {seconds:7.2f} {model.n_iter_:5d} "
                f"{finals[init][-1]:9.4f}",
                flush=True,
            )
    ratios = np.array(times["noise"]) / np.array(times["subsample"])
    relative = np.array(finals["subsample"]) / np.array(finals["noise"]) - 1
    print(
        f"noise / subsample fit time, median of {args.rounds} rounds: "
        f"{np.median(ratios):.2f} (rounds {', '.join(f'{r:.2f}' for r in ratios)})"
    )
    print(
        "subsample F/N relative to noise: " + ", ".join(f"{r:+.4f}" for r in relative)
    )


if __name__ == "__main__":
    main()
