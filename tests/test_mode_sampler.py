"""Tests of WritingModeSampler and the writing-mode kernels."""

import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.pipeline import make_pipeline

from shiftnmf import ActivityAligner, CopiesWarning, WritingModeSampler
from shiftnmf.datasets import make_activation_timing
from shiftnmf.generation import _writing_modes as writing_modes


def _two_modes(n=20, n_timesteps=40):
    """Half the class writes its stroke with primitive 0 at step 10, half with
    primitive 1 at step 25; everyone has primitive 2 at step 30."""
    rng = np.random.RandomState(0)
    H = np.zeros((n, 3, n_timesteps))
    half = n // 2
    H[np.arange(half), 0, 10 + rng.randint(-1, 2, half)] = 1.0
    H[np.arange(half, n), 1, 25 + rng.randint(-1, 2, n - half)] = 2.0
    H[:, 2, 30] = rng.uniform(1.0, 3.0, n)
    return H, np.zeros(n, dtype=int)


def test_event_slots_by_hand():
    H = np.zeros((4, 2, 30))
    H[:, 0, 5] = 1.0
    H[:2, 0, 20] = [1.0, 4.0]
    H[np.arange(4), 1, [9, 10, 11, 10]] = [1.0, 2.0, 3.0, 4.0]
    slots, pattern, values = writing_modes.event_slots(H, 7, sigma=1.0)
    assert_array_equal(slots.mode, 7)
    assert_array_equal(slots.component, [0, 0, 1])
    assert_allclose(slots.presence, [1.0, 0.5, 1.0])
    assert_allclose(slots.time_mean, [5.0, 20.0, 10.0])
    assert_allclose(slots.time_std, [0.0, 0.0, np.std([9, 10, 11, 10])])
    assert_allclose(slots.log_amplitude_mean, [0.0, np.log(2.0), np.log(24) / 4])
    assert_array_equal(pattern, [[1, 1, 1], [1, 1, 1], [1, 0, 1], [1, 0, 1]])
    assert_allclose(values[..., 0], [[5, 20, 9], [5, 20, 10], [5, 0, 11], [5, 0, 10]])
    assert_allclose(
        values[..., 1], np.log([[1, 1, 1], [1, 4, 2], [1, 1, 3], [1, 1, 4]])
    )


@pytest.mark.parametrize("gap", [15, 16])
def test_a_flat_minimum_between_two_strokes_splits_them(gap):
    # Events of one primitive an odd number of steps apart leave two equal
    # steps at the bottom of the smoothed count: still two slots.
    H = np.zeros((6, 1, 40))
    H[:, 0, 5] = 1.0
    H[:, 0, 5 + gap] = 2.0
    slots, pattern, _ = writing_modes.event_slots(H, 0, sigma=2.0)
    assert_allclose(slots.time_mean, [5.0, 5.0 + gap])
    assert_array_equal(pattern, True)


def test_modes_keep_alternative_strokes_apart():
    H, y = _two_modes()
    sampler = WritingModeSampler(n_modes=2, random_state=0).fit(H, y)
    assert len(sampler.mode_class_) == 2
    assert_allclose(sampler.mode_weight_, [0.5, 0.5])
    codes, _ = sampler.sample(200)
    first, second = codes[:, 0].any(axis=-1), codes[:, 1].any(axis=-1)
    # Exactly one of the alternatives, both used; the shared stroke always.
    assert_array_equal(first ^ second, True)
    assert 0.35 < first.mean() < 0.65
    assert codes[:, 2].any(axis=-1).all()


def test_times_and_amplitudes_come_from_the_slots():
    H, y = _two_modes()
    independent = dict(event_model="independent", amplitude_scale=0.0)
    one_mode = WritingModeSampler(
        n_modes=1, time_scale=0.0, random_state=0, **independent
    )
    codes, _ = one_mode.fit(H, y).sample(50)
    # time_scale=0: every event at its slot's mean time, with its slot's
    # geometric-mean amplitude.
    assert_array_equal(np.flatnonzero(codes[:, 2].any(axis=0)), [30])
    assert_allclose(codes[:, 2, 30], np.exp(np.log(H[:, 2, 30]).mean()))
    jittered = WritingModeSampler(time_scale=0.5, random_state=0, **independent)
    jittered = jittered.fit(H, y).sample(200)[0]
    times = np.nonzero(jittered[:, 0])[1]
    assert set(times) <= {8, 9, 10, 11, 12}
    assert len(set(times)) >= 3


