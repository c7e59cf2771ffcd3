"""Tests of IntegrateFireSampler and the integrate-and-fire kernels."""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.pipeline import make_pipeline

from shiftnmf import ActivityAligner, IntegrateFireSampler, WritingModeSampler
from shiftnmf.datasets import make_activation_timing
from shiftnmf.generation import _integrate_fire as integrate_fire


@pytest.fixture(scope="module")
def planted():
    """Codes as if already aligned: class timing, ±1 step noise, no jitter."""
    return make_activation_timing(
        n_per_class=40,
        start_jitter=0.0,
        speed_jitter=0.0,
        event_noise=0.7,
        random_state=0,
    )


@pytest.fixture(scope="module")
def sampler(planted):
    return IntegrateFireSampler(random_state=0).fit(planted.data, planted.target)


def _distance_to_planted(planted, sampler, codes, labels):
    """Per spike: steps to the planted event of its class and primitive."""
    class_index = np.searchsorted(sampler.classes_, labels)
    event_step = np.floor(8.0 + planted.event_times[class_index] + 0.5)
    sample, component, time = np.nonzero(codes)
    return np.abs(time - event_step[sample, component])


@pytest.mark.parametrize("label", ["a", "b", "c"])
def test_sampled_spikes_sit_at_the_planted_events(planted, sampler, label):
    codes, labels = sampler.sample(60, y=label)
    assert_array_equal(labels, label)
    distance = _distance_to_planted(planted, sampler, codes, labels)
    near = (distance <= 2).mean()
    counts = np.count_nonzero(codes, axis=-1).mean()
    assert near >= 0.8, f"{near:.1%} of spikes within 2 steps"
    # Every training sample has exactly one event per primitive.
    assert 0.8 <= counts <= 1.2, counts


def test_amplitudes_follow_the_training_events(planted, sampler):
    codes, labels = sampler.sample(30, y="b")
    amplitudes = np.where(codes > 0, codes, np.nan)
    per_primitive = np.nanmean(amplitudes, axis=(0, 2))
    assert_allclose(per_primitive, planted.amplitudes[1], rtol=0.1)


def test_a_high_threshold_std_fires_spurious_spikes(planted):
    spurious = {}
    for std in (0.1, 0.3):
        # The whole-class intensity has a background of low intensity around
        # each event, where per-step threshold draws fire spuriously once the
        # (here short) refractory time has passed.
        model = IntegrateFireSampler(
            threshold_std=std, refractory=2, n_neighbors=None, random_state=0
        )
        codes, labels = model.fit(planted.data, planted.target).sample(60)
        distance = _distance_to_planted(planted, model, codes, labels)
        spurious[std] = (distance > 3).sum() / 60
    assert spurious[0.1] < 0.1, spurious
    assert spurious[0.3] > 5 * max(spurious[0.1], 0.01), spurious


def test_fitted_attributes(planted, sampler):
    assert_array_equal(sampler.classes_, ["a", "b", "c"])
    assert_allclose(sampler.class_prior_, 1 / 3)
    for name in ("intensity_", "scaling_", "smoothed_scaling_"):
        assert getattr(sampler, name).shape == (3, 4, 80)
    assert_allclose(sampler.intensity_.sum(-1), 1.0)
    assert sampler.n_features_in_ == 4
    # Smoothed amplitudes exist wherever a spike might fall, raw ones only on events.
    used = sampler.intensity_ > 0
    assert np.all(sampler.scaling_[~used] == 0)
    assert np.all(sampler.smoothed_scaling_ > 0)


def test_same_random_state_same_samples(planted, sampler):
    first = sampler.sample(5, random_state=3)
    second = sampler.sample(5, random_state=3)
    other = sampler.sample(5, random_state=4)
    assert_array_equal(first[0], second[0])
    assert_array_equal(first[1], second[1])
    assert not np.array_equal(first[0], other[0])
    # Without a seed for the call, the estimator's own random_state is used.
    assert_array_equal(sampler.sample(5)[0], sampler.sample(5, random_state=0)[0])


