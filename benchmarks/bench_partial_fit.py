"""Online learning (partial_fit) against the full-batch fit on the same letters.

Fits ShiftSemiNMF (the defaults, K = 20, L = 32) on the 1422 training letters of
Character Trajectories once with ``fit`` and once by streaming them through
``partial_fit`` in shuffled batches (128 letters, 3 epochs by default), and
prints for both the time, the peak memory of the NumPy arrays (tracemalloc, in
a second, identical run) and the relative reconstruction error
``||V - R||^2 / ||V||^2`` of the 1436 held-out test letters encoded with the
learnt primitives; then the ratio of the two errors (the target is at most
1.10).

With ``--synthetic N`` it instead streams N synthetic letters of the shape of
Character Trajectories (2 channels, 182 steps, 5 events each of 20 planted
primitives of 32 steps), generated batch by batch so that no more than one
batch exists at a time, through one pass of ``partial_fit``, and prints the
time, the peak resident memory of the process after a tenth of the stream and
at its end (it should not grow with N), and the relative error on 1436 fresh
letters. 285800 is 100 times the data set (about 8 minutes here).

Run::

    python benchmarks/bench_partial_fit.py
    python benchmarks/bench_partial_fit.py --batch-size 256 --epochs 2
    python benchmarks/bench_partial_fit.py --synthetic 28580
"""

import argparse
import os
import resource
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
from sklearn.base import clone
from sklearn.exceptions import ConvergenceWarning

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import fetch_character_trajectories, make_motion_primitives
from shiftnmf.primitives._convolution import reconstruct

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data"
SHARED = SHARED / "character_trajectories" / "uea"


def load(subset):
    folder = Path(os.environ.get("SHIFTNMF_SHARED_DATA", SHARED))
    if (folder / "uea").is_dir():
        folder = folder / "uea"
    return fetch_character_trajectories(
        subset=subset, data_home=folder, download_if_missing=False, return_X_y=True
    )[0]


def relative_error(model, X):
    R = model.inverse_transform(model.transform(X))
    return float(np.sum((X - R) ** 2) / np.sum(X**2))


def stream(model, X, batch_size, epochs, seed):
    rng = np.random.default_rng(seed)
    for _ in range(epochs):
        order = rng.permutation(len(X))
        for start in range(0, len(X), batch_size):
            model.partial_fit(X[order[start : start + batch_size]])
    return model


def timed(run, memory):
    start = time.perf_counter()
    model = run()
    seconds = time.perf_counter() - start
    peak = float("nan")
    if memory:
        tracemalloc.start()
        run()
        peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    return model, seconds, peak


def synthetic_batch(components, n_samples, seed, noise=0.05):
    """Letters made of the planted ``components`` at fresh random events."""
    K, _, L = components.shape
    events = make_motion_primitives(
        n_samples=n_samples, n_components=K, n_timesteps=182, atom_length=L,
        n_events=5, random_state=seed,
    ).activations  # fmt: skip
    X = reconstruct(events, components)
    return X + noise * np.random.default_rng(seed).standard_normal(X.shape)


def peak_rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def synthetic_stream(n_letters, batch_size, seed):
    components = make_motion_primitives(
        n_samples=1, n_components=20, atom_length=32, random_state=seed
    ).components
    X_test = synthetic_batch(components, 1436, seed=seed + 10**6)
    model = ShiftSemiNMF(random_state=seed)
    n_batches = -(-n_letters // batch_size)
    start = time.perf_counter()
    for b in range(n_batches):
        size = min(batch_size, n_letters - b * batch_size)
        model.partial_fit(synthetic_batch(components, size, seed=seed + 1 + b))
        if b + 1 == max(1, n_batches // 10):
            early = peak_rss_mb()
    seconds = time.perf_counter() - start
    print(f"{n_letters} synthetic letters in {n_batches} batches of {batch_size}")
    print(f"time {seconds:.1f} s ({1e3 * seconds / n_letters:.2f} ms per letter)")
    print(f"peak RSS after a tenth {early:.0f} MB, at the end {peak_rss_mb():.0f} MB")
    print(f"held-out rel err {relative_error(model, X_test):.4f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch-size", type=int, default=128)
    parser.add_argument("--epochs", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-memory", dest="memory", action="store_false")
    parser.add_argument("--synthetic", type=int, default=0, metavar="N")
    args = parser.parse_args()
    if args.synthetic:
        synthetic_stream(args.synthetic, args.batch_size, args.seed)
        return

    X_train, X_test = load("train"), load("test")
    print(f"train {X_train.shape}, held-out {X_test.shape}")
    base = ShiftSemiNMF(random_state=args.seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        full, full_s, full_peak = timed(lambda: clone(base).fit(X_train), args.memory)
    online, online_s, online_peak = timed(
        lambda: stream(clone(base), X_train, args.batch_size, args.epochs, args.seed),
        args.memory,
    )
    full_err, online_err = relative_error(full, X_test), relative_error(online, X_test)
    print(f"{'':28} {'time s':>7} {'peak MB':>8} {'held-out rel err':>17}")
    print(f"{'fit (full batch)':28} {full_s:7.1f} {full_peak:8.0f} {full_err:17.4f}")
    label = f"partial_fit {args.batch_size} x {args.epochs} ep"
    print(f"{label:28} {online_s:7.1f} {online_peak:8.0f} {online_err:17.4f}")
    print(f"error ratio online / full: {online_err / full_err:.3f}")


if __name__ == "__main__":
    main()