def test_sampled_events_sit_at_the_planted_events():
    planted = make_activation_timing(
        n_per_class=40,
        start_jitter=0.0,
        speed_jitter=0.0,
        event_noise=0.7,
        random_state=0,
    )
    sampler = WritingModeSampler(random_state=0).fit(planted.data, planted.target)
    codes, labels = sampler.sample(90, y=np.repeat(["a", "b", "c"], 30))
    class_index = np.searchsorted(sampler.classes_, labels)
    event_step = np.floor(8.0 + planted.event_times[class_index] + 0.5)
    sample, component, time = np.nonzero(codes)
    assert np.mean(np.abs(time - event_step[sample, component]) <= 2) > 0.95
    # One event per primitive, as in every training sample.
    assert_array_equal(np.count_nonzero(codes, axis=-1), 1)


def test_small_modes_are_merged():
    H, y = _two_modes(n=20)
    H[0, 1, 5] = 5.0  # one odd sample
    sampler = WritingModeSampler(n_modes=10, min_mode_size=5, random_state=0)
    sampler.fit(H, y)
    assert np.bincount(sampler.mode_labels_).min() >= 5
    assert len(sampler.mode_class_) <= 4


def test_same_random_state_same_samples():
    H, y = _two_modes()
    sampler = WritingModeSampler(random_state=0).fit(H, y)
    first, second = sampler.sample(5, random_state=3), sampler.sample(5, random_state=3)
    assert_array_equal(first[0], second[0])
    assert not np.array_equal(first[0], sampler.sample(5, random_state=4)[0])
    assert_array_equal(sampler.sample(5)[0], sampler.sample(5, random_state=0)[0])


def test_inputs_are_not_mutated():
    H, y = _two_modes()
    H_before, y_before = H.copy(), y.copy()
    sampler = WritingModeSampler(random_state=0).fit(H, y)
    labels = np.zeros(4, dtype=int)
    sampler.sample(4, y=labels)
    assert_array_equal(H, H_before)
    assert_array_equal(y, y_before)
    assert_array_equal(labels, 0)


@pytest.mark.parametrize(
    "H, y, message",
    [
        (np.ones((2, 1, 5, 1)), [0, 1], "ndim=4"),
        (-np.ones((2, 1, 5)), [0, 1], "Negative values"),
        (np.ones((2, 1, 5)), None, "requires y to be passed"),
        (np.stack([np.ones((1, 5)), np.zeros((1, 5))]), [0, 1], r"\[1\] have no ev"),
    ],
)
def test_fit_rejects_bad_input(H, y, message):
    with pytest.raises(ValueError, match=message):
        WritingModeSampler().fit(H, y)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"n_samples": 0}, "at least one sample"),
        ({"n_samples": 2, "y": "z"}, r"Unknown class label\(s\) \['z'\]"),
        ({"n_samples": 2, "y": [0, 0, 0]}, "one label per sample"),
    ],
)
def test_sample_rejects_bad_arguments(kwargs, message):
    H, y = _two_modes()
    sampler = WritingModeSampler(random_state=0).fit(H, y)
    with pytest.raises(ValueError, match=message):
        sampler.sample(**kwargs)


def test_pipeline_fits_and_samples():
    data = make_activation_timing(n_per_class=20, random_state=3)
    pipe = make_pipeline(ActivityAligner(), WritingModeSampler(random_state=0))
    pipe.fit(data.data, data.target)
    codes, labels = pipe[-1].sample(3, y="a")
    assert_array_equal(pipe[:-1].inverse_transform(codes), codes)
    assert codes.shape == (3, 4, 80)
    assert_array_equal(labels, "a")


def test_former_spelling_centres_warns_and_is_centers():
    H, y = _two_modes()
    sampler = WritingModeSampler(n_modes=2, random_state=0).fit(H, y)
    with pytest.warns(FutureWarning, match="renamed centers_"):
        assert_array_equal(sampler.centres_, sampler.centers_)


