"""Tests of make_rhythmic_motion: shapes, seeding, bad input, planted rhythm."""

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_rhythmic_motion
from shiftnmf.metrics import match_primitives
from shiftnmf.primitives._convolution import reconstruct


def test_shapes_and_fields():
    d = make_rhythmic_motion(
        n_per_class=3, n_classes=4, n_components=5, n_channels=3, random_state=0
    )
    assert d.data.shape == (12, 3, 120)
    assert d.components.shape == (5, 3, 16)
    assert d.activations.shape == (12, 5, 120)
    assert d.target.tolist() == [0] * 3 + [1] * 3 + [2] * 3 + [3] * 3
    assert d.periods.shape == d.starts.shape == (12,)
    assert d.class_primitives.shape == d.class_phases.shape == (4, 5)
    np.testing.assert_allclose(np.linalg.norm(d.components.reshape(5, -1), axis=1), 1)
    # Every primitive is used: 4 classes x 2 primitives cover all 5.
    assert d.class_primitives.any(axis=0).all()
    assert (d.class_primitives.sum(axis=1) == 2).all()
    # Unused primitives have no phase and never fire in that class.
    assert np.isnan(d.class_phases[~d.class_primitives]).all()
    fired = d.activations.sum(axis=2) > 0
    np.testing.assert_array_equal(fired, d.class_primitives[d.target])


def test_data_is_the_planted_model_plus_noise():
    d = make_rhythmic_motion(n_per_class=5, noise=0.05, random_state=1)
    residual = d.data - reconstruct(d.activations, d.components)
    assert abs(residual.std() - 0.05) < 0.005
    assert abs(residual.mean()) < 0.005


def test_same_seed_same_data_other_seed_other_data():
    a = make_rhythmic_motion(n_per_class=3, random_state=7)
    b = make_rhythmic_motion(n_per_class=3, random_state=np.random.RandomState(7))
    c = make_rhythmic_motion(n_per_class=3, random_state=8)
    np.testing.assert_array_equal(a.data, b.data)
    np.testing.assert_array_equal(a.activations, b.activations)
    assert not np.allclose(a.data, c.data)


def test_planted_timing_is_periodic_with_the_class_rhythm():
    d = make_rhythmic_motion(n_per_class=10, period_jitter=0.05, random_state=2)
    # Class periods spread over the range, one per class.
    np.testing.assert_allclose(np.sort(d.class_periods), [32.0, 40.0, 48.0])
    for n, c in enumerate(d.target):
        assert abs(d.periods[n] / d.class_periods[c] - 1) < 0.25
        onsets = {}
        for k in np.flatnonzero(d.class_primitives[c]):
            times = np.flatnonzero(d.activations[n, k])
            # It first fires within one period and then in every cycle that
            # fits (the last onset is at n_timesteps - atom_length = 104).
            assert times[0] < d.periods[n] + 1
            assert times[-1] + d.periods[n] > 104 - 1
            # Successive events of a primitive are one sample period apart
            # (to the rounding of each onset to a step).
            np.testing.assert_allclose(np.diff(times), d.periods[n], atol=1.0)
            onsets[k] = times[0]
        # Each primitive's phase within the cycle is its class's.
        for k, t in onsets.items():
            phase = ((t - d.starts[n]) / d.periods[n]) % 1.0
            expected = d.class_phases[c, k]
            assert min(abs(phase - expected), 1 - abs(phase - expected)) < 1.5 / 32


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="primitives_per_class=5 exceeds"):
        make_rhythmic_motion(n_components=4, primitives_per_class=5)
    with pytest.raises(ValueError, match="period_range"):
        make_rhythmic_motion(period_range=(10.0, 40.0), atom_length=16)
    with pytest.raises(ValueError, match="period_range"):
        make_rhythmic_motion(period_range=(40.0, 32.0))
    with pytest.raises(ValueError, match="period_range"):
        make_rhythmic_motion(period_range=(32.0,))
    with pytest.raises(ValueError, match="n_timesteps=100 is too short"):
        make_rhythmic_motion(n_timesteps=100)
    with pytest.raises(ValueError, match="n_per_class"):
        make_rhythmic_motion(n_per_class=0)
    with pytest.raises(ValueError, match="period_jitter"):
        make_rhythmic_motion(period_jitter=-0.1)


UNFOUND = pytest.mark.xfail(
    strict=True, reason="a local optimum: one primitive stays unfound (0.14)"
)


@pytest.mark.parametrize(
    "seed", [pytest.param(s, marks=UNFOUND) if s == 8 else s for s in range(10)]
)
def test_planted_rhythmic_primitives_are_recovered(seed):
    # What a user would pick: the true K and L, the default penalties, and
    # restarts against poor local optima (the estimator's own advice). With
    # n_init=3, or 10 samples per class, 2 to 3 of these 10 data sets leave a
    # primitive unfound (similarity 0.1 to 0.3); with the default kernel one
    # does even with n_init=5 to 10 (the method's kernel finds all four there).
    d = make_rhythmic_motion(random_state=seed)
    model = ShiftSemiNMF(n_components=4, atom_length=16, n_init=5, random_state=0)
    model.fit(d.data)
    _, _, similarity = match_primitives(d.components, model.components_)
    assert similarity.min() >= 0.9, similarity
