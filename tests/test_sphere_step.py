"""The primitives' Armijo step on the unit sphere (_solver.sphere_step)."""

import numpy as np

from shiftnmf._unit_norm import unit_normalize
from shiftnmf.primitives._solver import (
    _ARMIJO,
    _GROW,
    _MAX_BACKTRACKS,
    sphere_step,
    tangent,
)

rng = np.random.default_rng(0)
TARGET = unit_normalize(rng.standard_normal((3, 2, 5)))


def distance(W):
    """``1/2 ||W - TARGET||^2`` and its gradient; least at ``W = TARGET``."""
    return 0.5 * float(np.sum((W - TARGET) ** 2)), W - TARGET


def test_an_accepted_step_lowers_the_objective_by_the_armijo_rule():
    W = unit_normalize(rng.standard_normal(TARGET.shape))
    f, gradient = distance(W)
    G = tangent(gradient, W)
    step = sphere_step(W, G, 0.5, f, distance)
    assert step.W is not None
    np.testing.assert_allclose(np.sum(step.W**2, axis=(1, 2)), 1.0)
    assert step.f == distance(step.W)[0]
    np.testing.assert_array_equal(step.extra, distance(step.W)[1])
    assert step.f <= f - _ARMIJO * 0.5 * np.sum(G * G)
    assert step.mu == 0.5 * _GROW  # the first trial was accepted: mu grows


def test_too_long_a_step_is_halved_until_it_is_accepted():
    W = unit_normalize(rng.standard_normal(TARGET.shape))
    f, gradient = distance(W)
    G = tangent(gradient, W)

    def near(W1):
        """The distance, for trials close to ``W`` only (a trust region)."""
        return distance(W1) if np.abs(W1 - W).max() < 1e-3 else (np.inf, None)

    step = sphere_step(W, G, 1.0, f, near)
    assert step.W is not None and step.f < f
    # Halved a whole number of times, and not grown after a rejection.
    halvings = np.log2(1.0 / step.mu)
    assert halvings >= 1 and halvings % 1 == 0


def test_no_step_where_the_gradient_is_zero_or_nothing_is_lower():
    W = TARGET.copy()
    assert sphere_step(W, np.zeros_like(W), 0.3, 0.0, distance).W is None
    G = tangent(rng.standard_normal(W.shape), W)
    calls = []

    def never_lower(W1):
        calls.append(1)
        return np.inf, None

    step = sphere_step(W, G, 1.0, 0.0, never_lower)
    assert step.W is None and len(calls) == _MAX_BACKTRACKS + 1
    assert step.mu == 0.5 ** (_MAX_BACKTRACKS + 1)


def test_a_slack_accepts_a_step_that_only_rounding_would_reject():
    W = unit_normalize(rng.standard_normal(TARGET.shape))
    G = tangent(rng.standard_normal(W.shape), W)

    def flat(W1):
        return 1.0, None

    assert sphere_step(W, G, 1.0, 1.0, flat).W is None
    assert sphere_step(W, G, 1.0, 1.0, flat, slack=1e-3).W is not None


def test_float32_primitives_stay_float32():
    W = unit_normalize(rng.standard_normal(TARGET.shape)).astype(np.float32)
    f, gradient = distance(W)
    step = sphere_step(W, tangent(gradient, W).astype(np.float32), 0.5, f, distance)
    assert step.W.dtype == np.float32
