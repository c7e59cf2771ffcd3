"""RhythmSampler: periods and phases recovered from planted periodic codes, and
new codes that repeat the class's cycle from random phases."""

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter1d

from shiftnmf import (
    ActivityAligner,
    CopiesWarning,
    RhythmSampler,
    ShiftSemiNMF,
    WritingModeSampler,
    generate,
    make_generator,
)
from shiftnmf.datasets import make_activation_timing, make_rhythmic_motion
from shiftnmf.generation import _cycles


@pytest.fixture(scope="module")
def planted():
    return make_rhythmic_motion(n_per_class=30, random_state=0)


@pytest.fixture(scope="module")
def fitted(planted):
    return RhythmSampler(random_state=0).fit(planted.activations, planted.target)


def _resultant(phases):
    """Length of the mean unit vector of phases (fractions of a cycle)."""
    return np.abs(np.mean(np.exp(2j * np.pi * np.asarray(phases))))


def test_planted_periods_are_recovered(planted, fitted):
    assert fitted.periodic_.all()
    np.testing.assert_allclose(fitted.class_period_, planted.class_periods, atol=1.0)
    assert np.abs(fitted.period_ - planted.periods).max() < 1.5
    for c in range(len(fitted.classes_)):
        members = planted.target == c
        assert (
            np.corrcoef(fitted.period_[members], planted.periods[members])[0, 1] > 0.9
        )
        # The planted relative spread of the periods is 0.03.
        assert 0.015 < fitted.log_period_[c, 1] < 0.06


def test_planted_start_phases_are_recovered_up_to_the_cycle_origin(planted, fitted):
    for c in range(len(fitted.classes_)):
        members = planted.target == c
        planted_phase = planted.starts[members] / planted.periods[members]
        # The cycle's phase 0 is the sampler's choice: one constant apart.
        assert _resultant(fitted.start_phase_[members] - planted_phase) > 0.95
        # The planted starts are uniform over the cycle, and so are the fitted.
        assert _resultant(fitted.start_phase_[members]) < 0.45


def _first_events(codes, k, period):
    """Time of every series' first event of primitive ``k``, over the period."""
    return np.array([np.flatnonzero(c[k])[0] for c in codes if c[k].any()]) / period


def test_sampled_codes_repeat_the_class_period_from_random_phases(planted, fitted):
    for c in range(len(fitted.classes_)):
        codes, labels = fitted.sample(40, y=c, random_state=1)
        assert (labels == c).all()
        assert np.count_nonzero(codes, axis=(1, 2)).min() > 0
        # A sampler fitted on the generated codes finds the class's period.
        refit = RhythmSampler().fit(codes, labels)
        assert abs(refit.class_period_[0] - planted.class_periods[c]) < 1.0
        # Every primitive fires once a period.
        for k in np.flatnonzero(planted.class_primitives[c]):
            gaps = np.concatenate([np.diff(np.flatnonzero(h[k])) for h in codes])
            assert abs(np.median(gaps) - planted.class_periods[c]) <= 1.0
            # The series start anywhere in the cycle, as the real ones do.
            assert _resultant(_first_events(codes, k, planted.class_periods[c])) < 0.45
        assert _resultant(refit.start_phase_) < 0.45


def test_generated_codes_are_not_copies(planted):
    train = np.arange(len(planted.target)) % 2 == 0
    H, y = planted.activations, planted.target
    sampler = RhythmSampler(random_state=0).fit(H[train], y[train])
    codes, labels = sampler.sample(45, y=np.repeat([0, 1, 2], 15), random_state=0)

    def nearest(A, B):
        a = gaussian_filter1d(A, 2.0, axis=-1).reshape(len(A), -1)
        b = gaussian_filter1d(B, 2.0, axis=-1).reshape(len(B), -1)
        return np.sqrt(((a[:, None] - b[None]) ** 2).sum(axis=-1)).min(axis=1)

    generated = nearest(codes, H[train])
    held_out = nearest(H[~train], H[train])
    assert np.median(generated) > 0.5 * np.median(held_out)
    assert generated.min() > 0


def test_same_random_state_same_codes(fitted):
    a, ya = fitted.sample(10, random_state=3)
    b, yb = fitted.sample(10, random_state=3)
    c, _ = fitted.sample(10, random_state=4)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ya, yb)
    assert not np.array_equal(a, c)
    refit = RhythmSampler(random_state=0).fit(*_planted_arrays())
    np.testing.assert_array_equal(refit.sample(10)[0], fitted.sample(10)[0])


