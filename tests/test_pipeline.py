"""The full generative Pipeline, generate() and velocity_to_position()."""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.exceptions import NotFittedError
from sklearn.neighbors import NearestCentroid
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from shiftnmf import (
    ActivityAligner,
    IntegrateFireSampler,
    ShiftSemiNMF,
    generate,
    velocity_to_position,
)
from shiftnmf.datasets import make_motion_primitives


def _primitives():
    return ShiftSemiNMF(n_components=4, atom_length=16, max_iter=100, random_state=0)


@pytest.fixture(scope="module")
def planted():
    return make_motion_primitives(n_samples=60, n_classes=3, random_state=0)


@pytest.fixture(scope="module")
def pipe(planted):
    return make_pipeline(
        _primitives(), ActivityAligner(), IntegrateFireSampler(random_state=0)
    ).fit(planted.data, planted.target)


def best_shift(planted_primitive, learned_primitive):
    """Best inner product and its lag ``s``: ``learned[j]`` matches ``planted[j + s]``.

    A learned activation at ``t`` then stands for a planted onset at ``t - s``.
    """
    L = planted_primitive.shape[1]
    best = (-np.inf, 0)
    for s in range(-L + 1, L):
        a = planted_primitive[:, max(s, 0) : L + min(s, 0)]
        b = learned_primitive[:, max(-s, 0) : L - max(s, 0)]
        best = max(best, (float(np.sum(a * b)), s))
    return best


def test_pipeline_generates_trajectories_of_the_requested_class(planted, pipe):
    trajectories, labels = generate(pipe, 6, y=2, random_state=0)
    assert trajectories.shape == (6, 2, 100)
    assert_array_equal(labels, 2)
    # The one call is the sampler followed by the steps before it, in reverse.
    codes, _ = pipe[-1].sample(6, y=2, random_state=0)
    assert_allclose(pipe[:-1].inverse_transform(codes), trajectories)
    mixed, labels = generate(pipe, 3, y=[0, 1, 0], random_state=0)
    assert mixed.shape == (3, 2, 100)
    assert_array_equal(labels, [0, 1, 0])
    _, labels = generate(pipe, 300, random_state=0)
    assert set(labels) == {0, 1, 2}


def test_generated_trajectories_are_recognisable(planted, pipe):
    scaler = StandardScaler().fit(planted.data.reshape(len(planted.data), -1))
    classifier = NearestCentroid().fit(
        scaler.transform(planted.data.reshape(len(planted.data), -1)), planted.target
    )
    trajectories, labels = generate(pipe, 90, y=np.repeat([0, 1, 2], 30))
    predicted = classifier.predict(scaler.transform(trajectories.reshape(90, -1)))
    accuracy = (predicted == labels).mean()
    assert accuracy >= 0.9, f"nearest-centroid accuracy {accuracy:.1%}"


def test_sampled_spikes_sit_at_planted_events_of_the_right_primitive(planted, pipe):
    learned = pipe[0].components_
    similarity = np.array(
        [[best_shift(p, w)[0] for w in learned] for p in planted.components]
    )
    match = similarity.argmax(axis=0)
    # A clean fit pairs every planted primitive with one learned primitive.
    assert sorted(match) == [0, 1, 2, 3], similarity.round(2)
    lag = np.array(
        [best_shift(planted.components[match[k]], learned[k])[1] for k in range(4)]
    )

    within = []
    for c, template in enumerate(planted.templates):
        members = planted.target == c
        kinds = template[:, 0].astype(int)
        # Planted onsets of the class, averaged over its samples: the aligned
        # frame is the class's average time frame.
        onsets = np.mean(
            planted.offsets[members, None]
            + planted.stretches[members, None] * template[None, :, 1],
            axis=0,
        )
        codes, _ = pipe[-1].sample(40, y=c, random_state=1)
        _, k, t = np.nonzero(codes)
        assert len(t) >= 40 * len(kinds) * 0.8
        planted_time = t - lag[k]
        distance = np.array(
            [
                np.min(np.abs(onsets[kinds == match[kk]] - tt), initial=np.inf)
                for kk, tt in zip(k, planted_time, strict=True)
            ]
        )
        within.append((distance <= 3).mean())
    # The share of spikes within 3 steps of a planted event, per class.
    assert min(within) >= 0.8, np.round(within, 3)


def test_same_random_state_same_trajectories(pipe):
    first = generate(pipe, 4, y=1, random_state=5)
    second = generate(pipe, 4, y=1, random_state=5)
    other = generate(pipe, 4, y=1, random_state=6)
    assert_array_equal(first[0], second[0])
    assert not np.array_equal(first[0], other[0])
    # Without a seed, the sampler's own random_state (0) is used.
    assert_array_equal(
        generate(pipe, 4, y=1)[0], generate(pipe, 4, y=1, random_state=0)[0]
    )


def test_fit_and_generate_do_not_mutate_their_inputs(planted):
    X, y = planted.data.copy(), planted.target.copy()
    pipe = make_pipeline(
        _primitives(), ActivityAligner(), IntegrateFireSampler(random_state=0)
    ).fit(X, y)
    labels = [0, 2]
    generate(pipe, 2, y=labels)
    assert_array_equal(X, planted.data)
    assert_array_equal(y, planted.target)
    assert labels == [0, 2]


