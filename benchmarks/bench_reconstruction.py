"""Are reconstructed letters still the letters? The lower layer judged in pen space.

Fits ``ShiftSemiNMF(n_components=20)`` with each configuration asked for on the
1422 letters of the official UEA training split (x and y velocity), encodes
and reconstructs the 1436 test letters and the training letters, and judges
them with :mod:`shiftnmf.metrics` (every measure over the moving part, from the
first to the last step faster than 0.1 % of the peak speed; nothing trimmed).

The first table is recognition: the share of test letters that each of the
four judges of :func:`shiftnmf.metrics.pen_shape_judges` (3-NN and RBF-SVM on
pen paths resampled in time and in arc length), trained on the real training
letters only, assigns to their class, overall and for the worst class. Its
first row is the real test letters, the ceiling.

The second table, one row per configuration (its first row: real letters,
where a measure has a real reference):

* ``events``: events (non-zero codes) per test letter; ``crowd``: share of
  events with another event, of any primitive, at most 4 steps away (the
  spikes should stay isolated spikes);
* ``vel err`` and ``pos err``: relative squared error ``||V - R||^2 / ||V||^2``
  of the test letters' velocities, and the same of their pen paths (the time
  integral of both, over the whole padded window, so that movement after a
  letter's end counts);
* ``after``: for the median test letter, the largest reconstructed speed after
  the letter's true end over its peak speed
  (:func:`~shiftnmf.metrics.speed_after_end`);
* ``end med`` and ``end p90``: median and 90th percentile of the end-point
  error (:func:`~shiftnmf.metrics.end_point_error`, in units of the letter's
  rms radius);
* ``dur`` and ``len``: the moving duration and path length of each
  reconstruction over its original's (:func:`~shiftnmf.metrics.duration_ratio`,
  :func:`~shiftnmf.metrics.path_length_ratio`): the median over classes of
  each class's median, and the class furthest from 1;
* ``prec`` and ``recall``: improved precision and recall
  (:func:`~shiftnmf.metrics.precision_recall`, k = 3, time-resampled pen
  shapes) of the reconstructed training letters against the real test
  letters, per class, averaged over classes (real: the real training letters);
* ``disc arc`` and ``disc t+s``: :func:`~shiftnmf.metrics.discriminative_score`
  of the reconstructed test letters against the real ones, on arc-length pen
  shapes and on time-resampled shapes with the speed profile (paired: each
  class split in halves, so that no real letter meets its own
  reconstruction); 0 means indistinguishable, 0.5 always told apart (real:
  the real training against the real test letters). Which half of a class
  stays real, and the folds, are drawn at random: ``--disc-splits N`` gives
  the mean over ``random_state`` 0 to N - 1 and prints each configuration's
  range (one split moves the score by about 0.02 either way). Below the
  table, :func:`~shiftnmf.metrics.discriminative_score_by_part` gives the
  same discriminator for the start, middle and end of the movement, each
  third on its own path and speed: where the reconstructions give themselves
  away;
* ``fit s`` and ``s/iter``: fitting time and time per iteration, after a
  short fit of the same configuration on 60 letters that compiles (or loads)
  every kernel it uses, so that no row pays for the others.

Run from the repository root, with the shared copy of the data::

    python benchmarks/bench_reconstruction.py \\
        --data-home ../shared/data/character_trajectories/uea --per-class

``--configs`` picks configurations by name (default: ``default``; ``all`` runs
every one, about 20 s each on a 2-core machine); ``--per-class`` prints, for
the first one, every class's recognition by each judge beside that of the
real test letters of the class, and its median ratios and end-point error.
A configuration's ``encode`` entry is set on the fitted model before it
encodes (the fit itself without it). Everything is seeded (``random_state=0``;
``--random-state`` seeds the fits otherwise).
"""

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from sklearn.base import clone

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from shiftnmf import ShiftSemiNMF, velocity_to_position  # noqa: E402
from shiftnmf.datasets import fetch_character_trajectories  # noqa: E402
from shiftnmf.metrics import (  # noqa: E402
    discriminative_score,
    discriminative_score_by_part,
    duration_ratio,
    end_point_error,
    event_crowding,
    path_length_ratio,
    pen_shape_judges,
    pen_shapes,
    precision_recall,
    recognition,
    speed_after_end,
)

