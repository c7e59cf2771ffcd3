"""How well the series judge classifies real movements, by its SVM's C.

:func:`shiftnmf.metrics.series_classifier` is the judge of the movements that
are not letters (``bench_motion.py``, ``bench_rhythm.py``, the gallery) and
the default classifier of ``select_penalties(criterion="tstr")``. A judge
that under-fits real series sets a low ceiling for generated ones and ranks
the helper's candidates by noise. This benchmark fits it, with its RBF-SVM at
several ``C`` and with a 1-nearest-neighbour classifier in its place, on the
real series only, and prints its accuracy:

* ``3-fold``: cross-validated on the training series, in stratified shuffled
  folds (as the helper's folds);
* ``leave-one-out``: cross-validated on the training series, one at a time;
* ``train -> test``: trained on the training series, scored on the test
  series (the ``real`` column of ``bench_motion.py``).

Data: :func:`shiftnmf.datasets.make_rhythmic_motion` at ``--seed`` (split as
``bench_motion.py`` splits it), BasicMotions with ``--basic-motions DIR`` and
any equal-length UEA/UCR data set with ``--ts PREFIX`` (see
``bench_motion.py``), every channel divided by its training standard
deviation. Run from the repository root::

    python benchmarks/bench_judges.py [--basic-motions DIR] [--ts PREFIX ...]

A few seconds.
"""

import argparse
import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_motion import load_real  # noqa: E402
from sklearn.base import clone  # noqa: E402
from sklearn.model_selection import (  # noqa: E402
    LeaveOneOut,
    StratifiedKFold,
    cross_val_score,
    train_test_split,
)
from sklearn.neighbors import KNeighborsClassifier  # noqa: E402
from sklearn.svm import SVC  # noqa: E402

from shiftnmf.datasets import make_rhythmic_motion  # noqa: E402
from shiftnmf.datasets._ts_format import _read_ts  # noqa: E402
from shiftnmf.metrics import series_classifier  # noqa: E402

JUDGES = {
    "SVC(C=1)": SVC(C=1.0),
    "SVC(C=10), the default": None,
    "SVC(C=100)": SVC(C=100.0),
    "1-NN": KNeighborsClassifier(1),
}


def rows(X_train, y_train, X_test, y_test, seed):
    scale = X_train.std(axis=(0, 2), keepdims=True)
    X_train, X_test = X_train / scale, X_test / scale
    folds = StratifiedKFold(3, shuffle=True, random_state=seed)
    for name, estimator in JUDGES.items():
        judge = series_classifier(estimator)
        with warnings.catch_warnings():
            # A leave-one-out fold leaves a class one series short; fine.
            warnings.simplefilter("ignore", UserWarning)
            three = cross_val_score(judge, X_train, y_train, cv=folds).mean()
            one = cross_val_score(judge, X_train, y_train, cv=LeaveOneOut()).mean()
        test = clone(judge).fit(X_train, y_train).score(X_test, y_test)
        print(f"  {name:24s}{three:10.3f}{one:16.3f}{test:16.3f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--basic-motions", metavar="DIR")
    parser.add_argument("--ts", metavar="PREFIX", action="append", default=[])
    args = parser.parse_args()
    header = (
        f"  {'judge':24s}{'3-fold':>10s}{'leave-one-out':>16s}{'train -> test':>16s}"
    )
    data = make_rhythmic_motion(n_per_class=40, random_state=args.seed)
    X_train, X_test, y_train, y_test = train_test_split(
        data.data, data.target, test_size=0.5, stratify=data.target,
        random_state=args.seed,
    )  # fmt: skip
    print(f"make_rhythmic_motion, seed {args.seed} (60 training, 60 test series)")
    print(header)
    rows(X_train, y_train, X_test, y_test, args.seed)
    real = load_real(args.basic_motions)
    if real is not None:
        print("BasicMotions (40 training, 40 test series)")
        print(header)
        rows(*real, args.seed)
    for prefix in args.ts:
        X_train, y_train, _ = _read_ts(f"{prefix}_TRAIN.ts")
        X_test, y_test, _ = _read_ts(f"{prefix}_TEST.ts")
        print(
            f"{Path(prefix).name} ({len(X_train)} training, {len(X_test)} test series)"
        )
        print(header)
        rows(X_train, y_train, X_test, y_test, args.seed)


if __name__ == "__main__":
    main()
