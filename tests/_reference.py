"""Brute-force reference implementations of the model, written from the equations.

They are the oracles the compiled kernels are tested against, and are used by
the tests only.
"""

import numpy as np

from shiftnmf.primitives._competition import smooth
from shiftnmf.primitives._convolution import codes_major, dense_codes
from shiftnmf.primitives._pen_term import effective_residual
from shiftnmf.primitives._penalties import L1, Competition


def reconstruct(H, W):
    """Eq. 2 with explicit loops: R[n,d,t] = sum_k sum_s H[n,k,s] W[k,d,t-s]."""
    N, K, T = H.shape
    R = np.zeros((N, W.shape[1], T))
    for n in range(N):
        for k in range(K):
            for d in range(W.shape[1]):
                R[n, d] += np.convolve(H[n, k], W[k, d])[:T]
    return R


def competition_kernel(dt, width):
    """Eq. 8 as the paper writes it: z = (1 - |dt / w|) * 1(|dt / w| < 1)."""
    ratio = np.abs(np.asarray(dt, dtype=float) / width)
    return (1.0 - ratio) * (ratio < 1)


def competition(H, width):
    """h(H) as the explicit double sum, excluding only the (k = k', dt = 0) term."""
    N, K, T = H.shape
    t = np.arange(T)
    z = competition_kernel(t[:, None] - t[None, :], width)
    total = 0.0
    for n in range(N):
        for k in range(K):
            for k2 in range(K):
                zz = z.copy()
                if k == k2:
                    np.fill_diagonal(zz, 0.0)
                total += H[n, k] @ zz @ H[n, k2]
    return total


def pen_term(E, path, end, lengths):
    """The pen-space data term written out: every sample's pen path residual
    (the running sum of ``E`` over its own ``lengths[n]`` steps) and end point."""
    total = 0.0
    for n in range(E.shape[0]):
        for d in range(E.shape[1]):
            pen = np.cumsum(E[n, d])
            total += path * np.sum(pen[: lengths[n]] ** 2) + end * pen[-1] ** 2
    return 0.5 * total


def objective(
    V, H, W, alpha, lam, width, path=0.0, end=0.0, lengths=None, cut_at=None
):  # fmt: skip
    """F of the method for raw (unnormalised) primitives W.

    ``path`` and ``end`` weigh the pen path's and the end point's residual
    (:func:`pen_term`; ``lengths`` None: every sample's whole length).
    ``cut_at`` ``(N,)`` leaves out each sample's residual from that step on
    (``boundary="cut"``: a sample ends there); None keeps all of it.
    """
    W_hat = W / np.sqrt((W**2).sum(axis=(1, 2)))[:, None, None]
    E = V - reconstruct(H, W_hat)
    if cut_at is not None:
        for n, stop in enumerate(cut_at):
            E[n, :, stop:] = 0.0
    if lengths is None:
        lengths = np.full(V.shape[0], V.shape[2])
    return (
        0.5 * np.sum(E**2)
        + pen_term(E, path, end, lengths)
        + alpha * H.sum()
        + lam * competition(H, width)
    )


def codes_step(
    V, H, H_prev, beta, W, step, gradient, alpha, lam, width, support,
    path=0.0, end=0.0, lengths=None,
):  # fmt: skip
    """One projected-gradient step per sample from ``Y = H + beta (H - H_prev)``.

    ``gradient(Y)`` is dF/dH at ``Y``; ``step`` is each sample's first trial step,
    halved until the sufficient-decrease condition holds (40 times at most).
    Returns the new codes and, per sample, the accepted step (or None) and
    whether the result was worse than ``H`` (then ``H`` is kept).
    """
    H_new, accepted, worse = H.copy(), [], []
    Y = H + beta[:, None, None] * (H - H_prev)
    G = gradient(Y)
    for n in range(H.shape[0]):

        def f(codes, n=n):
            length = None if lengths is None else lengths[n : n + 1]
            return objective(
                V[n : n + 1], codes[None], W, alpha, lam, width, path, end, length
            )

        eta = step[n]
        for _ in range(41):
            trial = np.maximum(Y[n] - eta * G[n], 0) * support[n]
            delta = trial - Y[n]
            model = f(Y[n]) + np.sum(G[n] * delta) + np.sum(delta**2) / (2 * eta)
            if f(trial) <= model + 1e-12 * abs(f(Y[n])):
                break
            eta /= 2
        else:
            accepted.append(None)
            worse.append(False)
            continue
        accepted.append(eta)
        worse.append(f(trial) > f(H[n]))
        if not worse[-1]:
            H_new[n] = trial
    return H_new, accepted, worse


def samples_major(Hk):
    """``(K, N, T)`` codes back in the public ``(N, K, T)`` layout."""
    return np.ascontiguousarray(Hk.transpose(1, 0, 2))


def correlate_primitives(E, W):
    """``G[k, n, t] = sum_d sum_l W[k, d, l] E[n, d, t + l]``, ``E`` 0 past ``T``.

    The gradient of ``1/2 ||E||^2`` with respect to the codes ``(K, N, T)`` when
    ``E = R - V``, at every entry.
    """
    N, D, T = E.shape
    L = W.shape[2]
    padded = np.concatenate([E, np.zeros((N, D, L - 1), E.dtype)], axis=2)
    windows = np.lib.stride_tricks.sliding_window_view(padded, L, axis=2)[:, :, :T]
    return np.einsum("kdl,ndtl->knt", W.astype(E.dtype, copy=False), windows)


def penalty_gradient(Hk, width, alpha, competition):
    """``alpha + competition * dh/dH`` at every entry of codes ``Hk`` ``(K, N, T)``."""
    K, N, T = Hk.shape
    smoothed = np.zeros((N, T))
    if competition > 0:
        for n in range(N):
            smooth(Hk[:, n].sum(axis=0), width, smoothed[n])
    return alpha + 2 * competition * (smoothed[None] - Hk)


def state_codes(state):
    """The codes of a solver state as a dense ``(K, N, T)`` array."""
    return codes_major(dense_codes(state.events, state.n_components, state.E.shape[2]))


def codes_gradient(state, W, terms, V=None):
    """``dF/dH`` ``(K, N, T)`` of a solver state, at every entry.

    The compiled step computes it only where it can matter; this dense form is
    checked against finite differences. ``V`` gives a pen-path term the
    samples' lengths.
    """
    E = state.E
    if terms.pen_space:
        E = effective_residual(E, terms.data_term(E if V is None else V))
    return correlate_primitives(E, W) + penalty_gradient(
        state_codes(state), *model_weights(terms)
    )


def model_weights(terms):
    """``(width, alpha, competition)`` of the model's penalties in ``terms``.

    Penalties left out (as debiasing leaves them) count as weight 0.
    """
    width, alpha, competition = 1.0, 0.0, 0.0
    for penalty in terms.penalties:
        if isinstance(penalty, L1):
            alpha = penalty.alpha
        elif isinstance(penalty, Competition):
            width, competition = penalty.width, penalty.weight
        else:
            raise TypeError(f"No brute-force form of {penalty!r}.")
    return width, alpha, competition
