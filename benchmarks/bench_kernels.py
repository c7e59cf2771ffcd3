"""Cost of the solver's kernels as the codes get denser.

Times, on random codes of the Character Trajectories shape (N = 2858, K = 20,
T = 182, D = 2, L = 32) at several fractions of non-zero codes, the kernels of
:mod:`shiftnmf.primitives._convolution`: finding the events (``find_events``), the
reconstruction spread from them (``convolve``) and the primitives' gradient
gathered at them (``correlate_codes``), next to the dense code gradient at
every entry (one BLAS product of the residual's lagged windows with the
primitives, block by block), whose cost does not depend on the codes. The
event-wise kernels should cost in proportion to the events, and
stay below the dense product even at the density of a fit's first iterations
(about a quarter of the codes non-zero).

Run::

    python benchmarks/bench_kernels.py
    python benchmarks/bench_kernels.py --n-samples 1000 --dtype float32
"""

import argparse
import time

import numpy as np
from threadpoolctl import threadpool_limits

from shiftnmf.primitives._convolution import convolve, correlate_codes, find_events


def dense_code_gradient(E, W, block=256):
    """``G[k, n, t] = sum_{d,l} W[k, d, l] E[n, d, t + l]`` at every entry."""
    N, D, T = E.shape
    K, _, L = W.shape
    padded = np.concatenate([E, np.zeros((N, D, L - 1), E.dtype)], axis=2)
    W_rows = W.reshape(K, D * L)
    G = np.empty((N, K, T), E.dtype)
    for start in range(0, N, block):
        rows = padded[start : start + block]
        windows = np.lib.stride_tricks.sliding_window_view(rows, L, axis=2)[:, :, :T]
        columns = windows.transpose(0, 2, 1, 3).reshape(len(rows), T, D * L)
        G[start : start + block] = np.matmul(columns, W_rows.T).transpose(0, 2, 1)
    return G


def best_of(repeats, function, *args):
    function(*args)  # compiles the kernel for these types
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function(*args)
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-samples", type=int, default=2858)
    parser.add_argument("--n-components", type=int, default=20)
    parser.add_argument("--n-timesteps", type=int, default=182)
    parser.add_argument("--atom-length", type=int, default=32)
    parser.add_argument("--dtype", choices=["float64", "float32"], default="float64")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--densities",
        type=float,
        nargs="+",
        default=[0.001, 0.01, 0.05, 0.25, 1.0],
    )
    args = parser.parse_args()
    N, K, T, L = args.n_samples, args.n_components, args.n_timesteps, args.atom_length
    rng = np.random.default_rng(0)
    W = rng.standard_normal((K, 2, L)).astype(args.dtype)
    E = rng.standard_normal((N, 2, T)).astype(args.dtype)
    print(f"N={N} K={K} T={T} D=2 L={L} {args.dtype}, one thread")
    print(f"best of {args.repeats} runs, seconds")
    with threadpool_limits(1, user_api="blas"):
        gradient = best_of(args.repeats, dense_code_gradient, E, W)
        print(f"dense code gradient (BLAS product): {gradient:.4f} s")
        print(
            f"{'density':>8} {'events/sample':>13} {'find_events':>11} "
            f"{'convolve':>9} {'correlate_codes':>15}"
        )
        for density in args.densities:
            H = rng.random((K, N, T)) * (rng.random((K, N, T)) < density)
            H = H.astype(args.dtype)
            events = find_events(H)
            row = [
                best_of(args.repeats, find_events, H),
                best_of(args.repeats, convolve, events, W, N, T),
                best_of(args.repeats, correlate_codes, events, E, K, L),
            ]
            print(
                f"{density:8.3f} {events.k.size / N:13.1f} {row[0]:11.4f} "
                f"{row[1]:9.4f} {row[2]:15.4f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
