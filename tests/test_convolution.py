import numpy as np
import pytest

from shiftnmf.primitives import _convolution
from shiftnmf.primitives._convolution import (
    codes_major,
    convolve,
    correlate_codes,
    dense_codes,
    find_events,
    reconstruct,
    take_events,
)

from ._reference import correlate_primitives, samples_major
from ._reference import reconstruct as reference_reconstruct


@pytest.fixture
def problem():
    rng = np.random.default_rng(0)
    H = np.abs(rng.standard_normal((3, 4, 23)))
    W = rng.standard_normal((4, 2, 7))
    E = rng.standard_normal((3, 2, 23))
    return H, W, E


def test_reconstruct_matches_direct_convolution(problem):
    H, W, _ = problem
    H[:, :, ::3] = 0  # events and gaps, boundaries included
    np.testing.assert_allclose(
        reconstruct(H, W), reference_reconstruct(H, W), atol=1e-12
    )


def test_correlations_are_adjoints_of_the_convolution(problem):
    # <E, conv(H, W)> = <corr_W(E), H> = <corr_H(E), W>: both correlations are
    # the exact adjoints (gradients) of eq. 2, boundaries included.
    H, W, E = problem
    lhs = np.sum(E * reference_reconstruct(H, W))
    corr_h = samples_major(correlate_primitives(E, W))
    Hk = codes_major(H)
    corr_w = correlate_codes(find_events(Hk), E, W.shape[0], W.shape[2])
    assert corr_h.shape == H.shape and corr_w.shape == W.shape
    np.testing.assert_allclose(np.sum(corr_h * H), lhs, rtol=1e-12)
    np.testing.assert_allclose(np.sum(corr_w * W), lhs, rtol=1e-12)


def test_blocks_cover_many_samples(monkeypatch):
    # The solver's code steps give the same codes one sample per block.
    from shiftnmf.primitives import _solver

    rng = np.random.default_rng(1)
    W = _solver.unit_normalize(rng.standard_normal((3, 2, 6)))
    V = rng.standard_normal((9, 2, 30))
    terms = _solver.Terms.build(30, 6, 0.3, 0.1, 12, None)
    monkeypatch.setattr(_convolution, "_BLOCK_BYTES", 1)
    one_per_block, _ = _solver.encode(V, W, terms, max_iter=50, tol=0)
    monkeypatch.setattr(_convolution, "_BLOCK_BYTES", 2**30)
    one_block, _ = _solver.encode(V, W, terms, max_iter=50, tol=0)
    assert one_block.max() > 0
    np.testing.assert_allclose(one_block, one_per_block, rtol=1e-12, atol=1e-14)


def test_dense_codes_reconstruct_like_sparse_ones():
    # Every entry non-zero, events at the series' last steps included.
    rng = np.random.default_rng(2)
    H = np.abs(rng.standard_normal((4, 3, 30))) + 0.1
    W = rng.standard_normal((3, 2, 6))
    np.testing.assert_allclose(reconstruct(H, W), reference_reconstruct(H, W))


def test_events_are_the_non_zero_codes():
    Hk = np.zeros((2, 3, 5))
    Hk[1, 2, 4], Hk[0, 1, 0] = 2.0, 0.5
    events = find_events(Hk)
    samples = _convolution.event_samples(events)
    assert [events.k.tolist(), samples.tolist(), events.t.tolist()] == [
        [0, 1],
        [1, 2],
        [0, 4],
    ]
    np.testing.assert_array_equal(events.value, [0.5, 2.0])


def test_zero_codes_reconstruct_zero(problem):
    H, W, E = problem
    assert not reconstruct(np.zeros_like(H), W).any()
    zero = codes_major(np.zeros_like(H))
    assert not correlate_codes(find_events(zero), E, 4, 7).any()


def test_float32_stays_float32(problem):
    H, W, E = problem
    H32, W32, E32 = (a.astype(np.float32) for a in (H, W, E))
    assert reconstruct(H32, W32).dtype == np.float32
    assert correlate_primitives(E32, W32).dtype == np.float32
    Hk = codes_major(H32)
    assert correlate_codes(find_events(Hk), E32, 4, 7).dtype == np.float32
    assert convolve(find_events(Hk), W, 3, 23).dtype == np.float32


def test_events_of_some_samples():
    rng = np.random.default_rng(5)
    Hk = np.abs(rng.standard_normal((3, 6, 20))) * (rng.random((3, 6, 20)) < 0.2)
    samples = np.array([4, 0, 5, 2])
    taken = take_events(find_events(Hk), samples)
    expected = find_events(np.ascontiguousarray(Hk[:, samples]))
    for got, want in zip(taken, expected, strict=True):
        np.testing.assert_array_equal(got, want)


def test_dense_codes_invert_find_events():
    rng = np.random.default_rng(6)
    Hk = np.abs(rng.standard_normal((3, 5, 17))) * (rng.random((3, 5, 17)) < 0.3)
    np.testing.assert_array_equal(
        dense_codes(find_events(Hk), 3, 17), samples_major(Hk)
    )


def test_the_primitives_gradient_does_not_depend_on_threads():
    rng = np.random.default_rng(3)
    # Enough events for the threads to share the parts of the samples.
    H = rng.random((300, 5, 120)) * (rng.random((300, 5, 120)) < 0.5)
    E = rng.standard_normal((300, 2, 120))
    events = find_events(codes_major(H))
    assert events.k.size > 2**16
    one = correlate_codes(events, E, 5, 9, n_jobs=1)
    for n_jobs in (2, 3, -1):
        np.testing.assert_array_equal(correlate_codes(events, E, 5, 9, n_jobs), one)
    # The sum over the parts is the gradient: sum_n,t H[n,k,t] E[n,d,t+l].
    expected = np.zeros_like(one)
    for lag in range(9):
        expected[:, :, lag] = np.einsum(
            "nkt,ndt->kd", H[:, :, : 120 - lag], E[:, :, lag:]
        )
    np.testing.assert_allclose(one, expected, rtol=1e-10)
