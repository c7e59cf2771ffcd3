import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin

from shiftnmf.datasets import make_motion_primitives
from shiftnmf.metrics import (
    copy_rate,
    discriminative_score,
    discriminative_score_by_part,
    duration_ratio,
    end_point_error,
    event_crowding,
    path_length_ratio,
    pen_shape_classifier,
    pen_shape_judges,
    pen_shapes,
    precision_recall,
    recognition,
    speed_after_end,
    speed_profiles,
    spread_ratio,
    train_synthetic_test_real,
)


def _letters(n, rng, n_timesteps=80):
    """Velocities of noisy circles (class 0) and of noisy zig-zags (class 1)."""
    t = np.linspace(0, 2 * np.pi, 50)
    X = np.zeros((2 * n, 2, n_timesteps))
    for i in range(2 * n):
        if i < n:
            v = np.stack([-np.sin(t), np.cos(t)])
        else:
            v = np.stack([np.ones_like(t), np.sign(np.sin(3 * t))])
        X[i, :, :50] = v + 0.1 * rng.standard_normal(v.shape)
    return X, np.repeat([0, 1], n)


def test_shapes_ignore_scale_position_timing_and_padding():
    rng = np.random.default_rng(0)
    X, _ = _letters(3, rng)
    shapes = pen_shapes(X)
    later = np.zeros((6, 2, 120))
    later[:, :, 30:80] = 3.0 * X[:, :, :50]  # bigger, later, longer padding
    np.testing.assert_allclose(pen_shapes(later), shapes, atol=1e-12)
    as_list = [x[:, :50] for x in X]
    np.testing.assert_allclose(pen_shapes(as_list), shapes, atol=1e-12)


def test_shapes_see_movement_after_the_end():
    rng = np.random.default_rng(1)
    X, _ = _letters(1, rng)
    moved = X.copy()
    moved[:, 0, 50:70] = 0.5  # the pen drifts on after the letter
    assert np.linalg.norm(pen_shapes(moved) - pen_shapes(X)) > 0.1


def test_still_trajectory_is_all_zeros_and_bad_input_is_refused():
    assert np.all(pen_shapes(np.zeros((2, 2, 10))) == 0)
    with pytest.raises(ValueError, match="NaN"):
        pen_shapes(np.full((1, 2, 5), np.nan))
    with pytest.raises(ValueError, match="ndim=2"):
        pen_shapes(np.zeros((2, 10)))
    with pytest.raises(ValueError, match="channels"):
        pen_shapes(np.zeros((2, 1, 10)))


def test_classifier_recognises_held_out_shapes():
    rng = np.random.default_rng(2)
    X, y = _letters(20, rng)
    X_test, y_test = _letters(10, rng)
    judge = pen_shape_classifier().fit(X, y)
    assert judge.score(X_test, y_test) == 1.0
    # A zig-zag written backwards (right to left) is closer to no training shape
    # than to the zig-zags: the judge compares paths, not velocity statistics.
    backwards = X_test[10:, :, :50][:, :, ::-1] * np.array([[-1.0], [1.0]])
    assert pen_shapes(backwards).shape == (10, 96)
    distances = judge[-1].kneighbors(pen_shapes(backwards))[0]
    own = judge[-1].kneighbors(pen_shapes(X_test[10:]))[0]
    assert distances.mean() > 2 * own.mean()


def test_precision_and_recall():
    rng = np.random.default_rng(3)
    real = rng.standard_normal((300, 2))
    assert precision_recall(real, real) == (1.0, 1.0)
    # A generator collapsed onto one mode: plausible, not varied.
    collapsed = 0.05 * rng.standard_normal((300, 2))
    precision, recall = precision_recall(real, collapsed)
    assert precision > 0.95 and recall < 0.3
    # Samples spread far wider than the real ones: varied, not plausible.
    wide = 5.0 * rng.standard_normal((300, 2))
    precision, recall = precision_recall(real, wide)
    assert precision < 0.3 and recall > 0.9
    with pytest.raises(ValueError, match="features"):
        precision_recall(real, real[:, :1])
    with pytest.raises(ValueError, match="NaN"):
        precision_recall(real, np.full((3, 2), np.nan))


