"""Dense against event-wise convolution kernels, as the codes get sparser.

Times the reconstruction (``convolve``) and the primitives' gradient
(``correlate_codes``) of :mod:`shiftnmf._convolution` on random codes of the
Character Trajectories shape (N = 2858, K = 20, T = 182, D = 2, L = 32) at
several fractions of non-zero codes, with the dense block products and with
the event-wise kernels, and the code gradient (``correlate_atoms``, always
dense) for scale. The crossing point sets ``_SPARSE_DENSITY``.

Run::

    python benchmarks/bench_kernels.py
    python benchmarks/bench_kernels.py --n-samples 1000 --dtype float32
"""

import argparse
import time

import numpy as np
from threadpoolctl import threadpool_limits

from shiftnmf import _convolution
from shiftnmf._convolution import convolve, correlate_atoms, correlate_codes


def best_of(repeats, function, *args):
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
        default=[0.001, 0.003, 0.01, 0.015, 0.02, 0.05],
    )
    args = parser.parse_args()
    N, K, T, L = args.n_samples, args.n_components, args.n_timesteps, args.atom_length
    rng = np.random.default_rng(0)
    W = rng.standard_normal((K, 2, L)).astype(args.dtype)
    E = rng.standard_normal((N, 2, T)).astype(args.dtype)
    print(
        f"N={N} K={K} T={T} D=2 L={L} {args.dtype}, one BLAS thread, best of "
        f"{args.repeats}; threshold _SPARSE_DENSITY = {_convolution._SPARSE_DENSITY}"
    )
    with threadpool_limits(1, user_api="blas"):
        gradient = best_of(args.repeats, correlate_atoms, E, W)
        print(f"correlate_atoms (dense): {gradient:.3f} s")
        print(
            f"{'density':>8} {'events/sample':>13} {'convolve dense':>14} "
            f"{'events':>7} {'correlate_codes dense':>21} {'events':>7}"
        )
        for density in args.densities:
            H = rng.random((K, N, T)) * (rng.random((K, N, T)) < density)
            H = H.astype(args.dtype)
            events = _convolution.Events(*np.nonzero(H), H[np.nonzero(H)])
            row = [
                best_of(args.repeats, convolve, H, W, None),
                best_of(args.repeats, convolve, H, W, events),
                best_of(args.repeats, correlate_codes, H, E, L, None),
                best_of(args.repeats, correlate_codes, H, E, L, events),
            ]
            print(
                f"{density:8.3f} {events.k.size / N:13.1f} {row[0]:14.3f} "
                f"{row[1]:7.3f} {row[2]:21.3f} {row[3]:7.3f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