L = 32
BEFORE = dict(alpha=0.3, competition=0.2, competition_width=L, boundary="cut")
# Name: the ShiftSemiNMF parameters that differ from its defaults (K = 20).
# "before" is the library before this calibration: a kernel of half the
# paper's width (w = L in the paper's terms), primitives cut at the end of the
# padded array, no debiasing.
CONFIGS = {
    "default": {},
    # The competition kernel's width (issue 20): the method's w = 2L with the
    # former default weight, and narrower kernels, which let successive
    # strokes keep their own events.
    "w 2L, c 0.07": dict(competition=0.07, competition_width=None),
    "w 8, c 0.1": dict(competition=0.1),
    "w 8, c 0.15": dict(competition=0.15),
    "w 8, c 0.3": dict(competition=0.3),
    "w 12, c 0.2": dict(competition_width=12.0),
    "w 16, c 0.2": dict(competition_width=16.0),
    "w 8, c 0.2, end 0.1": dict(end_weight=0.1),
    # The pen path in the fit (and so in the encoding), on today's kernel and
    # on wider ones, for fewer events.
    "w 8, c 0.2, path 1e-3": dict(path_weight=1e-3),
    "w 8, c 0.2, path 3e-3": dict(path_weight=3e-3),
    "w 12, c 0.2, path 1e-3": dict(competition_width=12.0, path_weight=1e-3),
    "w 16, c 0.2, path 3e-3": dict(competition_width=16.0, path_weight=3e-3),
    "w 16, c 0.4, path 3e-3": dict(
        competition_width=16.0, competition=0.4, path_weight=3e-3
    ),
    "w 20, c 0.3, path 3e-3": dict(
        competition_width=20.0, competition=0.3, path_weight=3e-3
    ),
    # Longer primitives, to cover a stroke with one event.
    "w 8, L 40": dict(atom_length=40),
    "w 8, L 48": dict(atom_length=48),
    "w 12, L 48": dict(atom_length=48, competition_width=12.0),
    "w 8, L 48, a 1.0": dict(atom_length=48, alpha=1.0),
    # More primitives, so that each stroke may have its own.
    "w 8, K 40": dict(n_components=40),
    "w 12, K 40": dict(n_components=40, competition_width=12.0),
    "w 16, K 40": dict(n_components=40, competition_width=16.0),
    "w 16, K 40, L 40": dict(n_components=40, competition_width=16.0, atom_length=40),
    # The end-point term in the encoding only: the default fit, then
    # set_params(end_weight=...) before transform.
    "encode end 0.03": dict(encode=dict(end_weight=0.03)),
    "encode end 0.1": dict(encode=dict(end_weight=0.1)),
    # The end-point term in the debiasing refit alone (debias_end_weight).
    "refit end 0.03": dict(encode=dict(debias_end_weight=0.03)),
    "refit end 0.1": dict(encode=dict(debias_end_weight=0.1)),
    # The pen path in the debiasing refit alone (debias_path_weight), with
    # and without the end point.
    "refit path 1e-4": dict(encode=dict(debias_path_weight=1e-4)),
    "refit path 1e-3": dict(encode=dict(debias_path_weight=1e-3)),
    "refit path 1e-3, end 0.03": dict(
        encode=dict(debias_path_weight=1e-3, debias_end_weight=0.03)
    ),
    # The pen path in the encoding only: the events may move, the default
    # primitives stay.
    "encode path 1e-3": dict(encode=dict(path_weight=1e-3)),
    "encode path 3e-3": dict(encode=dict(path_weight=3e-3)),
    "encode path 1e-2": dict(encode=dict(path_weight=1e-2)),
    # A lower L1 weight where the pen moves slowly (slow_speed), in the fit
    # and the encoding, at other thresholds and floors, and in the encoding
    # alone.
    "slow 0.3": dict(slow_speed=0.3),
    "slow 0.2": dict(slow_speed=0.2),
    "slow 0.5": dict(slow_speed=0.5),
    "slow 0.3, floor 0.5": dict(slow_speed=0.3, slow_floor=0.5),
    "slow 0.3, floor 0.05": dict(slow_speed=0.3, slow_floor=0.05),
    "encode slow 0.3": dict(encode=dict(slow_speed=0.3)),
    "slow 0.3, refit end 0.03": dict(slow_speed=0.3, debias_end_weight=0.03),
    # Wider competition kernels (fewer events) with the slow strokes kept.
    "w 12, slow 0.3": dict(competition_width=12.0, slow_speed=0.3),
    "w 16, slow 0.3": dict(competition_width=16.0, slow_speed=0.3),
    "w 16, slow 0.3, floor 0.05": dict(
        competition_width=16.0, slow_speed=0.3, slow_floor=0.05
    ),
    "w 16, c 0.4, slow 0.3": dict(
        competition_width=16.0, competition=0.4, slow_speed=0.3
    ),
    # The default fit, encoded by exact solves on the events.
    "encode active set": dict(encode=dict(transform_algorithm="active_set")),
    # Primitives that may run past a letter's last moving step, cut there.
    "open end": dict(boundary="open_end"),
    "encode open end": dict(encode=dict(boundary="open_end")),
    "open end, slow 0.3": dict(boundary="open_end", slow_speed=0.3),
    "open end, slow 0.3, refit end 0.03": dict(
        boundary="open_end", slow_speed=0.3, debias_end_weight=0.03
    ),
    # The fit started from primitives learnt on a tenth of the letters.
    "init subsample": dict(init="subsample"),
    "init subsample, encode active set": dict(
        init="subsample", encode=dict(transform_algorithm="active_set")
    ),
    # The end point's term with the faster start and the exact encode, which
    # both take it.
    "end 0.1, init subsample": dict(end_weight=0.1, init="subsample"),
    "end 0.1, init subsample, encode active set": dict(
        end_weight=0.1,
        init="subsample",
        encode=dict(transform_algorithm="active_set"),
    ),
}
# The configurations tried while choosing the former defaults, each on the
# former kernel (w = 2L, competition 0.07) unless it names its own: the tables
# of the User Guide measured with them are reproduced under the same names.
FORMER = dict(competition=0.07, competition_width=None)
LEGACY = {
    "before": dict(BEFORE, debias=False),
    "before, debias": BEFORE,
    "eq. 8, old weights, cut": dict(
        alpha=0.3, competition=0.2, boundary="cut", debias=False
    ),
    "eq. 8, old weights": dict(alpha=0.3, competition=0.2, debias=False),
    "no debias": dict(debias=False),
    "cut": dict(boundary="cut"),
    "c 0.1": dict(competition=0.1),
    "c 0.08, a 0.4": dict(competition=0.08, alpha=0.4),
    "a 0.8": dict(alpha=0.8),
    "c 0.06": dict(competition=0.06),
    "c 0.06, a 0.8": dict(competition=0.06, alpha=0.8),
    "c 0.05": dict(competition=0.05),
    "c 0.05, a 1.0": dict(competition=0.05, alpha=1.0),
    "c 0.1, a 0.3": dict(competition=0.1, alpha=0.3),
    "c 0.1, a 0.1": dict(competition=0.1, alpha=0.1),
    "c 0.07, a 0.3": dict(competition=0.07, alpha=0.3),
    "c 0.07, a 0.1": dict(competition=0.07, alpha=0.1),
    "c 0.1, a 0.3, K 30": dict(competition=0.1, alpha=0.3, n_components=30),
    "c 0.1, a 0.3, K 40": dict(competition=0.1, alpha=0.3, n_components=40),
    "K 40": dict(n_components=40),
    "c 0.1, a 0.3, L 48": dict(competition=0.1, alpha=0.3, atom_length=48),
    "L 48": dict(atom_length=48),
    "L 24": dict(atom_length=24),
    "L 24, c 0.1": dict(atom_length=24, competition=0.1),
    "tol 1e-5": dict(tol=1e-5),
    "n_init 3": dict(n_init=3),
    # The pen-space data term (issue 20): the end point's and the pen path's
    # residual, alone and with recalibrated penalties.
    "end 0.03": dict(end_weight=0.03),
    "end 0.1": dict(end_weight=0.1),
    "end 1": dict(end_weight=1.0),
    "end 0.1, c 0.1": dict(end_weight=0.1, competition=0.1),
    "end 0.1, a 0.3": dict(end_weight=0.1, alpha=0.3),
    "path 1e-4": dict(path_weight=1e-4),
    "path 1e-3": dict(path_weight=1e-3),
    "end 0.1, path 1e-4": dict(end_weight=0.1, path_weight=1e-4),
}
CONFIGS.update({name: {**FORMER, **params} for name, params in LEGACY.items()})


