"""Cost of ``transform`` with the primitives fixed, side by side with a baseline.

Fits ``ShiftSemiNMF(n_components=20)`` (the defaults otherwise, one thread;
``--lower-layer generator``: the default generator's lower layer, with codes
up to each letter's end; ``--end-weight``: with the end point's term) on the
1422 letters of the UEA training split, then, in separate processes that
alternate round after round between this checkout and another one
(``--baseline``, e.g. the main branch), loads that model and times

* ``transform`` of the 1436 test letters (with debiasing, the default);
* the same with ``debias=False``: the encode alone.

``--algorithm`` sets this checkout's ``transform_algorithm`` and
``--baseline-algorithm`` the baseline's (both ``"gradient"`` by default), so
that ``--baseline . --algorithm active_set`` compares the two encodes of one
tree. It prints every run's seconds and the median over rounds of the
baseline's time over this checkout's, then compares the two checkouts' codes: the mean
objective ``F`` per letter of the encode (penalties included), the mean
squared error ``1/2 ||V - R||^2`` per letter after debiasing, the share of
letters whose events differ and the largest difference of a code. Last, the
code steps the encode gives each test letter in this checkout. On a shared
machine single timings are noisy: compare the ratios.

Run from the repository root::

    python benchmarks/bench_transform.py --baseline ../main \\
        --data-home ../shared/data/character_trajectories/uea --rounds 4
"""

import argparse
import json
import pickle
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]


def load_split(data_home, subset):
    from shiftnmf.datasets import fetch_character_trajectories

    X, _ = fetch_character_trajectories(
        data_home=data_home, subset=subset, download_if_missing=False, return_X_y=True
    )
    return X


def worker(repo, folder, data_home, tag, algorithm):
    """Time the transforms in this process with the library of ``repo``."""
    sys.path.insert(0, str(repo))
    X = load_split(data_home, "test")
    with open(Path(folder) / "model.pkl", "rb") as file:
        model = pickle.load(file)
    if algorithm != "gradient":  # a baseline from before the parameter has none
        model.set_params(transform_algorithm=algorithm)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.transform(X[:50])  # compile, or load the cached kernels
        times, codes = {}, {}
        for name, debias in (("transform", True), ("encode", False)):
            model.set_params(debias=debias)
            start = time.perf_counter()
            codes[name] = model.transform(X)
            times[name] = time.perf_counter() - start
    np.savez(Path(folder) / f"{tag}.npz", **codes)
    print(json.dumps(times))


def run(repo, folder, data_home, tag, algorithm):
    done = subprocess.run(
        [sys.executable, __file__, "--worker", str(repo), "--folder", str(folder),
         "--data-home", str(data_home), "--tag", tag, "--algorithm", algorithm],
        capture_output=True, text=True, check=True, cwd=repo,
    )  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1])