def _cut_recordings(n=30, n_timesteps=60, held=True):
    """Recordings cut while the movement goes on: an event on the first step
    and one on the last step at which the class has events (``held``), or
    on them in half the samples only, with a jittered stroke between."""
    rng = np.random.RandomState(0)
    H = np.zeros((n, 3, n_timesteps))
    edged = np.arange(n) if held else np.arange(0, n, 2)
    H[edged, 0, 0] = rng.uniform(1.0, 2.0, len(edged))
    H[edged, 2, 44] = rng.uniform(1.0, 2.0, len(edged))
    H[np.arange(n), 1, 20 + rng.randint(-4, 5, n)] = rng.uniform(1.0, 3.0, n)
    return H, np.zeros(n, dtype=int)


def test_edges_held_by_the_recordings_stay_held():
    H, y = _cut_recordings()
    # The joint model shifts a sample's events together, the edge's too.
    sampler = WritingModeSampler(random_state=0).fit(H, y)
    assert_array_equal(sampler.window_, [[0, 44]])
    assert_array_equal(sampler.window_held_, [[True, True]])
    codes, _ = sampler.sample(200, y=0, random_state=1)
    # Every drawn sample starts and ends where the recordings do.
    assert codes[:, :, 0].any(axis=1).all()
    assert codes[:, :, 44].any(axis=1).all()
    assert not codes[:, :, 45:].any()
    # The stroke between keeps its spread of times.
    stroke = codes[:, 1].argmax(axis=1)
    assert 1.0 < stroke.std() < 5.0


def test_edges_that_half_the_recordings_hold_are_not_held():
    H, y = _cut_recordings(held=False)
    sampler = WritingModeSampler(random_state=0).fit(H, y)
    assert_array_equal(sampler.window_held_, [[False, False]])


def test_hold_edges_moves_the_nearest_step_onto_an_empty_edge():
    codes = np.zeros((3, 2, 10))
    codes[0, :, 2] = [1.0, 0.5]  # starts late: both events move to step 1
    codes[0, 0, 7] = 2.0
    codes[1, 0, [1, 3]] = [1.0, 1.0]  # starts on the edge: unchanged
    codes[1, 1, 6] = 1.0  # ends early: moves to step 8
    codes[2, 0, 4] = 1.0  # its class holds no edge: unchanged
    before = codes.copy()
    window = np.array([[1, 8], [1, 8], [1, 8]])
    held = np.array([[True, False], [True, True], [False, False]])
    writing_modes.hold_edges(codes, window, held)
    expected = before.copy()
    expected[0, :, 1], expected[0, :, 2] = [1.0, 0.5], 0.0
    expected[1, 1, 8], expected[1, 1, 6] = 1.0, 0.0
    assert_array_equal(codes, expected)


def test_a_model_that_would_draw_copies_warns(own_patterns):
    H, y = own_patterns
    with pytest.warns(CopiesWarning, match="no deviation for any class") as caught:
        sampler = WritingModeSampler(
            slot_width=0.5, pattern_shrinkage=0, random_state=0
        ).fit(H, y)
    assert caught[0].filename == __file__
    drawn, _ = sampler.sample(10, y=0, random_state=0)
    assert all(any(np.array_equal(d, h) for h in H[y == 0]) for d in drawn)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        WritingModeSampler(random_state=0).fit(H, y)
        WritingModeSampler(
            slot_width=0.5, pattern_shrinkage=0.25, deviations="leave_one_out"
        ).fit(H, y)


def test_a_class_without_deviations_borrows_the_others_spreads(own_patterns):
    H, y = own_patterns
    # Class 2: one pattern, held by three samples at other amplitudes.
    shared = np.repeat(H[:1], 3, axis=0) * np.array([0.8, 1.0, 1.25])[:, None, None]
    H, y = np.concatenate([H, shared]), np.concatenate([y, [2, 2, 2]])
    params = {"slot_width": 0.5, "pattern_shrinkage": 0, "random_state": 0}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sampler = WritingModeSampler(**params).fit(H, y)
    alone = WritingModeSampler(**params).fit(H[y == 2], y[y == 2])
    assert alone.residual_std_[0, 1] > 0
    for c in (0, 1):
        assert_allclose(sampler.residual_std_[c], alone.residual_std_[0])
        assert_allclose(
            sampler.latent_factor_[c] @ sampler.latent_factor_[c].T,
            alone.latent_factor_[0] @ alone.latent_factor_[0].T,
            atol=1e-12,
        )
    drawn, _ = sampler.sample(10, y=0, random_state=0)
    assert not any(any(np.array_equal(d, h) for h in H[y == 0]) for d in drawn)