def reconstruction(model, H, letters):
    """The reconstruction of ``letters`` from their codes ``H``, cut at each
    letter's end where the primitives may run past it
    (``boundary="open_end"``): the recording ends there, and so does what it
    is compared with."""
    R = model.inverse_transform(H)
    if model.boundary == "open_end":
        R *= np.arange(R.shape[2]) < np.asarray(letters.lengths)[:, None, None]
    return R


def evaluate(name, params, train, test, judges, seed=0, disc_splits=1):
    params = dict(params)
    encode = params.pop("encode", {})
    model = ShiftSemiNMF(**{"n_components": 20, "random_state": seed, **params})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # A subsample start of 20 of the 60 letters takes the start's path.
        warm = clone(model).set_params(max_iter=2, init_size=20)
        warm.fit(train.data[:60]).set_params(**encode).transform(train.data[:60])
        start = time.perf_counter()
        model.fit(train.data)
        fit_time = time.perf_counter() - start
    model.set_params(**encode)
    H = model.transform(test.data)
    R = reconstruction(model, H, test)
    V, y = test.data, test.target
    P, P_hat = velocity_to_position(V), velocity_to_position(R)
    R_train = reconstruction(model, model.transform(train.data), train)
    end = end_point_error(R, V)
    return dict(
        name=name,
        recognition=recognition(judges, R, y),
        events=float((H > 0).sum(axis=(1, 2)).mean()),
        crowd=event_crowding(H),
        vel=float(np.sum((V - R) ** 2) / np.sum(V**2)),
        pos=float(np.sum((P - P_hat) ** 2) / np.sum(P**2)),
        after=float(np.median(speed_after_end(R, test.lengths))),
        end=end,
        end_per_class=class_medians(end, y),
        duration=class_medians(duration_ratio(R, V), y),
        length=class_medians(path_length_ratio(R, V), y),
        pr=strict_precision_recall(R_train, train.target, test),
        disc=discrimination(V, R, y, paired=True, splits=disc_splits),
        fit=fit_time,
        # The subsample start's iterations are only those on all letters.
        per_iter=float("nan")
        if model.init == "subsample"
        else fit_time / model.n_iter_,
    )


