import numpy as np
import pytest

from shiftnmf import _convolution
from shiftnmf._convolution import (
    codes_major,
    convolve,
    correlate_atoms,
    correlate_codes,
    find_events,
    reconstruct,
    samples_major,
)

from ._reference import reconstruct as reference_reconstruct


@pytest.fixture
def problem():
    rng = np.random.default_rng(0)
    H = np.abs(rng.standard_normal((3, 4, 23)))
    W = rng.standard_normal((4, 2, 7))
    E = rng.standard_normal((3, 2, 23))
    return H, W, E


@pytest.fixture(params=["dense", "events"])
def kernels(request, monkeypatch):
    """Run a test with the dense products, then with the event-wise kernels."""
    density = 0.0 if request.param == "dense" else 1.0
    monkeypatch.setattr(_convolution, "_SPARSE_DENSITY", density)
    return request.param


def test_reconstruct_matches_direct_convolution(problem, kernels):
    H, W, _ = problem
    H[:, :, ::3] = 0  # events and gaps, boundaries included
    np.testing.assert_allclose(
        reconstruct(H, W), reference_reconstruct(H, W), atol=1e-12
    )


def test_correlations_are_adjoints_of_the_convolution(problem, kernels):
    # <E, conv(H, W)> = <corr_W(E), H> = <corr_H(E), W>: both correlations are
    # the exact adjoints (gradients) of eq. 2, boundaries included.
    H, W, E = problem
    lhs = np.sum(E * reference_reconstruct(H, W))
    corr_h = samples_major(correlate_atoms(E, W))
    Hk = codes_major(H)
    corr_w = correlate_codes(Hk, E, W.shape[2], find_events(Hk))
    assert corr_h.shape == H.shape and corr_w.shape == W.shape
    np.testing.assert_allclose(np.sum(corr_h * H), lhs, rtol=1e-12)
    np.testing.assert_allclose(np.sum(corr_w * W), lhs, rtol=1e-12)


def test_blocks_cover_many_samples(monkeypatch):
    # The dense products on one sample per block give the same as the events.
    rng = np.random.default_rng(1)
    H = np.abs(rng.standard_normal((9, 3, 30)))
    H *= rng.random(H.shape) < 0.3
    W = rng.standard_normal((3, 2, 6))
    E = rng.standard_normal((9, 2, 30))
    Hk = codes_major(H)
    events = find_events(Hk)  # the default threshold: events at this density
    expected = (convolve(Hk, W, events), correlate_codes(Hk, E, 6, events))
    monkeypatch.setattr(_convolution, "_BLOCK_BYTES", 1)
    np.testing.assert_allclose(convolve(Hk, W, None), expected[0], atol=1e-12)
    np.testing.assert_allclose(correlate_codes(Hk, E, 6, None), expected[1], atol=1e-12)
    np.testing.assert_allclose(reconstruct(H, W), reference_reconstruct(H, W))
    one_per_block = samples_major(correlate_atoms(E, W))
    monkeypatch.setattr(_convolution, "_BLOCK_BYTES", 2**30)
    np.testing.assert_allclose(samples_major(correlate_atoms(E, W)), one_per_block)


def test_events_are_the_non_zero_codes(monkeypatch):
    monkeypatch.setattr(_convolution, "_SPARSE_DENSITY", 0.5)
    Hk = np.zeros((2, 3, 5))
    Hk[1, 2, 4], Hk[0, 1, 0] = 2.0, 0.5
    events = find_events(Hk)
    assert [events.k.tolist(), events.n.tolist(), events.t.tolist()] == [
        [0, 1],
        [1, 2],
        [0, 4],
    ]
    np.testing.assert_array_equal(events.value, [0.5, 2.0])
    assert find_events(np.ones((2, 3, 5))) is None  # dense


def test_zero_codes_reconstruct_zero(problem, kernels):
    H, W, E = problem
    assert not reconstruct(np.zeros_like(H), W).any()
    zero = codes_major(np.zeros_like(H))
    assert not correlate_codes(zero, E, 7, find_events(zero)).any()


def test_float32_stays_float32(problem, kernels):
    H, W, E = problem
    H32, W32, E32 = (a.astype(np.float32) for a in (H, W, E))
    assert reconstruct(H32, W32).dtype == np.float32
    assert correlate_atoms(E32, W32).dtype == np.float32
    Hk = codes_major(H32)
    assert correlate_codes(Hk, E32, 7, find_events(Hk)).dtype == np.float32
    assert convolve(Hk, W, find_events(Hk)).dtype == np.float32
