"""Input/output shared by the runners (numpy only: it runs in the peers' venvs).

A runner is called as ``python run_<method>.py PROBLEM.npz RESULT.npz``.

The problem file holds ``V`` (N, D, T) float64 (already padded by the
benchmark), ``alpha``, ``n_components``, ``atom_length``, ``W0`` (K, D, L) unit
norm, ``max_iter``, ``tol`` and ``seed``.

The result file holds ``W`` (K, D, L), ``H`` (N, K, T) in shiftnmf's layout
(``R[n, d, t] = sum_k sum_s H[n, k, s] W[k, d, t - s]``), ``seconds`` (the
solve, see each runner), ``wall_seconds`` (everything from the start of the
solve to its return), ``n_iter``, ``peak_rss_mb`` (the process's own peak RSS,
``VmHWM``), ``ru_maxrss_mb`` (``getrusage``'s, see :func:`ru_maxrss_mb`),
``rss_before_mb`` (peak RSS after imports and loading, before the solve),
``trace_t`` / ``trace_f`` (seconds since the start of the solve and the
objective as the library reports it, one point per outer iteration, the first
at the start), ``own_objective`` (the library's own final objective) and
``info`` (a JSON string).
"""

import json
import resource
import sys

import numpy as np


def ru_maxrss_mb():
    """``getrusage(RUSAGE_SELF).ru_maxrss`` (Linux reports kilobytes).

    On Linux it survives ``execve``: a runner started by a large parent (the
    benchmark, ~190 MB with the data loaded) reports at least the parent's size
    until it grows past it. :func:`peak_rss_mb` does not have that problem.
    """
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def peak_rss_mb():
    """Peak resident set size of this process's own memory, in MB.

    ``VmHWM`` of ``/proc/self/status`` (reset by ``execve``) where there is one,
    else :func:`ru_maxrss_mb`.
    """
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return ru_maxrss_mb()


def load_problem():
    if len(sys.argv) != 3:
        sys.exit(f"usage: {sys.argv[0]} PROBLEM.npz RESULT.npz")
    with np.load(sys.argv[1]) as data:
        problem = {key: data[key] for key in data.files}
    problem["V"] = np.ascontiguousarray(problem["V"], dtype=np.float64)
    problem["W0"] = np.ascontiguousarray(problem["W0"], dtype=np.float64)
    for key in ("n_components", "atom_length", "max_iter", "seed"):
        problem[key] = int(problem[key])
    for key in ("alpha", "tol"):
        problem[key] = float(problem[key])
    return problem


def save_result(
    *,
    W,
    H,
    seconds,
    wall_seconds,
    n_iter,
    trace_t,
    trace_f,
    own_objective,
    rss_before_mb,
    info,
):
    np.savez(
        sys.argv[2],
        W=np.asarray(W, dtype=np.float64),
        H=np.asarray(H, dtype=np.float64),
        seconds=float(seconds),
        wall_seconds=float(wall_seconds),
        n_iter=int(n_iter),
        peak_rss_mb=peak_rss_mb(),
        ru_maxrss_mb=ru_maxrss_mb(),
        rss_before_mb=float(rss_before_mb),
        trace_t=np.asarray(trace_t, dtype=np.float64),
        trace_f=np.asarray(trace_f, dtype=np.float64),
        own_objective=float(own_objective),
        info=json.dumps(info),
    )
