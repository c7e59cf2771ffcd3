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
  series (K in 4, 8; L 16, or ``--atom-lengths``; alpha 0.02 to 0.2 of
  ``alpha_max``; competition 0 or 0.07; at most 10 % of the entries
  non-zero, the issue's target, or what ``--max-share-nonzero`` and
  ``--max-events`` ask; the helper's default folds, 3 drawn twice over
  with ``--criterion tstr`` on these few series and once otherwise, or 3
  drawn ``--cv-repeats`` times over; the grid widened past a chosen end up to
  ``--grid-extensions`` times, by default not at all, as the helper's own
  default). With ``--criterion tstr`` the
  helper chooses among the sparse enough candidates within its error limit
  by the TSTR of the series that ``--generator`` draws from their codes, on
  its own folds of the training series, with ``--tstr-noise`` with the
  residuals' noise added to them, preferring the candidates whose generated
  series are recognised within ``--max-recognition-gap`` (default 0.05, the
  helper's; ``none`` switches it off) of the held-out real ones on those
  folds.

Each is fitted inside ``make_generator(primitives=...)`` (the default
generator) on the training series, and 20 series per class are generated:
as the primitives give them, and (the row ``+ noise``) with the noise of a
:class:`shiftnmf.ResidualNoise` fitted on the training series' residuals
added by ``generate(..., noise=...)``. Printed per configuration:

* ``error``: held-out relative error ``sum ||V - R||^2 / sum ||V||^2`` of the
  test series' reconstructions; ``nonzero``: share of non-zero entries of
  their codes; ``events``: non-zero entries per test series;
* ``sim``: the smallest similarity of a planted primitive to its learned
  partner (:func:`shiftnmf.metrics.match_primitives`);
* ``real`` and ``gen``: accuracy of an RBF-SVM (C = 10,
  :func:`shiftnmf.metrics.series_classifier`) trained on the real training
  series (resampled to 64 steps, standardised) on the real test series and
  on the generated series; ``gen 200``: the same on the second, larger draw
  of the energy column (on a few dozen series ``gen`` moves by several
  points from draw to draw);
* ``TSTR`` and ``TRTR``: accuracy on the real test series of the same
  classifier trained on the generated series, and on as many real ones;
  ``TSTR 200``: mean and standard deviation of TSTR over the disjoint sets
  of the training set's size in the draw of ``gen 200`` (one set moves by
  several points from draw to draw);
* ``real s``, ``gen s`` and ``TSTR s``: the same with a second, phase-blind
  judge, :func:`shiftnmf.metrics.spectrum_classifier` (a logistic regression
  on the log power of each channel in 8 frequency bands);
* ``energy``: per class, the mean energy (sum of squares) of generated
  series over that of the real training series, as min / max over classes;
  ``empty``: share of generated series with no event at all; both over a
  second draw of ``ENERGY_PER_CLASS`` (200) series per class, and printed
  per class below the table;
* ``phase``: per class, the standard deviation of the time of the first event
  of the class's most used primitive in generated series (their codes) over
  that in the real training series, the smallest over classes: a rhythmic
  movement starts at any phase, and a generator that fixes it gives
  recognisable series that do not vary like real ones.

With ``--basic-motions DIR`` (a folder that
:func:`shiftnmf.datasets.load_basic_motions` accepts as ``data_home``, holding
``BasicMotions_TRAIN.ts`` and ``BasicMotions_TEST.ts``), or with them in the
data home, the same table follows for BasicMotions of the UEA multivariate
archive (timeseriesclassification.com: four activities, standing, walking,
running and badminton, recorded by a smart watch's 3-D accelerometer and
gyroscope; 40 training and 40 test series of 100 steps; see the loader's
``DESCR`` for provenance and terms). There the helper searches K in 4, 8, 16
and ``sim`` is left blank (no planted primitives). Without the files, that
part is skipped with a message; nothing is downloaded. The data are read from
where they lie and never copied into the repository. ``--ts PREFIX`` adds
the same table for ``PREFIX_TRAIN.ts`` and ``PREFIX_TEST.ts``, any data set of
the archive with series of equal length (such as GunPoint).

