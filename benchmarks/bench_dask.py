"""transform and partial_fit in memory and on a local dask cluster, side by side.

Fits the default ShiftSemiNMF on the 1422 training letters of Character
Trajectories (``tol=1e-3``, to keep the set-up short), then times, in one run:

- ``transform`` of the 1436 test letters in memory with one thread, with
  ``n_jobs=2`` threads, and as a dask array (chunks of 128 letters) on a
  ``distributed.LocalCluster`` of 2 single-threaded workers (threads of this
  process, or with ``--processes`` worker processes; TCP on 127.0.0.1);
- one ``partial_fit`` step on all 1422 training letters as one batch, in
  memory and as a dask array on the same cluster;

and prints each time with its ratio to the one-thread, in-memory time, and the
largest difference between the results. The cluster's start-up is not timed.

Run::

    python benchmarks/bench_dask.py
    python benchmarks/bench_dask.py --processes
    python benchmarks/bench_dask.py --chunk 256 --repeat 3
"""

import argparse
import time
import warnings

import dask.array as da
import numpy as np
from bench_partial_fit import load
from distributed import Client, LocalCluster
from sklearn.base import clone
from sklearn.exceptions import ConvergenceWarning

from shiftnmf import ShiftSemiNMF


def best_time(run, repeat):
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return min(times), result


def with_primitives(model, **params):
    """An unfitted copy of ``model`` with ``params``, given its fitted primitives.

    partial_fit then starts from them, as after ``fit``.
    """
    copy = clone(model).set_params(**params)
    for name in ("components_", "n_features_in_", "_fit_layout", "n_reseeded_"):
        setattr(copy, name, getattr(model, name))
    return copy


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chunk", type=int, default=128)
    parser.add_argument("--repeat", type=int, default=2, help="best of")
    parser.add_argument(
        "--processes", action="store_true", help="worker processes, not threads"
    )
    args = parser.parse_args()

    X_train, X_test = load("train"), load("test")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model = ShiftSemiNMF(tol=1e-3, random_state=0).fit(X_train)
    model.transform(X_test[:8])  # compile (or load) the kernels once
    threads = with_primitives(model, n_jobs=2)

    one, H = best_time(lambda: model.transform(X_test), args.repeat)
    two, H2 = best_time(lambda: threads.transform(X_test), args.repeat)
    step, W = best_time(
        lambda: with_primitives(model).partial_fit(X_train).components_, args.repeat
    )
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=args.processes,
            protocol="tcp", host="127.0.0.1", dashboard_address=None,
        ) as cluster,
        Client(cluster),
    ):  # fmt: skip
        # Every worker loads the compiled kernels before the timing.
        model.transform(da.from_array(X_test[:16], chunks=(8, 2, -1))).compute()
        chunks = (args.chunk, 2, -1)
        test, train = da.from_array(X_test, chunks), da.from_array(X_train, chunks)
        spread, H3 = best_time(lambda: model.transform(test).compute(), args.repeat)
        spread_step, W3 = best_time(
            lambda: with_primitives(model).partial_fit(train).components_,
            args.repeat,
        )
    kind = "processes" if args.processes else "threads"
    rows = [
        ("transform 1436 letters, in memory, 1 thread", one, one, 0.0),
        ("transform, in memory, n_jobs=2", two, one, np.abs(H2 - H).max()),
        (f"transform, dask, 2 {kind}, chunks of {args.chunk}", spread, one,
         np.abs(H3 - H).max()),
        ("partial_fit 1422 letters, in memory", step, step, 0.0),
        (f"partial_fit, dask, 2 {kind}, chunks of {args.chunk}", spread_step, step,
         np.abs(W3 - W).max()),
    ]  # fmt: skip
    print(f"{'':50} {'s':>6} {'speed-up':>8} {'max diff':>9}")
    for name, seconds, reference, diff in rows:
        print(f"{name:50} {seconds:6.2f} {reference / seconds:8.2f} {diff:9.1e}")


if __name__ == "__main__":
    main()
