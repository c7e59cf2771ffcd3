"""Generated Character Trajectories letters, judged by their pen paths.

Run from the repository root, with the shared copy of the data::

    OMP_NUM_THREADS=1 python benchmarks/bench_generation.py \
        --data-home ../shared/data/character_trajectories/uea \
        --cache /tmp/shiftnmf_bench_cache --dependencies

Fits the lower layer (``ShiftSemiNMF``: that of the default generator,
``make_generator()``, or with ``--lower-layer estimator`` the estimator's
defaults, either with the parameters given on the command line instead:
``--n-components``, ``--alpha``, ``--competition``, ``--competition-width``,
``--atom-length``, ``--max-iter``, ``--debias``, ``--path-weight``,
``--end-weight``, ``--debias-end-weight``, ``--debias-path-weight``,
``--slow-speed``, ``--boundary``) on the
official UEA training split and encodes the training letters, with the
pen-space data term set on the fitted model first if ``--encode-path-weight``
or ``--encode-end-weight`` is given, and its encoder if
``--encode-transform-algorithm`` is (the primitives stay those of the fit);
``--cache`` keeps that fit and the alignments (a joblib memory) in a folder
outside the repository. Every
generator of :func:`shiftnmf.make_generator` then gets its aligner and sampler
fitted on those codes, is joined into a Pipeline with the fitted lower layer and
draws ``--n-per-class`` letters of every class with :func:`shiftnmf.generate`.
The rows ``modes ...`` and ``left out ...`` are the default pipeline with other
parameters of its :class:`~shiftnmf.WritingModeSampler` (``MODE_VARIANTS``;
``left out``: those of ``"modes-left-out"``, deviations learnt without each
letter, and the change named); ``--generators`` picks the rows to draw.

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
  indistinguishable, 0.5: always told apart); ``--disc-splits N`` gives the
  mean over ``random_state`` 0 to N - 1 (which real letters are drawn to
  match the generated ones, and the folds), and prints each row's scores;
  below the tables, :func:`~shiftnmf.metrics.discriminative_score_by_part`
  gives the same discriminator for the start, middle and end of the
  movement, each third on its own path and speed;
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
primitives can at best reach). Below the table, the near-copies of new real
letters: each real test letter judged against the other test letters of its
class, above the measure's quantile of 0.05 (see ``bench_copy_frontier.py``).
``--per-class`` adds every judge's
recognition of every class, and ``--confusions`` what each judge reads the
letters of the classes it recognises below 0.9 as, row by row (the real
letters' row too: a class the judge confuses in real letters is one it
confuses in generated ones). ``--dependencies`` first prints how the events of
a training letter depend on each other in the default sampler's modes (slot
times and log amplitudes: correlations between slots, the share of their
deviations common to a letter, the share explained by the slot pattern), each
beside the same figure with every slot's values shuffled over its letters.
The last line times the default generator's aligner and sampler fitted on all
the letters (training and test, encoded by the fitted lower layer), the
drawing of 1000 letters, and the whole pipeline fitted on all the letters,
its lower layer (the one above, unfitted) included; ``--no-timing`` skips it.
"""

import argparse
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import joblib
import numpy as np
from scipy.spatial.distance import cdist
from sklearn.base import clone
from sklearn.pipeline import Pipeline

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from shiftnmf import ShiftSemiNMF, generate, make_generator  # noqa: E402
from shiftnmf.datasets import fetch_character_trajectories  # noqa: E402
from shiftnmf.generation import _registry, _writing_modes  # noqa: E402
from shiftnmf.generation._registry import LEFT_OUT_SAMPLER  # noqa: E402
from shiftnmf.metrics import (  # noqa: E402
    copy_rate,
    discriminative_score,
    discriminative_score_by_part,
    duration_ratio,
    path_length_ratio,
    pen_shape_judges,
    pen_shapes,
    precision_recall,
    recognition,
    spread_ratio,
    train_synthetic_test_real,
)

GENERATORS = ("modes", "modes-left-out", "paper", "neighborhoods")
# Rows of the writing-mode sampler beside the default ("modes"): each is the
# default pipeline with these sampler parameters.
MODE_VARIANTS = {
    "modes joint shrink 0, 1/1": dict(pattern_shrinkage=0.0, amplitude_scale=1.0),
    "modes independent": dict(
        event_model="independent", time_scale=0.5, amplitude_scale=0.0
    ),
    "modes independent 1/1": dict(
        event_model="independent", time_scale=1.0, amplitude_scale=1.0
    ),
    "modes n_modes 5": dict(n_modes=5),
    "modes, amplitude 0.5": dict(amplitude_scale=0.5),
    "left out, shrink 1": {**LEFT_OUT_SAMPLER, "pattern_shrinkage": 1.0},
    "left out, shrink 4": {**LEFT_OUT_SAMPLER, "pattern_shrinkage": 4.0},
    "left out, amplitude 0.5": {**LEFT_OUT_SAMPLER, "amplitude_scale": 0.5},
    "left out, time 0.5": {**LEFT_OUT_SAMPLER, "time_scale": 0.5},
    "left out, n_modes 5": {**LEFT_OUT_SAMPLER, "n_modes": 5},
}