def test_simulate_exposes_every_stage(planted, sampler):
    result = sampler.simulate(4, y=["a", "b", "b", "c"], random_state=1)
    codes, labels = sampler.sample(4, y=["a", "b", "b", "c"], random_state=1)
    assert_array_equal(result.codes, codes)
    assert_array_equal(result.labels, labels)
    for name in ("threshold", "potential", "spikes"):
        assert result[name].shape == codes.shape
    assert np.all(result.potential[result.spikes] > result.threshold[result.spikes])
    assert_array_equal(codes > 0, result.spikes)
    # Each drive is the intensity of the neighbourhood (3 samples, the anchor
    # among them) of a training sample of the requested class.
    assert sampler.n_neighbors == 3
    assert_array_equal(planted.target[result.anchors], labels)
    assert_allclose(result.drive.sum(axis=-1), 1.0)  # one event per primitive
    assert_allclose(result.drive * 3, np.round(result.drive * 3))
    anchor_events = planted.data[result.anchors] > 0
    assert np.all(result.drive[anchor_events] >= 1 / 3 - 1e-12)


def test_whole_class_intensity_drives_every_sample_alike(planted):
    sampler = IntegrateFireSampler(n_neighbors=None, random_state=0)
    result = sampler.fit(planted.data, planted.target).simulate(3, y=["a", "c", "c"])
    assert result.anchors is None
    assert_array_equal(result.drive, sampler.intensity_[[0, 2, 2]])
    # A neighbourhood larger than the class is the whole class.
    large = IntegrateFireSampler(n_neighbors=1000, random_state=0)
    result = large.fit(planted.data, planted.target).simulate(3, y=["a", "c", "c"])
    assert_allclose(result.drive, sampler.intensity_[[0, 2, 2]])


def test_neighborhoods_keep_alternative_events_apart():
    # Half of the class writes its stroke with primitive 0, half with primitive
    # 1, at the same time: either event, never both.
    H = np.zeros((20, 2, 30))
    H[:10, 0, 10] = 1.0
    H[10:, 1, 10] = 1.0
    y = np.zeros(20, dtype=int)
    both, neither = {}, {}
    for n_neighbors in (5, None):
        sampler = IntegrateFireSampler(
            threshold_mean=0.3, n_neighbors=n_neighbors, random_state=0
        )
        codes, _ = sampler.fit(H, y).sample(200)
        fired = codes.any(axis=-1)
        both[n_neighbors] = fired.all(axis=1).mean()
        neither[n_neighbors] = (~fired.any(axis=1)).mean()
    assert both[5] == 0 and neither[5] == 0, (both, neither)
    # The class-wide intensity drives both neurons with half the samples' events.
    assert both[None] > 0.5, both


def test_classes_are_drawn_by_training_frequency():
    H = np.zeros((40, 1, 10))
    H[:, 0, 5] = 1.0
    y = np.array([0] * 30 + [1] * 10)
    sampler = IntegrateFireSampler(random_state=0).fit(H, y)
    _, labels = sampler.sample(2000)
    assert (labels == 0).mean() == pytest.approx(0.75, abs=0.03)


def test_inputs_are_not_mutated(planted):
    H, y = planted.data.copy(), planted.target.copy()
    labels = ["a", "b"]
    IntegrateFireSampler(random_state=0).fit(H, y).sample(2, y=labels)
    assert_array_equal(H, planted.data)
    assert_array_equal(y, planted.target)
    assert labels == ["a", "b"]


def test_two_dimensional_codes_are_one_component():
    H = np.zeros((3, 12))
    H[:, 4] = 2.0
    codes, _ = IntegrateFireSampler(random_state=0).fit(H, [1, 1, 1]).sample(2)
    assert codes.shape == (2, 1, 12)
    assert_array_equal(np.nonzero(codes)[2], [4, 4])