def test_copy_rate_separates_replays_from_new_samples():
    rng = np.random.default_rng(4)
    train, test, new = (rng.standard_normal((200, 3)) for _ in range(3))
    assert copy_rate(train + 1e-6, train, test) == 1.0
    assert copy_rate(new, train, test) < 0.15


def test_copy_rate_of_new_real_samples_matches_the_order_statistics():
    # Train, test and "generated" samples from one distribution: the threshold
    # is an order statistic of the n test distances, which a new sample's
    # distance falls below with probability (q (n - 1) + 1) / (n + 1) on
    # average, not q.
    rng = np.random.default_rng(6)
    n, repeats, quantile = 71, 400, 0.05
    rates = [
        copy_rate(*(rng.standard_normal((size, 4)) for size in (200, 60, n)))
        for _ in range(repeats)
    ]
    expected = (quantile * (n - 1) + 1) / (n + 1)
    # The threshold varies from draw to draw: the mean of 400 rates has a
    # standard error of about 0.0015 here.
    assert np.mean(rates) == pytest.approx(expected, abs=0.004)
    assert abs(np.mean(rates) - quantile) > 0.008


def test_spread_ratio():
    rng = np.random.default_rng(5)
    real = rng.standard_normal((100, 4))
    assert spread_ratio(2 * real, real) == pytest.approx(2.0)
    with pytest.raises(ValueError, match="at least 2"):
        spread_ratio(real[:1], real)


def test_speed_after_end():
    V = np.zeros((2, 2, 10))
    V[0, 0, :6] = 2.0
    V[0, 1, 7] = 0.2
    V[1, 1, :4] = 1.0
    np.testing.assert_allclose(speed_after_end(V, [6, 4]), [0.1, 0.0])
    np.testing.assert_allclose(speed_after_end(np.zeros((1, 2, 3)), [2]), [0.0])
    with pytest.raises(ValueError, match="lengths"):
        speed_after_end(V, [6, 11])


def test_event_crowding():
    H = np.zeros((2, 3, 40))
    H[0, 0, [5, 30]] = 1.0
    H[1, 1, 10] = 1.0
    assert event_crowding(H) == 0.0
    H[1, 2, 14] = 1.0  # 4 steps from the event of another primitive
    assert event_crowding(H) == pytest.approx(0.5)
    assert event_crowding(H, radius=3) == 0.0
    assert event_crowding(np.zeros((1, 2, 5))) == 0.0
    with pytest.raises(ValueError, match="3-D"):
        event_crowding(np.zeros((2, 5)))
    # A negative or missing code would count as an event.
    with pytest.raises(ValueError, match="non-negative; its smallest value is -1"):
        event_crowding(-H)
    with pytest.raises(ValueError, match="finite"):
        event_crowding(np.where(H > 0, np.nan, 0.0))


def test_intensity_sharpness_rises_when_events_line_up():
    from shiftnmf.metrics import intensity_peak, intensity_spread

    smeared = np.zeros((2, 3, 20))
    smeared[:, :, 5:9] = 0.25  # each event's times spread over 4 steps
    aligned = np.zeros((2, 3, 20))
    aligned[:, :, 7] = 1.0
    assert intensity_peak(aligned) == 1.0 > intensity_peak(smeared) == 0.25
    assert intensity_spread(aligned) == 0.0 < intensity_spread(smeared)
    with pytest.raises(ValueError, match="non-negative"):
        intensity_peak(-aligned)
    with pytest.raises(ValueError, match="ndim=1"):
        intensity_spread(np.ones(5))
    with pytest.raises(ValueError, match="finite"):
        intensity_peak(np.full((2, 3), np.nan))


def _drawn(curve, progress):
    """Velocities that draw ``curve(s)``, s in [0, 1], at ``s = progress[k]``."""
    points = curve(np.asarray(progress))
    return np.diff(points, axis=1)[None]


def _wave(s):
    return np.stack([3.0 * s, np.sin(2 * np.pi * s) + 0.3 * np.sin(6 * np.pi * s)])


