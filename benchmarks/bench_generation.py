"""Generated Character Trajectories letters, judged by their pen paths.

Run from the repository root, with the shared copy of the data::

    python benchmarks/bench_generation.py \
        --data-home ../shared/data/character_trajectories/uea \
        --cache /tmp/shiftnmf_bench_cache --competition 0.1 --debias

Fits the lower layer (``ShiftSemiNMF``, its parameters from the command line:
``--n-components``, ``--alpha``, ``--competition``, ``--competition-width``,
``--atom-length``, ``--max-iter``, ``--debias``) on the official UEA training
split and encodes the training letters; ``--cache`` keeps that fit and the
alignments (a joblib memory) in a folder outside the repository. Every
generator of :func:`shiftnmf.make_generator` then gets its aligner and sampler
fitted on those codes, is joined into a Pipeline with the fitted lower layer and
draws ``--n-per-class`` letters of every class with :func:`shiftnmf.generate`.

One table, the same columns for every row (:mod:`shiftnmf.metrics`):

* **recognised**: share of generated letters that a judge trained on real
  training letters only assigns to the requested class, overall and the worst
  class. Judge 1 is a support-vector classifier on :func:`~shiftnmf.metrics.
  pen_shapes`; judge 2 the 3-nearest-neighbour
  :func:`~shiftnmf.metrics.pen_shape_classifier`. Their accuracy on the real
  test letters is printed first;
* **precision, recall**: improved precision and recall (k = 3) per class
  against the real test letters of the class, averaged over classes;
* **copies**: share of generated letters closer to a training letter than 95 %
  of real test letters are (:func:`~shiftnmf.metrics.copy_rate`);
* **spread**: within-class mean pairwise distance over that of the real test
  letters, averaged over classes;
* **no align / shuffled**: recognised (judge 1) with the aligner replaced by
  ``"passthrough"``, and with the primitive axis of the aligned codes permuted
  before the sampler is fitted (each event's timing kept, its primitive wrong);
* **ms/letter**: sampling time (codes and decoding) per generated letter.

The first rows are references: real training letters, and training letters
encoded and reconstructed by the lower layer (what any generator made of these
primitives can at best reach).
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

import joblib
import numpy as np
from sklearn.base import clone
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import FunctionTransformer
from sklearn.svm import SVC

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from shiftnmf import ShiftSemiNMF, generate, make_generator  # noqa: E402
from shiftnmf.datasets import fetch_character_trajectories  # noqa: E402
from shiftnmf.metrics import (  # noqa: E402
    copy_rate,
    pen_shape_classifier,
    pen_shapes,
    precision_recall,
    spread_ratio,
)

GENERATORS = ("modes", "paper", "neighbourhoods")


def _fit_lower(params, X):
    nmf = ShiftSemiNMF(**params).fit(X)
    return nmf, nmf.transform(X)


def _align(aligner, codes, y):
    aligned = aligner.fit_transform(codes, y)
    return aligner, aligned


class Judges:
    """Classifiers and per-class reference shapes, all from real letters."""

    def __init__(self, train, test):
        self.classes = train.target_names
        self.train_shapes = pen_shapes(train.data)
        self.test_shapes = pen_shapes(test.data)
        self.train_target, self.test_target = train.target, test.target
        self.svc = make_pipeline(FunctionTransformer(pen_shapes), SVC(C=10.0))
        self.knn = pen_shape_classifier()
        for judge in (self.svc, self.knn):
            judge.fit(train.data, train.target)

    def score(self, V, labels):
        shapes = pen_shapes(V)
        right = [judge[-1].predict(shapes) == labels for judge in (self.svc, self.knn)]
        per_class = np.array([right[0][labels == c].mean() for c in self.classes])
        columns = {"precision": [], "recall": [], "copies": [], "spread": []}
        for c in self.classes:
            generated = shapes[labels == c]
            real = self.test_shapes[self.test_target == c]
            train = self.train_shapes[self.train_target == c]
            precision, recall = precision_recall(real, generated)
            columns["precision"].append(precision)
            columns["recall"].append(recall)
            columns["copies"].append(copy_rate(generated, train, real))
            columns["spread"].append(spread_ratio(generated, real))
        row = {name: float(np.mean(values)) for name, values in columns.items()}
        row["judge 1"] = right[0].mean()
        row["judge 2"] = right[1].mean()
        row["worst"] = f"{self.classes[per_class.argmin()]} {per_class.min():.2f}"
        return row, per_class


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
        for name, judge in (
            ("judge 1 (SVC)", judges.svc),
            ("judge 2 (3-NN)", judges.knn),
        ):
            accuracy = judge.score(test.data, test.target)
            print(f"{name}: {accuracy:.3f} of real test letters")

        labels = np.repeat(judges.classes, args.n_per_class)
        rows = [
            ("real training letters", judges.score(X, y)[0], {}),
            (
                "reconstructed training",
                judges.score(nmf.inverse_transform(codes), y)[0],
                {},
            ),
        ]
        per_class = {}
        for generator in GENERATORS:
            template = make_generator(generator, primitives=nmf, random_state=seed)
            aligner, aligned = memory.cache(_align)(template[1], codes, y)
            sampler = clone(template[2]).fit(aligned, y)
            pipe = Pipeline(
                [("primitives", nmf), ("aligner", aligner), ("sampler", sampler)]
            )
            V, drawn, ms = _draw(pipe, labels, seed)
            row, per_class[generator] = judges.score(V, drawn)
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
                extra[name] = judges.score(V, drawn)[0]["judge 1"]
            extra["ms"] = ms
            rows.append((generator, row, extra))
        _print_table(rows)
        if args.per_class:
            print("\nRecognised per class (judge 1)")
            print("      " + " ".join(f"{c:>4s}" for c in judges.classes))
            for generator, values in per_class.items():
                print(f"{generator[:5]:5s} " + " ".join(f"{v:4.2f}" for v in values))


def _print_table(rows):
    header = (
        f"{'':24s} {'judge 1':>7s} {'worst':>7s} {'judge 2':>7s} {'prec':>5s} "
        f"{'recall':>6s} {'copies':>6s} {'spread':>6s} {'no align':>8s} "
        f"{'shuffled':>8s} {'ms/letter':>9s}"
    )
    print("\n" + header)
    for name, row, extra in rows:
        line = (
            f"{name:24s} {row['judge 1']:7.3f} {row['worst']:>7s} "
            f"{row['judge 2']:7.3f} "
            f"{row['precision']:5.2f} {row['recall']:6.2f} {row['copies']:6.3f} "
            f"{row['spread']:6.2f}"
        )
        if extra:
            line += (
                f" {extra['no align']:8.3f} {extra['shuffled']:8.3f} {extra['ms']:9.2f}"
            )
        print(line)


if __name__ == "__main__":
    main()
