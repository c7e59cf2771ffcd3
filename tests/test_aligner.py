"""Tests of ActivityAligner and its alignment kernels."""

import re
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.exceptions import ConvergenceWarning

from shiftnmf import ActivityAligner, _class_statistics
from shiftnmf.datasets import make_activation_timing
from shiftnmf.metrics import intensity_peak, intensity_spread
from shiftnmf.timing import _warping as alignment


def within_class_correlation(values, planted, class_index):
    """Mean over classes of the Pearson correlation of ``values`` and ``planted``."""
    return float(
        np.mean(
            [
                np.corrcoef(values[class_index == c], planted[class_index == c])[0, 1]
                for c in np.unique(class_index)
            ]
        )
    )


@pytest.fixture(scope="module")
def jittered():
    return make_activation_timing(event_noise=0.5, random_state=0)


@pytest.fixture(scope="module")
def fitted(jittered):
    return ActivityAligner().fit(jittered.data, jittered.target)


def _planted_centroid(data):
    """Planted time of each sample's event centroid."""
    return 8.0 + data.delay + data.duration * data.event_times[data.class_index].mean(1)


def test_alignment_sharpens_intensity_and_recovers_jitter(jittered, fitted):
    peak = intensity_peak(fitted.intensity_), intensity_peak(fitted.aligned_intensity_)
    spread = (
        intensity_spread(fitted.intensity_),
        intensity_spread(fitted.aligned_intensity_),
    )
    index = jittered.class_index
    stretch_corr = within_class_correlation(
        fitted.stretches_, 1.0 / jittered.duration, index
    )
    offset_corr = within_class_correlation(
        fitted.offsets_, -_planted_centroid(jittered), index
    )
    delay_corr = within_class_correlation(fitted.offsets_, -jittered.delay, index)
    assert peak[1] > 3 * peak[0], peak
    assert spread[1] < 0.25 * spread[0], spread
    assert stretch_corr > 0.75, stretch_corr
    assert offset_corr > 0.95, offset_corr
    assert delay_corr > 0.75, delay_corr


def test_fitted_attributes(jittered, fitted):
    n_classes, n_components, n_timesteps = 3, 4, 80
    assert_array_equal(fitted.classes_, ["a", "b", "c"])
    for name in ("intensity_", "aligned_intensity_", "aligned_scaling_"):
        assert getattr(fitted, name).shape == (n_classes, n_components, n_timesteps)
    assert fitted.offsets_.shape == fitted.stretches_.shape == (len(jittered.target),)
    lo, hi = fitted.offset_bounds
    assert np.all((fitted.offsets_ >= lo) & (fitted.offsets_ <= hi))
    lo, hi = fitted.stretch_bounds
    assert np.all((fitted.stretches_ >= lo) & (fitted.stretches_ <= hi))
    assert 1 <= fitted.n_iter_ <= fitted.max_iter
    assert fitted.n_features_in_ == n_components
    # Every sample has one event per primitive: intensity sums to 1 over time.
    assert_allclose(fitted.intensity_.sum(-1), 1.0)


def test_aligned_matrices_are_those_of_the_fitted_warps(jittered, fitted):
    events = alignment.event_times(jittered.data)
    aligned = alignment.warp_codes(
        events, fitted.offsets_, fitted.stretches_, np.float64
    )
    intensity, scaling, _ = _class_statistics.class_event_statistics(
        aligned, jittered.class_index, 3
    )
    assert_allclose(fitted.aligned_intensity_, intensity)
    assert_allclose(fitted.aligned_scaling_, scaling)


def test_fit_transform_agrees_with_fit_then_transform(jittered):
    aligner = ActivityAligner()
    assert_array_equal(
        aligner.fit_transform(jittered.data, jittered.target),
        ActivityAligner()
        .fit(jittered.data, jittered.target)
        .transform(jittered.data, jittered.target),
    )


def test_transform_of_training_data_reproduces_fitted_warps(jittered, fitted):
    aligned = fitted.transform(jittered.data, jittered.target)
    intensity, _, _ = _class_statistics.class_event_statistics(
        aligned, jittered.class_index, 3
    )
    # The fit converged, so re-aligning moves at most a few events by a step.
    assert np.abs(intensity - fitted.aligned_intensity_).sum() < 0.1 * 3 * 4


def test_transform_moves_whole_spikes(jittered, fitted):
    H = jittered.data
    aligned = fitted.transform(H, jittered.target)
    assert aligned.shape == H.shape and aligned.dtype == H.dtype
    # Events sit between steps 3 and 60, far enough from the ends to stay inside.
    assert_allclose(aligned.sum(-1), H.sum(-1))
    values = np.sort(aligned[aligned > 0])
    assert np.isin(values, H[H > 0]).mean() > 0.99


