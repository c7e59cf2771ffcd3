"""What a second thread buys: ``fit`` and ``transform`` with ``n_jobs`` 1 and 2.

Fits ``ShiftSemiNMF(n_components=20)`` (the defaults otherwise) on the 1422
letters of the UEA training split and transforms the 1436 test letters, once
with each ``n_jobs``, alternating round after round in one process (after a
warm-up that loads or compiles the kernels). Prints every run's seconds, the
median over rounds of the one-thread time over the ``n_jobs`` one, and whether
the primitives and codes are the same bit for bit. On a shared machine single
timings are noisy: compare the ratios.

Run from the repository root::

    python benchmarks/bench_threads.py \\
        --data-home ../shared/data/character_trajectories/uea --rounds 3
    python benchmarks/bench_threads.py --init subsample \\
        --transform-algorithm active_set --data-home ... # the faster options
"""

import argparse
import time
import warnings

import numpy as np

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import fetch_character_trajectories


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-home", required=True)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--n-jobs", type=int, default=2)
    parser.add_argument("--init", choices=("noise", "subsample"), default="noise")
    parser.add_argument(
        "--transform-algorithm", choices=("gradient", "active_set"), default="gradient"
    )
    args = parser.parse_args()
    options = dict(init=args.init, transform_algorithm=args.transform_algorithm)

    def split(subset):
        return fetch_character_trajectories(
            data_home=args.data_home, subset=subset, download_if_missing=False,
            return_X_y=True,
        )[0]  # fmt: skip

    X_train, X_test = split("train"), split("test")
    # The short warm-up fit leaves primitives unused and does not converge.
    warnings.simplefilter("ignore", UserWarning)
    warm = ShiftSemiNMF(
        n_components=20, max_iter=2, random_state=0, init_size=20, **options
    )
    warm.fit(X_train[:50]).transform(X_test[:50])
    jobs = (1, args.n_jobs)
    seconds = {(task, n): [] for task in ("fit", "transform") for n in jobs}
    results = {}
    print(f"{'round':>5} {'n_jobs':>6} {'fit s':>8} {'transform s':>12}")
    for round_ in range(args.rounds):
        for n_jobs in jobs:
            model = ShiftSemiNMF(
                n_components=20, random_state=0, n_jobs=n_jobs, **options
            )
            start = time.perf_counter()
            model.fit(X_train)
            fitted = time.perf_counter()
            codes = model.transform(X_test)
            done = time.perf_counter()
            seconds["fit", n_jobs].append(fitted - start)
            seconds["transform", n_jobs].append(done - fitted)
            results[n_jobs] = (model.components_, codes)
            print(
                f"{round_ + 1:>5} {n_jobs:>6} {fitted - start:>8.2f} "
                f"{done - fitted:>12.2f}",
                flush=True,
            )
    for task in ("fit", "transform"):
        ratios = np.divide(seconds[task, 1], seconds[task, args.n_jobs])
        print(
            f"{task}: one thread / {args.n_jobs} threads, median over rounds "
            f"{np.median(ratios):.2f} (rounds: "
            f"{', '.join(f'{r:.2f}' for r in ratios)})"
        )
    same = all(
        np.array_equal(a, b)
        for a, b in zip(results[1], results[args.n_jobs], strict=True)
    )
    print(f"primitives and codes the same bit for bit: {same}")


if __name__ == "__main__":
    main()