def test_arc_length_shape_ignores_the_speed_along_the_path():
    t = np.linspace(0.0, 1.0, 401)
    even = _drawn(_wave, t)
    uneven = _drawn(_wave, 0.5 * (1 - np.cos(np.pi * t)))  # slow, fast, slow
    arc_even = pen_shapes(even, resample="arc")
    arc_uneven = pen_shapes(uneven, resample="arc")
    np.testing.assert_allclose(arc_uneven, arc_even, atol=2e-3)
    # The same path in time: the slow ends get more of the points.
    time_gap = np.linalg.norm(pen_shapes(uneven) - pen_shapes(even))
    assert time_gap > 0.5 > 100 * np.linalg.norm(arc_uneven - arc_even)
    # The arc-length shape from first principles: the curve at evenly spaced
    # arc lengths, found on a fine polyline.
    fine = _wave(np.linspace(0.0, 1.0, 200_001))
    arc = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(fine, axis=1)))])
    points = np.stack([np.interp(np.linspace(0, arc[-1], 48), arc, c) for c in fine])
    points -= points.mean(axis=1, keepdims=True)
    expected = points / np.sqrt(np.mean(np.sum(points**2, axis=0)))
    np.testing.assert_allclose(arc_uneven, expected.reshape(1, -1), atol=2e-3)


def _with_slow_hook(hook_speed):
    """A fast stroke to the right, then 20 steps up at ``hook_speed`` of its speed."""
    V = np.zeros((1, 2, 90))
    V[0, 0, :50] = 1.0
    V[0, 1, 50:70] = hook_speed
    return V


def test_default_shapes_keep_slow_strokes_that_a_trim_hides():
    hooked, missing = _with_slow_hook(0.08), _with_slow_hook(0.0)
    for resample in ("time", "arc"):
        kept = np.linalg.norm(
            pen_shapes(hooked, resample=resample)
            - pen_shapes(missing, resample=resample)
        )
        assert kept > 0.1
        trimmed = pen_shapes(hooked, resample=resample, still_speed=0.1)
        np.testing.assert_allclose(
            trimmed, pen_shapes(missing, resample=resample), atol=1e-12
        )
    assert duration_ratio(missing, hooked)[0] == pytest.approx(50 / 70)
    assert path_length_ratio(missing, hooked)[0] == pytest.approx(50 / 51.6)


def test_speed_profiles_in_letter_sizes_per_step():
    n = 40
    for speed, steps in ((1.0, n), (0.5, 2 * n)):  # the same stroke, half as fast
        V = np.zeros((1, 2, 100))
        V[0, 1, :steps] = speed
        radius = speed * np.sqrt(steps * (steps + 2) / 12)  # of steps + 1 points
        np.testing.assert_allclose(speed_profiles(V, n_points=5), speed / radius)
    assert np.all(speed_profiles(np.zeros((2, 2, 5))) == 0)


def _circle(n_steps=400, radius=2.0, n_timesteps=450):
    angle = 2 * np.pi * np.arange(n_steps + 1) / n_steps
    points = radius * np.stack([np.cos(angle), np.sin(angle)])
    V = np.zeros((1, 2, n_timesteps))
    V[0, :, :n_steps] = np.diff(points, axis=1)
    return V


def test_end_point_error_zero_for_the_same_letter_and_known_for_an_offset():
    V = _circle()
    np.testing.assert_array_equal(end_point_error(V, V), [0.0])
    offset = V.copy()
    offset[0, 1, 100] += 0.6  # the pen ends 0.6 higher: 0.3 of the radius 2
    np.testing.assert_allclose(end_point_error(offset, V), [0.3], rtol=1e-4)
    drift = V.copy()
    drift[0, 0, 420:440] = 0.04  # moves on by 0.8 after the letter's end
    np.testing.assert_allclose(end_point_error(drift, V), [0.4], rtol=1e-4)
    with pytest.raises(ValueError, match="reference 2"):
        end_point_error(V, np.concatenate([V, V]))
    with pytest.raises(ValueError, match="never moves"):
        end_point_error(V, np.zeros_like(V))


