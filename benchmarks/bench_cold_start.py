"""Cold start: a user's first fit and transform, with an empty numba cache.

Runs, each in a fresh Python process, a default ``ShiftSemiNMF`` fit of 100
synthetic samples (``make_motion_primitives``, 2 channels, 182 steps) and a
``transform`` of them, with ``NUMBA_CACHE_DIR`` pointed at a new, empty folder
(cold: every kernel is compiled), then the same again with that folder filled
by the first run (warm: the compiled kernels are loaded). Prints the seconds of
the import, the fit and the transform of each run, and the cold run's excess
over the warm one, and the CPU seconds of each process (the import, the
data, the fit and the transform, over all its threads), which another load of the
machine changes less than the wall-clock time: on the shared 2-core machine
of the project the wall-clock excess of the same tree varied from 7 to 13 s
within an hour. ``--rounds`` repeats the cold/warm pair, each round with a
new folder.

Run::

    python benchmarks/bench_cold_start.py
    python benchmarks/bench_cold_start.py --rounds 3
    python benchmarks/bench_cold_start.py --checkout ../other   # another tree
    python benchmarks/bench_cold_start.py --functions   # where the compile goes
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# The measured process: times the import, the fit and the transform, and
# with --functions the compilation of every numba function (numba's compile
# events; a function's time includes that of the functions it calls).
_CHILD = """
import json, sys, time, warnings
from collections import Counter
cpu = time.process_time()
start = time.perf_counter()
from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
imported = time.perf_counter() - start
from numba.core import event

compiled, begun = Counter(), {}


def key(ev):
    return id(ev.data["dispatcher"]), str(ev.data["args"])


class Compiles(event.Listener):
    def on_start(self, ev):
        begun[key(ev)] = time.perf_counter()

    def on_end(self, ev):
        name = ev.data["dispatcher"].py_func.__qualname__
        compiled[name] += time.perf_counter() - begun.pop(key(ev))


if sys.argv[1:] == ["functions"]:
    event.register("numba:compile", Compiles())
X = make_motion_primitives(
    n_samples=100, n_components=5, n_timesteps=182, atom_length=32,
    n_events=5, random_state=0,
).data
model = ShiftSemiNMF(random_state=0)
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    start = time.perf_counter()
    model.fit(X)
    fitted = time.perf_counter() - start
    start = time.perf_counter()
    model.transform(X)
    transformed = time.perf_counter() - start
print(json.dumps({
    "import": imported, "fit": fitted, "transform": transformed,
    "cpu": time.process_time() - cpu, "functions": compiled.most_common(12),
}))
"""


def run_once(cache_dir, root, functions=False):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    env["PYTHONPATH"] = os.pathsep.join(
        [str(root), *filter(None, [os.environ.get("PYTHONPATH")])]
    )
    done = subprocess.run(
        [sys.executable, "-c", _CHILD, *(["functions"] if functions else [])],
        env=env,
        cwd=root,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument(
        "--checkout",
        type=Path,
        default=ROOT,
        help="root of the checkout whose shiftnmf is measured (default: this one)",
    )
    parser.add_argument(
        "--functions",
        action="store_true",
        help="print the compile time of the slowest numba functions of each cold run",
    )
    args = parser.parse_args()
    print(f"shiftnmf from {args.checkout.resolve()}")
    print(
        f"{'round':>5} {'cache':>5} {'import s':>8} {'fit s':>7} {'transform s':>11} "
        f"{'CPU s':>6}"
    )
    for number in range(1, args.rounds + 1):
        with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache_dir:
            runs = {
                name: run_once(cache_dir, args.checkout, args.functions)
                for name in ("cold", "warm")
            }
        for name, times in runs.items():
            print(
                f"{number:5d} {name:>5} {times['import']:8.2f} {times['fit']:7.2f} "
                f"{times['transform']:11.2f} {times['cpu']:6.2f}"
            )
        functions = runs["cold"].pop("functions")
        runs["warm"].pop("functions")
        cpu = runs["cold"].pop("cpu") - runs["warm"].pop("cpu")
        excess = sum(runs["cold"].values()) - sum(runs["warm"].values())
        print(
            f"{number:5d} cold - warm, import + fit + transform: {excess:.2f} s "
            f"({cpu:.2f} s of CPU)"
        )
        if args.functions:
            print("      compile s, inclusive, of the slowest numba functions:")
            for name, seconds in functions:
                print(f"      {seconds:7.2f}  {name}")


if __name__ == "__main__":
    main()