def test_colliding_spikes_add_up_and_outside_ones_go_to_the_end():
    H = np.zeros((1, 1, 10))
    H[0, 0, [3, 4, 8]] = [1.0, 2.0, 4.0]
    events = alignment.event_times(H)
    # Around the centre 5, stretch 0.1 sends the events to 4.8, 4.9 and 5.3.
    squeezed = alignment.warp_codes(events, np.zeros(1), np.full(1, 0.1), float)
    assert_array_equal(squeezed[0, 0], [0, 0, 0, 0, 0, 7.0, 0, 0, 0, 0])
    # Shifted by 6 to 9, 10 and 14: the last two land on the end, nothing is lost.
    pushed = alignment.warp_codes(events, np.full(1, 6.0), np.ones(1), float)
    assert_array_equal(pushed[0, 0], [0, 0, 0, 0, 0, 0, 0, 0, 0, 7.0])
    pulled = alignment.warp_codes(events, np.full(1, -4.0), np.ones(1), float)
    assert_array_equal(pulled[0, 0], [3.0, 0, 0, 0, 4.0, 0, 0, 0, 0, 0])


def test_transform_without_labels_uses_best_class(jittered, fitted):
    with_labels = fitted.transform(jittered.data, jittered.target)
    without = fitted.transform(jittered.data)
    same = np.all(with_labels == without, axis=(1, 2))
    assert same.mean() > 0.9


def test_transform_is_sample_independent(jittered, fitted):
    order = np.random.default_rng(0).permutation(len(jittered.target))
    full = fitted.transform(jittered.data)
    assert_array_equal(fitted.transform(jittered.data[order]), full[order])
    assert_array_equal(fitted.transform(jittered.data[:7]), full[:7])


def test_transform_accepts_longer_codes(jittered, fitted):
    padded = np.concatenate([jittered.data[:6], np.zeros((6, 4, 15))], axis=2)
    aligned = fitted.transform(padded, jittered.target[:6])
    assert aligned.shape == (6, 4, 95)
    assert_array_equal(
        aligned[:, :, :80], fitted.transform(jittered.data[:6], jittered.target[:6])
    )
    assert_array_equal(aligned[:, :, 80:], 0.0)


def test_two_dimensional_input_keeps_its_layout():
    H = np.zeros((5, 20))
    for n, start in enumerate([4, 5, 6, 7, 8]):
        H[n, [start, start + 5]] = 1.0
    aligner = ActivityAligner(offset_bounds=(-3.0, 3.0))
    aligned = aligner.fit_transform(H, np.zeros(5))
    assert aligned.shape == H.shape
    assert_array_equal(np.nonzero(aligned)[1], [6, 11] * 5)
    assert aligner.inverse_transform(aligned).shape == H.shape


def test_inverse_transform_is_a_validated_copy(jittered, fitted):
    codes = fitted.transform(jittered.data[:4], jittered.target[:4])
    back = fitted.inverse_transform(codes)
    assert_array_equal(back, codes)
    assert not np.shares_memory(back, codes)
    with pytest.raises(ValueError, match="Negative values"):
        fitted.inverse_transform(-codes)


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_inputs_are_not_mutated(jittered):
    H, y = jittered.data.copy(), jittered.target.copy()
    aligner = ActivityAligner(max_iter=2).fit(H, y)
    aligner.transform(H)
    aligner.transform(H, y)
    aligner.inverse_transform(H)
    assert_array_equal(H, jittered.data)
    assert_array_equal(y, jittered.target)


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_fit_is_deterministic(jittered):
    first = ActivityAligner(max_iter=3).fit(jittered.data, jittered.target)
    second = ActivityAligner(max_iter=3).fit(jittered.data, jittered.target)
    assert_array_equal(first.offsets_, second.offsets_)
    assert_array_equal(first.aligned_intensity_, second.aligned_intensity_)


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_integer_labels_and_float32_codes(jittered):
    H = jittered.data.astype(np.float32)
    aligner = ActivityAligner(max_iter=3)
    aligned = aligner.fit_transform(H, jittered.class_index + 10)
    assert aligned.dtype == np.float32
    assert_array_equal(aligner.classes_, [10, 11, 12])


