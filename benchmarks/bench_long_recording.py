"""transform of one long recording: time and peak memory against its length.

Fits the default ShiftSemiNMF on the 1422 training letters of Character
Trajectories (``tol=1e-3``, to keep the set-up short), builds recordings of the
given lengths by concatenating test letters (each cut at its last non-zero
step) and encodes each as one sample of shape ``(1, 2, T)``: with
``transform``, which encodes a long sample in overlapping windows; in one
piece, as ``transform`` did before (up to ``--one-piece-max`` steps); and the
same letters as separate samples. Prints the time, the peak memory of the
NumPy arrays (tracemalloc, in a second run: tracing slows the encoding down)
and the relative error ``||V - R||^2 / ||V||^2`` of each. 720000 steps is one
hour at 200 Hz.

For the shortest length (if within ``--one-piece-max``) it then prints how
much the reconstruction depends on where the windows were cut (another grid,
cores of 1000 steps instead of 1536), beside how much the one-piece encoding
changes when the recording is shifted by one step, both as
``||R - R'||^2 / ||V||^2``.

Run::

    python benchmarks/bench_long_recording.py          # 18000 and 72000 steps
    python benchmarks/bench_long_recording.py --lengths 720000 --one-piece-max 0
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
from shiftnmf.primitives._encoding import encode_in_one_piece
from shiftnmf.primitives._long_samples import encode_long, window_sizes
from shiftnmf.primitives._rows import last_starts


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
    result = run()
    seconds = time.perf_counter() - start
    tracemalloc.start()
    run()
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return seconds, peak, result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lengths", type=int, nargs="+", default=[18000, 72000])
    parser.add_argument("--one-piece-max", type=int, default=72000)
    args = parser.parse_args()

    X_train, X_test = load("train"), load("test")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model = ShiftSemiNMF(tol=1e-3, random_state=0).fit(X_train)
    model.transform(X_test[:8])  # compile (or load) the kernels once

    def encode(X, last_start):
        return encode_in_one_piece(
            X, model.components_, model._terms(X), last_start,
            max_iter=model.transform_max_iter, tol=model.transform_tol, debias=True,
        )  # fmt: skip

    def one_piece(X):
        return encode(X, last_starts(X, model.atom_length, inside=True))

    def error(X, H):
        R = model.inverse_transform(H)
        return float(np.sum((X - R) ** 2) / np.sum(X**2))

    nan = (float("nan"),) * 3
    print(f"{'':15} {'windows':>20} {'one piece':>20} {'separate':>20}")
    print(f"{'steps letters':15}" + f" {'s':>6} {'MB':>6} {'err':>6}" * 3)
    for n_timesteps in args.lengths:
        X, n_letters = recording(X_test, n_timesteps)
        letters = X_test[np.arange(n_letters) % len(X_test)]
        columns = [measure(lambda X=X: model.transform(X))]
        if n_timesteps <= args.one_piece_max:
            columns.append(measure(lambda X=X: one_piece(X)))
        else:
            columns.append(None)
        columns.append(measure(lambda letters=letters: model.transform(letters)))
        line = f"{n_timesteps:7d} {n_letters:7d}"
        for column, data in zip(columns, (X, X, letters), strict=True):
            s, mb, err = (
                nan if column is None else (*column[:2], error(data, column[2]))
            )
            line += f" {s:6.1f} {mb:6.0f} {err:6.4f}"
        print(line, flush=True)

    if min(args.lengths) > args.one_piece_max:
        return
    X, _ = recording(X_test, min(args.lengths))
    R = model.inverse_transform(model.transform(X))
    core, margin = window_sizes(model.atom_length, model._width())
    other = np.zeros((1, model.n_components, X.shape[2]))
    encode_long(
        X[0], other[0], 1000, margin, encode,
        last_start=last_starts(X, model.atom_length, inside=True)[0], group=16,
    )  # fmt: skip
    grids = np.sum((model.inverse_transform(other) - R) ** 2) / np.sum(X**2)
    shifted = np.concatenate([np.zeros_like(X[:, :, :1]), X], axis=2)
    R_one = model.inverse_transform(one_piece(X))
    R_shift = model.inverse_transform(one_piece(shifted)[:, :, 1:])
    shift = np.sum((R_shift - R_one) ** 2) / np.sum(X**2)
    print(
        f"{min(args.lengths)} steps: windows cut on two grids differ by {grids:.1e}; "
        f"one piece shifted by one step differs by {shift:.1e}"
    )


if __name__ == "__main__":
    main()
