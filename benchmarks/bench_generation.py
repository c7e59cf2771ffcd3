"""Generated Character Trajectories letters, judged by their pen paths.

Run from the repository root, with the shared copy of the data::

    python benchmarks/bench_generation.py \
        --data-home ../shared/data/character_trajectories/uea \
        --cache /tmp/shiftnmf_bench_cache

Fits the lower layer (``ShiftSemiNMF``, its parameters from the command line:
``--n-components``, ``--alpha``, ``--competition``, ``--competition-width``,
``--atom-length``, ``--max-iter``, ``--debias``) on the official UEA training
split and encodes the training letters; ``--cache`` keeps that fit and the
alignments (a joblib memory) in a folder outside the repository. Every
generator of :func:`shiftnmf.make_generator` then gets its aligner and sampler
fitted on those codes, is joined into a Pipeline with the fitted lower layer and
draws ``--n-per-class`` letters of every class with :func:`shiftnmf.generate`.

Two tables, the same columns for every row (:mod:`shiftnmf.metrics`; every
measure over the moving part of a letter, from its first to its last step
faster than 0.1 % of its peak speed, nothing trimmed):

* **recognised**: share of generated letters that each of the four judges of
  :func:`~shiftnmf.metrics.pen_shape_judges` (3-NN and RBF-SVM, on pen paths
  resampled in time and in arc length), trained on real training letters
  only, assigns to the requested class, overall and for the worst class;
* **precision, recall**: improved precision and recall (k = 3, time-resampled
  pen shapes) per class against the real test letters of the class, averaged
  over classes;
* **copies**: share of generated letters closer to a training letter than 95 %
  of real test letters are (:func:`~shiftnmf.metrics.copy_rate`, per class);
* **spread**: within-class mean pairwise distance over that of the real test
  letters, averaged over classes;
* **dur, len**: each letter's moving duration and path length over the median
  real test letter of its class (:func:`~shiftnmf.metrics.duration_ratio`,
  :func:`~shiftnmf.metrics.path_length_ratio`): the median over classes of
  the class medians, and the class furthest from 1;
* **disc arc, disc t+s**: :func:`~shiftnmf.metrics.discriminative_score`
  against the real test letters, as many of each class, on arc-length pen
  shapes and on time-resampled shapes with the speed profile (0:
  indistinguishable, 0.5: always told apart);
* **TSTR, TRTR**: :func:`~shiftnmf.metrics.train_synthetic_test_real`: the
  time 3-NN trained on the generated letters only, and on as many real
  training letters per class, each tested on the real test letters;
* **no align / shuffled**: recognised (time SVM) with the aligner replaced by
  ``"passthrough"``, and with the primitive axis of the aligned codes permuted
  before the sampler is fitted (each event's timing kept, its primitive wrong);
* **ms/letter**: sampling time (codes and decoding) per generated letter.

The first rows are references: real letters (recognition of the real test
letters; the other measures of the real training letters, held against the
real test letters as generated letters are), and training letters encoded and
reconstructed by the lower layer (what any generator made of these
primitives can at best reach). ``--per-class`` adds every judge's
recognition of every class.
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

import joblib
import numpy as np
from sklearn.base import clone
from sklearn.pipeline import Pipeline

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from shiftnmf import ShiftSemiNMF, generate, make_generator  # noqa: E402
from shiftnmf.datasets import fetch_character_trajectories  # noqa: E402
from shiftnmf.metrics import (  # noqa: E402
    copy_rate,
    discriminative_score,
    duration_ratio,
    path_length_ratio,
    pen_shape_judges,
    pen_shapes,
    precision_recall,
    recognition,
    spread_ratio,
    train_synthetic_test_real,
)

GENERATORS = ("modes", "paper", "neighbourhoods")


def _fit_lower(params, X):
    nmf = ShiftSemiNMF(**params).fit(X)
    return nmf, nmf.transform(X)


def _align(aligner, codes, y):
    aligned = aligner.fit_transform(codes, y)
    return aligner, aligned


class Judges:
    """The four judges and the per-class references, all from real letters."""

    def __init__(self, train, test):
        self.train, self.test = train, test
        self.classes = np.unique(train.target)
        self.judges = pen_shape_judges()
        for judge in self.judges.values():
            judge.fit(train.data, train.target)
        self.train_shapes = pen_shapes(train.data)
        self.test_shapes = pen_shapes(test.data)

    def recognition(self, V, labels):
        return recognition(self.judges, V, labels)

    def score(self, V, labels):
        shapes = pen_shapes(V)
        row = dict(
            zip(
                ("precision", "recall"),
                precision_recall(
                    self.test_shapes,
                    shapes,
                    y_real=self.test.target,
                    y_generated=labels,
                ),
                strict=True,
            )
        )
        copies, spread = [], []
        for c in self.classes:
            generated = shapes[labels == c]
            real = self.test_shapes[self.test.target == c]
            train = self.train_shapes[self.train.target == c]
            copies.append(copy_rate(generated, train, real))
            spread.append(spread_ratio(generated, real))
        row["copies"], row["spread"] = float(np.mean(copies)), float(np.mean(spread))
        against_real = dict(reference=self.test.data, y=labels)
        against_real["y_reference"] = self.test.target
        for name, ratio in (("dur", duration_ratio), ("len", path_length_ratio)):
            values = ratio(V, **against_real)
            medians = np.array([np.median(values[labels == c]) for c in self.classes])
            worst = np.argmax(np.abs(medians - 1))
            row[name] = (
                f"{np.median(medians):4.2f} {self.classes[worst]} {medians[worst]:4.2f}"
            )
        for name, features in (("disc arc", "arc"), ("disc t+s", "time+speed")):
            row[name] = discriminative_score(
                self.test.data,
                V,
                features=features,
                y_real=self.test.target,
                y_generated=labels,
            )
        row["TSTR"], row["TRTR"] = train_synthetic_test_real(
            V,
            labels,
            self.train.data,
            self.train.target,
            self.test.data,
            self.test.target,
        )
        return row


def _draw(pipe, labels, seed):
    start = time.perf_counter()
    V, drawn = generate(pipe, len(labels), y=labels, random_state=seed)
    return V, drawn, (time.perf_counter() - start) / len(labels) * 1e3


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-home", default=None, help="folder of the data set")
    parser.add_argument("--cache", default=None, help="joblib cache folder")
    parser.add_argument("--n-per-class", type=int, default=30)
    parser.add_argument("--random-state", type=int, default=0)
    parser.add_argument("--n-components", type=int, default=20)
    parser.add_argument("--atom-length", type=int, default=None)
    parser.add_argument("--alpha", type=float, default=None)
    parser.add_argument("--competition", type=float, default=None)
    parser.add_argument("--competition-width", type=int, default=None)
    parser.add_argument("--max-iter", type=int, default=None)
    parser.add_argument("--debias", action="store_true")
    parser.add_argument("--per-class", action="store_true", help="print per class")
    args = parser.parse_args(argv)
    seed = args.random_state
    lower = {"n_components": args.n_components, "random_state": seed}
    for name in ("atom_length", "alpha", "competition", "competition_width"):
        if getattr(args, name) is not None:
            lower[name] = getattr(args, name)
    if args.max_iter is not None:
        lower["max_iter"] = args.max_iter
    if args.debias:
        lower["debias"] = True

    train = fetch_character_trajectories(data_home=args.data_home, subset="train")
    test = fetch_character_trajectories(data_home=args.data_home, subset="test")
    X, y = train.data, train.target
    judges = Judges(train, test)
    print(
        f"Lower layer: ShiftSemiNMF({', '.join(f'{k}={v}' for k, v in lower.items())})"
    )

    with tempfile.TemporaryDirectory() as scratch:
        memory = joblib.Memory(args.cache or scratch, verbose=0)
        start = time.perf_counter()
        nmf, codes = memory.cache(_fit_lower)(lower, X)
        print(
            f"{len(y)} training letters encoded, "
            f"{np.count_nonzero(codes) / len(codes):.1f} events per letter "
            f"({time.perf_counter() - start:.0f} s); {len(test.target)} test letters"
        )
        labels = np.repeat(judges.classes, args.n_per_class)
        reconstructed = nmf.inverse_transform(codes)
        rows = [
            (
                "real letters",
                judges.recognition(test.data, test.target),
                judges.score(X, y),
                {},
            ),
            (
                "reconstructed training",
                judges.recognition(reconstructed, y),
                judges.score(reconstructed, y),
                {},
            ),
        ]
        for generator in GENERATORS:
            template = make_generator(generator, primitives=nmf, random_state=seed)
            aligner, aligned = memory.cache(_align)(template[1], codes, y)
            sampler = clone(template[2]).fit(aligned, y)
            pipe = Pipeline(
                [("primitives", nmf), ("aligner", aligner), ("sampler", sampler)]
            )
            V, drawn, ms = _draw(pipe, labels, seed)
            recognised = judges.recognition(V, drawn)
            row = judges.score(V, drawn)
            # Ablations: the sampler fitted on unaligned codes, and on aligned
            # codes whose primitive axis is permuted (decoded unpermuted).
            permutation = np.random.RandomState(seed).permutation(codes.shape[1])
            extra = {"ms": ms}
            for name, ablated in (
                ("no align", codes),
                ("shuffled", aligned[:, permutation]),
            ):
                pipe = Pipeline(
                    [("primitives", nmf), ("sampler", clone(sampler).fit(ablated, y))]
                )
                V, drawn, _ = _draw(pipe, labels, seed)
                extra[name] = judges.recognition(V, drawn)["time SVM"][0]
            rows.append((generator, recognised, row, extra))
        _print_tables(rows, judges, per_class=args.per_class)


def _print_tables(rows, judges, *, per_class):
    classes = judges.classes
    print("\nRecognised by judges trained on real training letters (overall, worst)")
    print(f"{'':24s} " + "  ".join(f"{name:>12s}" for name in judges.judges))
    for name, recognised, _, _ in rows:
        cells = (
            f"{overall:5.3f} {classes[per_class.argmin()]} {per_class.min():4.2f}"
            for overall, per_class in recognised.values()
        )
        print(f"{name:24s} " + "  ".join(f"{cell:>12s}" for cell in cells))
    print(
        f"\n{'':24s} {'prec':>5s} {'recall':>6s} {'copies':>6s} {'spread':>6s} "
        f"{'dur (worst)':>13s} {'len (worst)':>13s} {'disc arc':>8s} "
        f"{'disc t+s':>8s} {'TSTR':>5s} {'TRTR':>5s} {'no align':>8s} "
        f"{'shuffled':>8s} {'ms/letter':>9s}"
    )
    for name, _, row, extra in rows:
        line = (
            f"{name:24s} {row['precision']:5.2f} {row['recall']:6.2f} "
            f"{row['copies']:6.3f} {row['spread']:6.2f} {row['dur']:>13s} "
            f"{row['len']:>13s} {row['disc arc']:8.3f} {row['disc t+s']:8.3f} "
            f"{row['TSTR']:5.3f} {row['TRTR']:5.3f}"
        )
        if extra:
            line += (
                f" {extra['no align']:8.3f} {extra['shuffled']:8.3f} {extra['ms']:9.2f}"
            )
        print(line)
    if per_class:
        for judge in judges.judges:
            print(f"\nRecognised per class ({judge})")
            print(f"{'':24s} " + " ".join(f"{c:>4s}" for c in classes))
            for name, recognised, _, _ in rows:
                shares = recognised[judge][1]
                print(f"{name:24s} " + " ".join(f"{v:4.2f}" for v in shares))


if __name__ == "__main__":
    main()