def test_convergence_warning_when_max_iter_is_hit(jittered):
    with pytest.warns(
        ConvergenceWarning, match="Maximum number of iterations 2"
    ) as caught:
        aligner = ActivityAligner(max_iter=2).fit(jittered.data, jittered.target)
    assert aligner.n_iter_ == 2
    # It says by how much the times still moved, against the tolerance.
    moved = re.search(r"moved by ([0-9.e+-]+) steps on average", str(caught[0].message))
    assert float(moved.group(1)) > 0.05
    assert "more than tol=0.05" in str(caught[0].message)
    # The warning points at the caller's line, not inside scikit-learn.
    assert caught[0].filename == __file__
    with pytest.warns(ConvergenceWarning) as caught:
        ActivityAligner(max_iter=2).fit_transform(jittered.data, jittered.target)
    assert caught[0].filename == __file__


def test_a_single_alignment_does_not_warn(jittered):
    """max_iter=1 is one alignment (the method's), not a fixed point cut short."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        aligner = ActivityAligner(max_iter=1).fit(jittered.data, jittered.target)
    assert aligner.n_iter_ == 1


def test_a_class_whose_warps_cycle_is_held_at_the_best_state_of_the_cycle():
    """Warps that return to an earlier iteration's repeat for ever: hold them."""
    events = alignment.event_times(np.zeros((4, 1, 6)))
    class_index = np.array([0, 0, 1, 1])
    cycles = alignment._Cycles(events, class_index, 2, 1.0, np.float64)
    scores = {}
    cycles._own_score = lambda state, rows: scores[float(state[0][rows][0])]
    # Class 0 visits 1, 2, 3 and is back at 2: its cycle is (2, 3), of which
    # 3 scores best. Class 1 settles on 5 at the second iteration.
    scores.update({1.0: 0.0, 2.0: 0.1, 3.0: 0.9, 5.0: 0.0, 6.0: 0.0})
    ones = np.ones(4)
    for offsets, expected in (
        ([1, 1, 6, 6], [1, 1, 6, 6]),
        ([2, 2, 5, 5], [2, 2, 5, 5]),
        ([3, 3, 5, 5], [3, 3, 5, 5]),
        ([2, 2, 5, 5], [3, 3, 5, 5]),
        ([1, 1, 6, 6], [3, 3, 5, 5]),
    ):
        held, stretches = cycles.hold(np.array(offsets, dtype=float), ones)
        assert_array_equal(held, expected)
        assert_array_equal(stretches, ones)
    assert set(cycles.held) == {0, 1}


def _periodic_event_trains(seed, n_samples=8, n_timesteps=60):
    """Two primitives firing in turn at a period of 12-20 steps, random phase."""
    rng = np.random.RandomState(seed)
    H = np.zeros((n_samples, 2, n_timesteps))
    for codes in H:
        period = rng.uniform(12, 20)
        phase = rng.uniform(0, period)
        for k in range(2):
            t = phase + k * period / 2
            while t < n_timesteps:
                codes[k, int(t)] = rng.uniform(0.5, 1.5)
                t += period * rng.uniform(0.9, 1.1)
    return H


@pytest.mark.parametrize("seed", [34, 76])
def test_periodic_codes_whose_alignment_cycles_converge(seed):
    """Here the alternation cycles: before, 1000 iterations never settled it."""
    H, y = _periodic_event_trains(seed), np.zeros(8, dtype=int)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConvergenceWarning)
        aligner = ActivityAligner(max_iter=100).fit(H, y)
    assert aligner.n_iter_ < 20
    # The matrices are those of the warps kept.
    aligned = alignment.warp_codes(
        alignment.event_times(H), aligner.offsets_, aligner.stretches_, H.dtype
    )
    intensity, _, _ = _class_statistics.class_event_statistics(aligned, y, 1)
    assert_array_equal(intensity, aligner.aligned_intensity_)


def test_fit_transform_can_return_the_codes_the_fit_aligned(jittered):
    aligner = ActivityAligner(max_iter=1, fit_transform_codes="fit")
    aligned = aligner.fit_transform(jittered.data, jittered.target)
    intensity, scaling, _ = _class_statistics.class_event_statistics(
        aligned, jittered.class_index, 3
    )
    assert_array_equal(intensity, aligner.aligned_intensity_)
    assert_array_equal(scaling, aligner.aligned_scaling_)
    # Realigned once more, the same codes no longer give those matrices.
    realigned = aligner.transform(jittered.data, jittered.target)
    assert not np.array_equal(realigned, aligned)


