"""The paper's generator (``make_generator("paper")``) on Character Trajectories.

Run from the repository root, with the shared copy of the data::

    python benchmarks/bench_paper.py \
        --data-home ../shared/data/character_trajectories/uea \
        --cache /tmp/shiftnmf_paper_cache

Fits the paper preset's lower layer on the official UEA training split and
hands its own codes (``fit_transform``) to the preset's aligner; the sampler is
then fitted on the aligned codes and draws ``--n-per-class`` letters of every
class with :func:`shiftnmf.generate`, for every combination of the values
given to ``--leak``, ``--threshold-mean``, ``--threshold-std`` and
``--refractory`` (the values the paper leaves open; several values sweep
them). The letters are judged as in ``benchmarks/bench_generation.py``: the
four judges of :func:`~shiftnmf.metrics.pen_shape_judges` (trained on real
training letters only; overall and worst class), and against the real test
letters precision, recall, copies, spread, duration and path-length ratios
(median over classes, and the worst class), the discriminative scores and
train-synthetic-test-real; ``--recognition-only`` skips all but the judges
and the spread (for sweeps).

The remaining deviations from the paper can be switched on one at a time, to
measure their effect: ``--reseed``, ``--debias``, ``--boundary inside``,
``--reencode`` (``fit_transform`` re-encodes instead of returning the fit's
codes), ``--realign`` (the aligner's ``fit_transform`` aligns the training
codes a second time), ``--aligner-defaults`` (the library's aligner: a coarse
grid, smoothed templates, repeated until the warps settle),
``--offset-bounds`` and ``--stretch-bounds`` (the alignment's box bounds),
``--no-normalise`` (the warps kept as the gradient ascent found them, not
normalised to a mean of the identity per class),
``--amplitude-smoothing`` and ``--amplitude-fallback`` (amplitudes other than
the scaling matrix itself), ``--alpha``, ``--competition`` and
``--atom-length`` (λ_g, λ_h and L, which the paper does not give) and
``--no-trim`` (the model is fitted on the UCI windows, leading and trailing
zeros kept, as the paper's V pads its trajectories; needs the UCI file and the
UEA-to-UCI index map in ``--data-home``; the judges still learn from the
letters as the loader trims them). ``--cache`` keeps the fits (a joblib
memory) in a folder outside the repository.

Besides the judges, every row prints the events per generated letter and the
share of spikes that fell where the scaling matrix is 0 (and so, with the
paper's amplitudes, add nothing to the letter).
"""

import argparse
import itertools
import sys
import tempfile
import warnings
from pathlib import Path

import joblib
import numpy as np
from sklearn.base import clone
from sklearn.pipeline import Pipeline

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_generation import Judges  # noqa: E402

from shiftnmf import ActivityAligner, generate, make_generator  # noqa: E402
from shiftnmf.datasets import fetch_character_trajectories  # noqa: E402
from shiftnmf.metrics import pen_shapes, spread_ratio  # noqa: E402


def _fit_lower(params, X):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        nmf = make_generator("paper")[0].set_params(**params)
        codes = nmf.fit_transform(X)
    return nmf, codes, [str(w.message) for w in caught]


def _align(params, codes, y):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        aligner = make_generator("paper")[1].set_params(**params)
        aligned = aligner.fit_transform(codes, y)
    return aligner, aligned, [str(w.message) for w in caught]


def _recognised(classes, overall, per_class):
    return f"{overall:5.3f} {classes[per_class.argmin()]} {per_class.min():4.2f}"


def _spread(judges, V, labels):
    shapes = pen_shapes(V)
    return np.mean(
        [
            spread_ratio(
                shapes[labels == c], judges.test_shapes[judges.test.target == c]
            )
            for c in judges.classes
        ]
    )