Run from the repository root::

    python benchmarks/bench_motion.py [--basic-motions DIR] [--ts PREFIX ...]
        [--generator NAME] [--criterion tstr [--tstr-noise]
        [--helper-classifier spectrum] [--max-recognition-gap G]]
        [--atom-lengths 16,32]
        [--debias-end-weight W] [--debias-path-weight W] [--boundary cut]

``--generator`` names the generator of :func:`shiftnmf.make_generator` that
the table is printed for (default ``modes``; ``rhythm`` for rhythmic data).
With several, comma-separated, and ``--criterion tstr`` the helper chooses
one of them with the penalties; its row is generated by the chosen one, the
defaults' row by the first named.
``--debias-end-weight`` and ``--debias-path-weight`` set
``ShiftSemiNMF(debias_end_weight=..., debias_path_weight=...)`` in the
helper's search and in both fits (default: the estimator's, 0), and
``--boundary`` its ``boundary`` rule (``cut`` for windows of an ongoing
movement).

Everything is seeded (``--seed``, default 0); about 15 s on 2 cores for the
synthetic set.
"""

import argparse
import inspect
import sys
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sklearn.model_selection import (  # noqa: E402
    RepeatedStratifiedKFold,
    train_test_split,
)

from shiftnmf import (  # noqa: E402
    ResidualNoise,
    ShiftSemiNMF,
    generate,
    make_generator,
)
from shiftnmf._cli._common import _fraction_or_none  # noqa: E402
from shiftnmf.datasets import (  # noqa: E402
    DataNotFoundError,
    load_basic_motions,
    make_rhythmic_motion,
)
from shiftnmf.datasets._ts_format import _read_ts  # noqa: E402
from shiftnmf.generation._registry import DEFAULT_GENERATOR  # noqa: E402
from shiftnmf.metrics import (  # noqa: E402
    match_primitives,
    series_classifier,
    spectrum_classifier,
)
from shiftnmf.model_selection import select_penalties  # noqa: E402
from shiftnmf.model_selection._penalties import (  # noqa: E402
    _DEFAULT_FOLDS,
    _generator_names,
)
from shiftnmf.primitives._convolution import reconstruct  # noqa: E402

# The TSTR classifiers of --helper-classifier.
HELPER_CLASSIFIERS = {"series": series_classifier, "spectrum": spectrum_classifier}

# Series per class drawn for the energy and empty columns.
ENERGY_PER_CLASS = 200


def _energy_ratios(generated, y_generated, real, y_real):
    return np.array(
        [
            np.mean(np.sum(generated[y_generated == c] ** 2, axis=(1, 2)))
            / np.mean(np.sum(real[y_real == c] ** 2, axis=(1, 2)))
            for c in np.unique(y_real)
        ]
    )


def load_real(folder):
    """BasicMotions' training and test splits, or None with a message.

    Read with :func:`shiftnmf.datasets.load_basic_motions` from ``folder``, else
    from the data home, never downloaded.
    """
    try:
        train = load_basic_motions(folder, subset="train", download_if_missing=False)
    except DataNotFoundError as exc:
        print(f"BasicMotions skipped: {exc.problem} Pass --basic-motions DIR.")
        return None
    X_test, y_test = load_basic_motions(
        train.folder, subset="test", download_if_missing=False, return_X_y=True
    )
    return train.data, train.target, X_test, y_test


def _phase_spread(H, y):
    """Per class, the spread of the first event of its most used primitive."""
    spreads = []
    for c in np.unique(y):
        Hc = H[y == c]
        k = np.argmax(Hc.sum(axis=(0, 2)))
        first = [np.flatnonzero(h[k])[0] for h in Hc if h[k].any()]
        spreads.append(np.std(first) if first else np.nan)
    return np.array(spreads)


def evaluate(nmf, data, X_train, y_train, X_test, y_test, judges, seed,
             generator=DEFAULT_GENERATOR):  # fmt: skip
    """Rows of measures for a lower layer ``nmf`` (unfitted), generated by the
    registered ``generator``: without noise, and with the :class:`ResidualNoise`
    of the training series' residuals (the row named ``"+ noise"``).

    A generator that refuses the codes (e.g. a class without events) leaves
    the generation columns at "failed" and its reason is printed.
    """
    pipe = make_generator(generator, primitives=nmf, random_state=seed)
    try:
        pipe.fit(X_train, y_train)
        failure = None
    except ValueError as exc:
        # The lower layer is fitted before the sampler refuses its codes.
        failure = str(exc)
    H = nmf.transform(X_test)
    residual = X_test - reconstruct(H, nmf.components_)
    row = {
        "error": np.sum(residual**2) / np.sum(X_test**2),
        "nonzero": np.count_nonzero(H) / H.size,
        "events": np.count_nonzero(H) / len(H),
        "sim": (
            ""
            if data is None
            else f"{match_primitives(data.components, nmf.components_)[2].min():.3f}"
        ),
        "real": judges[0].score(X_test, y_test),
        "TRTR": judges[0].score(X_test, y_test),
        "real s": judges[1].score(X_test, y_test),
    }
    if failure is not None:
        print(f"generation failed: {failure}")
        generated = "gen, gen 200, TSTR, TSTR 200, gen s, TSTR s, energy, empty, phase"
        failed = dict.fromkeys(generated.split(", "), "failed")
        return {"": {**row, **failed}}
    H_train = nmf.transform(X_train)
    noise = ResidualNoise(random_state=seed).fit(
        X_train - reconstruct(H_train, nmf.components_), y_train
    )
    # A class's mean energy over as few series as the training set has varies
    # by a tenth or more from draw to draw: the energy and the empty share are
    # taken over a draw of ENERGY_PER_CLASS series per class, the same
    # movements for both rows.
    many = np.repeat(np.unique(y_train), ENERGY_PER_CLASS)
    drawn, y_drawn = generate(pipe, len(many), y=many, random_state=seed + 1)
    shared = {
        "drawn": drawn,
        "y_drawn": y_drawn,
        # No event in the movements before any noise, which is no event.
        "empty": np.count_nonzero(nmf.transform(drawn), axis=(1, 2)) == 0,
        "real_phase": _phase_spread(H_train, y_train),
    }
    return {
        suffix: {
            **row,
            **_generated(
                pipe, used, shared, X_train, y_train, X_test, y_test, judges, seed
            ),  # fmt: skip
        }
        for suffix, used in (("", None), (" + noise", noise))
    }


def _generated(pipe, noise, shared, X_train, y_train, X_test, y_test, judges, seed):
    """The measures of series generated by ``pipe`` with ``noise``; ``shared``
    holds the draw for the energy, its empty series and the real series'
    phase spread."""
    classes = np.unique(y_train)
    n_per_class = int(np.min([np.sum(y_train == c) for c in classes]))
    wanted = np.repeat(classes, n_per_class)
    generated, y_generated = generate(
        pipe, len(wanted), y=wanted, noise=noise, random_state=seed
    )
    drawn, y_drawn, empty = shared["drawn"], shared["y_drawn"], shared["empty"]
    if noise is not None:
        drawn = drawn + noise.sample(len(drawn), y=y_drawn, random_state=seed + 1)[0]
    ratios = _energy_ratios(drawn, y_drawn, X_train, y_train)
    phase = (
        _phase_spread(pipe[0].transform(generated), y_generated)
        / (shared["real_phase"])
    )
    # The draw's series of each class, dealt into disjoint training-sized sets.
    order = np.argsort(y_drawn, kind="stable")
    n_sets = ENERGY_PER_CLASS // n_per_class
    sets = order.reshape(len(classes), ENERGY_PER_CLASS)[:, : n_sets * n_per_class]
    tstr = [
        series_classifier().fit(drawn[part], y_drawn[part]).score(X_test, y_test)
        for part in sets.reshape(len(classes), n_sets, n_per_class)
        .transpose(1, 0, 2)
        .reshape(n_sets, -1)
    ]
    return {
        "gen": judges[0].score(generated, y_generated),
        "gen 200": judges[0].score(drawn, y_drawn),
        "TSTR": series_classifier().fit(generated, y_generated).score(X_test, y_test),
        "TSTR 200": f"{np.mean(tstr):.3f}±{np.std(tstr):.3f}",
        "gen s": judges[1].score(generated, y_generated),
        "TSTR s": spectrum_classifier()
        .fit(generated, y_generated)
        .score(X_test, y_test),
        "energy": f"{ratios.min():.2f} / {ratios.max():.2f}",
        "empty": np.mean(empty),
        "per class": [
            f"{c} {ratio:.2f} ({np.mean(empty[y_drawn == c]):.0%})"
            for c, ratio in zip(classes, ratios, strict=True)
        ],
        "phase": f"{np.nanmin(phase):.2f}",
    }


def _helper_cv(repeats, seed):
    """The helper's folds: its default (None), its 3 folds once (1), or R times."""
    if repeats is None:
        return None
    if repeats == 1:
        return _DEFAULT_FOLDS
    return RepeatedStratifiedKFold(
        n_splits=_DEFAULT_FOLDS, n_repeats=repeats, random_state=seed
    )


