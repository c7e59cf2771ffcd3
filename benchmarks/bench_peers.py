"""Side-by-side benchmark of shiftnmf's solver against SPORCO and alphacsc.

Learns K = 20 non-negative-code convolutional primitives of length L = 32 from
the same padded letters, with the same L1 weight and the same initial
primitives, with shiftnmf's alternating solver (``shiftnmf.primitives._solver.fit``),
SPORCO 0.2.2 (``ConvBPDNDictLearn``) and alphacsc 0.4.1 (``learn_d_z_multi``).
Each method runs as a subprocess in its own interpreter (the peers in their own
virtual environments, see ``benchmarks/peers/README.md``), single-threaded.
Prints one table (seconds, outer iterations, s/iter, peak RSS, final objective,
relative squared reconstruction error ``||V - R||^2 / ||V||^2`` and events per
sample, all computed here by one numpy function from the returned primitives
and codes), how the problems were matched, and the key line: the objective the
fastest peer reaches at its stopping point, the time shiftnmf first reaches it
(from its per-iteration trace) and the ratio peer time / shiftnmf time.

Create the peers' virtual environments once (outside the repository)::

    python3 -m venv /work/peers/sporco
    /work/peers/sporco/bin/pip install sporco==0.2.2 filetype numpy scipy
    python3 -m venv /work/peers/alphacsc
    /work/peers/alphacsc/bin/pip install "numpy==2.2.*" alphacsc==0.4.1

(``filetype`` is an undeclared import of sporco 0.2.2; alphacsc 0.4.1 crashes
with NumPy >= 2.3.) Then run, from the repository root::

    .venv/bin/python benchmarks/bench_peers.py        # all 2858 letters
    .venv/bin/python benchmarks/bench_peers.py --n-samples 100 \\
        --max-iter 300 --alphacsc-max-iter 2          # a check, ~2.5 min
    .venv/bin/python benchmarks/bench_peers.py --data synthetic --peers sporco
    .venv/bin/python benchmarks/bench_peers.py --peers sporco \
        --init noise subsample     # both starts of shiftnmf, in turn

Measured on 2858 letters (one core): shiftnmf 72 s (500 iterations) from the
noise start, 8 s from the subsample start (to its own ``tol``), sporco 618 s
(300 iterations; 690 s with the objective evaluations its trace needs);
alphacsc, extrapolated from N = 100 and 300, ~15-20 min per iteration (2), so
``--peers sporco`` skips it there. ``--timeout`` bounds each method.

A peer whose interpreter is missing (``--sporco-python``, ``--alphacsc-python``,
default ``/work/peers/<name>/bin/python``) or cannot import its library is
reported as skipped.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
RUNNERS = HERE / "peers"
SHARED = HERE.parents[1] / "shared" / "data" / "character_trajectories" / "uea"
PEERS_HOME = Path("/work/peers")
IMPORT_CHECK = {
    "sporco": "import sporco.dictlrn.cbpdndl, sporco.pgm.backtrack",
    "alphacsc": "from alphacsc import learn_d_z_multi",
}
# The boundary model of each method's reconstruction on the padded length T.
BOUNDARY = {"shiftnmf": "linear", "sporco": "circular", "alphacsc": "valid"}
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMBA_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)


# --------------------------------------------------------------------------
# Data


def load_data(kind, n_samples, n_components, atom_length, seed):
    """Trajectories (N, D, T) float64 and a description of their source."""
    from shiftnmf.datasets import fetch_character_trajectories, make_motion_primitives

    shape = (2858, 2, 182)  # the letters as the loader returns them
    if kind == "letters":
        folder = Path(os.environ.get("SHIFTNMF_SHARED_DATA", SHARED))
        if (folder / "uea").is_dir():
            folder = folder / "uea"
        try:
            X, _ = fetch_character_trajectories(
                data_home=folder, download_if_missing=False, return_X_y=True
            )
        except OSError as exc:
            print(f"shared data not found ({exc}); using synthetic data of its shape")
            kind = "synthetic"
        else:
            source = f"Character Trajectories ({folder})"
            shape = X.shape
    if kind == "synthetic":
        X = make_motion_primitives(
            n_samples=max(n_samples, 1),
            n_components=n_components,
            n_channels=shape[1],
            n_timesteps=shape[2],
            atom_length=atom_length,
            n_events=5,
            random_state=seed,
        ).data
        source = "synthetic (make_motion_primitives, the letters' shape)"
    order = np.random.default_rng(seed).permutation(len(X))[:n_samples]
    return np.ascontiguousarray(X[order], dtype=np.float64), source


def pad(X, atom_length):
    """L - 1 zeros at both ends: no primitive need overlap a signal boundary."""
    p = atom_length - 1
    return np.ascontiguousarray(np.pad(X, ((0, 0), (0, 0), (p, p))))


def initial_primitives(n_components, n_channels, atom_length, seed):
    """Gaussian primitives of unit norm jointly over channels and lags."""
    rng = np.random.default_rng([seed, 1])
    W0 = rng.standard_normal((n_components, n_channels, atom_length))
    return W0 / np.sqrt(np.einsum("kdl,kdl->k", W0, W0))[:, None, None]


# --------------------------------------------------------------------------
# The common objective evaluator


def reconstruct(W, H, boundary, chunk=256):
    """``R[n, d, t] = sum_k sum_s H[n, k, s] W[k, d, t - s]`` on ``t < T``.

    boundary: "linear" (shiftnmf: the linear convolution truncated to T),
    "circular" (sporco: ``t - s`` taken modulo T) or "valid" (alphacsc: only the
    codes at ``s <= T - L`` exist; full linear reconstruction, which then has
    exactly T steps).
    """
    N, K, T = H.shape
    L = W.shape[2]
    if boundary == "valid":
        H = H[:, :, : T - L + 1]
    n = T if boundary == "circular" else T + L - 1
    W_hat = np.fft.rfft(W, n, axis=2)
    R = np.empty((N, W.shape[1], T))
    for i in range(0, N, chunk):
        H_hat = np.fft.rfft(H[i : i + chunk], n, axis=2)
        R_hat = np.einsum("nkf,kdf->ndf", H_hat, W_hat)
        R[i : i + chunk] = np.fft.irfft(R_hat, n, axis=2)[:, :, :T]
    return R


def evaluate(V, W, H, alpha, boundary):
    """F = 1/2 ||V - R||^2 + alpha * sum(H) and the parts of the table."""
    E = V - reconstruct(W, H, boundary)
    rec = 0.5 * float(np.einsum("ndt,ndt->", E, E))
    l1 = float(np.abs(H).sum())
    return {
        "objective": rec + alpha * l1,
        "rel_err": 2 * rec / float(np.einsum("ndt,ndt->", V, V)),
        "events": float((H != 0).sum()) / V.shape[0],
        "min_code": float(H.min()),
    }


# --------------------------------------------------------------------------
# Running the methods


def run_method(name, python, problem, workdir, timeout):
    """Run one runner; returns (result dict, None) or (None, why)."""
    problem_path = workdir / f"problem_{name}_{problem.get('init', '')}.npz"
    result_path = workdir / f"result_{name}_{problem.get('init', '')}.npz"
    np.savez(problem_path, **problem)
    env = dict(os.environ, **dict.fromkeys(THREAD_VARIABLES, "1"))
    if name == "shiftnmf":  # the same shiftnmf as the one imported here
        import shiftnmf

        where = str(Path(shiftnmf.__file__).resolve().parents[1])
        env["PYTHONPATH"] = os.pathsep.join([where, env.get("PYTHONPATH", "")])
    command = [str(python), str(RUNNERS / f"run_{name}.py"), problem_path, result_path]
    start = time.perf_counter()
    try:
        done = subprocess.run(
            command, env=env, capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        return None, f"failed: timed out after {timeout} s"
    process_seconds = time.perf_counter() - start
    if done.returncode != 0:
        lines = (done.stderr or done.stdout).strip().splitlines() or ["(no output)"]
        return None, f"failed (exit {done.returncode}): {lines[-1]}"
    with np.load(result_path) as data:
        result = {key: data[key] for key in data.files}
    for key in ("seconds", "wall_seconds", "peak_rss_mb", "rss_before_mb"):
        result[key] = float(result[key])
    for key in ("ru_maxrss_mb",):
        result[key] = float(result[key])
    result["own_objective"] = float(result["own_objective"])
    result["n_iter"] = int(result["n_iter"])
    result["info"] = json.loads(str(result["info"]))
    result["process_seconds"] = process_seconds
    return result, None


def peer_python(name, given):
    """The interpreter for a peer, or (None, why it is skipped)."""
    python = Path(given) if given else PEERS_HOME / name / "bin" / "python"
    if not python.exists():
        return None, f"skipped: no interpreter at {python} (see the module docstring)"
    check = subprocess.run(
        [str(python), "-c", IMPORT_CHECK[name]],
        capture_output=True,
        text=True,
        env=dict(os.environ, **dict.fromkeys(THREAD_VARIABLES, "1")),
    )
    if check.returncode != 0:
        lines = check.stderr.strip().splitlines() or ["(no output)"]
        return None, f"skipped: {python} cannot import {name}: {lines[-1]}"
    return python, None


def time_to_reach(trace_t, trace_f, target):
    """Seconds at the first trace point with objective <= target, or None."""
    hit = np.flatnonzero(np.asarray(trace_f) <= target)
    return float(trace_t[hit[0]]) if hit.size else None


# --------------------------------------------------------------------------


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", choices=["letters", "synthetic"], default="letters")
    parser.add_argument("--n-samples", type=int, default=2858)
    parser.add_argument("--alpha", type=float, default=0.3)
    parser.add_argument("--n-components", type=int, default=20)
    parser.add_argument("--atom-length", type=int, default=32)
    parser.add_argument(
        "--max-iter", type=int, default=500, help="shiftnmf outer iterations"
    )
    parser.add_argument(
        "--tol",
        type=float,
        default=1e-6,
        help="shiftnmf: stop when an iteration lowers F by less than tol * F",
    )
    parser.add_argument(
        "--init",
        nargs="+",
        choices=["noise", "subsample"],
        default=["noise"],
        help="shiftnmf's starts, each run in turn: the method's noise codes, or "
        "the steps of ShiftSemiNMF(init='subsample') from the same W0",
    )
    parser.add_argument(
        "--init-size",
        type=int,
        default=0,
        help="samples of the subsample start (0: the estimator's default, a "
        "tenth and at least 100)",
    )
    parser.add_argument(
        "--subsample-tol",
        type=float,
        default=1e-4,
        help="tol of the subsample start's run, both its fits (default: the "
        "estimator's); --tol applies to the noise start",
    )
    parser.add_argument(
        "--sporco-max-iter",
        type=int,
        default=300,
        help="sporco MaxMainIter (its only stopping rule): outer iterations",
    )
    parser.add_argument(
        "--alphacsc-max-iter",
        type=int,
        default=2,
        help="alphacsc n_iter (measured 0.3-0.4 s per sample each: ~15-20 min "
        "at N = 2858)",
    )
    parser.add_argument(
        "--alphacsc-eps",
        type=float,
        default=1e-6,
        help="alphacsc eps: stop when both steps lower F by less than eps * F",
    )
    parser.add_argument(
        "--peers", nargs="*", choices=["sporco", "alphacsc"], default=None
    )
    parser.add_argument("--sporco-python", default=None)
    parser.add_argument("--alphacsc-python", default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=None, help="s per method")
    parser.add_argument(
        "--workdir", default=None, help="keep the problem and result files here"
    )
    args = parser.parse_args()
    if args.init_size < 0:
        parser.error(f"--init-size must be 0 (the default) or more: {args.init_size}")
    peers = ["sporco", "alphacsc"] if args.peers is None else args.peers
    K, L, alpha = args.n_components, args.atom_length, args.alpha

    X, source = load_data(args.data, args.n_samples, K, L, args.seed)
    V = pad(X, L)
    N, D, T = V.shape
    W0 = initial_primitives(K, D, L, args.seed)
    common = dict(V=V, alpha=alpha, n_components=K, atom_length=L, W0=W0)
    common["seed"] = args.seed
    settings = {
        "shiftnmf": dict(max_iter=args.max_iter, tol=args.tol),
        "sporco": dict(max_iter=args.sporco_max_iter, tol=0.0),
        "alphacsc": dict(max_iter=args.alphacsc_max_iter, tol=args.alphacsc_eps),
    }
    print(f"data: {source}; {X.shape[0]} samples, {D} channels, {X.shape[2]} steps")
    print(
        f"problem: padded by L - 1 = {L - 1} zeros at both ends to T = {T}; "
        f"K = {K}, L = {L}, alpha = {alpha}, std(V) = {V.std():.4f}, "
        f"||V||^2 = {np.sum(V * V):.1f}; W0: Gaussian, unit norm (seed {args.seed})"
    )

    if args.workdir:
        workdir = Path(args.workdir)
        workdir.mkdir(parents=True, exist_ok=True)
    else:
        workdir = Path(tempfile.mkdtemp(prefix="bench_peers_"))
    results, skipped = {}, {}
    ours = {"noise": "shiftnmf", "subsample": "shiftnmf, subsample"}
    try:
        methods = []
        for init in args.init:
            start = dict(init=init, init_size=args.init_size)
            if init == "subsample":
                start["tol"] = args.subsample_tol
            methods.append((ours[init], "shiftnmf", sys.executable, None, start))
        for name in peers:
            python, why = peer_python(name, getattr(args, f"{name}_python"))
            methods.append((name, name, python, why, {}))
        for label, name, python, why, extra in methods:
            if why is not None:
                skipped[label] = why
                print(f"{label}: {why}", flush=True)
                continue
            print(f"running {label} ({python}) ...", flush=True)
            problem = dict(common, **{**settings[name], **extra})
            result, why = run_method(name, python, problem, workdir, args.timeout)
            if why is not None:
                skipped[label] = why
                print(f"{label}: {why}", flush=True)
            else:
                result["boundary"] = BOUNDARY[name]
                results[label] = result
    finally:
        if not args.workdir:
            shutil.rmtree(workdir, ignore_errors=True)

    # One evaluator for everyone: own boundary model and shiftnmf's model.
    for result in results.values():
        W, H = result["W"], result["H"]
        result["eval"] = evaluate(V, W, H, alpha, result["boundary"])
        result["eval_linear"] = evaluate(V, W, H, alpha, "linear")

    print()
    width = max(len(ours[init]) for init in args.init)
    header = (
        f"{'method':<{width}} {'seconds':>9} {'iters':>6} {'s/iter':>8} "
        f"{'peak MB':>8} {'objective':>12} {'rel err':>8} {'events':>7}"
    )
    print(header)
    print("-" * len(header))
    for name in [*(ours[init] for init in args.init), *peers]:
        if name not in results:
            print(f"{name:<{width}} {skipped.get(name, 'skipped')}")
            continue
        r, e = results[name], results[name]["eval"]
        print(
            f"{name:<{width}} {r['seconds']:9.2f} {r['n_iter']:6d} "
            f"{r['seconds'] / max(r['n_iter'], 1):8.4f} {r['peak_rss_mb']:8.0f} "
            f"{e['objective']:12.2f} {e['rel_err']:8.4f} {e['events']:7.2f}"
        )
    print(
        "(seconds: the solve, without imports, loading or sporco's extra "
        "objective evaluations; objective, rel err and events per sample "
        "evaluated here on the padded data with each method's own boundary "
        "model; peak MB: the process's peak RSS, VmHWM)"
    )

    print("\nmatching:")
    print(
        "  all: same padded V, same W0, non-negative codes, L1 weight alpha on V, "
        "primitives normalised jointly over channels and lags; 1 thread each"
    )
    print(
        f"  shiftnmf: _solver.fit, competition 0, max_iter {args.max_iter}, "
        f"tol {args.tol}; linear model truncated to T; unit-norm primitives"
    )
    if "subsample" in args.init:
        size = results.get(ours["subsample"], {}).get("info", {}).get("init_size")
        print(
            f"  shiftnmf, subsample: ShiftSemiNMF(init='subsample', "
            f"tol={args.subsample_tol}): a fit of {size} random letters, the "
            "active-set encode of the others (primitives inside T), then the "
            "fit of all; its time includes all three"
        )
    if "sporco" in peers:
        print(
            f"  sporco: ConvBPDNDictLearn(admm, pgm), lmbda = alpha, NonNegCoef, "
            f"CCMOD Backtrack=BacktrackStandard(), FastSolve; MaxMainIter "
            f"{args.sporco_max_iter}; circular over T; atoms on the unit sphere"
        )
    if "alphacsc" in peers:
        returned = results.get("alphacsc", {}).get("info", {}).get("reg_returned")
        returned = "" if returned is None else f"; it reports reg {returned:.5g}"
        print(
            f"  alphacsc: learn_d_z_multi(rank1=False, solver_z='lgcd', "
            f"lmbd_max='fixed'), reg = alpha / std(V) = {alpha / V.std():.5g} "
            f"(it divides X by X.std(){returned}), n_iter "
            f"{args.alphacsc_max_iter}, eps {args.alphacsc_eps}; valid codes "
            f"(T - L + 1 of them), full reconstruction; atoms in the unit ball"
        )
    print("  checks (boundary model, codes, primitives, the library's own report):")
    for name, r in results.items():
        e, el = r["eval"], r["eval_linear"]
        norms = np.sqrt(np.einsum("kdl,kdl->k", r["W"], r["W"]))
        tail = float(np.abs(r["H"][:, :, T - L + 1 :]).sum())
        own = r["own_objective"]
        pad_name = " " * (len(name) + 2)
        print(
            f"    {name}: F({r['boundary']}) = {e['objective']:.8g}, "
            f"F(linear, shiftnmf's model) = {el['objective']:.8g} "
            f"(difference {e['objective'] - el['objective']:.2g}); "
            f"code mass in the last L - 1 positions {tail:.3g}; "
            f"min code {e['min_code'] + 0.0:.3g}"
        )
        print(
            f"    {pad_name}primitive norms {norms.min():.6f} to {norms.max():.6f}; "
            f"library's own final objective {own:.8g} (relative difference "
            f"{(own - e['objective']) / e['objective']:.1e})"
        )
        print(
            f"    {pad_name}{r['info']['library']}, numpy {r['info']['numpy']}; "
            f"peak RSS {r['peak_rss_mb']:.0f} MB ({r['rss_before_mb']:.0f} MB "
            f"before the solve; ru_maxrss {r['ru_maxrss_mb']:.0f} MB); "
            f"wall {r['wall_seconds']:.2f} s"
        )

    print()
    ran = [name for name in peers if name in results]
    mine = [ours[init] for init in args.init if ours[init] in results]
    if not mine or not ran:
        print("key line: needs shiftnmf and at least one peer")
        return
    ran.sort(key=lambda name: results[name]["seconds"])
    for i, name in enumerate(ran):
        target = results[name]["eval"]["objective"]
        peer_time = results[name]["seconds"]
        label = "key line" if i == 0 else "also"
        what = "fastest peer" if i == 0 else "peer"
        print(
            f"{label}: {what} {name} stops at F = {target:.6g} after {peer_time:.2f} s;"
        )
        for us in mine:
            r = results[us]
            reached = time_to_reach(r["trace_t"], r["trace_f"], target)
            if reached is None:
                print(
                    f"  {us} never reached it (its final F = "
                    f"{r['eval']['objective']:.6g} after {r['seconds']:.2f} s)"
                )
            else:
                print(
                    f"  {us} first reaches it after {reached:.2f} s; ratio "
                    f"{name}/{us} = {peer_time / max(reached, 1e-9):.1f}"
                )


if __name__ == "__main__":
    main()