def class_medians(values, y):
    """The median of ``values`` in each class, in the order of ``np.unique(y)``."""
    return np.array([np.median(values[y == c]) for c in np.unique(y)])


def strict_precision_recall(X, y, test):
    """Precision and recall of X against the real test letters, class by class."""
    return precision_recall(
        pen_shapes(test.data), pen_shapes(X), y_real=test.target, y_generated=y
    )


def discrimination(real, other, y, *, y_other=None, paired=False, splits=1):
    """Discriminative scores on arc-length shapes and on time shapes and
    speeds, each the mean over ``splits`` random splits, then each one's
    scores over the splits, then the mean scores of the start, middle and
    end of the movement."""
    scores = np.array(
        [
            [
                discriminative_score(
                    real,
                    other,
                    features=features,
                    paired=paired,
                    y_real=y,
                    y_generated=y if y_other is None else y_other,
                    random_state=split,
                )
                for split in range(splits)
            ]
            for features in ("arc", "time+speed")
        ]
    )
    parts = np.mean(
        [
            discriminative_score_by_part(
                real,
                other,
                paired=paired,
                y_real=y,
                y_generated=y if y_other is None else y_other,
                random_state=split,
            )
            for split in range(splits)
        ],
        axis=0,
    )
    return (*scores.mean(axis=1), scores, parts)


def _furthest_from_one(medians, classes):
    worst = np.argmax(np.abs(medians - 1))
    return f"{np.median(medians):4.2f} {classes[worst]} {medians[worst]:4.2f}"


