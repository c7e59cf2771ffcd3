"""Tests of activations_to_events and events_to_activations."""

import numpy as np
import pandas as pd
import pytest

from shiftnmf import activations_to_events, events_to_activations


def sparse_code(shape=(4, 3, 20), density=0.1, seed=0, dtype=np.float64):
    rng = np.random.default_rng(seed)
    H = rng.exponential(size=shape) * (rng.random(shape) < density)
    return H.astype(dtype)


def test_one_row_per_nonzero_activation():
    H = sparse_code()
    events = activations_to_events(H)
    assert list(events.columns) == ["sample", "primitive", "onset", "amplitude"]
    assert len(events) == np.count_nonzero(H)
    for row in events.itertuples():
        assert H[row.sample, row.primitive, row.onset] == row.amplitude
    assert (events["amplitude"] > 0).all()
    for column in ["sample", "primitive", "onset"]:
        assert events[column].dtype == np.int64


def test_events_are_sorted_by_sample_then_onset():
    H = np.zeros((2, 2, 4))
    H[1, 0, 3] = 1.0
    H[0, 1, 0] = 2.0
    H[0, 0, 2] = 3.0
    H[0, 1, 2] = 4.0
    events = activations_to_events(H)
    assert events[["sample", "onset", "primitive"]].values.tolist() == [
        [0, 0, 1],
        [0, 2, 0],
        [0, 2, 1],
        [1, 3, 0],
    ]
    assert events["amplitude"].tolist() == [2.0, 3.0, 4.0, 1.0]


def test_labels_follow_the_samples():
    H = sparse_code(seed=1)
    y = np.array(["a", "b", "c", "d"])
    events = activations_to_events(H, y)
    assert (events["label"] == y[events["sample"]]).all()
    assert set(events["label"]) == {y[i] for i in np.flatnonzero(H.any(axis=(1, 2)))}


def test_threshold_keeps_only_larger_activations():
    H = np.array([[[0.0, 0.1, 0.5, 0.2]]])
    assert activations_to_events(H, threshold=0.2)["onset"].tolist() == [2]
    assert activations_to_events(H)["onset"].tolist() == [1, 2, 3]


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_round_trip_is_exact(dtype):
    H = sparse_code(shape=(5, 2, 30), seed=2, dtype=dtype)
    H[-1] = 0.0  # a last sample without events is kept through the shape record
    H[:, :, -3:] = 0.0
    events = activations_to_events(H)
    back = events_to_activations(events)
    assert back.dtype == dtype
    np.testing.assert_array_equal(back, H)


def test_round_trip_survives_filtering_with_the_recorded_shape():
    H = sparse_code(seed=3)
    events = activations_to_events(H)
    only_first = events[events["primitive"] == 0]
    back = events_to_activations(only_first)
    assert back.shape == H.shape
    np.testing.assert_array_equal(back[:, 0], H[:, 0])
    assert not back[:, 1:].any()


def test_shapes_are_inferred_without_a_recorded_shape():
    events = pd.DataFrame(
        {"sample": [0, 2], "primitive": [1, 0], "onset": [4, 0], "amplitude": [1, 2]}
    )
    H = events_to_activations(events)
    assert H.shape == (3, 2, 5)
    assert H.dtype == np.float64
    assert (H[0, 1, 4], H[2, 0, 0], H.sum()) == (1.0, 2.0, 3.0)
    assert events_to_activations(events, 4, 3, 10).shape == (4, 3, 10)


def test_empty_events():
    events = activations_to_events(np.zeros((2, 3, 4)))
    assert len(events) == 0
    assert events_to_activations(events).shape == (2, 3, 4)
    events.attrs.clear()
    assert events_to_activations(events).shape == (0, 0, 0)


def test_two_dimensional_H_is_one_component():
    H = np.array([[0.0, 1.0, 0.0], [2.0, 0.0, 0.0]])
    events = activations_to_events(H)
    assert events["primitive"].tolist() == [0, 0]
    np.testing.assert_array_equal(events_to_activations(events), H[:, None, :])


def test_variable_length_list_is_padded():
    codes = [np.array([[0.0, 1.0]]), np.array([[0.0, 0.0, 0.0, 3.0]])]
    events = activations_to_events(codes)
    assert events[["sample", "onset"]].values.tolist() == [[0, 1], [1, 3]]
    assert events_to_activations(events).shape == (2, 1, 4)