def _parse(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data-home", default=None, help="folder of the data set")
    parser.add_argument("--cache", default=None, help="joblib cache folder")
    parser.add_argument("--n-per-class", type=int, default=30)
    parser.add_argument("--random-state", type=int, default=0)
    sampler = make_generator("paper")[2]
    for name, kind in (
        ("leak", float),
        ("threshold_mean", float),
        ("threshold_std", float),
        ("refractory", int),
    ):
        parser.add_argument(
            "--" + name.replace("_", "-"),
            type=kind,
            nargs="+",
            default=[getattr(sampler, name)],
            help=f"one or more values; default {getattr(sampler, name)}",
        )
    parser.add_argument("--reseed", action="store_true")
    parser.add_argument("--debias", action="store_true")
    parser.add_argument("--boundary", choices=("cut", "inside"), default="cut")
    parser.add_argument("--reencode", action="store_true")
    parser.add_argument("--atom-length", type=int, default=None)
    parser.add_argument("--alpha", type=float, default=None)
    parser.add_argument("--competition", type=float, default=None)
    parser.add_argument("--realign", action="store_true")
    parser.add_argument("--aligner-defaults", action="store_true")
    parser.add_argument("--no-normalise", action="store_true")
    parser.add_argument("--offset-bounds", type=float, nargs=2, default=None)
    parser.add_argument("--stretch-bounds", type=float, nargs=2, default=None)
    parser.add_argument("--amplitude-smoothing", type=float, default=0.0)
    parser.add_argument("--amplitude-fallback", action="store_true")
    parser.add_argument("--no-trim", action="store_true")
    parser.add_argument("--recognition-only", action="store_true")
    return parser.parse_args(argv)


def _settings(args):
    lower = {"random_state": args.random_state, "boundary": args.boundary}
    lower.update(reseed=args.reseed, debias=args.debias)
    if args.reencode:
        lower["fit_transform_codes"] = "encode"
    for name in ("atom_length", "alpha", "competition"):
        if getattr(args, name) is not None:
            lower[name] = getattr(args, name)
    aligner = {}
    if args.aligner_defaults:
        defaults = ActivityAligner().get_params()
        aligner = {k: defaults[k] for k in ("grid_size", "max_iter")}
        aligner["template_smoothing"] = defaults["template_smoothing"]
    if args.realign:
        aligner["fit_transform_codes"] = "realign"
    if args.no_normalise:
        aligner["normalize_warps"] = False
    if args.offset_bounds is not None:
        aligner["offset_bounds"] = tuple(args.offset_bounds)
    if args.stretch_bounds is not None:
        aligner["stretch_bounds"] = tuple(args.stretch_bounds)
    sampler = {
        "amplitude_smoothing": args.amplitude_smoothing,
        "amplitude_fallback": args.amplitude_fallback,
    }
    return lower, aligner, sampler


def main(argv=None):
    args = _parse(argv)
    seed = args.random_state
    lower, aligner_params, sampler_params = _settings(args)
    train = fetch_character_trajectories(data_home=args.data_home, subset="train")
    test = fetch_character_trajectories(data_home=args.data_home, subset="test")
    judges = Judges(train, test)
    if args.no_trim:
        train = fetch_character_trajectories(
            data_home=args.data_home, subset="train", trim=False
        )
    X, y = train.data, train.target
    print(f"Lower layer: paper preset with {lower}")
    print(f"Aligner: paper preset with {aligner_params}")

    with tempfile.TemporaryDirectory() as scratch:
        memory = joblib.Memory(args.cache or scratch, verbose=0)
        # Keyed on every parameter, defaults included: a cache made before the
        # defaults changed must not be reused.
        every = make_generator("paper")[0].set_params(**lower).get_params()
        nmf, codes, lower_warnings = memory.cache(_fit_lower)(every, X)
        if args.no_trim:
            print(f"fitted on the UCI windows ({X.shape[-1]} steps)")
        aligner, aligned, align_warnings = memory.cache(_align)(
            aligner_params, codes, y
        )
    print(
        f"{len(y)} training letters, {np.count_nonzero(codes) / len(y):.1f} events "
        f"per letter; fit: {nmf.n_iter_} iterations of max_iter={nmf.max_iter}, "
        f"{nmf.n_reseeded_} re-seeded; alignment: {aligner.n_iter_} iteration(s)"
    )
    for message in lower_warnings + align_warnings:
        print(f"warning: {message}")
    real = judges.recognition(test.data, test.target)
    print(
        "real test letters: "
        + ", ".join(
            f"{name} {_recognised(judges.classes, *v)}" for name, v in real.items()
        )
    )
    labels = np.repeat(judges.classes, args.n_per_class)
    template = make_generator("paper")[2].set_params(random_state=seed)
    header = f"{'leak':>5s} {'θ mean':>6s} {'θ std':>5s} {'refr':>4s} " + " ".join(
        f"{name:>12s}" for name in judges.judges
    )
    if args.recognition_only:
        header += f" {'spread':>6s}"
    else:
        header += (
            f" {'prec':>5s} {'recall':>6s} {'copies':>6s} {'spread':>6s} "
            f"{'dur (worst)':>13s} {'len (worst)':>13s} {'disc arc':>8s} "
            f"{'disc t+s':>8s} {'TSTR':>5s}"
        )
    print("\n" + header + f" {'events':>6s} {'Ŝ=0':>5s}")
    for leak, mean, std, refractory in itertools.product(
        args.leak, args.threshold_mean, args.threshold_std, args.refractory
    ):
        sampler = clone(template).set_params(
            leak=leak,
            threshold_mean=mean,
            threshold_std=std,
            refractory=refractory,
            **sampler_params,
        )
        sampler.fit(aligned, y)
        pipe = Pipeline(
            [("primitives", nmf), ("aligner", aligner), ("sampler", sampler)]
        )
        V, drawn = generate(pipe, len(labels), y=labels, random_state=seed)
        line = f"{leak:5.2f} {mean:6.2f} {std:5.2f} {refractory:4d} " + " ".join(
            f"{_recognised(judges.classes, *shares):>12s}"
            for shares in judges.recognition(V, drawn).values()
        )
        if args.recognition_only:
            line += f" {_spread(judges, V, drawn):6.2f}"
        else:
            row = judges.score(V, drawn)
            line += (
                f" {row['precision']:5.2f} {row['recall']:6.2f} {row['copies']:6.3f} "
                f"{row['spread']:6.2f} {row['dur']:>13s} {row['len']:>13s} "
                f"{row['disc arc']:8.3f} {row['disc t+s']:8.3f} {row['TSTR']:5.3f}"
            )
        run = sampler.simulate(len(labels), y=labels, random_state=seed)
        n_spikes = max(int(run.spikes.sum()), 1)
        scaling = sampler.scaling_[np.searchsorted(sampler.classes_, run.labels)]
        silent = np.count_nonzero(run.spikes & (scaling == 0)) / n_spikes
        print(line + f" {run.spikes.sum() / len(labels):6.1f} {silent:5.2f}")


if __name__ == "__main__":
    main()