def _recognition_line(label, scores, classes):
    cells = [
        f"{overall:5.3f} {classes[per_class.argmin()]} {per_class.min():4.2f}"
        for overall, per_class in scores.values()
    ]
    return f"{label:<22} " + "  ".join(f"{cell:>12}" for cell in cells)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-home", default=None, help="folder of the data set")
    parser.add_argument(
        "--configs", nargs="*", default=["default"], help="names, or 'all'"
    )
    parser.add_argument("--per-class", action="store_true")
    parser.add_argument("--random-state", type=int, default=0, help="seed of the fits")
    parser.add_argument(
        "--disc-splits",
        type=int,
        default=1,
        help="random splits the discriminative scores are averaged over",
    )
    args = parser.parse_args(argv)
    if args.disc_splits < 1:
        parser.error(f"--disc-splits must be at least 1; got {args.disc_splits}")
    configs = list(CONFIGS) if args.configs == ["all"] else args.configs
    unknown = sorted(set(configs) - set(CONFIGS))
    if unknown:
        parser.error(f"unknown configurations {unknown}; known: {list(CONFIGS)}")

    train = fetch_character_trajectories(subset="train", data_home=args.data_home)
    test = fetch_character_trajectories(subset="test", data_home=args.data_home)
    classes = np.unique(test.target)
    judges = pen_shape_judges()
    for judge in judges.values():
        judge.fit(train.data, train.target)
    real = recognition(judges, test.data, test.target)
    rows = [
        evaluate(
            name,
            CONFIGS[name],
            train,
            test,
            judges,
            args.random_state,
            args.disc_splits,
        )  # fmt: skip
        for name in configs
    ]

    print("Test letters recognised by judges trained on real training letters")
    print(
        f"(overall, worst class):\n{'':<22} "
        + "  ".join(f"{name:>12}" for name in judges)
    )
    print(_recognition_line("real test letters", real, classes))
    for row in rows:
        print(_recognition_line(row["name"], row["recognition"], classes))

    real_pr = strict_precision_recall(train.data, train.target, test)
    real_disc = discrimination(
        test.data, train.data, test.target, y_other=train.target,
        splits=args.disc_splits,
    )  # fmt: skip
    print(
        f"\n{'configuration':<22} {'events':>6} {'crowd':>5} {'vel err':>7} "
        f"{'pos err':>7} {'after':>5} {'end med':>7} {'end p90':>7} "
        f"{'dur (worst)':>13} {'len (worst)':>13} {'prec':>4} {'recall':>6} "
        f"{'disc arc':>8} {'disc t+s':>8} {'fit s':>5} {'s/iter':>6}"
    )
    print(
        f"{'real letters':<22} {'':>6} {'':>5} {'':>7} {'':>7} {'':>5} {'':>7} "
        f"{'':>7} {'':>13} {'':>13} {real_pr[0]:4.2f} {real_pr[1]:6.2f} "
        f"{real_disc[0]:8.3f} {real_disc[1]:8.3f}"
    )
    for row in rows:
        print(
            f"{row['name']:<22} {row['events']:6.2f} {row['crowd']:5.2f} "
            f"{row['vel']:7.3f} {row['pos']:7.3f} {row['after']:5.3f} "
            f"{np.median(row['end']):7.2f} {np.quantile(row['end'], 0.9):7.2f} "
            f"{_furthest_from_one(row['duration'], classes):>13} "
            f"{_furthest_from_one(row['length'], classes):>13} "
            f"{row['pr'][0]:4.2f} {row['pr'][1]:6.2f} {row['disc'][0]:8.3f} "
            f"{row['disc'][1]:8.3f} {row['fit']:5.1f} {row['per_iter']:6.3f}"
        )
    if args.disc_splits > 1:
        print(
            f"\ndiscriminative scores over {args.disc_splits} splits "
            "(random_state 0 to N - 1; arc, then time+speed):"
        )
        for name, disc in [("real letters", real_disc)] + [
            (row["name"], row["disc"]) for row in rows
        ]:
            print(
                f"{name:<22} "
                + "   ".join(" ".join(f"{x:.3f}" for x in part) for part in disc[2])
            )
    print(
        "\nWhere the letters are told apart: discriminative_score_by_part of the "
        "start, middle and end\n(each third of the movement on its own path and "
        "speed)"
    )
    for name, disc in [("real letters", real_disc)] + [
        (row["name"], row["disc"]) for row in rows
    ]:
        print(f"{name:<22} " + " ".join(f"{x:6.3f}" for x in disc[3]))
    if args.per_class:
        first = rows[0]
        print(
            f"\nPer class ({first['name']}): recognised by each judge (real test "
            "letters in brackets); medians of the duration and path-length "
            "ratios and of the end-point error"
        )
        print(
            "     " + "".join(f"{name:>13}" for name in judges) + "   dur   len   end"
        )
        for i, c in enumerate(classes):
            cells = "".join(
                f"{first['recognition'][name][1][i]:6.2f} ({real[name][1][i]:4.2f})"
                for name in judges
            )
            print(
                f"  {c}: {cells} {first['duration'][i]:5.2f} {first['length'][i]:5.2f}"
                f" {first['end_per_class'][i]:5.2f}"
            )


if __name__ == "__main__":
    main()
