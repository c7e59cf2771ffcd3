"""The compiled refit of given events' amplitudes (debiasing with the plain data
term), against scipy's non-negative least squares on the events' columns."""

import numpy as np
from scipy.optimize import nnls

from shiftnmf.primitives._solver import exact_amplitudes


def columns(W, k, t, T):
    """The events' primitives, shifted and cut off at ``T``: ``(D * T, m)``."""
    K, D, L = W.shape
    out = np.zeros((len(k), D, T + L))
    for i in range(len(k)):
        out[i, :, t[i] : t[i] + L] = W[k[i]]
    return out[:, :, :T].reshape(len(k), D * T).T


def random_problem(seed, n_samples=6, T=60):
    rng = np.random.RandomState(seed)
    W = rng.normal(size=(3, 2, 8))
    W /= np.linalg.norm(W, axis=(1, 2), keepdims=True)
    V = rng.normal(size=(n_samples, 2, T))
    H = np.zeros((n_samples, 3, T))
    for n in range(n_samples):
        # Events anywhere, near the end too, where the columns are cut off.
        H[n, rng.randint(3, size=12), rng.randint(T, size=12)] = 1.0
    return V, W, H


def test_amplitudes_equal_scipy_s_nnls():
    for seed in range(5):
        V, W, H = random_problem(seed)
        refit = exact_amplitudes(V, W, H)
        for n in range(len(V)):
            k, t = np.nonzero(H[n])
            expected = nnls(columns(W, k, t, V.shape[2]), V[n].reshape(-1))[0]
            np.testing.assert_allclose(refit[n, k, t], expected, atol=1e-10)
            assert np.all(refit[n][H[n] == 0] == 0)  # the events stay where they are


def test_dependent_columns_are_solved_as_scipy_does():
    V, W, H = random_problem(0, n_samples=2)
    W[1] = W[0]  # two primitives alike: their columns at one step are one
    H[:, :2, 10] = 1.0
    refit = exact_amplitudes(V, W, H)
    for n in range(len(V)):
        k, t = np.nonzero(H[n])
        A = columns(W, k, t, V.shape[2])
        expected = nnls(A, V[n].reshape(-1))[0]
        residual = np.sum((A @ refit[n, k, t] - V[n].reshape(-1)) ** 2)
        best = np.sum((A @ expected - V[n].reshape(-1)) ** 2)
        assert residual <= best * (1 + 1e-9)
        assert np.all(refit[n] >= 0)


def test_float32_data_gives_float32_amplitudes():
    V, W, H = random_problem(1)
    refit = exact_amplitudes(V.astype(np.float32), W.astype(np.float32), H)
    assert refit.dtype == np.float32
    np.testing.assert_allclose(refit, exact_amplitudes(V, W, H), rtol=1e-4, atol=1e-5)
