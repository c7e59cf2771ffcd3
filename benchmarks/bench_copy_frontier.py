"""How few near-copies a generator can draw at a given precision: reference generators.

Issue 21 asks for generated letters with at most 5 % near-copies of training
letters (:func:`~shiftnmf.metrics.copy_rate`) at a precision of at least 0.80
(:func:`~shiftnmf.metrics.precision_recall`). This benchmark puts the library's
generators beside simple generators that work on the real training letters'
pen shapes directly (time-resampled, :func:`~shiftnmf.metrics.pen_shapes`), so
that the two measures can be read against what each kind of generator reaches:

* **new real letters**: real test letters the reference has not seen, the
  only "generator" known to be drawn from the letters' own distribution;
* **training letters replayed**: every one a copy;
* **noise s**: a training letter plus isotropic Gaussian noise, its norm about
  ``s`` times the class's mean nearest-neighbour distance between training
  letters;
* **local k, s**: a training letter plus a Gaussian combination of the
  differences to its ``k`` nearest training letters (noise along the
  directions the letters vary in nearby), scaled by ``s``;
* **neighbour difference**: a training letter plus the difference between
  another training letter and that one's nearest neighbour (a real small
  variation moved onto another letter);
* **between neighbours**: a point between a training letter and one of its 5
  nearest, a fraction uniform in [0.3, 0.7] of the way;
* **mean of two**: the mean of two random training letters of the class.

The benchmark first prints the near-copies of the real test letters judged
one by one against the other test letters (leave one out): the level of new
handwriting against a reference of the test set's size, above the measure's
``quantile`` (0.05), which the in-sample row "real letters" of
``bench_generation.py`` reads by construction.

Every reference draws ``--n-per-class`` letters per class from the training
letters of the UEA split, and is renormalised as :func:`pen_shapes` normalises
a path (centred, unit root-mean-square radius). The rows after them are
generators of :func:`shiftnmf.make_generator` (``--generators``), drawn through
the default lower layer fitted on the training letters as
``bench_generation.py`` fits it (``--cache`` keeps that fit and the
alignments in a joblib cache outside the repository).

The test letters are split in two halves, class by class. Each row is scored
against one half (the reference of precision and recall, and of the
near-copy threshold), then against the other, and the two are averaged; the
row "new real letters" draws from the half that is not the reference. With
half the reference letters precision reads lower than in
``bench_generation.py``, for every row alike. Columns: precision and recall
(k = 3, per class, averaged over classes), near-copies (per class, averaged)
and spread (within-class mean pairwise distance over the reference's).

Run from the repository root::

    OMP_NUM_THREADS=1 python benchmarks/bench_copy_frontier.py \\
        --data-home ../shared/data/character_trajectories/uea \\
        --cache /tmp/shiftnmf_bench_cache
"""

import argparse
import sys
import tempfile
import warnings
from pathlib import Path

import joblib
import numpy as np
from scipy.spatial.distance import cdist
from sklearn.pipeline import Pipeline

from shiftnmf import ShiftSemiNMF, generate
from shiftnmf.datasets import fetch_character_trajectories
from shiftnmf.metrics import copy_rate, pen_shapes, precision_recall, spread_ratio

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_generation import (  # noqa: E402
    MODE_VARIANTS,
    _fit_lower,
    drawing_arguments,
    fitted_generator,
    held_out_copies,
)


def _neighbours(letters):
    """Each letter's other letters, nearest first, and the mean nearest distance."""
    distances = cdist(letters, letters)
    np.fill_diagonal(distances, np.inf)
    return np.argsort(distances, axis=1), float(distances.min(axis=1).mean())


def replayed(letters, n, rng):
    return letters[rng.randint(len(letters), size=n)]


def noise(scale):
    def draw(letters, n, rng):
        _, nearest = _neighbours(letters)
        sigma = scale * nearest / np.sqrt(letters.shape[1])
        return replayed(letters, n, rng) + sigma * rng.standard_normal(
            (n, letters.shape[1])
        )

    return draw


def local(k, scale):
    def draw(letters, n, rng):
        order, _ = _neighbours(letters)
        base = rng.randint(len(letters), size=n)
        differences = letters[order[base, :k]] - letters[base, None]
        weights = rng.standard_normal((n, 1, k)) / np.sqrt(k)
        return letters[base] + scale * (weights @ differences)[:, 0]

    return draw


def neighbour_difference(letters, n, rng):
    order, _ = _neighbours(letters)
    base, other = rng.randint(len(letters), size=(2, n))
    return letters[base] + letters[other] - letters[order[other, 0]]


def between_neighbours(letters, n, rng):
    order, _ = _neighbours(letters)
    base = rng.randint(len(letters), size=n)
    other = order[base, rng.randint(5, size=n)]
    fraction = rng.uniform(0.3, 0.7, size=(n, 1))
    return letters[base] + fraction * (letters[other] - letters[base])


def mean_of_two(letters, n, rng):
    first, second = rng.randint(len(letters), size=(2, n))
    return 0.5 * (letters[first] + letters[second])


REFERENCES = {
    "training letters replayed": replayed,
    "noise 0.5": noise(0.5),
    "noise 0.7": noise(0.7),
    "noise 1": noise(1.0),
    "local 20, 0.7": local(20, 0.7),
    "local 20, 1": local(20, 1.0),
    "neighbour difference": neighbour_difference,
    "between neighbours": between_neighbours,
    "mean of two": mean_of_two,
}