def _planted_arrays():
    data = make_rhythmic_motion(n_per_class=30, random_state=0)
    return data.activations, data.target


def test_classes_without_a_period_fall_back_to_writing_modes(planted):
    timing = make_activation_timing(random_state=0)  # one event per primitive
    n_steps = planted.activations.shape[2]
    discrete = np.zeros((len(timing.data),) + planted.activations.shape[1:])
    discrete[:, :, : timing.data.shape[2]] = timing.data
    H = np.concatenate([planted.activations, discrete])
    y = np.concatenate([planted.target.astype(str), timing.target])
    sampler = RhythmSampler(random_state=0).fit(H, y)
    rhythmic = np.isin(sampler.classes_, ["0", "1", "2"])
    np.testing.assert_array_equal(sampler.periodic_, rhythmic)
    assert isinstance(sampler.fallback_, WritingModeSampler)
    np.testing.assert_array_equal(sampler.fallback_.classes_, ["a", "b", "c"])
    codes, labels = sampler.sample(12, y=["a", "0"] * 6, random_state=0)
    assert codes.shape == (12,) + H.shape[1:] and n_steps == H.shape[2]
    assert np.count_nonzero(codes, axis=(1, 2)).min() > 0
    # A letter-like class gets one event per primitive, as its samples have.
    assert np.count_nonzero(codes[labels == "a"], axis=2).max() <= 2
    # Finer slots than letters': recordings other than letters have many
    # events per series.
    assert sampler.fallback_.get_params()["slot_width"] == 0.5


def test_the_fallback_does_not_replay_series_whose_patterns_are_their_own(
    own_patterns,
):
    """Dense codes, every series with its own pattern: no drawn copies."""
    H, y = own_patterns
    sampler = RhythmSampler(random_state=0).fit(H, y)
    assert not sampler.periodic_.any()
    assert (sampler.fallback_.residual_std_ > 0).all()
    drawn, labels = sampler.sample(60, y=np.repeat([0, 1], 30), random_state=0)
    copies = [
        any(np.allclose(code, h, atol=1e-6, rtol=0) for h in H[y == label])
        for code, label in zip(drawn, labels, strict=True)
    ]
    assert not any(copies)


def test_periods_beyond_the_searched_range_are_not_periods(planted):
    # The planted periods are 32 to 48 steps; none is searched up to 20.
    sampler = RhythmSampler(max_period=20, random_state=0)
    sampler.fit(planted.activations, planted.target)
    assert not sampler.periodic_.any()
    assert np.isnan(sampler.period_).all() and len(sampler.cycle_class_) == 0
    np.testing.assert_array_equal(sampler.fallback_.classes_, [0, 1, 2])
    codes, _ = sampler.sample(3, y=1, random_state=0)
    expected, _ = sampler.fallback_.sample(3, y=[1, 1, 1], random_state=0)
    np.testing.assert_array_equal(codes, expected)


def test_bad_input_raises_clear_errors(planted):
    H, y = planted.activations, planted.target
    with pytest.raises(ValueError, match="Negative"):
        RhythmSampler().fit(-H, y)
    with pytest.raises(ValueError, match="NaN"):
        RhythmSampler().fit(np.where(H > 0, np.nan, 0.0), y)
    with pytest.raises(ValueError, match="ndim=4"):
        RhythmSampler().fit(H[..., None], y)
    with pytest.raises(ValueError, match="requires y"):
        RhythmSampler().fit(H, None)
    sampler = RhythmSampler().fit(H, y)
    with pytest.raises(ValueError, match="7"):
        sampler.sample(2, y=7)
    with pytest.raises(ValueError, match="n_samples"):
        sampler.sample(0)
    with pytest.raises(ValueError, match="min_periodicity"):
        RhythmSampler(min_periodicity=2.0).fit(H, y)


def test_nothing_passed_is_mutated(planted):
    H, y = planted.activations.copy(), planted.target.copy()
    wanted = np.array([0, 1, 2, 0])
    sampler = RhythmSampler(random_state=0).fit(H, y)
    sampler.sample(4, y=wanted)
    np.testing.assert_array_equal(H, planted.activations)
    np.testing.assert_array_equal(y, planted.target)
    np.testing.assert_array_equal(wanted, [0, 1, 2, 0])