def test_already_aligned_data_converges_at_once():
    data = make_activation_timing(start_jitter=0.0, speed_jitter=0.0, random_state=2)
    aligner = ActivityAligner().fit(data.data, data.target)
    assert aligner.n_iter_ == 1
    assert_array_equal(aligner.offsets_, 0.0)
    assert_array_equal(aligner.aligned_intensity_, aligner.intensity_)


@pytest.mark.parametrize(
    "H, y, message",
    [
        (-np.ones((2, 1, 5)), [0, 1], "Negative values"),
        (np.full((2, 1, 5), np.nan), [0, 1], "NaN"),
        (np.ones((2, 1, 5)), None, "requires y to be passed"),
        (np.ones((2, 1, 5, 1)), [0, 1], "ndim=4"),
        (np.ones((2, 1, 5)), [0, 1, 2], "inconsistent numbers of samples"),
    ],
)
def test_fit_rejects_bad_input(H, y, message):
    with pytest.raises(ValueError, match=message):
        ActivityAligner().fit(H, y)


@pytest.mark.parametrize(
    "params, message",
    [
        ({"offset_bounds": (1.0, 5.0)}, "low <= 0 <= high"),
        ({"offset_bounds": (-1.0, 0.0, 1.0)}, "pair of numbers"),
        ({"stretch_bounds": (0.0, 1.5)}, "0 < low <= 1 <= high"),
        ({"stretch_bounds": (1.1, 1.5)}, "0 < low <= 1 <= high"),
        ({"grid_size": (0, 3)}, "pair of positive integers"),
    ],
)
def test_fit_rejects_bad_bounds(params, message):
    with pytest.raises(ValueError, match=message):
        ActivityAligner(**params).fit(np.ones((2, 1, 5)), [0, 1])


def test_transform_rejects_unknown_labels_and_wrong_components(fitted, jittered):
    with pytest.raises(ValueError, match=r"Unknown class label\(s\) \['z'\]"):
        fitted.transform(jittered.data[:2], ["a", "z"])
    with pytest.raises(ValueError, match="Unknown class label"):
        fitted.transform(jittered.data[:2], [1, 2])
    with pytest.raises(ValueError, match="features"):
        fitted.transform(jittered.data[:, :2])


def test_correlation_gradient_matches_finite_differences():
    rng = np.random.default_rng(0)
    templates = alignment.smooth_templates(rng.random((2, 3, 30)), 1.5)
    H = (rng.random((4, 3, 30)) < 0.1) * rng.random((4, 3, 30))
    events = alignment.event_times(H)
    template_index = np.array([0, 1, 1, 0])
    position = events.center + rng.uniform(-2, 2, 4)
    scale = events.spread * rng.uniform(0.9, 1.1, 4)
    _, gradient = alignment.correlation(
        events, templates, template_index, position, scale
    )
    eps = 1e-6
    for j, (dp, ds) in enumerate([(eps, 0.0), (0.0, eps)]):
        up, _ = alignment.correlation(
            events, templates, template_index, position + dp, scale + ds
        )
        down, _ = alignment.correlation(
            events, templates, template_index, position - dp, scale - ds
        )
        assert_allclose(gradient[:, j], (up - down) / (2 * eps), rtol=1e-5)


def test_optimizer_recovers_a_planted_warp():
    times = np.array([5.0, 12.0, 20.0, 31.0])
    template = np.zeros((1, 1, 40))
    template[0, 0, times.astype(int)] = 1.0
    # The sample is the template executed 1.1 times faster, 2 steps later.
    centre = times.mean()
    sample_times = centre + 2.0 + (times - centre) / 1.1
    H = np.zeros((1, 1, 40))
    H[0, 0, np.floor(sample_times + 0.5).astype(int)] = 1.0
    events = alignment.event_times(H)
    offsets, stretches, score = alignment.optimize_warps(
        events,
        alignment.smooth_templates(template, 1.0),
        np.zeros(1, dtype=int),
        offset_bounds=(-5.0, 5.0),
        stretch_bounds=(0.8, 1.25),
        grid_size=(5, 3),
        step_size=1.0,
        max_iter=100,
        tol=1e-3,
    )
    aligned = alignment.warp_codes(events, offsets, stretches, float)
    assert_array_equal(np.flatnonzero(aligned), times.astype(int))
    assert stretches[0] == pytest.approx(1.1, abs=0.05)