def test_ratios_against_the_original_or_the_class_median():
    V = _circle()
    short = V.copy()
    short[0, :, 300:] = 0.0  # three quarters of the circle
    np.testing.assert_allclose(duration_ratio(short, V), [0.75])
    np.testing.assert_allclose(path_length_ratio(short, V), [0.75])
    real = np.concatenate([V, short, 2 * V])
    y_real = ["o", "c", "o"]
    # Each generated letter against the median real letter of its class.
    np.testing.assert_allclose(
        path_length_ratio(short, real, y=["o"], y_reference=y_real), [0.5]
    )
    np.testing.assert_allclose(
        duration_ratio(real, real, y=y_real, y_reference=y_real), [1, 1, 1]
    )
    assert duration_ratio(np.zeros((1, 2, 5)), V)[0] == 0.0
    with pytest.raises(ValueError, match="neither"):
        duration_ratio(short, real, y=["o"])
    with pytest.raises(ValueError, match="no reference letter"):
        path_length_ratio(short, real, y=["x"], y_reference=y_real)
    with pytest.raises(ValueError, match="one label per trajectory"):
        duration_ratio(short, real, y=["o", "o"], y_reference=y_real)
    with pytest.raises(ValueError, match="as many"):
        duration_ratio(short, real)


@pytest.mark.parametrize(
    "function",
    [
        pen_shapes,
        speed_profiles,
        lambda X: end_point_error(X, np.ones((1, 2, 5))),
        lambda X: duration_ratio(np.ones((1, 2, 5)), X),
        lambda X: discriminative_score(X, X),
        lambda X: discriminative_score_by_part(X, np.ones((3, 2, 5))),
    ],
)
def test_bad_trajectories_are_refused_by_name(function):
    bad = np.ones((1, 2, 5))
    bad[0, 0, 2] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        function(bad)
    with pytest.raises(ValueError, match="ndim=2"):
        function(np.ones((2, 5)))
    with pytest.raises(ValueError, match="channels"):
        function(np.ones((1, 1, 5)))


def _classes(n_per_class, random_state, n_classes=4):
    data = make_motion_primitives(
        n_samples=n_per_class * n_classes,
        n_classes=n_classes,
        random_state=random_state,
    )
    return data.data, data.target


def test_discriminative_score_of_real_against_real_is_about_zero():
    X, y = _classes(100, 0)
    half = np.random.default_rng(0).permutation(len(y))
    a, b = half[:200], half[200:]
    for features in ("arc", "time", "time+speed"):
        score = discriminative_score(
            X[a], X[b], y_real=y[a], y_generated=y[b], features=features
        )
        assert score < 0.1
    assert discriminative_score(X[a], X[b]) < 0.1


def test_discriminative_score_sees_what_each_feature_set_sees():
    X, y = _classes(100, 1)
    slow = np.zeros((X.shape[0], 2, 2 * X.shape[2]))
    slow[:, :, ::2] = slow[:, :, 1::2] = 0.5 * X  # the same paths, half as fast
    arc = discriminative_score(X, slow, paired=True, y_real=y, y_generated=y)
    timed = discriminative_score(
        X, slow, paired=True, y_real=y, y_generated=y, features="time+speed"
    )
    assert arc < 0.15 and timed > 0.45
    mirrored = X * np.array([[-1.0], [1.0]])
    assert discriminative_score(X, mirrored, paired=True) > 0.45


def test_discriminative_score_needs_unpaired_sets():
    X, y = _classes(100, 2)
    copies = X + 1e-6 * np.random.default_rng(0).standard_normal(X.shape)
    nearest = pen_shape_classifier(n_neighbors=1)[-1]
    # Each real letter's nearest neighbour is its own copy: 1-NN is always wrong.
    fooled = discriminative_score(X, copies, estimator=nearest)
    assert fooled > 0.35
    fair = discriminative_score(X, copies, estimator=nearest, paired=True)
    assert fair < 0.15


def test_discriminative_score_is_seeded_and_checks_its_input():
    X, y = _classes(40, 3)
    X_other = X[:, :, ::-1] * 0.9 + X * 0.1
    first = discriminative_score(X, X_other, random_state=7)
    assert discriminative_score(X, X_other, random_state=7) == first
    X_before = X.copy()
    discriminative_score(X, X_other, y_real=y, y_generated=y, features="time")
    np.testing.assert_array_equal(X, X_before)
    with pytest.raises(ValueError, match="same classes"):
        discriminative_score(X, X, y_real=y, y_generated=np.zeros_like(y))
    with pytest.raises(ValueError, match="or neither"):
        discriminative_score(X, X, y_real=y)
    with pytest.raises(ValueError, match="one label per trajectory"):
        discriminative_score(X, X, y_real=y[:3], y_generated=y)
    with pytest.raises(ValueError, match="same labels"):
        discriminative_score(X, X[:10], paired=True)
    with pytest.raises(ValueError, match="cross-validation"):
        discriminative_score(X[:3], X[3:6])
    with pytest.raises(ValueError, match="2-D array"):
        discriminative_score(X, X, features=lambda X: np.ones(len(X)))


