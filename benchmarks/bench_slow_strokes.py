"""Cost per iteration of the pen-space data term, side by side with a baseline.

Fits ``ShiftSemiNMF`` (the defaults otherwise) on all 2858 letters of
Character Trajectories for a fixed number of iterations (``tol=0``), in
separate processes that alternate, round after round, between

* the library of another checkout (``--baseline``, e.g. the main branch before
  the term), with its defaults;
* this checkout with its defaults;
* this checkout with ``end_weight`` set (``--end-weight``),

and prints the seconds per iteration of every run and, per round, the ratio
of each run of this checkout to the baseline's, then the median ratios. On a
shared machine single timings are noisy: compare the ratios.

Run from the repository root::

    python benchmarks/bench_slow_strokes.py --baseline ../main \\
        --data-home ../shared/data/character_trajectories/uea
"""

import argparse
import json
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]


def worker(repo, data_home, max_iter, params):
    """Time one fit in this process with the library of ``repo``."""
    sys.path.insert(0, str(repo))
    from shiftnmf import ShiftSemiNMF
    from shiftnmf.datasets import fetch_character_trajectories

    X, _ = fetch_character_trajectories(
        data_home=data_home, download_if_missing=False, return_X_y=True
    )
    X = X[np.random.default_rng(0).permutation(len(X))]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # Compile (or load the cached kernels) outside the timing.
        ShiftSemiNMF(max_iter=2, tol=0, random_state=0, **params).fit(X[:50])
        model = ShiftSemiNMF(max_iter=max_iter, tol=0, random_state=0, **params)
        start = time.perf_counter()
        model.fit(X)
    print(json.dumps((time.perf_counter() - start) / model.n_iter_))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, help="checkout to compare with")
    parser.add_argument("--data-home", default=None, help="folder of the data set")
    parser.add_argument("--end-weight", type=float, default=0.03)
    parser.add_argument("--max-iter", type=int, default=30)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--worker", nargs=2, metavar=("REPO", "PARAMS"))
    args = parser.parse_args()
    if args.worker:
        repo, params = args.worker
        return worker(Path(repo), args.data_home, args.max_iter, json.loads(params))
    if args.baseline is None:
        parser.error("--baseline is required")

    runs = {
        "baseline": (args.baseline, {}),
        "defaults": (HERE, {}),
        f"end_weight={args.end_weight:g}": (HERE, {"end_weight": args.end_weight}),
    }
    ratios = {name: [] for name in list(runs)[1:]}
    print(f"{'round':>5} " + " ".join(f"{name:>16}" for name in runs) + "  (s/iter)")
    for number in range(args.rounds):
        seconds = {}
        for name, (repo, params) in runs.items():
            command = [sys.executable, __file__, "--max-iter", str(args.max_iter)]
            if args.data_home:
                command += ["--data-home", args.data_home]
            command += ["--worker", str(repo), json.dumps(params)]
            output = subprocess.run(command, check=True, capture_output=True, text=True)
            seconds[name] = float(output.stdout.split()[-1])
        for name in ratios:
            ratios[name].append(seconds[name] / seconds["baseline"])
        print(
            f"{number + 1:5d} " + " ".join(f"{s:16.3f}" for s in seconds.values()),
            flush=True,
        )
    for name, values in ratios.items():
        print(
            f"{name}: median ratio to the baseline {np.median(values):.2f} "
            f"(rounds: {', '.join(f'{v:.2f}' for v in values)})"
        )


if __name__ == "__main__":
    main()