@pytest.mark.parametrize(
    "H, y, message",
    [
        (np.full((2, 1, 5), np.nan), [0, 1], "NaN"),
        (-np.ones((2, 1, 5)), [0, 1], "Negative values"),
        (np.ones((2, 1, 5, 1)), [0, 1], "ndim=4"),
        (np.ones((2, 1, 5)), None, "requires y to be passed"),
    ],
)
def test_fit_rejects_bad_input(H, y, message):
    with pytest.raises(ValueError, match=message):
        IntegrateFireSampler().fit(H, y)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"n_samples": 0}, "at least one sample"),
        ({"n_samples": 2.5}, "positive integer"),
        ({"n_samples": 2, "y": "z"}, r"Unknown class label\(s\) \['z'\]"),
        ({"n_samples": 2, "y": [0, 1]}, "Unknown class label"),
        ({"n_samples": 2, "y": ["a", "b", "c"]}, "one label per sample"),
    ],
)
def test_sample_rejects_bad_arguments(sampler, kwargs, message):
    with pytest.raises(ValueError, match=message):
        sampler.sample(**kwargs)


def test_pipeline_fits_and_samples():
    data = make_activation_timing(n_per_class=20, random_state=3)
    pipe = make_pipeline(ActivityAligner(), IntegrateFireSampler(random_state=0)).fit(
        data.data, data.target
    )
    codes, labels = pipe[-1].sample(3, y="a")
    assert_array_equal(pipe[:-1].inverse_transform(codes), codes)
    assert codes.shape == (3, 4, 80)


def _run(drive, threshold, leak, refractory):
    drive = np.asarray(drive, dtype=float)[None, None, :]
    potential, spikes = integrate_fire.integrate_and_fire(
        drive, np.full(drive.shape, threshold), leak=leak, refractory=refractory
    )
    return potential[0, 0], spikes[0, 0]


def test_eq10_all_three_cases_by_hand():
    # nu = 0.5, theta = 0.5, delta = 3, constant drive 0.3.
    potential, spikes = _run([0.3] * 8, 0.5, leak=0.5, refractory=3)
    # Case 1 (no spike yet): 0.3, 0.3 + 0.5 * 0.3 = 0.45, 0.3 + 0.225 = 0.525 > 0.5.
    # Case 2 (t - t' = 1): 0.3 - 0.5 * 0.525 = 0.0375.
    # Case 3 (1 < t - t' = 2 < 3): 0.
    # Case 1 again from t - t' = 3: 0.5 * 0 + 0.3, then 0.45, 0.525 > 0.5.
    assert_allclose(potential, [0.3, 0.45, 0.525, 0.0375, 0.0, 0.3, 0.45, 0.525])
    assert_array_equal(spikes, [0, 0, 1, 0, 0, 0, 0, 1])


def test_eq10_refractory_2_holds_no_step():
    potential, spikes = _run([0.3] * 5, 0.5, leak=0.5, refractory=2)
    # After the spike at 2: 0.0375 (case 2), then case 1: 0.5 * 0.0375 + 0.3.
    assert_allclose(potential, [0.3, 0.45, 0.525, 0.0375, 0.31875])
    assert_array_equal(spikes, [0, 0, 1, 0, 0])


def test_eq10_can_fire_the_step_after_a_spike():
    # u_1 = 1.2 - 0.5 * 1.0 = 0.7 > 0.5: case 2 fires at t' + 1; then
    # u_2 = 0.1 - 0.5 * 0.7 < 0, steps 3-5 (t - t' = 2, 3, 4 < delta = 5) are
    # held at 0, and step 6 integrates again from 0.
    potential, spikes = _run([1.0, 1.2, 0.1, 1.0, 1.0, 1.0, 1.0], 0.5, 0.5, 5)
    assert_allclose(potential, [1.0, 0.7, 0.1 - 0.35, 0.0, 0.0, 0.0, 1.0])
    assert_array_equal(spikes, [1, 1, 0, 0, 0, 0, 1])


