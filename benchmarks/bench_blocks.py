"""Anchored blocks by the neighbourhood they are copied from: real-looking or replayed.

:class:`shiftnmf.BlockSampler` copies every block of a new series from a
training series of its class, from a start drawn within ``r`` steps of the
block's own (``neighborhood`` times the mean block length, rounded down; 0
copies from the very steps the block fills). This benchmark fits one lower
layer per data set, as the helper of ``bench_motion.py`` chooses it on
BasicMotions (K 32, L 16, alpha 0.01 of ``alpha_max``, no competition; or
``--n-components``, ``--atom-length``, ``--alpha-fraction``,
``--competition``), on the
training series divided by their channels' standard deviation, and then,
for every ``--neighborhoods`` value, draws series from
``make_generator("blocks")`` with that neighbourhood and prints:

* ``reach``: ``r`` in steps, per class (the first class's if all agree);
* ``gen``: accuracy on 200 generated series per class of the RBF-SVM judge
  (:func:`shiftnmf.metrics.series_classifier`) trained on the real training
  series, beside the same on the real test series (row ``real test``); then
  per class;
* ``TSTR``: accuracy on the real test series of the judge trained on as many
  generated series per class as there are training series, mean and
  standard deviation over 10 such draws (TRTR is the row ``real test``);
* ``copies``: per class, :func:`shiftnmf.metrics.copy_rate` of the generated
  series (flattened) against the training series, with the test series as
  new real ones (about 0.05 for new recordings);
* ``energy``: per class, the mean energy of generated series over that of
  the real training series (the codes alone, no residual noise).

Data: BasicMotions with ``--basic-motions DIR`` (see ``bench_motion.py``)
and any equal-length UEA/UCR data set with ``--ts PREFIX``. Run from the
repository root::

    python benchmarks/bench_blocks.py --basic-motions DIR [--ts PREFIX ...] \\
        [--seed 1]

About half a minute per data set.
"""

import argparse
import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from bench_motion import _energy_ratios, _read_ts, load_real  # noqa: E402
from sklearn.base import clone  # noqa: E402
from sklearn.metrics import recall_score  # noqa: E402

from shiftnmf import ShiftSemiNMF, make_generator  # noqa: E402
from shiftnmf.metrics import copy_rate, series_classifier  # noqa: E402

PER_CLASS = 200
TSTR_DRAWS = 10


def run(X_train, y_train, X_test, y_test, args):
    """Print one row per neighbourhood for one data set."""
    scale = X_train.std(axis=(0, 2), keepdims=True)
    X_train, X_test = X_train / scale, X_test / scale
    classes = np.unique(y_train)
    judge = series_classifier().fit(X_train, y_train)
    nmf = ShiftSemiNMF(
        n_components=args.n_components,
        atom_length=args.atom_length,
        alpha=args.alpha_fraction,
        alpha_scale="max",
        competition=args.competition,
        random_state=args.seed,
    ).fit(X_train)
    H = nmf.transform(X_train)
    per_class = recall_score(
        y_test, judge.predict(X_test), labels=classes, average=None
    )
    names = ", ".join(map(str, classes))
    print(f"{'':10s} {'reach':>5s} {'gen':>6s}  per class ({names})")
    print(
        f"{'real test':10s} {'':5s} {judge.score(X_test, y_test):6.3f}  "
        f"{np.round(per_class, 2).tolist()}"
    )
    n_train = np.array([np.sum(y_train == c) for c in classes])
    flat = {
        c: (X_train[y_train == c].reshape(np.sum(y_train == c), -1),
            X_test[y_test == c].reshape(np.sum(y_test == c), -1))
        for c in classes
    }  # fmt: skip
    for neighborhood in args.neighborhoods:
        pipe = make_generator("blocks", primitives=nmf, random_state=args.seed)
        pipe.set_params(blocksampler__neighborhood=neighborhood)
        pipe[1:].fit(H, y_train)
        labels = np.repeat(classes, PER_CLASS)
        codes, drawn = pipe[-1].sample(
            len(labels), y=labels, random_state=args.seed + 1
        )
        G = pipe[:-1].inverse_transform(codes)
        recognised = recall_score(drawn, judge.predict(G), labels=classes, average=None)
        tstr = []
        for d in range(TSTR_DRAWS):
            # As many series per class as it has training series, each draw
            # disjoint from the others.
            rows = np.concatenate(
                [
                    np.flatnonzero(drawn == c)[d::TSTR_DRAWS][:m]
                    for c, m in zip(classes, n_train, strict=True)
                ]
            )
            tstr.append(clone(judge).fit(G[rows], drawn[rows]).score(X_test, y_test))
        copies = [
            copy_rate(G[drawn == c].reshape(PER_CLASS, -1), *flat[c]) for c in classes
        ]
        energy = _energy_ratios(G, drawn, X_train, y_train)
        reach = np.unique(pipe[-1].reach_)
        print(
            f"{'nbh ' + format(neighborhood, 'g'):10s} {'/'.join(map(str, reach)):>5s} "
            f"{judge.score(G, drawn):6.3f}  {np.round(recognised, 2).tolist()}\n"
            f"{'':16s} TSTR {np.mean(tstr):.3f} +- {np.std(tstr):.3f}, copies "
            f"{np.round(copies, 2).tolist()}, energy {np.round(energy, 2).tolist()}"
        )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--basic-motions", metavar="DIR")
    parser.add_argument("--ts", metavar="PREFIX", action="append", default=[])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--n-components", type=int, default=32)
    parser.add_argument("--atom-length", type=int, default=16)
    parser.add_argument("--alpha-fraction", type=float, default=0.01)
    parser.add_argument("--competition", type=float, default=0.0)
    parser.add_argument(
        "--neighborhoods",
        type=lambda text: [float(part) for part in text.split(",")],
        default=[0.0, 0.1, 0.25, 0.5, 1.0],
        metavar="LIST",
    )
    args = parser.parse_args()
    real = load_real(args.basic_motions)
    if real is not None:
        print("BasicMotions")
        run(*real, args)
    for prefix in args.ts:
        X_train, y_train, _ = _read_ts(f"{prefix}_TRAIN.ts")
        X_test, y_test, _ = _read_ts(f"{prefix}_TEST.ts")
        print(f"\n{Path(prefix).name}")
        run(X_train, y_train, X_test, y_test, args)


if __name__ == "__main__":
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", ".*primitives have no activations")
        main()
