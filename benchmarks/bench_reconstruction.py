"""Are reconstructed letters still the letters? The lower layer judged in pen space.

Fits ``ShiftSemiNMF(n_components=20)`` with each configuration below on the 1422
letters of the official UEA training split (x and y velocity), encodes and
reconstructs the 1436 test letters and the training letters, and prints per
configuration:

* ``events``: events (non-zero codes) per test letter; ``crowd``: share of
  events with another event, of any primitive, less than 5 steps away (the
  spikes should stay isolated spikes);
* ``vel err`` and ``pos err``: relative squared error ``||V - R||^2 / ||V||^2``
  of the test letters' velocities, and the same of their pen paths (the time
  integral of both, over the whole padded window, so that movement after a
  letter's end counts);
* ``end``: for the median test letter, the largest reconstructed speed after the
  letter's true end over its peak speed (:func:`shiftnmf.metrics.speed_after_end`);
* ``recog`` and ``worst``: the share of reconstructed test letters that a
  pen-shape classifier trained on real training letters only recognises
  (:func:`shiftnmf.metrics.pen_shape_classifier`, 3 neighbours on 48 points along
  the path), overall and for the worst class; the same classifier on the real
  test letters is the ceiling, printed first;
* ``prec`` and ``recall``: improved precision and recall
  (:func:`shiftnmf.metrics.precision_recall`, k = 3) of the reconstructed
  training letters against the real test letters, per class, averaged over
  classes (real training letters against the same: the ceiling);
* ``fit s`` and ``s/iter``: fitting time and time per iteration.

Run from the repository root, with the shared copy of the data::

    python benchmarks/bench_reconstruction.py \\
        --data-home ../shared/data/character_trajectories/uea

``--configs`` picks configurations by name (default: all, about 20 s each on
this 2-core machine); ``--per-class`` prints the recognition of every class for
the first one, beside that of the real test letters of the class. Everything
is seeded (``random_state=0``).
"""

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from shiftnmf import ShiftSemiNMF, velocity_to_position  # noqa: E402
from shiftnmf.datasets import fetch_character_trajectories  # noqa: E402
from shiftnmf.metrics import (  # noqa: E402
    event_crowding,
    pen_shape_classifier,
    pen_shapes,
    precision_recall,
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
}


def evaluate(name, params, train, test, judge):
    model = ShiftSemiNMF(**{"n_components": 20, "random_state": 0, **params})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        start = time.perf_counter()
        model.fit(train.data)
        fit_time = time.perf_counter() - start
    H = model.transform(test.data)
    R = model.inverse_transform(H)
    V = test.data
    P, P_hat = velocity_to_position(V), velocity_to_position(R)
    correct = judge.predict(R) == test.target
    per_class = np.array([correct[test.target == c].mean() for c in train.target_names])
    R_train = model.inverse_transform(model.transform(train.data))
    pr = class_precision_recall(R_train, train.target, test)
    return dict(
        name=name,
        events=float((H > 0).sum(axis=(1, 2)).mean()),
        crowd=event_crowding(H),
        vel=float(np.sum((V - R) ** 2) / np.sum(V**2)),
        pos=float(np.sum((P - P_hat) ** 2) / np.sum(P**2)),
        end=float(np.median(speed_after_end(R, test.lengths))),
        recog=float(correct.mean()),
        worst=float(per_class.min()),
        worst_class=train.target_names[per_class.argmin()],
        per_class=per_class,
        prec=pr[0],
        recall=pr[1],
        fit=fit_time,
        per_iter=fit_time / model.n_iter_,
    )


def class_precision_recall(X, y, test):
    """Mean over classes of the precision and recall of X against real test letters."""
    shapes, real = pen_shapes(X), pen_shapes(test.data)
    scores = [
        precision_recall(real[test.target == c], shapes[y == c], k=3)
        for c in np.unique(test.target)
    ]
    return tuple(float(v) for v in np.mean(scores, axis=0))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-home", default=None, help="folder of the data set")
    parser.add_argument("--configs", nargs="*", default=list(CONFIGS))
    parser.add_argument("--per-class", action="store_true")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.configs) - set(CONFIGS))
    if unknown:
        parser.error(f"unknown configurations {unknown}; known: {list(CONFIGS)}")

    train = fetch_character_trajectories(subset="train", data_home=args.data_home)
    test = fetch_character_trajectories(subset="test", data_home=args.data_home)
    judge = pen_shape_classifier().fit(train.data, train.target)
    ceiling = judge.score(test.data, test.target)
    real_correct = judge.predict(test.data) == test.target
    real_per_class = [real_correct[test.target == c].mean() for c in train.target_names]
    real_pr = class_precision_recall(train.data, train.target, test)
    print(
        f"real test letters recognised {ceiling:.3f}; real training letters as "
        f"samples: precision {real_pr[0]:.2f}, recall {real_pr[1]:.2f}"
    )
    header = (
        f"{'configuration':<20} {'events':>6} {'crowd':>5} {'vel err':>7} "
        f"{'pos err':>7} {'end':>5} {'recog':>5} {'worst':>9} {'prec':>4} "
        f"{'recall':>6} {'fit s':>5} {'s/iter':>6}"
    )
    print(header)
    first = None
    for name in args.configs:
        row = evaluate(name, CONFIGS[name], train, test, judge)
        first = first or row
        print(
            f"{name:<20} {row['events']:6.2f} {row['crowd']:5.2f} {row['vel']:7.3f} "
            f"{row['pos']:7.3f} {row['end']:5.3f} {row['recog']:5.3f} "
            f"{row['worst']:5.2f} ({row['worst_class']}) {row['prec']:4.2f} "
            f"{row['recall']:6.2f} {row['fit']:5.1f} {row['per_iter']:6.3f}",
            flush=True,
        )
    if args.per_class:
        print(f"recognised per class ({first['name']}; real test letters):")
        for c, value, real in zip(
            train.target_names, first["per_class"], real_per_class, strict=True
        ):
            print(f"  {c}: {value:.2f} ({real:.2f})")


if __name__ == "__main__":
    main()
