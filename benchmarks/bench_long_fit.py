"""fit on one long recording against the same letters fitted as separate samples.

Takes the first ``--letters`` training letters of Character Trajectories, each
cut at its last non-zero step, and fits the default ShiftSemiNMF (``--seeds``
initialisations each) on:

- ``separate``: the letters as separate samples, ``(n, 2, T)``;
- ``recording``: the letters end to end, one sample ``(1, 2, sum T_i)``, which
  ``fit`` lays out as tiles (see ``doc/scaling.rst``);
- ``one piece``: the same recording solved as one sample, as ``fit`` did
  before tiling (``--one-piece`` only: it is slow);
- ``gaps``: the letters end to end with ``2 L`` zero steps between them;
- ``mixed``: a list of the first half of the letters as separate samples and
  the second half as one recording.

All are fitted in turn, ``--repeats`` rounds. For each it prints the fit
time (the fastest run), its ratio to the separate letters' (the median over
the rounds of each round's ratio, which holds when the machine's speed
drifts), the iterations, the time per iteration and its ratio, the final
objective F and the relative error ``||V - R||^2 / ||V||^2`` of the fit.
``F ratio`` compares F with that of the same problem at the separate
letters' solution: their own F for ``gaps`` (the pauses keep the letters
apart); for ``recording`` and ``mixed``, whose letters touch and so also
compete across their ends, F of the recording with the separate fit's
primitives and the codes ``transform`` finds for it.

Then it fits recordings of a quarter, half, one and two times the letters, to
show how the cost grows with the length, and the recording with 57 zero
steps in front, so that every tile is cut elsewhere in the letters, to show
that the result does not depend on where the tiles are cut: it prints both
objectives and how similar the two sets of primitives are (the mean
similarity of the one-to-one pairs of ``shiftnmf.metrics.match_primitives``),
beside their similarity to the separate letters' primitives.

The cost table gives for each length the fit's time, iterations, final
objective F, the peak memory of the fit (the peak resident memory while it
ran, less the memory before it; Linux only) and the process's peak. With
``--start noise`` the recordings' codes start as the method's small noise at
every entry, as on main, rather than at zero.

Run::

    python benchmarks/bench_long_fit.py
    python benchmarks/bench_long_fit.py --letters 600 --seeds 0 1 2 --one-piece
    python benchmarks/bench_long_fit.py --lengths-only --factors 1 10.63  # an hour
"""

import argparse
import copy
import functools
import resource
import time
import warnings
from pathlib import Path
from unittest import mock

import numpy as np
from bench_partial_fit import load
from sklearn.exceptions import ConvergenceWarning

from shiftnmf import ShiftSemiNMF, pad_trajectories
from shiftnmf._validation import data_lengths
from shiftnmf.metrics import match_primitives
from shiftnmf.primitives import _restarts, _tiles
from shiftnmf.primitives._convolution import codes_major, reconstruct
from shiftnmf.primitives._penalties import L1, Competition, combine, values


def fit(X, seed):
    model = ShiftSemiNMF(random_state=seed)
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(X)
    return time.perf_counter() - start, model


def resident_mb():
    """The process's resident memory now and its peak since the last
    :func:`reset_peak`, in MB (NaN where /proc does not say)."""
    status = Path("/proc/self/status")
    if not status.exists():
        return float("nan"), float("nan")
    fields = dict(line.split(":", 1) for line in status.read_text().splitlines())
    return tuple(int(fields[name].split()[0]) / 1024 for name in ("VmRSS", "VmHWM"))


def reset_peak():
    """Start the peak resident memory afresh (Linux; elsewhere a no-op)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        pass


def objective(model, X):
    """F of ``model``'s primitives with the codes ``transform`` finds for X."""
    H = model.transform(X)
    X3 = pad_trajectories(X)[0] if isinstance(X, list) else X
    E = reconstruct(H, model.components_) - X3
    width = 2 * model.atom_length
    weights = combine([L1(model.alpha), Competition(model.competition, width)])
    pen = values(codes_major(H), weights)
    return 0.5 * float(np.sum(E * E)) + float(pen.sum())


def relative_error(model, X):
    total = sum(float(np.sum(np.square(x))) for x in X)
    return model.reconstruction_err_**2 / total


def similarity(a, b):
    return float(match_primitives(a, b)[2].mean())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--letters", type=int, default=600)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--one-piece", action="store_true")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--factors", type=float, nargs="+", default=[0.25, 0.5, 1, 2],
        help="lengths of the cost table's recordings, as multiples of --letters",
    )  # fmt: skip
    parser.add_argument(
        "--lengths-only", action="store_true", help="print only the cost table"
    )
    parser.add_argument(
        "--start", choices=["default", "noise"], default="default",
        help="the codes' start for long samples: the default (zero) or the "
        "method's small noise at every entry",
    )  # fmt: skip
    args = parser.parse_args()
    if args.start == "noise":
        _restarts.fit = functools.partial(_restarts.fit, initial_codes="noise")

    X = load("train")[: args.letters]
    lengths = data_lengths(X)
    letters = [X[n, :, : lengths[n]] for n in range(len(X))]
    recording = np.concatenate(letters, axis=1)
    half = len(letters) // 2
    pause = np.zeros((X.shape[1], 2 * ShiftSemiNMF().atom_length))
    gaps = np.concatenate([part for x in letters for part in (x, pause)], axis=1)
    mixed = letters[:half] + [np.concatenate(letters[half:], axis=1)]
    print(f"{len(letters)} letters, {recording.shape[1]} steps; ShiftSemiNMF defaults")
    ShiftSemiNMF(max_iter=2).fit(recording[None, :, :2000])  # compile the kernels

    runs = [
        ("separate", X),
        ("recording", recording[None]),
        ("gaps", gaps[None]),
        ("mixed", mixed),
    ]
    if args.one_piece:
        runs.insert(2, ("one piece", recording[None]))
    if not args.lengths_only:
        compare(runs, args, recording, mixed, letters)
    lengths_table(args, letters)
    if not args.lengths_only:
        cut_elsewhere(args, X, recording)