def test_alignment_can_be_switched_off(planted):
    pipe = make_pipeline(
        _primitives(), "passthrough", IntegrateFireSampler(random_state=0)
    ).fit(planted.data, planted.target)
    trajectories, labels = generate(pipe, 2, y=0)
    assert trajectories.shape == (2, 2, 100)
    assert_array_equal(labels, 0)


class _NoInverse:
    def fit(self, X, y=None):
        return self

    def transform(self, X):
        return X


@pytest.mark.parametrize(
    "make, error, message",
    [
        (lambda pipe: pipe[-1], TypeError, "expects a fitted sklearn Pipeline"),
        (
            lambda pipe: pipe[:-1],
            ValueError,
            "last step must be a sampler of codes",
        ),
        (lambda pipe: pipe[1:], ValueError, "has no ShiftSemiNMF"),
        (
            lambda pipe: make_pipeline(pipe[0], _NoInverse(), pipe[-1]),
            TypeError,
            "has no inverse_transform",
        ),
        (
            lambda pipe: make_pipeline(_primitives(), IntegrateFireSampler()),
            NotFittedError,
            "not fitted yet",
        ),
    ],
)
def test_generate_rejects_unusable_pipelines(pipe, make, error, message):
    with pytest.raises(error, match=message):
        generate(make(pipe), 2)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"y": "a"}, r"Unknown class label\(s\) \['a'\]"),
        ({"y": [0, 7]}, "Unknown class label"),
        ({"n_samples": 0}, "at least one sample"),
    ],
)
def test_generate_rejects_bad_requests(pipe, kwargs, message):
    kwargs = {"n_samples": 2, **kwargs}
    with pytest.raises(ValueError, match=message):
        generate(pipe, **kwargs)


def test_velocity_to_position_is_a_cumulative_sum():
    rng = np.random.RandomState(0)
    V = rng.standard_normal((3, 2, 10))
    assert_allclose(velocity_to_position(V), np.cumsum(V, axis=-1))
    assert_allclose(velocity_to_position(V, dt=0.5), 0.5 * np.cumsum(V, axis=-1))
    assert_allclose(velocity_to_position(V[:, 0]), np.cumsum(V[:, 0], axis=-1))
    assert velocity_to_position(V.astype(np.float32)).dtype == np.float32
    assert velocity_to_position(np.ones((1, 1, 3), dtype=int)).dtype == np.float64


def test_velocity_to_position_ignores_the_padding():
    V = np.ones((2, 1, 5))
    V[0, 0, 3:] = 7.0  # not zero, but padding all the same: length 3
    held = velocity_to_position(V, lengths=[3, 0])
    assert_array_equal(held[0, 0], [1, 2, 3, 3, 3])
    assert_array_equal(held[1, 0], 0.0)  # an empty trajectory stays at the origin
    cut = velocity_to_position(V, lengths=np.array([3.0, 5.0]), after_end="nan")
    assert_array_equal(cut[0, 0], [1, 2, 3, np.nan, np.nan])
    assert_array_equal(cut[1, 0], [1, 2, 3, 4, 5])
    assert_array_equal(V[0, 0], [1, 1, 1, 7, 7])


def test_velocity_to_position_of_a_list_keeps_the_lengths():
    positions = velocity_to_position([np.ones((2, 3)), np.ones((2, 5))])
    assert [p.shape for p in positions] == [(2, 3), (2, 5)]
    assert_array_equal(positions[1][0], [1, 2, 3, 4, 5])


@pytest.mark.parametrize(
    "X, kwargs, message",
    [
        (np.ones((2, 1, 4)), {"lengths": [1]}, r"shape \(2,\)"),
        (np.ones((2, 1, 4)), {"lengths": [1, 5]}, r"lie in \[0, 4\]"),
        (np.ones((2, 1, 4)), {"lengths": [1, -1]}, r"lie in \[0, 4\]"),
        (np.ones((2, 1, 4)), {"lengths": [1.5, 2]}, "whole numbers"),
        (np.ones((2, 1, 4)), {"dt": 0}, r"'dt' parameter .* \(0.0, inf\)"),
        (np.ones((2, 1, 4)), {"dt": True}, "'dt' parameter"),
        (np.ones((2, 1, 4)), {"after_end": "zero"}, "'after_end' parameter"),
        (np.ones((2, 1, 4, 1)), {}, "ndim=4"),
        (np.array([["a", "b"]]), {}, "real numeric array"),
        ([np.ones((2, 3))], {"lengths": [3]}, "lengths must be None for a list"),
        (np.full((1, 2, 3), np.nan), {}, "NaN or infinity"),
        ([np.array([[1.0, np.inf]])], {}, "NaN or infinity"),
    ],
)
def test_velocity_to_position_rejects_bad_input(X, kwargs, message):
    with pytest.raises(ValueError, match=message):
        velocity_to_position(X, **kwargs)


def test_velocity_to_position_ignores_nan_in_the_padding():
    V = np.array([[[1.0, 1.0, np.nan]]])
    np.testing.assert_array_equal(velocity_to_position(V, lengths=[2])[0, 0], [1, 2, 2])


def test_make_generator_refuses_unknown_names_and_lower_layers():
    from shiftnmf import make_generator

    with pytest.raises(ValueError, match="'generator' parameter"):
        make_generator("best")
    with pytest.raises(TypeError, match="'primitives' parameter"):
        make_generator(primitives="ShiftSemiNMF")
