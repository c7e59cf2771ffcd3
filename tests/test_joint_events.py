"""Tests of the joint model of a letter's events (WritingModeSampler's default)."""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from shiftnmf import WritingModeSampler
from shiftnmf.generation import _joint_events as joint_events

INDEPENDENT = dict(event_model="independent", time_scale=1.0, amplitude_scale=1.0)


def _planted(shift_std=0.0, stretch_std=0.0, size_std=0.0, n=200, seed=0):
    """One class, one way of writing: primitives 0, 1, 2 at steps 20, 30, 40
    (amplitudes 1, 2, 3), every letter shifted, stretched about step 30 and
    scaled by its own planted amounts."""
    rng = np.random.RandomState(seed)
    shift = rng.normal(0.0, shift_std, n)
    stretch = rng.normal(0.0, stretch_std, n)
    size = np.exp(rng.normal(0.0, size_std, n))
    H = np.zeros((n, 3, 60))
    for k, (base, amplitude) in enumerate(
        zip((20, 30, 40), (1.0, 2.0, 3.0), strict=True)
    ):
        step = np.round(base + shift + stretch * (base - 30)).astype(int)
        H[np.arange(n), k, step] = amplitude * size
    return H, np.zeros(n, dtype=int)


def _events(codes):
    """Time and amplitude of the single event of every primitive of every code."""
    assert_array_equal(np.count_nonzero(codes, axis=-1), 1)
    time = codes.argmax(axis=-1).astype(float)
    return time, codes.max(axis=-1)


def _fit_sample(H, y, n=600, **params):
    sampler = WritingModeSampler(n_modes=1, slot_width=6.0, random_state=0, **params)
    sampler.fit(H, y)
    assert len(sampler.slots_.mode) == 3  # one slot per primitive
    return _events(sampler.sample(n, random_state=1)[0])


def test_joint_model_recovers_a_planted_shared_shift():
    H, y = _planted(shift_std=3.0)
    time, _ = _fit_sample(H, y)
    assert np.corrcoef(time[:, 0], time[:, 2])[0, 1] > 0.9
    assert_allclose(time[:, 0].std(), 3.0, rtol=0.2)
    # Drawn slot by slot, the shared shift is lost.
    time, _ = _fit_sample(H, y, **INDEPENDENT)
    assert abs(np.corrcoef(time[:, 0], time[:, 2])[0, 1]) < 0.15


def test_joint_model_recovers_a_planted_stretch():
    H, y = _planted(stretch_std=0.15)
    time, _ = _fit_sample(H, y)
    # A stretch about the middle stroke moves the first and last ones apart.
    assert np.corrcoef(time[:, 0], time[:, 2])[0, 1] < -0.8
    assert time[:, 1].std() < 0.6
    time, _ = _fit_sample(H, y, **INDEPENDENT)
    assert abs(np.corrcoef(time[:, 0], time[:, 2])[0, 1]) < 0.15


def test_joint_model_recovers_a_planted_letter_size():
    H, y = _planted(size_std=0.3)
    time, amplitude = _fit_sample(H, y, amplitude_scale=1.0)
    log_amplitude = np.log(amplitude)
    assert np.corrcoef(log_amplitude[:, 0], log_amplitude[:, 2])[0, 1] > 0.95
    assert_allclose(log_amplitude.std(axis=0), 0.3, rtol=0.2)
    # The default draws half the learnt spread.
    _, amplitude = _fit_sample(H, y)
    assert_allclose(np.log(amplitude).std(axis=0), 0.15, rtol=0.2)
    # The strokes keep their proportions 1 : 2 : 3.
    assert_allclose(amplitude[:, 1] / amplitude[:, 0], 2.0, rtol=1e-6)
    _, amplitude = _fit_sample(H, y, **INDEPENDENT)
    log_amplitude = np.log(amplitude)
    assert abs(np.corrcoef(log_amplitude[:, 0], log_amplitude[:, 2])[0, 1]) < 0.15


