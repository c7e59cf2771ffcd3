"""transform of one long recording: time and peak memory against its length.

Fits the default ShiftSemiNMF on the 1422 training letters of Character
Trajectories (``tol=1e-3``, to keep the set-up short), builds recordings of the
given lengths by concatenating test letters (each cut at its last non-zero
step) and encodes each as one sample of shape ``(1, 2, T)``, and, for
comparison, the same letters as separate samples. Prints the time and the peak
memory of the NumPy arrays (tracemalloc, in a second run: tracing slows the
encoding down) of both. 720000 steps is one hour at 200 Hz.

Run::

    python benchmarks/bench_long_recording.py                    # 18000, 72000
    python benchmarks/bench_long_recording.py --lengths 720000
"""

import argparse
import time
import tracemalloc
import warnings

import numpy as np
from bench_partial_fit import load
from sklearn.exceptions import ConvergenceWarning

from shiftnmf import ShiftSemiNMF
from shiftnmf._validation import data_lengths


def recording(letters, n_timesteps):
    """``(1, D, n_timesteps)`` of letters end to end (repeated as needed)."""
    lengths = data_lengths(letters)
    parts, total, i = [], 0, 0
    while total < n_timesteps:
        n = i % len(letters)
        parts.append(letters[n, :, : lengths[n]])
        total += lengths[n]
        i += 1
    return np.concatenate(parts, axis=1)[None, :, :n_timesteps], i


def measure(run):
    start = time.perf_counter()
    run()
    seconds = time.perf_counter() - start
    tracemalloc.start()
    run()
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return seconds, peak


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lengths", type=int, nargs="+", default=[18000, 72000])
    args = parser.parse_args()

    X_train, X_test = load("train"), load("test")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model = ShiftSemiNMF(tol=1e-3, random_state=0).fit(X_train)
    model.transform(X_test[:8])  # compile (or load) the kernels once
    print(f"{'steps':>7} {'letters':>7} {'one s':>7} {'one MB':>7} "
          f"{'separate s':>10} {'separate MB':>11}")  # fmt: skip
    for n_timesteps in args.lengths:
        X, n_letters = recording(X_test, n_timesteps)
        letters = X_test[np.arange(n_letters) % len(X_test)]
        one_s, one_mb = measure(lambda X=X: model.transform(X))
        sep_s, sep_mb = measure(lambda letters=letters: model.transform(letters))
        print(
            f"{n_timesteps:7d} {n_letters:7d} {one_s:7.1f} {one_mb:7.0f} "
            f"{sep_s:10.1f} {sep_mb:11.0f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