def test_eq10_held_steps_never_fire_even_on_negative_thresholds():
    potential, spikes = _run([1.0, 0.0, 0.0, 0.0], -1.0, leak=0.5, refractory=4)
    # Step 1 is case 2 (-0.5 <= 0, no spike), 2-3 are held.
    assert_allclose(potential, [1.0, -0.5, 0.0, 0.0])
    assert_array_equal(spikes, [1, 0, 0, 0])


@pytest.mark.parametrize("sharing", ["shared", "per_neuron"])
def test_threshold_sharing(planted, sharing):
    sampler = IntegrateFireSampler(
        n_neighbors=None, threshold_sharing=sharing, random_state=0
    ).fit(planted.data, planted.target)
    result = sampler.simulate(5, y="a")
    threshold = result.threshold
    assert threshold.shape == result.drive.shape
    same = np.all(threshold == threshold[:, :1], axis=1)
    assert same.all() if sharing == "shared" else not same.any()
    # One draw per step either way: different samples, different thresholds.
    assert not np.array_equal(threshold[0], threshold[1])


def test_a_shared_threshold_fires_neurons_with_equal_drive_together():
    H = np.zeros((10, 2, 40))
    H[:, :, 10] = 1.0
    H[:5, :, 11] = 1.0
    fired_apart = {}
    for sharing in ("shared", "per_neuron"):
        sampler = IntegrateFireSampler(
            n_neighbors=None,
            threshold_sharing=sharing,
            threshold_mean=0.7,
            threshold_std=0.2,
            random_state=0,
        ).fit(H, [0] * 10)
        spikes = sampler.simulate(200).spikes
        fired_apart[sharing] = np.mean(np.any(spikes[:, 0] != spikes[:, 1], axis=-1))
    assert fired_apart["shared"] == 0.0
    assert fired_apart["per_neuron"] > 0.1


def test_neurons_at_rest_never_fire():
    drive = np.zeros((2, 3, 20))
    potential, spikes = integrate_fire.integrate_and_fire(
        drive, np.full(drive.shape, -1.0), leak=0.2, refractory=1
    )
    assert not spikes.any()
    assert_array_equal(potential, 0.0)


def test_smoothed_amplitudes_reach_nearby_steps():
    scaling = np.zeros((1, 2, 20))
    counts = np.zeros((1, 2, 20))
    scaling[0, 0, [5, 6]] = [1.0, 4.0]
    counts[0, 0, [5, 6]] = [3.0, 1.0]
    amplitudes = integrate_fire.smoothed_amplitudes(scaling, counts, 1.0)
    # Next to the events: their count-weighted mean leans towards step 5.
    assert 1.0 < amplitudes[0, 0, 4] < 1.75 < amplitudes[0, 0, 7] < 4.0
    # Out of reach: the mean amplitude of all the events, (3 * 1 + 4) / 4.
    assert amplitudes[0, 0, 19] == pytest.approx(1.75)
    # A primitive without events gets 0.
    assert_array_equal(amplitudes[0, 1], 0.0)
    raw = integrate_fire.smoothed_amplitudes(scaling, counts, 0.0)
    assert_array_equal(raw[0, 0, [5, 6]], [1.0, 4.0])
    assert raw[0, 0, 4] == pytest.approx(1.75)


@pytest.mark.parametrize("sampler", [IntegrateFireSampler, WritingModeSampler])
def test_generated_codes_keep_the_training_dtype(sampler):
    data = make_activation_timing(random_state=0)
    for dtype in (np.float32, np.float64):
        fitted = sampler(random_state=0).fit(data.data.astype(dtype), data.target)
        codes, _ = fitted.sample(3, y=data.target[0])
        assert codes.dtype == dtype
        assert codes.max() > 0