def renormalised(shapes):
    """Shapes centred and scaled to a unit rms radius, as pen_shapes gives them."""
    xy = shapes.reshape(len(shapes), 2, -1)
    xy = xy - xy.mean(axis=2, keepdims=True)
    radius = np.sqrt(np.einsum("npt,npt->nt", xy, xy).mean(axis=1))
    return (xy / np.maximum(radius, np.finfo(float).tiny)[:, None, None]).reshape(
        len(shapes), -1
    )


def halves(y, rng):
    """Two boolean masks splitting every class of ``y`` in halves at random."""
    first = np.zeros(len(y), dtype=bool)
    for c in np.unique(y):
        members = rng.permutation(np.flatnonzero(y == c))
        first[members[: len(members) // 2]] = True
    return first, ~first


def score(generated, labels, train, y_train, reference, y_reference):
    """Precision, recall, near-copies and spread of ``generated``, over classes."""
    precision, recall = precision_recall(
        reference, generated, y_real=y_reference, y_generated=labels
    )
    copies, spread = [], []
    for c in np.unique(y_reference):
        mine, real = generated[labels == c], reference[y_reference == c]
        copies.append(copy_rate(mine, train[y_train == c], real))
        spread.append(spread_ratio(mine, real))
    return precision, recall, float(np.mean(copies)), float(np.mean(spread))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    drawing_arguments(parser)
    parser.add_argument(
        "--generators",
        nargs="*",
        default=["modes", "modes-left-out", "left out, shrink 4"],
        choices=["modes", "modes-left-out", "paper", *MODE_VARIANTS],
        help="generators of make_generator to draw (none: the references only)",
    )
    args = parser.parse_args(argv)
    if args.n_per_class < 2:
        parser.error(f"--n-per-class must be at least 2; got {args.n_per_class}")
    seed = args.random_state
    train = fetch_character_trajectories(data_home=args.data_home, subset="train")
    test = fetch_character_trajectories(data_home=args.data_home, subset="test")
    X, y = train.data, train.target
    train_shapes, test_shapes = pen_shapes(X), pen_shapes(test.data)
    classes = np.unique(y)
    labels = np.repeat(classes, args.n_per_class)
    split = halves(test.target, np.random.RandomState(seed))
    smallest = min(np.sum(half & (test.target == c)) for half in split for c in classes)
    if args.n_per_class > smallest:
        parser.error(
            f"--n-per-class must be at most {smallest}, the test letters of the "
            f"smallest class in a half; got {args.n_per_class}"
        )

    rows = {}

    def add(name, draw):
        """Score ``draw(other_half)`` against each half of the test letters."""
        scores = []
        for side in (0, 1):
            shapes, drawn = draw(split[1 - side])
            reference = split[side]
            real = test_shapes[reference], test.target[reference]
            scores.append(score(shapes, drawn, train_shapes, y, *real))
        rows[name] = np.mean(scores, axis=0)

    def new_real(other):
        rng = np.random.RandomState(seed)
        pool = np.flatnonzero(other)
        picked = np.concatenate(
            [
                rng.choice(pool[test.target[pool] == c], args.n_per_class, False)
                for c in classes
            ]
        )
        return test_shapes[picked], test.target[picked]

    add("new real letters", new_real)
    for name, reference in REFERENCES.items():

        def drawn(_, reference=reference):
            rng = np.random.RandomState(seed)
            letters = [train_shapes[y == c] for c in classes]
            shapes = [reference(mine, args.n_per_class, rng) for mine in letters]
            return renormalised(np.concatenate(shapes)), labels

        add(name, drawn)

    if args.generators:
        with tempfile.TemporaryDirectory() as scratch:
            memory = joblib.Memory(args.cache or scratch, verbose=0)
            # Keyed on every parameter, as in bench_generation.py.
            every = ShiftSemiNMF(n_components=20, random_state=seed).get_params()
            nmf, codes = memory.cache(_fit_lower)(every, X)
            for generator in args.generators:
                with warnings.catch_warnings():
                    # The aligner's iterations end before tol, as in
                    # bench_generation.py; the codes are used as they are.
                    warnings.simplefilter("ignore")
                    aligner, _, sampler = fitted_generator(
                        generator, nmf, codes, y, seed, memory
                    )
                pipe = Pipeline(
                    [("primitives", nmf), ("aligner", aligner), ("sampler", sampler)]
                )
                V, drawn = generate(pipe, len(labels), y=labels, random_state=seed)
                shapes = pen_shapes(V)
                add(generator, lambda _, s=shapes, d=drawn: (s, d))

    print(
        "Near-copies of each real test letter, judged against the other test "
        "letters of its class: "
        f"{held_out_copies(train_shapes, y, test_shapes, test.target):.3f}"
    )
    print(
        f"{len(y)} training letters, {args.n_per_class} drawn per class; each row "
        "scored against either half of the test letters, averaged"
    )
    print(f"{'':28s} {'prec':>5s} {'recall':>6s} {'copies':>6s} {'spread':>6s}")
    for name, (precision, recall, copies, spread) in rows.items():
        print(f"{name:28s} {precision:5.2f} {recall:6.2f} {copies:6.3f} {spread:6.2f}")


if __name__ == "__main__":
    main()
