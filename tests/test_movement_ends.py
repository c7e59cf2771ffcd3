"""Where movements coded without an end end: open-end primitives cut as in training."""

import pickle
import warnings

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError

from shiftnmf import ShiftSemiNMF, generate, make_generator
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.primitives._convolution import Events
from shiftnmf.primitives._movement_ends import end_overhang, movement_ends

L = 12
# Steps each planted primitive runs past the end of the samples it closes.
OVERHANG = np.array([3, 6, 9])


def _events(samples):
    """:class:`Events` of ``samples``, a list of ``[(k, t), ...]`` per sample."""
    start = np.cumsum([0] + [len(s) for s in samples])
    pairs = np.array([e for s in samples for e in s], dtype=np.int64).reshape(-1, 2)
    k, t = pairs.T
    return Events(k, t, np.ones(k.size), start)


def test_end_overhang_is_the_median_over_the_samples_each_primitive_closed():
    # Sample 0 and 1 end on primitive 0 (overhangs 2 and 4), sample 2 on
    # primitive 1 (overhang 5), sample 3 has no event; primitive 2 closes
    # none and gets the median over the samples (4).
    events = _events([[(1, 0), (0, 20)], [(0, 30), (1, 5)], [(1, 10)], []])
    ends = np.array([20 + L - 2, 30 + L - 4, 10 + L - 5, 40])
    np.testing.assert_array_equal(end_overhang(events, ends, L, 3), [3, 5, 4])


def test_end_overhang_is_never_negative():
    events = _events([[(0, 0)]])
    np.testing.assert_array_equal(end_overhang(events, np.array([L + 5]), L, 2), [0, 0])


def test_movement_ends_from_the_last_event_and_its_primitive():
    H = np.zeros((4, 2, 40))
    H[0, 0, 5], H[0, 1, 20] = 1.0, 1.0  # ends on primitive 1: 20 + L - 6
    H[1, 0, 30], H[1, 1, 30] = 1.0, 1.0  # both last: the later end (primitive 0)
    H[2, 1, 38] = 1.0  # past the array: cut at T
    np.testing.assert_array_equal(
        movement_ends(H, np.array([2, 6]), L), [20 + L - 6, 30 + L - 2, 40, 0]
    )
    # An overhang as long as the primitive still leaves the event's own step.
    np.testing.assert_array_equal(movement_ends(H[:1], np.array([0, L]), L), [21])


@pytest.fixture(scope="module")
def planted():
    """Samples cut ``OVERHANG[k]`` steps before their last planted event's end."""
    d = make_motion_primitives(
        n_samples=60, n_components=3, atom_length=L, n_timesteps=80,
        n_events=3, random_state=0,
    )  # fmt: skip
    series, ends = [], []
    for x, h in zip(d.data, d.activations, strict=True):
        k, t = np.nonzero(h)
        last = np.argmax(t)
        end = t[last] + L - OVERHANG[k[last]]
        series.append(x[:, :end])
        ends.append(end)
    return series, np.array(ends)


def _fit(X, **params):
    model = ShiftSemiNMF(
        n_components=3, atom_length=L, competition=0.0, max_iter=60,
        random_state=0, **params,
    )  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return model.fit(X)


def test_open_end_learns_where_each_primitive_was_cut(planted):
    series, ends = planted
    model = _fit(series, boundary="open_end")
    # The learnt primitives come in any order, each up to a step's lag.
    np.testing.assert_allclose(np.sort(model.end_overhang_), OVERHANG, atol=1)
    codes = model.transform(series)
    found = model.movement_ends(codes)
    assert np.mean(np.abs(found - ends) <= 1) >= 0.9
    # Ended after their last primitive, they would run on by 3 to 9 steps.
    naive = ShiftSemiNMF.movement_ends(_fit(series, boundary="cut"), codes)
    assert np.mean(np.abs(naive - ends) <= 1) < 0.2


@pytest.mark.parametrize("boundary", ["inside", "cut"])
def test_other_boundaries_end_with_the_last_primitive(planted, boundary):
    series, _ = planted
    model = _fit(series, boundary=boundary)
    np.testing.assert_array_equal(model.end_overhang_, 0)


def test_series_of_one_length_run_to_the_array_end():
    d = make_motion_primitives(n_samples=20, n_components=3, atom_length=L,
                               n_timesteps=60, random_state=1)  # fmt: skip
    np.testing.assert_array_equal(_fit(d.data, boundary="open_end").end_overhang_, 0)


def test_partial_fit_has_no_overhang(planted):
    series, _ = planted
    model = _fit(series, boundary="open_end")
    d = make_motion_primitives(n_samples=10, n_components=3, atom_length=L,
                               n_timesteps=60, random_state=1)  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model.partial_fit(d.data)
    np.testing.assert_array_equal(model.end_overhang_, 0)


def test_generate_ends_open_end_movements(planted):
    series, _ = planted
    labels = np.arange(len(series)) % 2
    pipe = make_generator(primitives=_fit(series, boundary="open_end"), random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pipe.fit(series, labels)
    V, _ = generate(pipe, 20, random_state=0)
    codes, _ = pipe[-1].sample(20, random_state=0)
    whole = pipe[:-1].inverse_transform(codes)
    ends = pipe[0].movement_ends(pipe[1].inverse_transform(codes))
    before = np.arange(V.shape[2]) < ends[:, None, None]
    np.testing.assert_array_equal(V, np.where(before, whole, 0.0))
    # Drawn whole, some would run on past their end.
    assert np.any(whole[~np.broadcast_to(before, whole.shape)] != 0)


def test_generate_of_inside_codes_draws_them_whole(planted):
    series, _ = planted
    labels = np.arange(len(series)) % 2
    pipe = make_generator(primitives=_fit(series), random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pipe.fit(series, labels)
    V, _ = generate(pipe, 20, random_state=0)
    codes, _ = pipe[-1].sample(20, random_state=0)
    np.testing.assert_array_equal(V, pipe[:-1].inverse_transform(codes))


def test_models_saved_before_the_overhang_end_with_their_last_primitive(planted):
    series, _ = planted
    model = _fit(series, boundary="open_end")
    state = model.__getstate__()
    del state["end_overhang_"]
    old = ShiftSemiNMF.__new__(ShiftSemiNMF)
    old.__setstate__(state)
    np.testing.assert_array_equal(old.end_overhang_, 0)
    loaded = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(loaded.end_overhang_, model.end_overhang_)


@pytest.mark.parametrize(
    "codes, message",
    [
        (-np.ones((1, 3, 20)), ">= 0"),
        (np.ones((1, 2, 20)), "n_components=3"),
        (np.full((1, 3, 20), np.nan), "NaN"),
    ],
)
def test_movement_ends_refuses_bad_codes(planted, codes, message):
    model = _fit(planted[0], boundary="open_end")
    with pytest.raises(ValueError, match=message):
        model.movement_ends(codes)


def test_movement_ends_needs_a_fitted_model():
    with pytest.raises(NotFittedError):
        ShiftSemiNMF().movement_ends(np.zeros((1, 20, 40)))


def test_movement_ends_does_not_change_the_codes(planted):
    model = _fit(planted[0], boundary="open_end")
    codes = model.transform(planted[0])
    kept = codes.copy()
    model.movement_ends(codes)
    np.testing.assert_array_equal(codes, kept)
