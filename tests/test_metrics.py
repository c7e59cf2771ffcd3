import numpy as np
import pytest

from shiftnmf.metrics import (
    copy_rate,
    event_crowding,
    pen_shape_classifier,
    pen_shapes,
    precision_recall,
    speed_after_end,
    spread_ratio,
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