def test_extra_columns_are_ignored_and_input_is_not_mutated():
    H = sparse_code(seed=4)
    H_before = H.copy()
    events = activations_to_events(H, y=[0, 1, 0, 1])
    events_before = events.copy()
    events_to_activations(events)
    np.testing.assert_array_equal(H, H_before)
    pd.testing.assert_frame_equal(events, events_before)


def test_nullable_integer_columns_are_accepted():
    events = activations_to_events(sparse_code(seed=6))
    nullable = events.astype({"sample": "Int64", "onset": "Int32"})
    np.testing.assert_array_equal(
        events_to_activations(nullable), events_to_activations(events)
    )
    nullable.loc[0, "onset"] = pd.NA
    with pytest.raises(ValueError, match="'onset' has missing values"):
        events_to_activations(nullable)


def test_float_index_columns_holding_whole_numbers_are_accepted():
    events = activations_to_events(sparse_code(seed=5))
    as_float = events.astype({"onset": float})
    np.testing.assert_array_equal(
        events_to_activations(as_float), events_to_activations(events)
    )


@pytest.mark.parametrize(
    "H, match",
    [
        (-np.ones((2, 2, 3)), "non-negative"),
        (np.full((1, 1, 2), np.nan), "NaN"),
        (np.full((1, 1, 2), np.inf), "infinity"),
        (np.ones(3), "shape"),
        (np.ones((1, 1, 1, 1)), "shape"),
    ],
)
def test_bad_activations(H, match):
    with pytest.raises(ValueError, match=match):
        activations_to_events(H)


@pytest.mark.parametrize("threshold", [-0.1, np.nan, np.inf, "0", True])
def test_bad_threshold(threshold):
    with pytest.raises(ValueError, match="threshold"):
        activations_to_events(np.ones((1, 1, 2)), threshold=threshold)


def test_labels_must_match_the_samples():
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        activations_to_events(np.ones((2, 1, 3)), y=[0, 1, 2])


def _events(**columns):
    data = {"sample": [0, 1], "primitive": [0, 1], "onset": [2, 3]}
    data["amplitude"] = [1.0, 2.0]
    data.update(columns)
    return pd.DataFrame(data)


@pytest.mark.parametrize(
    "events, kwargs, error, match",
    [
        (_events(amplitude=[1.0, -2.0]), {}, ValueError, "non-negative"),
        (_events(amplitude=[1.0, np.nan]), {}, ValueError, "finite"),
        (_events(amplitude=["x", "y"]), {}, ValueError, "numeric"),
        (_events(amplitude=[True, False]), {}, ValueError, "numeric"),
        (_events(onset=[2, -1]), {}, ValueError, "'onset'.*>= 0"),
        (_events(onset=[2.0, 3.5]), {}, ValueError, "'onset'.*integer"),
        (_events(sample=["0", "1"]), {}, ValueError, "'sample'.*integer"),
        (_events(), {"n_timesteps": 3}, ValueError, "'onset' has index 3"),
        (_events(), {"n_samples": 1}, ValueError, "'sample' has index 1"),
        (_events(), {"n_components": -1}, ValueError, r"'n_components'.*\[0, inf\)"),
        (_events(), {"n_components": 2.0}, TypeError, "int"),
        (_events(sample=[0, 0], primitive=[1, 1], onset=[3, 3]), {}, ValueError,
         "more than once"),
        ({"sample": [0]}, {}, TypeError, "DataFrame"),
    ],
)  # fmt: skip
def test_bad_events(events, kwargs, error, match):
    with pytest.raises(error, match=match):
        events_to_activations(events, **kwargs)


def test_missing_columns_are_named():
    events = _events().drop(columns=["onset", "amplitude"])
    with pytest.raises(ValueError, match=r"\['onset', 'amplitude'\]"):
        events_to_activations(events)


def test_recorded_shape_is_checked_against_the_events():
    events = activations_to_events(np.ones((1, 1, 2)))
    grown = pd.concat([events, _events().iloc[[1]]], ignore_index=True)
    grown.attrs = dict(events.attrs)
    with pytest.raises(ValueError, match="out of range"):
        events_to_activations(grown)
