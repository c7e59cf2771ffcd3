"""Run SPORCO 0.2.2's convolutional dictionary learning on a benchmark problem.

Run with the sporco venv's interpreter, e.g.
``/work/peers/sporco/bin/python benchmarks/peers/run_sporco.py problem.npz
result.npz`` (see README.md beside this file for the venv).

Solver: ``sporco.dictlrn.cbpdndl.ConvBPDNDictLearn`` with its default methods
(``xmethod='admm'``: one ADMM iteration of ConvBPDN per outer iteration,
``dmethod='pgm'``: one proximal-gradient step of ConvCnstrMOD per outer
iteration), ``lmbda = alpha`` (sporco does not rescale it),
``CBPDN.NonNegCoef = True`` (soft threshold then clip at 0, the prox of
``alpha * sum(x) + indicator(x >= 0)``), ``CCMOD.Backtrack =
BacktrackStandard()`` (the default fixed step ``L = 14 * N`` diverged on the
letters), ``FastSolve = True`` for both inner solvers (no inner iteration
statistics, which the outer loop does not need) and ``AccurateDFid = True`` so
that the outer loop evaluates the exact objective of the pair it returns after
every iteration; that evaluation is excluded from ``seconds`` (sporco's own
``solve_wo_eval`` timer) but included in ``wall_seconds``.

Model: circular convolution over the (padded) length T, a multi-channel
dictionary (``D`` of shape (L, C, M)), atoms projected onto the unit sphere
jointly over lags and channels (``cnvrep.normalise`` over ``dimN + dimCd``
axes). Layouts: ``S`` is (T, C, N), the coefficient maps are (T, 1, N, M).
"""

import time

import numpy as np
import sporco
import sporco.fft
from _common import load_problem, peak_rss_mb, save_result
from sporco.dictlrn import cbpdndl
from sporco.pgm.backtrack import BacktrackStandard


def main():
    problem = load_problem()
    V, W0 = problem["V"], problem["W0"]
    K, L = problem["n_components"], problem["atom_length"]
    lam, max_iter = problem["alpha"], problem["max_iter"]
    N, D, T = V.shape
    sporco.fft.pyfftw_threads = 1  # single thread, like the other methods

    S = np.ascontiguousarray(V.transpose(2, 1, 0))  # (T, C, N)
    D0 = np.ascontiguousarray(W0.transpose(2, 1, 0))  # (L, C, M)
    opt = cbpdndl.ConvBPDNDictLearn.Options(
        {
            "Verbose": False,
            "MaxMainIter": max_iter,
            "AccurateDFid": True,
            "IterTimer": "solve_wo_eval",
            "CBPDN": {"NonNegCoef": True, "FastSolve": True},
            "CCMOD": {"Backtrack": BacktrackStandard(), "FastSolve": True},
        },
        xmethod="admm",
        dmethod="pgm",
    )
    rss_before = peak_rss_mb()

    start = time.perf_counter()
    learner = cbpdndl.ConvBPDNDictLearn(
        D0, S, lam, opt, xmethod="admm", dmethod="pgm", dimK=1, dimN=1
    )
    init_seconds = time.perf_counter() - start
    learner.solve()
    wall = time.perf_counter() - start
    eval_seconds = learner.timer.elapsed("solve") - learner.timer.elapsed(
        "solve_wo_eval"
    )

    Dl = np.asarray(learner.getdict()).reshape(L, D, K)
    X = np.asarray(learner.getcoef())  # (T, 1, N, M)
    assert X.shape == (T, 1, N, K), X.shape
    W = Dl.transpose(2, 1, 0)
    H = X[:, 0].transpose(1, 2, 0)

    stats = learner.getitstat()
    trace_t = [0.0, *(init_seconds + np.asarray(stats.Time))]
    f0 = 0.5 * float(np.sum(V * V))  # the codes start at zero
    trace_f = [f0, *np.asarray(stats.ObjFun)]
    save_result(
        W=W,
        H=H,
        seconds=wall - eval_seconds,
        wall_seconds=wall,
        n_iter=len(stats.ObjFun),
        trace_t=trace_t,
        trace_f=trace_f,
        own_objective=trace_f[-1],
        rss_before_mb=rss_before,
        info={
            "library": f"sporco {sporco.__version__}",
            "numpy": np.__version__,
            "boundary": "circular over T",
            "solver": "ConvBPDNDictLearn(xmethod='admm', dmethod='pgm')",
            "lmbda": lam,
            "options": "NonNegCoef, Backtrack=BacktrackStandard(), FastSolve",
            "rho_final": float(learner.xstep.rho),
            "L_dict_final": float(learner.dstep.L),
            "init_seconds": init_seconds,
            "eval_seconds": eval_seconds,
            "max_iter": max_iter,
        },
    )


if __name__ == "__main__":
    main()