def _fit_lower(params, X):
    nmf = ShiftSemiNMF(**params).fit(X)
    return nmf, nmf.transform(X)


def _align(aligner, codes, y):
    aligned = aligner.fit_transform(codes, y)
    return aligner, aligned


def fitted_generator(generator, nmf, codes, y, seed, memory):
    """The fitted aligner, the aligned codes and the fitted sampler of a row."""
    template = make_generator(
        "modes" if generator in MODE_VARIANTS else generator,
        primitives=nmf,
        random_state=seed,
    )
    template[2].set_params(**MODE_VARIANTS.get(generator, {}))
    aligner, aligned = memory.cache(_align)(template[1], codes, y)
    return aligner, aligned, clone(template[2]).fit(aligned, y)


def held_out_copies(train, y_train, test, y_test, quantile=0.05):
    """Near-copies of every real test letter against the other test letters.

    Each letter is judged with the threshold that :func:`copy_rate` takes from
    the other test letters of its class: what new handwriting scores against
    a reference of the test set's size.
    """
    rates = []
    for c in np.unique(y_test):
        nearest = cdist(test[y_test == c], train[y_train == c]).min(axis=1)
        rates.append(
            np.mean(
                [
                    nearest[j] < np.quantile(np.delete(nearest, j), quantile)
                    for j in range(len(nearest))
                ]
            )
        )
    return float(np.mean(rates))


