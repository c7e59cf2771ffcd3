"""Run alphacsc 0.4.1's multivariate CSC on a benchmark problem.

Run with the alphacsc venv's interpreter (NumPy 2.2.x: alphacsc 0.4.1 crashes
with NumPy >= 2.3 at its second code update), e.g.
``/work/peers/alphacsc/bin/python benchmarks/peers/run_alphacsc.py problem.npz
result.npz`` (see README.md beside this file for the venv).

Solver: ``alphacsc.learn_d_z_multi`` with ``rank1=False`` (full-rank atoms,
``solver_d='fista'``), ``solver_z='lgcd'`` (its defaults: ``tol=1e-3`` times
each signal's std, greedy segments), ``algorithm='batch'``,
``lmbd_max='fixed'`` (no lambda_max rescaling), the given ``D_init`` and
``eps = tol`` (it stops when both the z and the d step lower the objective by
less than ``eps`` relatively), ``raise_on_increase=False`` (the resampling of
unused atoms may raise the objective), ``n_jobs=1``.

Scaling: ``learn_d_z_multi`` divides ``X`` by ``X.std()`` before solving and
returns ``z_hat * std`` and ``reg * std``. Its L1 weight thus acts on the
rescaled problem: ``reg`` on ``X / s`` equals ``reg * s`` on ``X``. We pass
``reg = alpha / s`` so the problem solved is the one with weight ``alpha`` on
``V``; its reported objective ``pobj`` (of the rescaled problem) is multiplied
by ``s**2``.

Model: codes of length ``T - L + 1`` ('valid') and a full linear reconstruction
of length T; atoms projected onto the unit ball jointly over channels and lags
(``prox_d``: ``D / max(1, ||D_k||)`` over axes (1, 2)). The codes are returned
in shiftnmf's layout by appending L - 1 zeros.
"""

import time

import alphacsc
import numpy as np
from _common import load_problem, peak_rss_mb, save_result
from alphacsc import learn_d_z_multi


def main():
    problem = load_problem()
    V, W0 = problem["V"], problem["W0"]
    K, L = problem["n_components"], problem["atom_length"]
    lam, max_iter, tol = problem["alpha"], problem["max_iter"], problem["tol"]
    N, _, T = V.shape
    s = float(V.std())  # what learn_d_z_multi divides X by
    f0 = 0.5 * float(np.sum(V * V))  # the codes start at zero
    rss_before = peak_rss_mb()

    trace_t, trace_f = [], []

    def callback(z_encoder, pobj):
        # Called once before the first iteration (pobj == []) and at the end
        # of every outer iteration, after pobj got the cost after the d step.
        trace_t.append(time.perf_counter() - start)
        trace_f.append(pobj[-1] * s**2 if pobj else f0)

    start = time.perf_counter()
    pobj, times, D_hat, z_hat, reg = learn_d_z_multi(
        V,
        K,
        L,
        n_iter=max_iter,
        n_jobs=1,
        lmbd_max="fixed",
        reg=lam / s,
        rank1=False,
        uv_constraint="auto",
        eps=tol,
        algorithm="batch",
        solver_z="lgcd",
        solver_d="auto",
        D_init=W0.copy(),
        raise_on_increase=False,
        verbose=0,
        callback=callback,
        random_state=problem["seed"],
    )
    wall = time.perf_counter() - start

    H = np.zeros((N, K, T))
    H[:, :, : T - L + 1] = z_hat
    n_iter = (len(pobj) - 1) // 2
    save_result(
        W=D_hat,
        H=H,
        seconds=wall,
        wall_seconds=wall,
        n_iter=n_iter,
        trace_t=trace_t,
        trace_f=trace_f,
        own_objective=pobj[-1] * s**2,
        rss_before_mb=rss_before,
        info={
            "library": f"alphacsc {alphacsc.__version__}",
            "numpy": np.__version__,
            "boundary": "valid codes (T - L + 1), full reconstruction",
            "reg_passed": lam / s,
            "reg_returned": float(np.mean(reg)),
            "std_X": s,
            "sum_times": float(np.sum(times)),
            "max_iter": max_iter,
            "eps": tol,
        },
    )


if __name__ == "__main__":
    main()
