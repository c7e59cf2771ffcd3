import numpy as np
import pytest

from shiftnmf.primitives._competition import kernel_reach, smooth, triangular_kernel
from shiftnmf.primitives._convolution import codes_major
from shiftnmf.primitives._penalties import L1, Competition, combine, values

from ._reference import competition as reference_competition
from ._reference import competition_kernel, penalty_gradient, samples_major


def _penalty_and_gradient(H, width):
    """Penalty per sample and gradient ``(N, K, T)`` of codes ``H`` ``(N, K, T)``."""
    Hk = codes_major(H)  # the solver's layout
    gradient = penalty_gradient(Hk, width, 0.0, 1.0)
    return values(Hk, combine([Competition(1.0, width)])), samples_major(gradient)


def test_triangular_kernel_shape():
    z = triangular_kernel(4)
    np.testing.assert_allclose(z, [0.25, 0.5, 0.75, 1.0, 0.75, 0.5, 0.25])
    assert kernel_reach(1) == 0


@pytest.mark.parametrize("width", [1, 2.5, 8, 64])
def test_kernel_is_equation_8(width):
    # Activations compete up to ceil(w) - 1 steps apart: at w = 2L, 2L - 1.
    m = kernel_reach(width)
    np.testing.assert_allclose(
        triangular_kernel(width), competition_kernel(np.arange(-m, m + 1), width)
    )
    assert competition_kernel(m + 1, width) == 0
    assert competition_kernel(m, width) > 0 or m == 0


def test_default_kernel_at_half_a_primitive():
    # The value the paper's kernel takes at L / 2 for L = 32, w = 2L.
    z = triangular_kernel(64)
    assert kernel_reach(64) == 63
    assert z[kernel_reach(64) + 16] == pytest.approx(0.75)


@pytest.mark.parametrize("width", [2, 5, 8, 64])
def test_penalty_matches_explicit_double_sum(width):
    rng = np.random.default_rng(1)
    H = np.abs(rng.standard_normal((2, 3, 20)))
    value, _ = _penalty_and_gradient(H, width)
    assert value.shape == (2,)
    np.testing.assert_allclose(value.sum(), reference_competition(H, width), rtol=1e-10)


def test_single_isolated_spike_has_no_penalty():
    H = np.zeros((1, 3, 30))
    H[0, 1, 10] = 2.0
    value, _ = _penalty_and_gradient(H, 16)
    assert abs(value[0]) < 1e-12


def test_gradient_matches_finite_differences():
    rng = np.random.default_rng(2)
    H = np.abs(rng.standard_normal((2, 3, 15)))
    width = 10
    _, grad = _penalty_and_gradient(H, width)
    eps = 1e-6
    for idx in [(0, 0, 0), (1, 2, 7), (0, 1, 14), (1, 0, 3)]:
        Hp, Hm = H.copy(), H.copy()
        Hp[idx] += eps
        Hm[idx] -= eps
        numeric = (
            reference_competition(Hp, width) - reference_competition(Hm, width)
        ) / (2 * eps)
        np.testing.assert_allclose(grad[idx], numeric, rtol=1e-6)


@pytest.mark.parametrize("width", [1, 2, 5, 9, 64, 80.5])
def test_smoothing_is_the_full_convolution_cut_to_the_series(width):
    rng = np.random.default_rng(3)
    total = np.abs(rng.standard_normal(25)) * (rng.random(25) < 0.4)
    z = triangular_kernel(width)
    out = np.empty(25)
    smooth(total, width, out)
    m = kernel_reach(width)
    np.testing.assert_allclose(out, np.convolve(total, z)[m : m + 25], atol=1e-13)


def test_l1_term_and_its_gradient():
    rng = np.random.default_rng(4)
    H = np.abs(rng.standard_normal((2, 3, 12)))
    Hk = codes_major(H)
    np.testing.assert_allclose(
        values(Hk, combine([L1(0.7), Competition(0.0, 6.0)])), 0.7 * H.sum(axis=(1, 2))
    )
    np.testing.assert_allclose(penalty_gradient(Hk, 6, 0.7, 0.0), 0.7)