def test_grid_search_prefers_the_mildest_warp():
    grid = alignment.warp_grid((-2.0, 4.0), (0.9, 1.2), (4, 3))
    assert_array_equal(grid[0], [0.0, 1.0])
    # A sample with no events scores 0 everywhere and keeps the identity.
    events = alignment.event_times(np.zeros((1, 1, 10)))
    offsets, stretches, score = alignment.optimize_warps(
        events,
        np.ones((1, 1, 10)),
        np.zeros(1, dtype=int),
        offset_bounds=(-2.0, 4.0),
        stretch_bounds=(0.9, 1.2),
        grid_size=(4, 3),
        step_size=1.0,
        max_iter=10,
        tol=0.01,
    )
    assert (offsets[0], stretches[0], score[0]) == (0.0, 1.0, 0.0)


def test_normalised_warps_average_to_the_identity():
    rng = np.random.default_rng(1)
    H = (rng.random((6, 2, 30)) < 0.2).astype(float)
    events = alignment.event_times(H)
    class_index = np.array([0, 0, 0, 1, 1, 1])
    offsets, stretches = alignment.normalize_warps(
        events,
        rng.uniform(-1, 3, 6),
        rng.uniform(0.9, 1.2, 6),
        class_index,
        2,
        (-10.0, 10.0),
        (0.5, 2.0),
    )
    intercept = events.center + offsets - stretches * events.center
    for c in range(2):
        assert intercept[class_index == c].mean() == pytest.approx(0.0, abs=1e-12)
        assert np.log(stretches[class_index == c]).mean() == pytest.approx(
            0.0, abs=1e-12
        )


def test_warps_are_kept_as_found_without_normalisation(jittered):
    events = alignment.event_times(jittered.data)
    raw = ActivityAligner(max_iter=1, normalize_warps=False).fit(
        jittered.data, jittered.target
    )
    # One alignment without normalisation: the optimiser's own warps against
    # the unaligned intensity, whose class means are not the identity.
    intensity, _, _ = _class_statistics.class_event_statistics(
        jittered.data, jittered.class_index, 3
    )
    offsets, stretches, _ = alignment.optimize_warps(
        events,
        alignment.smooth_templates(intensity, 1.0),
        jittered.class_index,
        offset_bounds=(-10.0, 10.0),
        stretch_bounds=(0.8, 1.25),
        grid_size=(11, 5),
        step_size=1.0,
        max_iter=50,
        tol=0.05,
    )
    assert_allclose(raw.offsets_, offsets)
    assert_allclose(raw.stretches_, stretches)
    normalised = ActivityAligner(max_iter=1).fit(jittered.data, jittered.target)
    assert np.abs(normalised.offsets_ - raw.offsets_).max() > 0.1


def test_make_activation_timing_plants_what_it_says():
    timing = make_activation_timing(
        n_per_class=5, n_classes=2, start_jitter=0.0, speed_jitter=0.0, random_state=4
    )
    assert timing.data.shape == (10, 4, 80)
    # One event per primitive and sample, at 8 + the class's template time.
    assert np.all(np.count_nonzero(timing.data, axis=2) == 1)
    onsets = timing.data.argmax(axis=2)
    expected = np.floor(8 + timing.event_times[timing.class_index] + 0.5)
    assert_array_equal(onsets, expected)
    again = make_activation_timing(n_per_class=5, n_classes=2, random_state=4)
    assert_array_equal(again.target, timing.target)
    with pytest.raises(ValueError, match="'n_classes' parameter"):
        make_activation_timing(n_classes=0)
    with pytest.raises(ValueError, match="'speed_jitter' parameter"):
        make_activation_timing(speed_jitter=1.5)


def test_former_spelling_normalise_warps_warns_and_still_works(jittered):
    new = ActivityAligner(max_iter=1, normalize_warps=False)
    new.fit(jittered.data, jittered.target)
    old = ActivityAligner(max_iter=1, normalise_warps=False)
    with pytest.warns(FutureWarning, match="renamed normalize_warps"):
        old.fit(jittered.data, jittered.target)
    assert_allclose(old.offsets_, new.offsets_)
    assert_allclose(old.stretches_, new.stretches_)


def test_warp_tol_stops_the_ascent_and_tol_the_realignment(jittered):
    # A coarse warp_tol ends each ascent after its first step sizes, so the
    # warps differ; tol alone leaves every ascent as it was in one alignment.
    fine = ActivityAligner(max_iter=1).fit(jittered.data, jittered.target)
    coarse = ActivityAligner(max_iter=1, warp_tol=0.9).fit(
        jittered.data, jittered.target
    )
    other_tol = ActivityAligner(max_iter=1, tol=0.9).fit(jittered.data, jittered.target)
    assert not np.allclose(coarse.offsets_, fine.offsets_)
    assert_allclose(other_tol.offsets_, fine.offsets_)
    assert_allclose(other_tol.stretches_, fine.stretches_)
