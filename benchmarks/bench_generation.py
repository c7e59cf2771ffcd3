"""How recognisable and how varied are generated Character Trajectories letters?

Fits ``make_pipeline(ShiftSemiNMF(n_components=20), ActivityAligner(),
IntegrateFireSampler())`` on the official UEA training split (x and y velocity,
trimmed, as :func:`~shiftnmf.datasets.fetch_character_trajectories` returns them),
generates ``--n-per-class`` letters of every class with :func:`shiftnmf.generate`
and prints, per class and overall:

* **accuracy**: the share of generated letters that a classifier trained on real
  letters only assigns to the requested class. The classifier is a 5-nearest-
  neighbour vote on pen-space shapes: the pen path (cumulative sum of the
  velocities) resampled at 32 points evenly spaced along its arc length, minus
  its mean. Arc length makes it blind to speed and to the still pen after the
  end of a generated letter, which has no recorded length. Its accuracy on the
  real test letters is the **ceiling**; the same classifier on real test letters
  encoded and reconstructed by the fitted ShiftSemiNMF is the ceiling of
  anything built from the learned primitives;
* **diversity**: mean pairwise distance between the shapes of a class's
  generated letters, divided by the same for its real training letters (1: as
  varied as real handwriting; 0: every sample the same);
* **novelty**: median distance from a generated letter to its nearest training
  letter of the class, divided by the same for test letters, both compared with
  the training letters as the fitted ShiftSemiNMF reconstructs them (about 1: as
  far from the training letters as new handwriting is; near 0: copies).

Ablations, each a whole Pipeline fitted and evaluated the same way: the
sampler's whole-class intensity matrices (``n_neighbors=None``, the model of the
method's paper), with the defaults and with its best settings on these codes;
alignment switched off (``"passthrough"`` in place of the aligner); and
intensity and amplitude matrices whose primitive rows are shuffled (timing and
event counts kept, the primitive of each event wrong: should collapse towards
chance, 5 %). A sweep over the sampler settings, one at a time, shows the
trade-off between recognisability and diversity.

Run from the repository root, with the shared copy of the data::

    python benchmarks/bench_generation.py \
        --data-home ../shared/data/character_trajectories/uea \
        --cache /tmp/shiftnmf_bench_cache

(without ``--data-home`` the loader's default folder is used, downloading the
data there if it is missing).

The ShiftSemiNMF fit on the 1422 training letters takes minutes; ``--cache``
keeps the fitted steps and the reconstructions (a joblib memory) in a folder
outside the repository so that a second run, or one that changes only the
sampler, skips them (about a minute then). Without it a
temporary folder shares the fit between the pipelines of one run.
``--max-iter`` and ``--n-train`` make a quicker, rougher run. Everything is
seeded by ``--random-state`` (default 0).

``--debias`` evaluates ``ShiftSemiNMF(debias=True)``: the amplitudes of the
events found are refitted without the penalties. Debiasing changes the codes,
not the primitives, so the ShiftSemiNMF is fitted (or taken from the cache)
exactly as without the flag, switched to ``debias=True``, and the training
letters re-encoded with it; every pipeline's later steps are fitted on those
codes, and the reconstructed letters (ceiling, novelty reference) are decoded
from debiased codes too.
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

import joblib
import numpy as np
from scipy.spatial.distance import cdist, pdist
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.model_selection import train_test_split
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import Pipeline, make_pipeline

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from shiftnmf import (  # noqa: E402
    ActivityAligner,
    IntegrateFireSampler,
    ShiftSemiNMF,
    generate,
    velocity_to_position,
)
from shiftnmf.datasets import fetch_character_trajectories  # noqa: E402

N_POINTS = 32
N_COMPONENTS = 20


def pen_shapes(X, lengths=None):
    """Pen paths resampled at ``N_POINTS`` points evenly spaced in arc length.

    Returns ``(n_samples, 2 * N_POINTS)``: x then y positions, each path minus
    its mean point.
    """
    positions = velocity_to_position(X, lengths)
    shapes = np.empty((len(positions), 2, N_POINTS))
    for i, path in enumerate(positions):
        end = path.shape[1] if lengths is None else int(lengths[i])
        path = path[:, :end]
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=1)))])
        grid = np.linspace(0.0, arc[-1], N_POINTS)
        resampled = np.stack([np.interp(grid, arc, channel) for channel in path])
        shapes[i] = resampled - resampled.mean(axis=1, keepdims=True)
    return shapes.reshape(len(positions), -1)


class ShufflePrimitives(TransformerMixin, BaseEstimator):
    """Ablation step: permute the primitive axis of the codes.

    Placed between the aligner and the sampler, it makes the sampler learn the
    intensity and amplitude matrices with their primitive rows in a random
    order. Its ``inverse_transform`` is deliberately the identity, so generated
    codes are decoded with the wrong primitives, at the right times.
    """

    def __init__(self, random_state=0):
        self.random_state = random_state

    def fit(self, H, y=None):
        rng = np.random.RandomState(self.random_state)
        self.permutation_ = rng.permutation(H.shape[1])
        return self

    def transform(self, H):
        return H[:, self.permutation_]

    def inverse_transform(self, H):
        return H


class Evaluation:
    """Classifier and reference statistics, all from real letters only."""

    def __init__(self, train, test):
        self.classes = train.target_names
        shapes = pen_shapes(train.data, train.lengths)
        self.classifier = KNeighborsClassifier(n_neighbors=5).fit(shapes, train.target)
        test_shapes = pen_shapes(test.data, test.lengths)
        self.ceiling = self.classifier.predict(test_shapes) == test.target
        self.real_spread = {
            c: pdist(shapes[train.target == c]).mean() for c in self.classes
        }

    def set_novelty_reference(
        self, train_shapes, train_target, test_shapes, test_target
    ):
        """Novelty is measured against reconstructed training letters."""
        self.reference = {c: train_shapes[train_target == c] for c in self.classes}
        self.real_novelty = np.median(self._nearest_training(test_shapes, test_target))

    def _nearest_training(self, shapes, target):
        distance = np.empty(len(shapes))
        for c in self.classes:
            rows = target == c
            distance[rows] = cdist(shapes[rows], self.reference[c]).min(axis=1)
        return distance

    def score(self, trajectories, labels):
        """Per-class accuracy and diversity, overall novelty."""
        shapes = pen_shapes(trajectories)
        correct = self.classifier.predict(shapes) == labels
        accuracy = np.array([correct[labels == c].mean() for c in self.classes])
        diversity = np.array(
            [
                pdist(shapes[labels == c]).mean() / self.real_spread[c]
                for c in self.classes
            ]
        )
        novelty = np.median(self._nearest_training(shapes, labels)) / self.real_novelty
        return accuracy, diversity, novelty


def _reconstruct(nmf, X):
    return nmf.inverse_transform(nmf.transform(X))


def _encode(nmf, X):
    return nmf.transform(X)


def generated_scores(pipe, evaluation, n_per_class, random_state):
    y = np.repeat(evaluation.classes, n_per_class)
    trajectories, labels = generate(pipe, len(y), y=y, random_state=random_state)
    return evaluation.score(trajectories, labels)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-home", default=None, help="folder of the data set")
    parser.add_argument("--cache", default=None, help="joblib cache folder")
    parser.add_argument("--max-iter", type=int, default=None, help="ShiftSemiNMF")
    parser.add_argument("--n-train", type=int, default=None, help="stratified subset")
    parser.add_argument("--n-per-class", type=int, default=20)
    parser.add_argument("--n-reconstructed", type=int, default=20, help="per class")
    parser.add_argument("--random-state", type=int, default=0)
    parser.add_argument(
        "--debias",
        action="store_true",
        help="re-encode with ShiftSemiNMF(debias=True) (same fitted primitives)",
    )
    args = parser.parse_args(argv)
    seed = args.random_state

    train = fetch_character_trajectories(data_home=args.data_home, subset="train")
    test = fetch_character_trajectories(data_home=args.data_home, subset="test")
    X, y = train.data, train.target
    if args.n_train is not None and args.n_train < len(y):
        X, _, y, _ = train_test_split(
            X, y, train_size=args.n_train, stratify=y, random_state=seed
        )
    print(
        f"Character Trajectories ({train.layout} files): {len(y)} training letters "
        f"of {len(train.target)}, {len(test.target)} test letters, "
        f"{len(train.target_names)} classes"
    )
    evaluation = Evaluation(train, test)

    nmf_params = {"n_components": N_COMPONENTS, "random_state": seed}
    if args.max_iter is not None:
        nmf_params["max_iter"] = args.max_iter

    with tempfile.TemporaryDirectory() as scratch:
        memory = args.cache or scratch
        cache = joblib.Memory(memory, verbose=0)

        codes = None
        if args.debias:
            # The same cached fit as the plain pipelines' first step, then the
            # training letters re-encoded with debiased amplitudes.
            start = time.perf_counter()
            fitted = make_pipeline(
                ShiftSemiNMF(**nmf_params), "passthrough", memory=memory
            ).fit(X, y)[0]
            fitted.set_params(debias=True)
            codes = cache.cache(_encode)(fitted, X)
            print(
                f"ShiftSemiNMF fitted and training letters re-encoded with "
                f"debias=True in {time.perf_counter() - start:.0f} s"
            )

        def fit(aligner, sampler, *middle):
            start = time.perf_counter()
            if codes is None:
                pipe = make_pipeline(
                    ShiftSemiNMF(**nmf_params), aligner, *middle, sampler, memory=memory
                ).fit(X, y)
            else:
                tail = make_pipeline(aligner, *middle, sampler, memory=memory)
                tail.fit(codes, y)
                pipe = Pipeline([("shiftseminmf", fitted), *tail.steps])
            return pipe, time.perf_counter() - start

        pipe, elapsed = fit(ActivityAligner(), IntegrateFireSampler(random_state=seed))
        nmf = pipe[0]
        print(
            f"Pipeline fitted in {elapsed:.0f} s (ShiftSemiNMF: {nmf.n_iter_} "
            f"iterations, reconstruction error {nmf.reconstruction_err_:.1f}, "
            f"debias={nmf.debias})"
        )

        # Real letters through the learned primitives: the test letters show what
        # any generated letter made of them could at best reach, the training
        # letters are what novelty is measured against.
        subset = np.concatenate(
            [
                np.flatnonzero(test.target == c)[: args.n_reconstructed]
                for c in evaluation.classes
            ]
        )
        start = time.perf_counter()
        reconstruct = cache.cache(_reconstruct)
        test_letters = reconstruct(nmf, test.data[subset])
        train_letters = (
            reconstruct(nmf, X) if codes is None else nmf.inverse_transform(codes)
        )
        evaluation.set_novelty_reference(
            pen_shapes(train_letters),
            y,
            pen_shapes(test_letters),
            test.target[subset],
        )
        rec_accuracy, rec_diversity, _ = evaluation.score(
            test_letters, test.target[subset]
        )
        print(
            f"Encoded and reconstructed {len(y)} training and {len(subset)} test "
            f"letters in {time.perf_counter() - start:.0f} s"
        )

        accuracy, diversity, novelty = generated_scores(
            pipe, evaluation, args.n_per_class, seed
        )
        ceiling = np.array(
            [evaluation.ceiling[test.target == c].mean() for c in evaluation.classes]
        )
        print(
            f"\nGenerated letters, {args.n_per_class} per class (sampler defaults: "
            f"{_settings(pipe[-1])})"
        )
        print("class  accuracy  diversity | real test  reconstructed test")
        for i, c in enumerate(evaluation.classes):
            print(
                f"  {c}      {accuracy[i]:5.2f}     {diversity[i]:5.2f}  |"
                f"   {ceiling[i]:5.2f}       {rec_accuracy[i]:5.2f}"
            )
        print(
            f"  mean   {accuracy.mean():5.3f}     {diversity.mean():5.2f}  |"
            f"   {evaluation.ceiling.mean():5.3f}       {rec_accuracy.mean():5.3f}"
        )
        print(
            f"  worst class {str(evaluation.classes[accuracy.argmin()])!r} at "
            f"{accuracy.min():.2f}; novelty {novelty:.2f}; reconstructed test "
            f"letters: diversity {rec_diversity.mean():.2f}"
        )

        rows = [("full pipeline (defaults)", accuracy, diversity, novelty)]
        variants = [
            (
                "whole-class intensity (n_neighbors=None)",
                (ActivityAligner(), IntegrateFireSampler(n_neighbors=None)),
            ),
            (
                "whole-class intensity, its best settings",
                (ActivityAligner(), IntegrateFireSampler(**WHOLE_CLASS_BEST)),
            ),
            ("no alignment (passthrough)", ("passthrough", IntegrateFireSampler())),
            (
                "no alignment, whole-class, its best settings",
                ("passthrough", IntegrateFireSampler(**WHOLE_CLASS_BEST)),
            ),
            (
                "shuffled intensity (primitive rows)",
                (ActivityAligner(), IntegrateFireSampler(), ShufflePrimitives(seed)),
            ),
            (
                "shuffled intensity, whole-class",
                (
                    ActivityAligner(),
                    IntegrateFireSampler(n_neighbors=None),
                    ShufflePrimitives(seed),
                ),
            ),
        ]
        for name, (aligner, sampler, *middle) in variants:
            sampler.set_params(random_state=seed)
            variant, _ = fit(aligner, sampler, *middle)
            rows.append(
                (name, *generated_scores(variant, evaluation, args.n_per_class, seed))
            )
        _print_rows("Ablations", rows)

        rows = []
        for settings in SWEEP:
            sampler = IntegrateFireSampler(random_state=seed, **settings)
            variant, _ = fit(ActivityAligner(), sampler)
            rows.append(
                (
                    _settings(sampler, settings),
                    *generated_scores(variant, evaluation, args.n_per_class, seed),
                )
            )
        _print_rows("Sampler settings: recognisability against diversity", rows)


# The best of a sweep of the class-wide model on these codes (threshold mean 0.2
# to 0.5, leak 0.05 to 0.15, refractory 2 to 16).
WHOLE_CLASS_BEST = {
    "n_neighbors": None,
    "threshold_mean": 0.3,
    "leak": 0.1,
    "refractory": 16,
}

# Each setting changed on its own from the defaults. n_neighbors=1 replays the
# codes of single training letters: the check that novelty sees copies.
SWEEP = (
    {"n_neighbors": 1},
    {"n_neighbors": 2},
    {"n_neighbors": 5},
    {"n_neighbors": 10},
    {"threshold_mean": 0.3},
    {"threshold_mean": 0.5},
    {"threshold_std": 0.1},
    {"refractory": 2},
)


def _settings(sampler, names=None):
    params = sampler.get_params()
    names = names or (
        "n_neighbors",
        "threshold_mean",
        "threshold_std",
        "leak",
        "refractory",
    )
    return ", ".join(f"{name}={params[name]}" for name in names)


def _print_rows(title, rows):
    print(f"\n{title}")
    print(f"  {'':48s} accuracy (worst)  diversity  novelty")
    for name, accuracy, diversity, novelty in rows:
        print(
            f"  {name:48s} {accuracy.mean():5.3f} ({accuracy.min():4.2f})"
            f"     {diversity.mean():5.2f}     {novelty:5.2f}"
        )


if __name__ == "__main__":
    main()