def test_amplitudes_follow_the_pattern():
    """A stroke written whole (amplitude 4) or split in two (2 + 1): the first
    part keeps the amplitude of the pattern it is drawn with."""
    H = np.zeros((20, 2, 40))
    H[:10, 0, 10], H[:10, 1, 20] = 2.0, 1.0
    H[10:, 0, 10] = 4.0
    y = np.zeros(20, dtype=int)
    sampler = WritingModeSampler(
        n_modes=1, amplitude_scale=0.0, pattern_shrinkage=1.0, random_state=0
    )
    codes, _ = sampler.fit(H, y).sample(200, random_state=0)
    split = codes[:, 1].any(axis=-1)
    assert 0.3 < split.mean() < 0.7
    first = codes[:, 0, 10]
    # Shrunk by one pseudo-letter towards the geometric mean sqrt(8).
    assert_allclose(first[split], np.exp((10 * np.log(2) + np.log(8) / 2) / 11))
    assert_allclose(first[~split], np.exp((10 * np.log(4) + np.log(8) / 2) / 11))
    # With the spread drawn, the split and the whole stroke stay apart.
    codes, _ = sampler.set_params(amplitude_scale=1.0).sample(200, random_state=0)
    split = codes[:, 1].any(axis=-1)
    assert codes[split, 0, 10].max() < codes[~split, 0, 10].min()
    independent = WritingModeSampler(
        n_modes=1, event_model="independent", amplitude_scale=0.0, random_state=0
    ).fit(H, y)
    codes, _ = independent.sample(200, random_state=0)
    assert_allclose(codes[:, 0, 10], np.sqrt(8.0))


def test_pattern_centers_by_hand():
    values = np.array(
        [[[1.0, 0.0], [5.0, 1.0]], [[3.0, 2.0], [7.0, 3.0]], [[8.0, 4.0], [0, 0]]]
    )
    pattern = np.array([[1, 1], [1, 1], [1, 0]], dtype=bool)
    unshrunk = joint_events.pattern_centers(values, pattern, 0.0)
    assert_allclose(unshrunk, [[[2, 1], [6, 2]], [[2, 1], [6, 2]], [[8, 4], [0, 0]]])
    # One pseudo-sample at the slot means over every sample having the slot:
    # (1 + 3 + 8) / 3 = 4 and (0 + 2 + 4) / 3 = 2 on the first slot.
    shrunk = joint_events.pattern_centers(values, pattern, 1.0)
    assert_allclose(shrunk[2, 0], [(8 + 4) / 2, (4 + 2) / 2])
    assert_allclose(shrunk[0, 0], [(4 + 4) / 3, (2 + 2) / 3])


def test_left_out_centers_by_hand():
    values = np.array(
        [[[1.0, 0.0], [5.0, 1.0]], [[3.0, 2.0], [7.0, 3.0]], [[8.0, 4.0], [0, 0]]]
    )
    pattern = np.array([[1, 1], [1, 1], [1, 0]], dtype=bool)
    # Unshrunk, a member's centre is the mean of the others with its pattern;
    # member 2 is alone with its pattern.
    centers, defined = joint_events.left_out_centers(values, pattern, 0.0)
    assert_array_equal(defined, [[1, 1], [1, 1], [0, 0]])
    assert_allclose(centers[0], values[1])
    assert_allclose(centers[1], values[0])
    # Shrunk by one pseudo-sample at the others' slot mean: for member 0 on
    # slot 0, (3 + (3 + 8) / 2) / 2 and (2 + (2 + 4) / 2) / 2.
    centers, defined = joint_events.left_out_centers(values, pattern, 1.0)
    assert_array_equal(defined, pattern)
    assert_allclose(centers[0], [[4.25, 2.5], [7.0, 3.0]])
    assert_allclose(centers[2, 0], [(1 + 3) / 2, (0 + 2) / 2])
    # A slot only one member has tells nothing of its spread.
    alone = np.array([[1, 1], [1, 0], [1, 0]], dtype=bool)
    _, defined = joint_events.left_out_centers(values, alone, 1.0)
    assert_array_equal(defined, [[1, 0], [1, 0], [1, 0]])