def _shaky(X, steps):
    """X with a tremor over the given steps of every (always moving) sample."""
    shaky = X.copy()
    shaky[:, :, steps] += 0.5 * np.sin(2 * np.pi * np.arange(X.shape[2])[steps] / 12)
    return shaky


def test_discriminative_score_by_part_finds_where_the_movements_differ():
    X, y = _classes(100, 5)
    assert np.all(np.hypot(X[:, 0], X[:, 1]) > 0)  # every step is moving
    half = np.random.default_rng(1).permutation(len(y))
    a, b = half[:200], half[200:]
    same = discriminative_score_by_part(X[a], X[b], y_real=y[a], y_generated=y[b])
    assert same.shape == (3,) and np.all(same < 0.1)
    T = X.shape[2]
    for third, steps in enumerate(
        [slice(0, T // 3), slice(T // 3, 2 * T // 3), slice(2 * T // 3, T)]
    ):
        scores = discriminative_score_by_part(
            X[a], _shaky(X[b], steps), y_real=y[a], y_generated=y[b]
        )
        assert scores[third] > 0.3
        assert np.all(np.delete(scores, third) < 0.15)
    # Two parts: the tremor over the last third lies in the second half.
    halves = discriminative_score_by_part(
        X[a], _shaky(X[b], slice(2 * T // 3, T)), n_parts=2,
        y_real=y[a], y_generated=y[b],
    )  # fmt: skip
    assert halves[0] < 0.15 and halves[1] > 0.3


def test_discriminative_score_by_part_is_seeded_and_checks_its_input():
    X, y = _classes(40, 6)
    other = _shaky(X, slice(60, 100))
    X_before, other_before = X.copy(), other.copy()
    first = discriminative_score_by_part(X, other, random_state=3)
    np.testing.assert_array_equal(
        discriminative_score_by_part(X, other, random_state=3), first
    )
    # A RandomState seeds every part alike, as its first draw's integer does.
    np.testing.assert_array_equal(
        discriminative_score_by_part(
            X, other, random_state=np.random.RandomState(3)
        ),
        discriminative_score_by_part(
            X, other,
            random_state=np.random.RandomState(3).randint(np.iinfo(np.int32).max),
        ),
    )  # fmt: skip
    np.testing.assert_array_equal(X, X_before)
    np.testing.assert_array_equal(other, other_before)
    with pytest.raises(ValueError, match="at least 2 \\* n_parts points"):
        discriminative_score_by_part(X, other, n_parts=5, n_points=9)
    with pytest.raises(ValueError, match="n_parts"):
        discriminative_score_by_part(X, other, n_parts=0)
    with pytest.raises(ValueError, match="of generated contains NaN"):
        discriminative_score_by_part(X, np.full_like(X, np.nan))
    with pytest.raises(ValueError, match="same classes"):
        discriminative_score_by_part(X, X, y_real=y, y_generated=np.zeros_like(y))


def test_copying_generator_scores_high_on_near_copies():
    rng = np.random.default_rng(6)
    train, _ = _letters(60, rng)
    test, _ = _letters(60, rng)
    new, _ = _letters(60, rng)
    replayed = train[rng.integers(0, len(train), 100)]
    replayed[:, :, :50] += 1e-3 * rng.standard_normal((100, 2, 50))
    for resample in ("time", "arc"):
        shapes = [
            pen_shapes(v, resample=resample) for v in (replayed, new, train, test)
        ]
        assert copy_rate(shapes[0], *shapes[2:]) > 0.95
        assert copy_rate(shapes[1], *shapes[2:]) < 0.15


def test_train_synthetic_test_real():
    X, y = _classes(100, 4, n_classes=5)
    X_test, y_test = X[300:], y[300:]
    generated, real = slice(0, 150), slice(150, 300)
    tstr, trtr = train_synthetic_test_real(
        X[generated], y[generated], X[real], y[real], X_test, y_test
    )
    assert tstr > 0.9 and trtr > 0.9
    # Letters that are real but labelled at random teach nothing: chance (0.2).
    shuffled = np.random.default_rng(0).permutation(y[generated])
    tstr, trtr = train_synthetic_test_real(
        X[generated], shuffled, X[real], y[real], X_test, y_test
    )
    assert abs(tstr - 0.2) < 0.15 and trtr > 0.9
    again = train_synthetic_test_real(
        X[generated], shuffled, X[real], y[real], X_test, y_test
    )
    assert again == (tstr, trtr)
    judge = pen_shape_classifier("svm", resample="arc")
    assert (
        train_synthetic_test_real(
            list(X[generated]),
            y[generated],
            X[real],
            y[real],
            X_test,
            y_test,
            estimator=judge,
        )[0]
        > 0.9
    )
    with pytest.raises(ValueError, match=r"Classes \[4\] .* no generated"):
        train_synthetic_test_real(X[y < 4], y[y < 4], X[real], y[real], X_test, y_test)
    with pytest.raises(ValueError, match="one label per trajectory"):
        train_synthetic_test_real(X, y[:5], X, y, X_test, y_test)


def test_four_judges_and_their_recognition():
    rng = np.random.default_rng(7)
    X, y = _letters(20, rng)
    X_test, y_test = _letters(10, rng)
    judges = pen_shape_judges()
    assert list(judges) == ["time 3-NN", "time SVM", "arc 3-NN", "arc SVM"]
    for judge in judges.values():
        judge.fit(X, y)
    flipped = y_test.copy()
    flipped[:5] = 1  # five circles labelled as zig-zags
    scores = recognition(judges, X_test, flipped)
    for overall, per_class in scores.values():
        assert overall == pytest.approx(15 / 20)
        np.testing.assert_allclose(per_class, [1.0, 10 / 15])
    assert judges["arc SVM"][0].kw_args["resample"] == "arc"
    with pytest.raises(ValueError, match="one label per trajectory"):
        recognition(judges, X_test, y_test[:3])
    with pytest.raises(ValueError, match="estimator"):
        pen_shape_classifier("forest")


def test_per_class_precision_recall_is_the_mean_over_classes():
    rng = np.random.default_rng(8)
    real = rng.standard_normal((200, 2))
    y = np.repeat([0, 1], 100)
    generated = real.copy()
    generated[100:] *= 0.05  # class 1 collapsed onto its mean
    expected = np.mean(
        [precision_recall(real[y == c], generated[y == c]) for c in (0, 1)], axis=0
    )
    assert precision_recall(real, generated, y_real=y, y_generated=y) == tuple(expected)
    with pytest.raises(ValueError, match="or neither"):
        precision_recall(real, generated, y_real=y)
    with pytest.raises(ValueError, match="at least 2"):
        precision_recall(real, generated[:101], y_real=y, y_generated=y[:101])


class _ClassMajority(ClassifierMixin, BaseEstimator):
    """Predicts the commoner label among training samples of the same class.

    It knows only the class (the first feature), never whether a sample is
    real: any accuracy other than 0.5 is an artefact of the folds.
    """

    def fit(self, X, y):
        self.classes_ = np.unique(y)
        self.share_ = {c: np.mean(y[X[:, 0] == c]) for c in np.unique(X[:, 0])}
        return self

    def predict(self, X):
        return np.array([int(self.share_.get(c, 0.5) > 0.5) for c in X[:, 0]])


def test_discriminative_folds_balance_each_class():
    y = np.tile(np.arange(20), 20)
    X = np.random.default_rng(9).standard_normal((400, 2, 6))
    real, generated = slice(0, 200), slice(200, 400)

    def score(**labels):
        return discriminative_score(
            X[real],
            X[generated],
            features=lambda V: np.round(V[:, 0, :1]),
            estimator=_ClassMajority(),
            **labels,
        )

    X[:, 0, 0] = y  # the class, and nothing about real or generated
    # Folds balanced in real/generated alone leave some classes mostly real
    # in training when their test letters are mostly generated, and back.
    assert score() > 0.1
    assert score(y_real=y[real], y_generated=y[generated]) == 0.0