def _generators(text):
    try:
        return _generator_names(text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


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
    parser.add_argument(
        "--grid-extensions",
        type=int,
        default=0,
        help="the helper's grid_extensions (default: %(default)s, its default)",
    )
    parser.add_argument(
        "--cv-repeats",
        type=int,
        default=None,
        metavar="R",
        help="the helper's 3 stratified folds drawn R times over "
        "(RepeatedStratifiedKFold; 1: cv=3; default: the helper's default folds)",
    )
    parser.add_argument(
        "--criterion",
        choices=("error", "tstr"),
        default="error",
        help="the helper's criterion; tstr judges the series of --generator "
        "(default: %(default)s, its default)",
    )
    parser.add_argument(
        "--tstr-noise",
        action="store_true",
        help="with --criterion tstr: the helper judges the series with the "
        "residuals' noise added (its noise=True)",
    )
    parser.add_argument(
        "--max-recognition-gap",
        type=_fraction_or_none,
        default=inspect.signature(select_penalties)
        .parameters["max_recognition_gap"]
        .default,
        metavar="G",
        help="with --criterion tstr: the helper's max_recognition_gap, 'none' "
        "for None (default: %(default)s, its default)",
    )
    parser.add_argument(
        "--helper-classifier",
        choices=tuple(HELPER_CLASSIFIERS),
        default="series",
        help="with --criterion tstr: the helper's TSTR classifier (default: "
        "%(default)s, its default)",
    )
    parser.add_argument(
        "--atom-lengths",
        type=lambda text: [int(part) for part in text.split(",")],
        default=[16],
        metavar="LIST",
        help="the helper's candidate primitive lengths (default: 16)",
    )
    parser.add_argument(
        "--basic-motions",
        metavar="DIR",
        help="folder with BasicMotions_TRAIN.ts and BasicMotions_TEST.ts",
    )
    parser.add_argument(
        "--ts",
        metavar="PREFIX",
        action="append",
        default=[],
        help="also PREFIX_TRAIN.ts and PREFIX_TEST.ts, any equal-length data set "
        "of the UEA/UCR archive (repeatable)",
    )
    parser.add_argument(
        "--debias-end-weight",
        type=float,
        default=ShiftSemiNMF().debias_end_weight,
        help="ShiftSemiNMF's debias_end_weight in every fit (default: "
        "%(default)s, its default)",
    )
    parser.add_argument(
        "--debias-path-weight",
        type=float,
        default=ShiftSemiNMF().debias_path_weight,
        help="ShiftSemiNMF's debias_path_weight in every fit (default: "
        "%(default)s, its default)",
    )
    parser.add_argument(
        "--boundary",
        choices=("inside", "cut"),
        default=ShiftSemiNMF().boundary,
        help="ShiftSemiNMF's boundary rule in every fit (default: %(default)s, "
        "its default; 'cut' for windows cut from an ongoing movement)",
    )
    parser.add_argument(
        "--generator",
        type=_generators,
        default=[DEFAULT_GENERATOR],
        metavar="NAME[,NAME...]",
        help="the generator of make_generator, or several among which the "
        f"helper chooses with --criterion tstr (default: {DEFAULT_GENERATOR})",
    )
    args = parser.parse_args()
    seed = args.seed
    if args.boundary != ShiftSemiNMF().boundary:
        print(f"ShiftSemiNMF(boundary={args.boundary!r}) in every fit")

    data = make_rhythmic_motion(n_per_class=40, random_state=seed)
    X_train, X_test, y_train, y_test = train_test_split(
        data.data, data.target, test_size=0.5, stratify=data.target,
        random_state=seed,
    )  # fmt: skip
    print("make_rhythmic_motion (3 classes, 6 channels, 120 steps, 4 primitives)")
    run(X_train, y_train, X_test, y_test, [4, 8], args, data)
    real = load_real(args.basic_motions)
    if real is not None:
        print("\nBasicMotions (4 classes, 6 channels, 100 steps)")
        run(*real, [4, 8, 16], args, None)
    for prefix in args.ts:
        X_train, y_train, _ = _read_ts(f"{prefix}_TRAIN.ts")
        X_test, y_test, _ = _read_ts(f"{prefix}_TEST.ts")
        print(
            f"\n{Path(prefix).name} ({len(np.unique(y_train))} classes, "
            f"{X_train.shape[1]} channels, {X_train.shape[2]} steps; "
            f"{len(X_train)} training and {len(X_test)} test series)"
        )
        run(X_train, y_train, X_test, y_test, [4, 8, 16], args, None)


def run(X_train, y_train, X_test, y_test, n_components_list, args, data):
    """Print the helper's choice and the table for one data set."""
    seed = args.seed
    scale = X_train.std(axis=(0, 2), keepdims=True)
    X_train, X_test = X_train / scale, X_test / scale
    # The judge and TRTR: trained on the real training series, all of them
    # (as many per class as are generated).
    judges = tuple(
        judge().fit(X_train, y_train) for judge in HELPER_CLASSIFIERS.values()
    )
    fit_options = {
        "debias_end_weight": args.debias_end_weight,
        "debias_path_weight": args.debias_path_weight,
        "boundary": args.boundary,
    }
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", ".*primitives have no activations")
        search = select_penalties(
            X_train,
            y_train,
            estimator=ShiftSemiNMF(**fit_options),
            n_components_list=n_components_list,
            atom_length_list=args.atom_lengths,
            alpha_fractions=[0.02, 0.05, 0.1, 0.2],
            competition_list=[0.0, 0.07],
            max_share_nonzero=args.max_share_nonzero,
            max_events_per_series=args.max_events,
            grid_extensions=args.grid_extensions,
            cv=_helper_cv(args.cv_repeats, seed),
            criterion=args.criterion,
            generator=args.generator,
            noise=args.tstr_noise,
            max_recognition_gap=args.max_recognition_gap,
            classifier=HELPER_CLASSIFIERS[args.helper_classifier](),
            random_state=seed,
        )
        best = search.attrs["best_params"]
        chosen = search[search["chosen"]].iloc[0]
        generators = {
            "defaults": args.generator[0],
            "helper": search.attrs.get("best_generator", args.generator[0]),
        }
        print(
            f"helper's choice: K = {best['n_components']}, L = "
            f"{best['atom_length']}, alpha = {best['alpha']:.3g} "
            f"({chosen['alpha_fraction']:g} of alpha_max), competition = "
            f"{best['competition']:g}, generator {generators['helper']}; its "
            f"cross-validated error {chosen['mean_error']:.3g}"
        )
        configs = {
            "defaults": ShiftSemiNMF(
                n_components=8, atom_length=16, random_state=seed, **fit_options
            ),
            "helper": ShiftSemiNMF(random_state=seed, **best, **fit_options),
        }
        rows = {
            name + suffix: row
            for name, nmf in configs.items()
            for suffix, row in evaluate(
                nmf,
                data,
                X_train,
                y_train,
                X_test,
                y_test,
                judges,
                seed,
                generators[name],
            ).items()
        }
    columns = [
        "error", "nonzero", "events", "sim", "real", "gen", "gen 200", "TSTR",
        "TSTR 200", "TRTR", "real s", "gen s", "TSTR s", "energy", "empty", "phase",
    ]  # fmt: skip
    print(f"{'':18s}" + "".join(f"{c:>13s}" for c in columns))
    for name, row in rows.items():
        cells = [
            f"{row[c]:13.3f}" if isinstance(row[c], float) else f"{row[c]:>13s}"
            for c in columns
        ]
        print(f"{name:18s}" + "".join(cells))
    # The targets are per class: energy within 20 %, no class empty.
    for name, row in rows.items():
        if "per class" in row:
            print(f"{name}, per class, energy ratio (share empty): "
                  + ", ".join(row["per class"]))  # fmt: skip


if __name__ == "__main__":
    main()