class Judges:
    """The four judges and the per-class references, all from real letters."""

    def __init__(self, train, test, disc_splits=1):
        self.train, self.test = train, test
        self.disc_splits = disc_splits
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
            splits = [
                discriminative_score(
                    self.test.data,
                    V,
                    features=features,
                    y_real=self.test.target,
                    y_generated=labels,
                    random_state=split,
                )
                for split in range(self.disc_splits)
            ]
            row[name], row[f"{name} splits"] = float(np.mean(splits)), splits
        row["disc parts"] = np.mean(
            [
                discriminative_score_by_part(
                    self.test.data,
                    V,
                    y_real=self.test.target,
                    y_generated=labels,
                    random_state=split,
                )
                for split in range(self.disc_splits)
            ],
            axis=0,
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


def _dependencies(sampler, aligned, seed):
    """Figures on how the events of a training letter depend on each other.

    Per mode of the fitted ``sampler``: every letter's time and log amplitude
    in each of its slots. Each figure is printed beside its value with every
    slot's values shuffled over the letters that have the slot (the null of
    independent slots).
    """
    rng = np.random.RandomState(seed)
    modes = []
    for m in range(len(sampler.mode_class_)):
        members = np.flatnonzero(sampler.mode_labels_ == m)
        _, pattern, values = _writing_modes.event_slots(
            aligned[members], m, sampler.slot_width
        )
        modes.append((pattern, values))
    sizes = np.array([len(p) for p, _ in modes])
    holders = np.concatenate([p.sum(axis=0) for p, _ in modes])
    unique = sum(
        (np.unique(p, axis=0, return_counts=True)[1] == 1).sum() for p, _ in modes
    )
    print(
        f"\nDependencies between a training letter's events: {len(modes)} modes "
        f"(median {np.median(sizes):.0f} letters),\n{len(holders) / len(modes):.1f} "
        f"slots per mode, {np.mean(holders == 1):.2f} of the slots held by one "
        f"letter, {unique / sizes.sum():.2f} of the letters\nwith a slot pattern "
        "no other letter of their mode has.\nColumns: mean |r| between two slots "
        "held by 8 letters or more; share of the\n(squared) deviations from the "
        "slot means common to all the letter's slots; share\nexplained by the "
        "slot pattern; number of slot pairs (time, log amplitude)."
    )
    print(
        f"{'':10s} {'|r| time':>9s} {'log amp':>8s} {'common time':>12s} "
        f"{'log amp':>8s} {'pattern time':>13s} {'log amp':>8s} {'pairs':>8s}"
    )

    def shuffled(pattern, values):
        values = values.copy()
        for j in range(pattern.shape[1]):
            have = np.flatnonzero(pattern[:, j])
            values[have, j] = values[rng.permutation(have), j]
        return values

    def figures(pattern, values):
        correlations = [[], []]
        for a in range(pattern.shape[1]):
            for b in range(a + 1, pattern.shape[1]):
                both = pattern[:, a] & pattern[:, b]
                for q in range(2):
                    u, v = values[both, a, q], values[both, b, q]
                    if both.sum() >= 8 and u.std() > 0 and v.std() > 0:
                        correlations[q].append(abs(np.corrcoef(u, v)[0, 1]))
        deviation = np.where(
            pattern[..., None],
            values - values.sum(0) / np.maximum(pattern.sum(0), 1)[:, None],
            0.0,
        )
        n = np.maximum(pattern.sum(axis=1), 1)
        common = (deviation.sum(axis=1) ** 2 / n[:, None]).sum(axis=0)
        _, group = np.unique(pattern, axis=0, return_inverse=True)
        between = np.zeros(2)
        for g in np.unique(group):
            inside = pattern[group.ravel() == g]
            mean = deviation[group.ravel() == g].mean(axis=0)
            between += (inside.sum(axis=0)[:, None] * mean**2).sum(axis=0)
        return correlations, common, between, (deviation**2).sum(axis=(0, 1))

    for label, draw in (("letters", lambda p, v: v), ("shuffled", shuffled)):
        correlations, common, between, total = [[], []], 0.0, 0.0, 0.0
        for pattern, values in modes:
            c, k, b, t = figures(pattern, draw(pattern, values))
            correlations[0] += c[0]
            correlations[1] += c[1]
            common, between, total = common + k, between + b, total + t
        print(
            f"{label:10s} {np.mean(correlations[0]):9.2f} "
            f"{np.mean(correlations[1]):8.2f} {common[0] / total[0]:12.2f} "
            f"{common[1] / total[1]:8.2f} {between[0] / total[0]:13.2f} "
            f"{between[1] / total[1]:8.2f} "
            f"{len(correlations[0]):4d} {len(correlations[1]):3d}"
        )


def _encode(nmf, X):
    return nmf.transform(X)


def _time_default_generator(nmf, codes, y, seed):
    """Seconds to fit the default generator's aligner and sampler on ``codes``,
    and to draw (codes and decoding) 1000 letters from it."""
    template = make_generator(primitives=nmf, random_state=seed)
    start = time.perf_counter()
    aligner = clone(template[1])
    aligned = aligner.fit_transform(codes, y)
    fitted_aligner = time.perf_counter() - start
    sampler = clone(template[2]).fit(aligned, y)
    fitted = time.perf_counter() - start
    pipe = Pipeline([("primitives", nmf), ("aligner", aligner), ("sampler", sampler)])
    start = time.perf_counter()
    generate(pipe, 1000, random_state=seed)
    return fitted_aligner, fitted, time.perf_counter() - start


def _time_whole_fit(nmf, letters, y, seed):
    """Seconds to fit the whole default generator on ``letters``, its lower
    layer (an unfitted copy of ``nmf``) included."""
    pipe = make_generator(primitives=clone(nmf), random_state=seed)
    start = time.perf_counter()
    pipe.fit(letters, y)
    return time.perf_counter() - start


def _draw(pipe, labels, seed):
    # The same draw first, untimed: a session's first draw loads or compiles
    # the kernels and first touches its arrays' memory (0.29 against 0.06 ms
    # per letter for the first row after one untimed letter only), which the
    # time per letter is not to count.
    generate(pipe, len(labels), y=labels, random_state=seed)
    start = time.perf_counter()
    V, drawn = generate(pipe, len(labels), y=labels, random_state=seed)
    return V, drawn, (time.perf_counter() - start) / len(labels) * 1e3


def drawing_arguments(parser):
    """The data, cache, draws per class and seed: the options of every
    benchmark that draws letters from a fitted lower layer."""
    parser.add_argument("--data-home", default=None, help="folder of the data set")
    parser.add_argument("--cache", default=None, help="joblib cache folder")
    parser.add_argument("--n-per-class", type=int, default=30)
    parser.add_argument("--random-state", type=int, default=0)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    drawing_arguments(parser)
    parser.add_argument(
        "--lower-layer", choices=("generator", "estimator"), default="generator",
        help="the lower layer's defaults: the default generator's lower layer "
        "(make_generator()) or ShiftSemiNMF's own; the options below replace "
        "them (default: %(default)s)",
    )  # fmt: skip
    parser.add_argument("--n-components", type=int, default=20)
    parser.add_argument("--atom-length", type=int, default=None)
    parser.add_argument("--alpha", type=float, default=None)
    parser.add_argument("--competition", type=float, default=None)
    parser.add_argument("--competition-width", type=int, default=None)
    parser.add_argument("--max-iter", type=int, default=None)
    parser.add_argument(
        "--init", choices=("noise", "subsample"), default=None,
        help="how the lower layer's fit starts",
    )  # fmt: skip
    parser.add_argument("--debias", action="store_true")
    parser.add_argument("--debias-end-weight", type=float, default=None)
    parser.add_argument("--debias-path-weight", type=float, default=None)
    parser.add_argument("--path-weight", type=float, default=None)
    parser.add_argument("--end-weight", type=float, default=None)
    parser.add_argument("--slow-speed", type=float, default=None)
    parser.add_argument(
        "--boundary", choices=("inside", "open_end", "cut"), default=None,
        help="where the lower layer's primitives may lie",
    )  # fmt: skip
    parser.add_argument("--encode-path-weight", type=float, default=None)
    parser.add_argument("--encode-end-weight", type=float, default=None)
    parser.add_argument(
        "--encode-transform-algorithm", choices=("gradient", "active_set"),
        default=None, help="how the fitted lower layer encodes the letters",
    )  # fmt: skip
    parser.add_argument("--per-class", action="store_true", help="print per class")
    parser.add_argument(
        "--disc-splits",
        type=int,
        default=1,
        help="random splits the discriminative scores are averaged over",
    )
    parser.add_argument(
        "--generators",
        nargs="+",
        default=list(GENERATORS) + list(MODE_VARIANTS),
        choices=list(GENERATORS) + list(MODE_VARIANTS),
        help="rows to draw (default: all)",
    )
    parser.add_argument(
        "--confusions",
        action="store_true",
        help="print what each judge reads the letters of the classes it "
        "recognises below 0.9 as",
    )
    parser.add_argument(
        "--dependencies",
        action="store_true",
        help="print how the events of the training letters depend on each other",
    )
    parser.add_argument(
        "--no-timing",
        action="store_true",
        help="skip timing the default generator on all 2858 letters",
    )
    args = parser.parse_args(argv)
    if args.disc_splits < 1:
        parser.error(f"--disc-splits must be at least 1; got {args.disc_splits}")
    seed = args.random_state
    lower = {}
    if args.lower_layer == "generator":
        lower.update(_registry.GENERATORS[_registry.DEFAULT_GENERATOR].primitives())
    lower.update(n_components=args.n_components, random_state=seed)
    for name in (
        "atom_length", "alpha", "competition", "competition_width",
        "debias_end_weight", "debias_path_weight", "path_weight", "end_weight",
        "init", "slow_speed", "boundary",
    ):  # fmt: skip
        if getattr(args, name) is not None:
            lower[name] = getattr(args, name)
    if args.max_iter is not None:
        lower["max_iter"] = args.max_iter
    if args.debias:
        lower["debias"] = True

    train = fetch_character_trajectories(data_home=args.data_home, subset="train")
    test = fetch_character_trajectories(data_home=args.data_home, subset="test")
    X, y = train.data, train.target
    judges = Judges(train, test, args.disc_splits)
    print(
        f"Lower layer: ShiftSemiNMF({', '.join(f'{k}={v}' for k, v in lower.items())})"
    )

    with tempfile.TemporaryDirectory() as scratch:
        memory = joblib.Memory(args.cache or scratch, verbose=0)
        start = time.perf_counter()
        # Keyed on every parameter, defaults included: a cache made before the
        # defaults changed must not be reused.
        every = ShiftSemiNMF(**lower).get_params()
        nmf, codes = memory.cache(_fit_lower)(every, X)
        encode = {
            name: getattr(args, f"encode_{name}")
            for name in ("path_weight", "end_weight", "transform_algorithm")
            if getattr(args, f"encode_{name}") is not None
        }
        if encode:
            print(f"Encoded with {', '.join(f'{k}={v}' for k, v in encode.items())}")
            codes = memory.cache(_encode)(nmf.set_params(**encode), X)
        print(
            f"{len(y)} training letters encoded, "
            f"{np.count_nonzero(codes) / len(codes):.1f} events per letter "
            f"({time.perf_counter() - start:.0f} s); {len(test.target)} test letters"
        )
        labels = np.repeat(judges.classes, args.n_per_class)
        reconstructed = nmf.inverse_transform(codes)
        if nmf.boundary == "open_end":
            # Cut at each letter's recorded end, as bench_reconstruction does;
            # generated letters have none, and end where generate() ends them.
            reconstructed *= np.arange(X.shape[2]) < train.lengths[:, None, None]
            miss = nmf.movement_ends(codes) - train.lengths
            size = np.abs(miss)
            print(
                "Ends of the training letters from their codes (movement_ends) "
                f"against the recorded ones: median |miss| {np.median(size):.0f} "
                f"steps, 90th percentile {np.percentile(size, 90):.0f}, mean "
                f"{miss.mean():+.1f}"
            )
        # Each row's letters and labels, for --confusions.
        letters = {
            "real letters": (test.data, test.target),
            "reconstructed training": (reconstructed, y),
        }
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
        for generator in args.generators:
            aligner, aligned, sampler = fitted_generator(
                generator, nmf, codes, y, seed, memory
            )
            if args.dependencies and generator == "modes":
                _dependencies(sampler, aligned, seed)
            pipe = Pipeline(
                [("primitives", nmf), ("aligner", aligner), ("sampler", sampler)]
            )
            V, drawn, ms = _draw(pipe, labels, seed)
            letters[generator] = V, drawn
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
        if args.confusions:
            _print_confusions(rows, letters, judges)
        if not args.no_timing:
            # The cost of the default generator on every letter (training and
            # test), the lower layer fitted above only encoding them.
            test_codes = memory.cache(_encode)(nmf, test.data)
            length = max(codes.shape[-1], test_codes.shape[-1])
            all_codes = np.concatenate(
                [
                    np.pad(c, ((0, 0), (0, 0), (0, length - c.shape[-1])))
                    for c in (codes, test_codes)
                ]
            )
            all_y = np.concatenate([y, test.target])
            aligner_s, fit_s, draw_s = _time_default_generator(
                nmf, all_codes, all_y, seed
            )
            letters = np.concatenate(
                [
                    np.pad(x, ((0, 0), (0, 0), (0, length - x.shape[-1])))
                    for x in (X, test.data)
                ]
            )
            whole_s = _time_whole_fit(nmf, letters, all_y, seed)
            print(
                f"\nDefault generator on all {len(all_y)} letters: aligner and "
                f"sampler fitted in {fit_s:.1f} s (aligner {aligner_s:.1f} s, "
                f"sampler {fit_s - aligner_s:.1f} s); 1000 letters drawn in "
                f"{draw_s:.2f} s; the whole pipeline, its lower layer fitted "
                f"and encoding the letters, fitted in {whole_s:.1f} s"
            )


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
    new_real = held_out_copies(
        judges.train_shapes, judges.train.target, judges.test_shapes, judges.test.target
    )
    print(
        "(copies of the real letters: the training letters are their own; each "
        f"real test letter judged against the other test letters: {new_real:.3f})"
    )
    print(
        "\nWhere the letters are told apart: discriminative_score_by_part of the "
        "start, middle and end\n(each third of the movement on its own path and "
        "speed)"
    )
    for name, _, row, _ in rows:
        print(f"{name:24s} " + " ".join(f"{x:6.3f}" for x in row["disc parts"]))
    if judges.disc_splits > 1:
        print(
            f"\ndiscriminative scores over {judges.disc_splits} splits "
            "(random_state 0 to N - 1; arc, then time+speed):"
        )
        for name, _, row, _ in rows:
            parts = (row["disc arc splits"], row["disc t+s splits"])
            print(
                f"{name:24s} "
                + "   ".join(" ".join(f"{x:.3f}" for x in part) for part in parts)
            )
    if per_class:
        for judge in judges.judges:
            print(f"\nRecognised per class ({judge})")
            print(f"{'':24s} " + " ".join(f"{c:>4s}" for c in classes))
            for name, recognised, _, _ in rows:
                shares = recognised[judge][1]
                print(f"{name:24s} " + " ".join(f"{v:4.2f}" for v in shares))


def _print_confusions(rows, letters, judges, below=0.9):
    """What each judge reads the letters of every class it recognises below
    ``below`` as, row by row."""
    classes = judges.classes
    for judge, model in judges.judges.items():
        print(f"\nRead as, for the classes recognised below {below:g} ({judge})")
        shown = 0
        for name, recognised, _, _ in rows:
            V, labels = letters[name]
            weak = classes[recognised[judge][1] < below]
            if not weak.size:
                continue
            shown += 1
            read = model.predict(V)
            parts = []
            for c in weak:
                counts = Counter(read[labels == c]).most_common()
                parts.append(f"{c}: " + ", ".join(f"{k} {n}" for k, n in counts))
            print(f"{name:24s} " + " | ".join(parts))
        if not shown:
            print("(every class of every row at or above it)")


if __name__ == "__main__":
    main()
