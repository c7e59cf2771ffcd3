"""Brute-force reference implementations of the model, written from the equations."""

import numpy as np


def reconstruct(H, W):
    """Eq. 2 with explicit loops: R[n,d,t] = sum_k sum_s H[n,k,s] W[k,d,t-s]."""
    N, K, T = H.shape
    R = np.zeros((N, W.shape[1], T))
    for n in range(N):
        for k in range(K):
            for d in range(W.shape[1]):
                R[n, d] += np.convolve(H[n, k], W[k, d])[:T]
    return R


def competition(H, width):
    """h(H) as the explicit double sum, excluding only the (k = k', dt = 0) term."""
    N, K, T = H.shape
    t = np.arange(T)
    z = np.maximum(0.0, 1.0 - 2.0 * np.abs(t[:, None] - t[None, :]) / width)
    total = 0.0
    for n in range(N):
        for k in range(K):
            for k2 in range(K):
                zz = z.copy()
                if k == k2:
                    np.fill_diagonal(zz, 0.0)
                total += H[n, k] @ zz @ H[n, k2]
    return total


def objective(V, H, W, alpha, lam, width):
    """F of the method for raw (unnormalised) primitives W."""
    W_hat = W / np.sqrt((W**2).sum(axis=(1, 2)))[:, None, None]
    E = V - reconstruct(H, W_hat)
    return 0.5 * np.sum(E**2) + alpha * H.sum() + lam * competition(H, width)
