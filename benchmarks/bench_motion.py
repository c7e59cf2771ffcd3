"""Movements other than letters: rhythmic many-channel motion, learned and generated.

On :func:`shiftnmf.datasets.make_rhythmic_motion` (3 classes of gait-like
movements, 6 channels, 120 steps, 4 planted primitives; 20 training and 20
test series per class, drawn together so that they share primitives and
rhythms), every channel divided by its training standard deviation as the
README asks, the benchmark fits two lower layers, the user's way:

* ``defaults``: ``ShiftSemiNMF(n_components=8, atom_length=16)`` with the
  default penalties (a small K, L below the shortest period);
* ``helper``: the ``alpha``, ``competition`` and K that
  :func:`shiftnmf.model_selection.select_penalties` picks on the training
  series (K in 4, 8; L 16; alpha 0.02 to 0.2 of ``alpha_max``; competition 0
  or 0.07; at most 10 % of the entries non-zero, the issue's target, or
  what ``--max-share-nonzero`` and ``--max-events`` ask; 3 folds).

Each is fitted inside ``make_generator(primitives=...)`` (the default
generator) on the training series, and 20 series per class are generated.
Printed per configuration:

* ``error``: held-out relative error ``sum ||V - R||^2 / sum ||V||^2`` of the
  test series' reconstructions; ``nonzero``: share of non-zero entries of
  their codes; ``events``: non-zero entries per test series;
* ``sim``: the smallest similarity of a planted primitive to its learned
  partner (:func:`shiftnmf.metrics.match_primitives`);
* ``real`` and ``gen``: accuracy of an RBF-SVM trained on the real training
  series (resampled to 64 steps, standardised) on the real test series and
  on the generated series;
* ``TSTR`` and ``TRTR``: accuracy on the real test series of the same
  classifier trained on the generated series, and on as many real ones;
* ``energy``: per class, the mean energy (sum of squares) of generated
  series over that of the real training series, as min / max over classes;
  ``empty``: share of generated series with no event at all.

Run from the repository root::

    python benchmarks/bench_motion.py

Everything is seeded (``--seed``, default 0); about a minute on 2 cores.
"""

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sklearn.model_selection import train_test_split  # noqa: E402
from sklearn.pipeline import make_pipeline  # noqa: E402
from sklearn.preprocessing import FunctionTransformer, StandardScaler  # noqa: E402
from sklearn.svm import SVC  # noqa: E402

from shiftnmf import ShiftSemiNMF, generate, make_generator  # noqa: E402
from shiftnmf.datasets import make_rhythmic_motion  # noqa: E402
from shiftnmf.metrics import match_primitives  # noqa: E402
from shiftnmf.model_selection import select_penalties  # noqa: E402
from shiftnmf.primitives._convolution import reconstruct  # noqa: E402

N_STEPS = 64


def _resampled(X):
    """Every series linearly resampled to N_STEPS steps, channels side by side."""
    X = np.asarray(X)
    old = np.linspace(0.0, 1.0, X.shape[2])
    new = np.linspace(0.0, 1.0, N_STEPS)
    out = np.empty((len(X), X.shape[1], N_STEPS))
    for n in range(len(X)):
        for d in range(X.shape[1]):
            out[n, d] = np.interp(new, old, X[n, d])
    return out.reshape(len(X), -1)


def real_classifier():
    """The judge of the issue: an RBF-SVM on series resampled to 64 steps."""
    return make_pipeline(
        FunctionTransformer(_resampled), StandardScaler(), SVC(kernel="rbf")
    )


def _energy_ratios(generated, y_generated, real, y_real):
    return np.array(
        [
            np.mean(np.sum(generated[y_generated == c] ** 2, axis=(1, 2)))
            / np.mean(np.sum(real[y_real == c] ** 2, axis=(1, 2)))
            for c in np.unique(y_real)
        ]
    )


def evaluate(nmf, data, X_train, y_train, X_test, y_test, judge, seed):
    """One row of measures for a lower layer ``nmf`` (unfitted)."""
    pipe = make_generator(primitives=nmf, random_state=seed).fit(X_train, y_train)
    H = nmf.transform(X_test)
    residual = X_test - reconstruct(H, nmf.components_)
    classes = np.unique(y_train)
    n_per_class = int(np.min([np.sum(y_train == c) for c in classes]))
    wanted = np.repeat(classes, n_per_class)
    generated, y_generated = generate(pipe, len(wanted), y=wanted, random_state=seed)
    codes = nmf.transform(generated)
    tstr = real_classifier().fit(generated, y_generated).score(X_test, y_test)
    ratios = _energy_ratios(generated, y_generated, X_train, y_train)
    return {
        "error": np.sum(residual**2) / np.sum(X_test**2),
        "nonzero": np.count_nonzero(H) / H.size,
        "events": np.count_nonzero(H) / len(H),
        "sim": match_primitives(data.components, nmf.components_)[2].min(),
        "real": judge.score(X_test, y_test),
        "gen": judge.score(generated, y_generated),
        "TSTR": tstr,
        "TRTR": judge.score(X_test, y_test),
        "energy": f"{ratios.min():.2f} / {ratios.max():.2f}",
        "empty": np.mean(np.count_nonzero(codes, axis=(1, 2)) == 0),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--max-share-nonzero",
        type=float,
        default=0.1,
        help="the helper's sparsity target (default: %(default)s, the issue's)",
    )
    parser.add_argument(
        "--max-events",
        type=float,
        default=None,
        help="also at most this many events per series (default: no limit)",
    )
    args = parser.parse_args()
    seed = args.seed

    data = make_rhythmic_motion(n_per_class=40, random_state=seed)
    X_train, X_test, y_train, y_test = train_test_split(
        data.data, data.target, test_size=0.5, stratify=data.target,
        random_state=seed,
    )  # fmt: skip
    scale = X_train.std(axis=(0, 2), keepdims=True)
    X_train, X_test = X_train / scale, X_test / scale
    # The judge and TRTR: trained on the real training series, all of them
    # (as many per class as are generated).
    judge = real_classifier().fit(X_train, y_train)

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", ".*primitives have no activations")
        search = select_penalties(
            X_train,
            estimator=ShiftSemiNMF(atom_length=16),
            n_components_list=[4, 8],
            alpha_fractions=[0.02, 0.05, 0.1, 0.2],
            competition_list=[0.0, 0.07],
            max_share_nonzero=args.max_share_nonzero,
            max_events_per_series=args.max_events,
            random_state=seed,
        )
        best = search.attrs["best_params"]
        chosen = search[search["chosen"]].iloc[0]
        print(
            f"helper's choice: K = {best['n_components']}, L = "
            f"{best['atom_length']}, alpha = {best['alpha']:.3g} "
            f"({chosen['alpha_fraction']:g} of alpha_max), competition = "
            f"{best['competition']:g}; its cross-validated error "
            f"{chosen['mean_error']:.3g}"
        )
        configs = {
            "defaults": ShiftSemiNMF(n_components=8, atom_length=16, random_state=seed),
            "helper": ShiftSemiNMF(random_state=seed, **best),
        }
        rows = {
            name: evaluate(nmf, data, X_train, y_train, X_test, y_test, judge, seed)
            for name, nmf in configs.items()
        }
    columns = list(next(iter(rows.values())))
    print(f"{'':10s}" + "".join(f"{c:>13s}" for c in columns))
    for name, row in rows.items():
        cells = [
            f"{value:13.3f}" if isinstance(value, float) else f"{value:>13s}"
            for value in row.values()
        ]
        print(f"{name:10s}" + "".join(cells))


if __name__ == "__main__":
    main()