def _unique_patterns(n=100, time_std=2.0, seed=0):
    """Primitives 0, 1, 2 at steps 20, 30, 40, each with its own time noise,
    and every letter one more event of a primitive no other letter uses: every
    letter's slot pattern is its own."""
    rng = np.random.RandomState(seed)
    H = np.zeros((n, 3 + n, 60))
    for k, base in enumerate((20, 30, 40)):
        step = np.round(base + rng.normal(0.0, time_std, n)).astype(int)
        H[np.arange(n), k, step] = 1.0
    H[np.arange(n), 3 + np.arange(n), 50] = 1.0
    return H, np.zeros(n, dtype=int)


@pytest.mark.parametrize("shrinkage", [1.0, 2.0])
def test_left_out_deviations_have_the_spread_of_new_letters(shrinkage):
    """Patterns of one letter each. Left out, a letter's deviations on the
    three shared slots are those of a new letter, independent with the
    planted spread 2: the shift (their mean) varies by 4 / 3 and the one
    direction that shift and stretch leave (1 degree of freedom) keeps 2.
    About centers that hold the letter they shrink by ``s / (1 + s)``, and
    the extra slot, its own, counts as a deviation of 0."""
    H, y = _unique_patterns()
    params = dict(
        n_modes=1, slot_width=6.0, pattern_shrinkage=shrinkage, random_state=0
    )
    left_out = WritingModeSampler(deviations="leave_one_out", **params).fit(H, y)
    factor = left_out.latent_factor_[0]
    assert_allclose((factor @ factor.T)[0, 0], 4.0 / 3.0, rtol=0.3)
    assert_allclose(left_out.residual_std_[0, 0], 2.0, rtol=0.2)
    in_sample = WritingModeSampler(**params).fit(H, y)
    assert in_sample.residual_std_[0, 0] < 0.8 * left_out.residual_std_[0, 0]
    spread = [
        sampler.sample(2000, random_state=1)[0][:, :3].argmax(axis=-1).std(axis=0)
        for sampler in (left_out, in_sample)
    ]
    assert np.all(spread[0] > 1.2 * spread[1])


def test_letter_latents_recover_shift_stretch_and_size():
    slot_time = np.array([10.0, 20.0, 30.0, 10.0, 30.0])
    sample = np.array([0, 0, 0, 1, 1])
    residual = np.column_stack(
        [
            [1.0 - 0.5, 1.0, 1.0 + 0.5, 2.0, 2.0],
            [0.3, 0.3, 0.3, -0.1, 0.1],
        ]
    )
    latents, leftover, n_entries = joint_events.letter_latents(
        residual, slot_time, sample, 2
    )
    # Sample 1 has two slots only: no stretch is fitted to it.
    assert_allclose(latents, [[1.0, 0.05, 0.3], [2.0, 0.0, 0.0]])
    assert_allclose(leftover[:, 0], 0.0, atol=1e-12)
    assert_allclose(leftover[:, 1], [0, 0, 0, -0.1, 0.1], atol=1e-12)
    assert_array_equal(n_entries, [3, 2])


@pytest.mark.parametrize(
    "params, message",
    [
        ({"event_model": "gaussian"}, "'event_model' parameter"),
        ({"pattern_shrinkage": -1.0}, "'pattern_shrinkage' parameter"),
        ({"deviations": "pooled"}, "'deviations' parameter"),
    ],
)
def test_bad_parameters_raise(params, message):
    H, y = _planted(shift_std=1.0, n=20)
    with pytest.raises(ValueError, match=message):
        WritingModeSampler(**params).fit(H, y)


def test_joint_samples_are_deterministic_per_random_state():
    H, y = _planted(shift_std=2.0, size_std=0.2, n=40)
    sampler = WritingModeSampler(random_state=0).fit(H, y)
    first = sampler.sample(20, random_state=5)[0]
    assert_array_equal(first, sampler.sample(20, random_state=5)[0])
    assert not np.array_equal(first, sampler.sample(20, random_state=6)[0])