def compare(runs, args, recording, mixed, letters):
    """The table of set-ups against the separate letters, seed by seed."""
    print(
        f"{'':10} {'seed':>4} {'fit s':>7} {'ratio':>6} {'iter':>5} {'s/iter':>7} "
        f"{'ratio':>6} {'F':>9} {'F ratio':>8} {'error':>7}"
    )
    for seed in args.seeds:
        # Every set-up is fitted --repeats times, in turn: the ratios are the
        # median over the rounds of each round's ratio, which holds when the
        # machine's speed drifts; the times are the fastest runs.
        times = {name: [] for name, _ in runs}
        models = {}
        for _ in range(args.repeats):
            for name, data in runs:
                if name == "one piece":
                    with mock.patch.object(_tiles, "plan", return_value=None):
                        took, models[name] = fit(data, seed)
                else:
                    took, models[name] = fit(data, seed)
                times[name].append(took)
        seconds = {name: min(took) for name, took in times.items()}
        ratio = {
            name: float(np.median(np.divide(took, times["separate"])))
            for name, took in times.items()
        }
        separate = models["separate"]
        # F of the recordings' own problem at the separate fit's solution.
        encoder = copy.deepcopy(separate).set_params(debias=False)
        reference = {
            "separate": float(separate.objective_[-1]),
            "gaps": float(separate.objective_[-1]),
            "recording": objective(encoder, recording[None]),
            "one piece": objective(encoder, recording[None]),
            "mixed": objective(encoder, mixed),
        }
        for name, _ in runs:
            model = models[name]
            F, per_iter = float(model.objective_[-1]), seconds[name] / model.n_iter_
            iter_ratio = ratio[name] * separate.n_iter_ / model.n_iter_
            print(
                f"{name:10} {seed:4d} {seconds[name]:7.2f} "
                f"{ratio[name]:6.2f} {model.n_iter_:5d} {per_iter:7.4f} "
                f"{iter_ratio:6.2f} {F:9.1f} "
                f"{F / reference[name]:8.4f} {relative_error(model, letters):7.4f}",
                flush=True,
            )


def lengths_table(args, letters):
    """Fit time, objective and memory against the recording's length.

    ``fit MB`` is the peak resident memory during the fit less that before
    it; ``peak RSS MB`` the process's so far (with the lengths in increasing
    order, at most that of the longest fit yet).
    """
    print(f"\ncost against the recording's length (seed {args.seeds[0]})")
    header = f"{'steps':>8} {'fit s':>7} {'iter':>5} {'s/iter':>7}"
    print(
        f"{header} {'s/iter/1e4 steps':>17} {'F':>10} {'fit MB':>7} "
        f"{'MB/hour':>8} {'peak RSS MB':>12}"
    )
    for factor in sorted(args.factors):
        count = int(round(factor * len(letters)))
        parts = [letters[n % len(letters)] for n in range(count)]
        data = np.concatenate(parts, axis=1)[None]
        del parts
        before, _ = resident_mb()
        reset_peak()
        seconds, model = fit(data, args.seeds[0])
        fit_mb = resident_mb()[1] - before
        per_iter = seconds / model.n_iter_
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        hours = data.shape[2] / (200 * 3600)  # at 200 Hz
        print(
            f"{data.shape[2]:8d} {seconds:7.2f} {model.n_iter_:5d} {per_iter:7.4f} "
            f"{per_iter / data.shape[2] * 1e4:17.4f} {model.objective_[-1]:10.1f} "
            f"{fit_mb:7.0f} {fit_mb / hours:8.0f} {rss:12.0f}",
            flush=True,
        )


def cut_elsewhere(args, X, recording):
    """The recording and the same behind 57 zero steps: F and primitives."""
    print(f"\nwhere the tiles are cut (seed {args.seeds[0]})")
    shifted = np.concatenate([np.zeros((recording.shape[0], 57)), recording], axis=1)
    _, model_a = fit(recording[None], args.seeds[0])
    _, model_b = fit(shifted[None], args.seeds[0])
    _, model_s = fit(X, args.seeds[0])
    Fa, Fb = float(model_a.objective_[-1]), float(model_b.objective_[-1])
    print(
        f"F {Fa:.1f} and, 57 steps later, {Fb:.1f} (ratio {Fb / Fa:.4f}); "
        "primitives' similarity "
        f"{similarity(model_a.components_, model_b.components_):.3f} "
        "(against the separate letters' fit: "
        f"{similarity(model_a.components_, model_s.components_):.3f} and "
        f"{similarity(model_b.components_, model_s.components_):.3f})"
    )


if __name__ == "__main__":
    main()