def compare(model, X, here, base):
    """The differences of the two checkouts' codes, as a dict of numbers."""
    from shiftnmf.primitives import _solver
    from shiftnmf.primitives._convolution import codes_major

    terms = model._terms(X)
    W = model.components_

    def objective(H, the_terms):
        state = _solver.evaluate(X, codes_major(H), W, the_terms)
        return state.f

    result = {}
    end = " + the end point's term" if model.end_weight else ""
    labels = {"encode": "F", "transform": f"1/2 ||V - R||^2{end}"}
    for name, the_terms in (("encode", terms), ("transform", terms.debiased())):
        f_here, f_base = (
            objective(here[name], the_terms),
            objective(base[name], the_terms),
        )
        result[f"{name}: {labels[name]} per letter"] = {
            "here": float(f_here.mean()),
            "baseline": float(f_base.mean()),
            "relative difference": float(
                (f_here.mean() - f_base.mean()) / f_base.mean()
            ),
            "letters lower": float(np.mean(f_here < f_base * (1 - 1e-9))),
            "letters higher": float(np.mean(f_here > f_base * (1 + 1e-9))),
            "letters with other events": float(
                np.mean(((here[name] > 0) != (base[name] > 0)).any(axis=(1, 2)))
            ),
            "largest code difference": float(np.abs(here[name] - base[name]).max()),
        }
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, help="checkout to compare with")
    parser.add_argument("--data-home", type=Path, default=None)
    parser.add_argument("--rounds", type=int, default=3)
    algorithms = ("gradient", "active_set")
    parser.add_argument("--algorithm", choices=algorithms, default="gradient")
    parser.add_argument("--baseline-algorithm", choices=algorithms, default="gradient")
    parser.add_argument(
        "--lower-layer", choices=("estimator", "generator"), default="estimator",
        help="ShiftSemiNMF's defaults or the default generator's lower layer "
        "(make_generator()) (default: %(default)s)",
    )  # fmt: skip
    parser.add_argument(
        "--end-weight", type=float, default=None,
        help="the lower layer's end_weight (default: the layer's own)",
    )  # fmt: skip
    parser.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--folder", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--tag", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker is not None:
        worker(args.worker, args.folder, args.data_home.resolve(), args.tag,
               args.algorithm)  # fmt: skip
        return
    if args.baseline is None:
        parser.error("--baseline is required")
    data_home = args.data_home.resolve()
    sys.path.insert(0, str(HERE))
    from shiftnmf import ShiftSemiNMF
    from shiftnmf.generation import _registry

    params = {}
    if args.lower_layer == "generator":
        params = _registry.GENERATORS[_registry.DEFAULT_GENERATOR].primitives()
    if args.end_weight is not None:
        params["end_weight"] = args.end_weight
    if params:
        print(f"Lower layer: {', '.join(f'{k}={v}' for k, v in params.items())}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = ShiftSemiNMF(**{"n_components": 20, **params, "random_state": 0})
        model.fit(load_split(data_home, "train"))
    X = load_split(data_home, "test")
    trees = {"here": HERE, "base": args.baseline.resolve()}
    algorithm = {"here": args.algorithm, "base": args.baseline_algorithm}
    times = {tag: [] for tag in trees}
    with tempfile.TemporaryDirectory(prefix="bench-transform-") as folder:
        with open(Path(folder) / "model.pkl", "wb") as file:
            pickle.dump(model, file)
        print(f"{'round':>5} {'tree':>5} {'transform s':>11} {'encode s':>8}")
        for number in range(1, args.rounds + 1):
            order = ("base", "here") if number % 2 else ("here", "base")
            for tag in order:
                seconds = run(trees[tag], folder, data_home, tag, algorithm[tag])
                times[tag].append(seconds)
                print(
                    f"{number:5d} {tag:>5} {seconds['transform']:11.2f} "
                    f"{seconds['encode']:8.2f}",
                    flush=True,
                )
        codes = {tag: dict(np.load(Path(folder) / f"{tag}.npz")) for tag in trees}
    for name in ("transform", "encode"):
        ratios = [
            base[name] / here[name]
            for base, here in zip(times["base"], times["here"], strict=True)
        ]
        print(f"{name}: baseline / this checkout, median of {args.rounds} rounds: "
              f"{np.median(ratios):.2f}")  # fmt: skip
    for name, numbers in compare(model, X, codes["here"], codes["base"]).items():
        print(f"{name}:")
        print("   ", ", ".join(f"{key} {value:.6g}" for key, value in numbers.items()))
    print(steps_per_letter(model, X))


def steps_per_letter(model, X):
    """The distribution of the encode's code steps over the letters ``X``."""
    from shiftnmf.primitives import _solver
    from shiftnmf.primitives._rows import last_starts

    last_start = last_starts(X, model.atom_length, inside=model.boundary == "inside")
    _, n_iter = _solver.encode(
        X, model.components_, model._terms(X), last_start=last_start,
        max_iter=model.transform_max_iter, tol=model.transform_tol,
    )  # fmt: skip
    low, middle, high = np.percentile(n_iter, [10, 50, 90])
    return (
        f"code steps per letter: mean {n_iter.mean():.1f}, median {middle:.0f}, "
        f"10-90 % {low:.0f}-{high:.0f}, most {n_iter.max()}"
    )


if __name__ == "__main__":
    main()
