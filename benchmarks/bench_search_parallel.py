"""Time one GridSearchCV over n_components with n_jobs=1 and n_jobs=2.

Run ``python benchmarks/bench_search_parallel.py``. The search fits
``len(grid) x cv`` ShiftSemiNMF models on synthetic data. Each fit uses one FFT
thread (``ShiftSemiNMF(n_jobs=None)``), and joblib's process workers cap the
BLAS/OpenMP pools at ``cpu_count // n_jobs`` threads, so ``n_jobs=2`` runs two
single-threaded fits at a time instead of oversubscribing the cores; the script
prints the thread pools a worker sees to show it.
"""

import argparse
import os
import time
import warnings

from joblib import Parallel, delayed
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import GridSearchCV, KFold
from threadpoolctl import threadpool_info

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.model_selection import reconstruction_scorer


def _worker_threads():
    return sorted(
        {(pool["user_api"], pool["num_threads"]) for pool in threadpool_info()}
    )


def search(X, n_jobs, grid):
    return GridSearchCV(
        ShiftSemiNMF(atom_length=16, random_state=0),
        {"n_components": grid},
        scoring=reconstruction_scorer,
        cv=KFold(4, shuffle=True, random_state=0),
        n_jobs=n_jobs,
        error_score="raise",
    ).fit(X)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-samples", type=int, default=120)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    warnings.simplefilter("ignore", ConvergenceWarning)
    warnings.filterwarnings("ignore", message=".*primitives have no activations")
    X = make_motion_primitives(
        n_samples=args.n_samples, n_components=4, random_state=0
    ).data
    grid = [2, 3, 4, 5, 6, 7]
    print(f"{os.cpu_count()} cores; {len(grid)} candidates x 4 folds on X {X.shape}")
    print("thread pools in a worker:", Parallel(n_jobs=2)(
        delayed(_worker_threads)() for _ in range(2))[0])  # fmt: skip
    # Interleaved, so that load from other processes hits both settings alike.
    times, scores = {1: [], 2: []}, {}
    for _ in range(args.repeats):
        for n_jobs in (1, 2):
            start = time.perf_counter()
            result = search(X, n_jobs, grid)
            times[n_jobs].append(time.perf_counter() - start)
            scores[n_jobs] = result.cv_results_["mean_test_score"]
    for n_jobs, runs in times.items():
        listed = ", ".join(f"{t:.2f}" for t in runs)
        print(f"n_jobs={n_jobs}: best {min(runs):.2f} s (runs: {listed} s)")
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    assert (scores[1] == scores[2]).all(), "parallel search changed the scores"


if __name__ == "__main__":
    main()