def test_make_generator_rhythm_keeps_the_series_timing():
    data = make_rhythmic_motion(n_per_class=8, random_state=1)
    lower = ShiftSemiNMF(n_components=4, atom_length=16, max_iter=30, random_state=0)
    pipe = make_generator("rhythm", primitives=lower, random_state=0)
    assert isinstance(pipe[1], ActivityAligner)
    pipe.fit(data.data, data.target)
    H = pipe[0].transform(data.data)
    # The aligner keeps every warp the identity: periods are not stretched.
    np.testing.assert_array_equal(pipe[1].transform(H, data.target), H)
    movements, labels = generate(pipe, 6, y=2, random_state=0)
    assert movements.shape == (6,) + data.data.shape[1:]
    assert (labels == 2).all()


def test_autocorrelation_is_the_normalised_overlap_of_each_primitive():
    rng = np.random.RandomState(0)
    H = rng.rand(3, 2, 30) * (rng.rand(3, 2, 30) < 0.2)
    r = _cycles.autocorrelations(H, 20, 0.0)
    for n in range(3):
        for lag in range(21):
            head, tail = H[n, :, : 30 - lag], H[n, :, lag:]
            norm = np.sqrt((head**2).sum() * (tail**2).sum())
            expected = (head * tail).sum() / norm if norm > 0 else 0.0
            assert r[n, lag] == pytest.approx(expected)
    # A train with one event every 7 steps has its period at 7, not 14 or 21.
    train = np.zeros((1, 1, 60))
    train[0, 0, 3::7] = 1.0
    r = _cycles.autocorrelations(train, 40, 1.0)[0]
    assert _cycles.class_period(r, 2) == pytest.approx(7.0, abs=0.05)


def test_edges_held_by_cut_recordings_stay_held(planted):
    """Series cut while the movement goes on have an event on the first and
    on the last step of the window; drawn series keep them, from any phase."""
    H = planted.activations.copy()
    first, last = 0, H.shape[-1] - 17
    H[:, :, last + 1 :] = 0
    H[:, 0, first] += 1.0
    H[:, 1, last] += 1.0
    sampler = RhythmSampler(random_state=0).fit(H, planted.target)
    assert sampler.periodic_.all()
    np.testing.assert_array_equal(sampler.window_, [[first, last]] * 3)
    assert sampler.window_held_.all()
    for c in range(3):
        codes, _ = sampler.sample(60, y=c, random_state=2)
        assert codes[:, :, first].any(axis=1).all()
        assert codes[:, :, last].any(axis=1).all()
        # Still from random phases (the first events past the held edge).
        k = np.flatnonzero(planted.class_primitives[c])[-1]
        inside = codes[:, :, first + 1 :]
        phases = _first_events(inside, k, planted.class_periods[c])
        assert _resultant(phases) < 0.45
    # The planted series start and end anywhere: no edge is held.
    assert (
        not RhythmSampler().fit(planted.activations, planted.target).window_held_.any()
    )


def test_lay_cycles_moves_the_nearest_event_beyond_an_empty_held_edge():
    rng = np.random.RandomState(0)
    cycle = (np.array([0]), np.array([0.5]), np.array([0.0]))
    # One event a period of 10, from phase 0.5: at 5, 15, ..., 95.
    args = (10.0, 0.0, [cycle], np.zeros(2), (0.0, 100.0))
    times, _, _ = _cycles.lay_cycles(rng, *args)
    np.testing.assert_allclose(times, np.arange(5.0, 100.0, 10.0))
    times, _, _ = _cycles.lay_cycles(rng, *args, held=(True, True))
    # The event at -5 moves onto 0, the one at 105 onto 100.
    np.testing.assert_allclose(times, np.r_[0.0, np.arange(5.0, 100.0, 10.0), 100.0])


def test_a_fallback_that_would_draw_copies_says_so_in_terms_of_the_data():
    # Every series has one event at a time of its own: each slot is one
    # series', and nothing is left to learn a deviation from.
    H = np.zeros((10, 2, 60))
    for i in range(10):
        H[i, i % 2, 3 + 5 * i] = 1.0 + 0.1 * i
    y = np.repeat(["a", "b"], 5)
    message = r"not periodic \(a, b\) as copies"
    with pytest.warns(CopiesWarning, match=message) as caught:
        sampler = RhythmSampler(random_state=0).fit(H, y)
    assert caught[0].filename == __file__
    assert not any("WritingModeSampler" in str(w.message) for w in caught)
    drawn, labels = sampler.sample(6, y="a", random_state=0)
    assert all(any(np.array_equal(d, h) for h in H[y == "a"]) for d in drawn)
