"""Run shiftnmf's alternating solver on a benchmark problem (see _common.py).

Run with the project's interpreter, e.g.
``.venv/bin/python benchmarks/peers/run_shiftnmf.py problem.npz result.npz``.

Model: ``R[n, d, t] = sum_k sum_s H[n, k, s] W[k, d, t - s]`` for ``t < T``
(linear convolution of length-T codes, truncated to the first T steps),
``F = 1/2 ||V - R||^2 + alpha * sum(H)``, ``H >= 0``, unit-norm primitives
(jointly over channels and lags), no competition term. ``seconds`` covers
building the solver's terms and ``_solver.fit`` (whose objective, computed for its
own stopping test, is part of the algorithm); the trace is recorded by the
solver's per-iteration callback.
"""

import time

import numpy as np
from _common import load_problem, peak_rss_mb, save_result

import shiftnmf
from shiftnmf import ShiftSemiNMF, _solver


def main():
    problem = load_problem()
    V, W0 = problem["V"], problem["W0"]
    K, L = problem["n_components"], problem["atom_length"]
    lam, max_iter, tol = problem["alpha"], problem["max_iter"], problem["tol"]
    N, _, T = V.shape

    # Small non-negative initial codes, as shiftnmf.primitives._restarts draws them.
    rng = np.random.default_rng(problem["seed"])
    scale = 1e-3 * float(np.sqrt(np.mean(V * V))) or 1e-3
    H0 = np.abs(rng.standard_normal((N, K, T))) * scale
    rss_before = peak_rss_mb()

    trace_t, trace_f = [], []

    def callback(n_iter, objective):
        trace_t.append(time.perf_counter() - start)
        trace_f.append(objective)

    start = time.perf_counter()
    est = ShiftSemiNMF(
        n_components=K,
        atom_length=L,
        alpha=lam,
        competition=0.0,
        max_iter=max_iter,
        tol=tol,
    )
    terms = est._terms(V)
    W, H, objective, n_iter, n_reseeded = _solver.fit(
        V, W0.copy(), H0, terms, max_iter=max_iter, tol=tol, callback=callback
    )
    seconds = time.perf_counter() - start

    save_result(
        W=W,
        H=H,
        seconds=seconds,
        wall_seconds=seconds,
        n_iter=n_iter,
        trace_t=[0.0, *trace_t],
        trace_f=[objective[0], *trace_f],
        own_objective=objective[-1],
        rss_before_mb=rss_before,
        info={
            "library": f"shiftnmf {getattr(shiftnmf, '__version__', '?')}",
            "numpy": np.__version__,
            "boundary": "linear, truncated to T",
            "n_reseeded": int(n_reseeded),
            "max_iter": max_iter,
            "tol": tol,
        },
    )


if __name__ == "__main__":
    main()
