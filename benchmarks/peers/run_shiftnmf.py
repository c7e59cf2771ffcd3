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

With ``init == "subsample"`` the run takes the steps of
``ShiftSemiNMF(init="subsample")`` from the same ``W0`` and noise codes: the
fit of a random subset of ``init_size`` samples (``max_iter``, ``tol``), the
exact active-set encode of the others (the estimator's ``transform_max_iter``
and ``transform_tol``), then the fit of all. Its time counts from the start of
the subset's fit, and its trace begins when the fit of all begins, since the
subset's objective is not the problem's.
"""

import time

import numpy as np
from _common import load_problem, peak_rss_mb, save_result

import shiftnmf
from shiftnmf import ShiftSemiNMF
from shiftnmf.primitives import _encoding, _restarts, _solver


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
    W, size = W0.copy(), None
    if str(problem["init"]) == "subsample":
        W, H0, size = subsample_start(V, W, H0, terms, est, problem, rng)
    first = time.perf_counter() - start
    W, H, objective, n_iter, n_reseeded = _solver.fit(
        V, W, H0, terms, max_iter=max_iter, tol=tol, callback=callback
    )
    seconds = time.perf_counter() - start

    save_result(
        W=W,
        H=H,
        seconds=seconds,
        wall_seconds=seconds,
        n_iter=n_iter,
        trace_t=[first, *trace_t],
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
            "init": str(problem["init"]),
            "init_size": size,
        },
    )


def subsample_start(V, W0, H0, terms, est, problem, rng):
    """``(W, H, size)``: the subset's fit from ``W0`` and its rows of ``H0``,
    and every other sample's exact encode with its primitives."""
    N, _, T = V.shape
    init_size = int(problem["init_size"])
    size = _restarts.subsample_size(init_size if init_size > 0 else None, N)
    subset = np.zeros(N, bool)
    subset[rng.choice(N, size, replace=False)] = True
    W, H_subset, _, _, _ = _solver.fit(
        V[subset], W0, H0[subset], terms,
        max_iter=int(problem["max_iter"]), tol=float(problem["tol"]),
    )  # fmt: skip
    H = np.empty_like(H0)
    H[subset] = H_subset
    # The padded letters end in L - 1 zeros: a primitive may start up to T - L,
    # where the codes of the shared model are zero at its optimum anyway.
    last_start = np.full(N - size, T - W0.shape[2], dtype=np.int64)
    H[~subset] = _encoding.encode_in_one_piece(
        V[~subset], W, terms, last_start, debias=False, algorithm="active_set",
        max_iter=est.transform_max_iter, tol=est.transform_tol,
    )  # fmt: skip
    return W, H, size


if __name__ == "__main__":
    main()
