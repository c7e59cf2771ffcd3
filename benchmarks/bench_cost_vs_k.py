"""Cost F/N and reconstruction error against the number of primitives K (Fig. 7).

For |C| = 5, 10 and 20 classes of Character Trajectories (the loader's
``classes=5``, ``10`` and ``None``), fit :class:`shiftnmf.ShiftSemiNMF` with its
default penalties for every K (``--preset paper``: the lower layer of
``make_generator("paper")``, without debiasing or re-seeding, primitives cut at
the end of the padded array) and print one row per fit: the objective per
letter ``F / N`` after fitting, the relative reconstruction error
``||V - R||_F / ||V||_F``, the iterations run and the time taken. The method's
paper finds the error saturating between K = 15 and 20, and at smaller K when
there are fewer classes.

Every class contributes the same letters whichever |C| it is part of (a fixed
random choice of ``--n-letters`` per class), so the rows for different |C|
differ only by the classes added.

Run from the repository root, with the data where the loader finds it::

    SHIFTNMF_DATA=../shared/data/character_trajectories/uci_rebuilt \\
        python benchmarks/bench_cost_vs_k.py --n-letters 40 --max-iter 300

The default run (40 letters per class, 15 fits) takes about three minutes on
two cores; ``--preset paper --n-letters 0 --max-iter 500 --components
5,10,15,20,25,30`` fits all 2858 letters to convergence in about five minutes,
the table that ``doc/cost_vs_k.txt`` stores (the standard output, below a
first line with the command) and the gallery's Fig. 7 draws.
"""

import argparse
import time

import numpy as np

from shiftnmf import ShiftSemiNMF, make_generator
from shiftnmf.datasets import fetch_character_trajectories

CLASS_COUNTS = {5: 5, 10: 10, 20: None}


def letters_per_class(data, n_letters, seed):
    """The same ``n_letters`` random letters of each class for every subset."""
    keep = []
    for letter in data.target_names:
        members = np.flatnonzero(data.target == letter)
        rng = np.random.RandomState([seed, ord(letter)])
        if n_letters is not None and n_letters < members.size:
            members = np.sort(rng.choice(members, n_letters, replace=False))
        keep.append(members)
    keep = np.concatenate(keep)
    # The padding to the longest letter of the subset, not of the whole set.
    n_timesteps = int(data.lengths[keep].max())
    return data.data[keep, :, :n_timesteps]


def _paper_lower():
    return make_generator("paper")[0]


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--n-letters",
        type=int,
        default=40,
        help="letters per class (0: all of them); default 40",
    )
    parser.add_argument(
        "--max-iter", type=int, default=300, help="iterations per fit; default 300"
    )
    parser.add_argument(
        "--tol", type=float, default=1e-4, help="ShiftSemiNMF tol; default 1e-4"
    )
    parser.add_argument(
        "--components",
        default="5,10,15,20,25",
        help="comma-separated values of K; default 5,10,15,20,25",
    )
    parser.add_argument(
        "--classes",
        default="5,10,20",
        help="comma-separated numbers of classes among 5, 10, 20; default all",
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed; default 0")
    parser.add_argument(
        "--preset",
        choices=("default", "paper"),
        default="default",
        help="ShiftSemiNMF() or the paper preset's lower layer; default default",
    )
    parser.add_argument(
        "--init",
        choices=("noise", "subsample"),
        default="noise",
        help="how every fit starts (ShiftSemiNMF's init); default noise",
    )
    parser.add_argument(
        "--data-home",
        default=None,
        help="data folder for the loader; default: SHIFTNMF_DATA",
    )
    args = parser.parse_args()
    args.components = [int(k) for k in args.components.split(",")]
    args.classes = [int(c) for c in args.classes.split(",")]
    unknown = sorted(set(args.classes) - set(CLASS_COUNTS))
    if unknown:
        parser.error(f"--classes must be among 5, 10, 20; got {unknown}")
    if args.n_letters < 0:
        parser.error("--n-letters must be >= 0")
    return args


def main():
    args = parse_args()
    name = "ShiftSemiNMF defaults" if args.preset == "default" else "paper preset"
    print(
        f"{name}, {args.n_letters or 'all'} letters per class, "
        f"max_iter={args.max_iter}, tol={args.tol:g}, init={args.init}, "
        f"seed={args.seed}"
    )
    print(
        f"{'|C|':>4} {'N':>5} {'K':>3} {'F/N':>8} {'rel. error':>10} "
        f"{'n_iter':>6} {'seconds':>8}"
    )
    for n_classes in args.classes:
        data = fetch_character_trajectories(
            data_home=args.data_home,
            classes=CLASS_COUNTS[n_classes],
            download_if_missing=False,
        )
        X = letters_per_class(data, args.n_letters or None, args.seed)
        norm = float(np.linalg.norm(X))
        for n_components in args.components:
            model = ShiftSemiNMF() if args.preset == "default" else _paper_lower()
            model.set_params(
                n_components=n_components,
                max_iter=args.max_iter,
                tol=args.tol,
                init=args.init,
                random_state=args.seed,
            )
            start = time.perf_counter()
            model.fit(X)
            elapsed = time.perf_counter() - start
            print(
                f"{n_classes:4d} {len(X):5d} {n_components:3d} "
                f"{model.objective_[-1] / len(X):8.3f} "
                f"{model.reconstruction_err_ / norm:10.4f} "
                f"{model.n_iter_:6d} {elapsed:8.1f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
