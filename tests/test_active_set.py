"""The active-set encode (``transform_algorithm="active_set"``): exact solves on
the events' support, checked against the objective's own optimality conditions
and against the projected-gradient encode."""

import copy
import pickle

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf._validation import data_lengths
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.primitives import _active_set, _solver
from shiftnmf.primitives._competition import triangular_kernel
from shiftnmf.primitives._convolution import reconstruct


@pytest.fixture(scope="module")
def data():
    return make_motion_primitives(n_samples=40, noise=0.02, random_state=0)


@pytest.fixture(scope="module")
def model(data):
    return ShiftSemiNMF(n_components=4, atom_length=16, random_state=0).fit(data.data)


# Where codes may start up to the end (boundary "open_end" or "cut"), the
# primitives of the last codes are cut by the end: A'A differs from the table
# there, and the encode takes that off (cut_tails).


@pytest.fixture(scope="module")
def ragged(data):
    """The synthetic trajectories, each ending 0 to 39 steps before the array."""
    X = data.data.copy()
    rng = np.random.RandomState(0)
    for n in range(len(X)):
        X[n, :, X.shape[2] - rng.randint(0, 40) :] = 0.0
    return X


@pytest.fixture(scope="module", params=["open_end", "cut"])
def open_model(request, ragged):
    return ShiftSemiNMF(
        n_components=4, atom_length=16, boundary=request.param, random_state=0
    ).fit(ragged)


def encode(model, X, algorithm, debias=False):
    return model.set_params(transform_algorithm=algorithm, debias=debias).transform(X)


def objective(model, X, H):
    """F of every sample, from the estimator's own evaluation of the codes."""
    Hk = np.ascontiguousarray(H.transpose(1, 0, 2))
    return _solver.evaluate(X, Hk, model.components_, model._terms(X)).f


def gradient(model, v, h):
    """dF/dH ``(K, T)`` of one sample from first principles, and the last step
    a code may start at: the data term's correlation with the primitives (the
    residual cut at the sample's end with ``boundary="open_end"``) and with
    ``end_weight`` times the residual's end point, the L1 weight and the
    competition's ``2 (z * s - h)``."""
    W = model.components_
    K, D, L = W.shape
    T = v.shape[1]
    length = data_lengths(v[None])[0]
    end = length if model.boundary == "open_end" else T
    last = {"inside": length - L, "open_end": length - 1, "cut": T - 1}
    residual = reconstruct(h[None], W)[0] - v
    residual[:, end:] = 0.0
    padded = np.concatenate([residual, np.zeros((D, L))], axis=1)
    G = np.stack([np.einsum("kdl,dl->k", W, padded[:, t : t + L]) for t in range(T)])
    # The end point's term: each code's primitive, cut at the end, summed.
    sums = np.stack([W[:, :, : max(end - t, 0)].sum(axis=2) for t in range(T)])
    G += model.end_weight * sums @ residual.sum(axis=1)
    z = triangular_kernel(model.competition_width)
    smoothed = np.convolve(h.sum(axis=0), z, mode="same")
    return G.T + model.alpha_ + 2 * model.competition * (smoothed - h), last[
        model.boundary
    ]


def assert_no_single_code_can_lower_the_objective(model, X, H):
    for n in range(len(X)):
        g, last = gradient(model, X[n], H[n])
        assert not H[n][:, last + 1 :].any()  # no code starts after the last start
        g, h = g[:, : last + 1], H[n][:, : last + 1]
        scale = np.abs(g[h == 0]).max()
        assert g[h == 0].min() >= -1e-9 * scale  # no zero code wants to grow
        assert np.abs(g[h > 0]).max() <= 1e-4 * scale  # stationary on the events


def test_no_single_code_can_lower_the_objective(model, data):
    X = data.data[:10]
    assert_no_single_code_can_lower_the_objective(
        model, X, encode(model, X, "active_set")
    )


def test_the_objective_is_no_higher_than_the_gradient_encode(model, data):
    X = data.data
    exact = objective(model, X, encode(model, X, "active_set"))
    steps = objective(model, X, encode(model, X, "gradient"))
    assert exact.mean() <= steps.mean() * (1 + 1e-4)
    # Not a copy of the gradient encode's codes: both reach their own points.
    assert not np.allclose(exact, steps)


@pytest.mark.parametrize("end_weight", [0.0, 0.1])
@pytest.mark.parametrize("boundary", ["inside", "open_end"])
def test_without_competition_the_codes_are_the_global_minimum(
    ragged, boundary, end_weight
):
    # Without the competition F is convex, so the encode stops without moving
    # events; its codes must then be the minimum that an independent bounded
    # quasi-Newton solve of the same F finds.
    from scipy.optimize import minimize

    model = ShiftSemiNMF(n_components=4, atom_length=16, competition=0.0,
                         boundary=boundary, end_weight=end_weight,
                         random_state=0).fit(ragged)  # fmt: skip
    X = ragged[[0, 5, 6, 8]]
    H = encode(model, X, "active_set")
    K, T = H.shape[1:]
    if boundary == "open_end":  # events whose primitive the end cuts are tested
        n, _, t = np.nonzero(H)
        assert np.any(t > data_lengths(X)[n] - model.atom_length)
    for n in range(len(X)):
        last = gradient(model, X[n], H[n])[1]
        bounds = [
            (0, None) if t <= last else (0, 0) for k in range(K) for t in range(T)
        ]

        def f_and_grad(flat, v=X[n], last=last):
            h = flat.reshape(K, T)
            residual = reconstruct(h[None], model.components_)[0] - v
            if boundary == "open_end":
                residual[:, last + 1 :] = 0.0
            f = 0.5 * np.sum(residual**2) + model.alpha_ * h.sum()
            f += 0.5 * model.end_weight * np.sum(residual.sum(axis=1) ** 2)
            g = gradient(model, v, h)[0]
            g[:, last + 1 :] = 0.0
            return f, g.ravel()

        ours = f_and_grad(H[n].ravel())[0]
        assert np.isclose(ours, objective(model, X[n : n + 1], H[n : n + 1])[0])
        reference = minimize(
            f_and_grad, np.zeros(K * T), jac=True, method="L-BFGS-B",
            bounds=bounds, options=dict(maxiter=5000, ftol=1e-15, gtol=1e-12),
        )  # fmt: skip
        assert ours <= reference.fun * (1 + 1e-9)
        assert np.allclose(H[n], reference.x.reshape(K, T), atol=1e-4 * H[n].max())


def test_planted_events_are_recovered():
    data = make_motion_primitives(n_samples=30, noise=0.0, random_state=3)
    model = ShiftSemiNMF(
        n_components=4, atom_length=16, transform_algorithm="active_set",
        random_state=0,
    ).fit(data.data)  # fmt: skip
    R = model.inverse_transform(model.transform(data.data))
    error = np.sum((R - data.data) ** 2) / np.sum(data.data**2)
    assert error < 0.05


def test_codes_depend_on_the_sample_alone(model, data):
    X = data.data[:12]
    H = encode(model, X, "active_set", debias=True)
    np.testing.assert_array_equal(encode(model, X[5:6], "active_set", True), H[5:6])
    np.testing.assert_array_equal(encode(model, X[::-1], "active_set", True), H[::-1])
    two = model.set_params(n_jobs=2).transform(X)
    model.set_params(n_jobs=None)
    np.testing.assert_array_equal(two, H)


@pytest.mark.parametrize("n_jobs", [None, 2])
def test_codes_do_not_depend_on_the_chunks_of_samples(model, data, monkeypatch, n_jobs):
    X = data.data[:10]
    H = encode(model, X, "active_set")
    # Chunks of 3 samples, handed to two threads as each finishes.
    monkeypatch.setattr(_active_set, "_CHUNK", 3)
    chunked = encode(model.set_params(n_jobs=n_jobs), X, "active_set")
    model.set_params(n_jobs=None)
    np.testing.assert_array_equal(chunked, H)


def test_float32_codes_stay_float32(model, data):
    X = data.data[:6]
    H64 = encode(model, X, "active_set")
    H32 = encode(model, X.astype(np.float32), "active_set")
    assert H32.dtype == np.float32
    np.testing.assert_array_equal(H32 > 0, H64 > 0)
    np.testing.assert_allclose(H32, H64, rtol=1e-3, atol=1e-4)


def test_samples_with_too_many_events_are_left_to_the_gradient_encode(
    model, data, monkeypatch
):
    X = data.data[:4]
    steps = encode(model, X, "gradient")
    monkeypatch.setattr(_active_set, "MAX_EVENTS", 1)
    np.testing.assert_array_equal(encode(model, X, "active_set"), steps)


def test_the_caller_s_data_is_not_changed(model, data):
    X = data.data[:5].copy()
    before = X.copy()
    encode(model, X, "active_set", debias=True)
    np.testing.assert_array_equal(X, before)


@pytest.mark.parametrize(
    "setting, message",
    [
        ({"path_weight": 1e-3}, "pen-path"),
    ],
)
def test_what_it_cannot_solve_is_a_value_error(data, setting, message):
    model = ShiftSemiNMF(
        n_components=2, atom_length=16, max_iter=5,
        transform_algorithm="active_set", **setting,
    )  # fmt: skip
    with pytest.raises(ValueError, match=message):
        model.fit(data.data[:5])


def test_models_saved_before_the_parameter_load(model):
    state = model.__getstate__()
    del state["transform_algorithm"]
    old = pickle.loads(pickle.dumps(model))
    old.__dict__.clear()
    old.__setstate__(state)
    assert old.transform_algorithm == "gradient"
    assert old.transform(np.zeros((1, 2, 100))).shape == (1, 4, 100)


@pytest.mark.parametrize(
    "params", [{}, {"boundary": "open_end", "slow_speed": 0.3}], ids=["inside", "open"]
)
def test_long_samples_are_encoded_window_by_window(data, params):
    from shiftnmf.primitives._long_samples import window_sizes

    model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0, **params)
    model.fit(data.data)
    core, margin = window_sizes(model.atom_length, model.competition_width)
    long = make_motion_primitives(
        n_samples=1, n_timesteps=2 * (core + 2 * margin) + 200, n_events=60,
        random_state=0,
    ).data  # fmt: skip
    errors = {}
    for algorithm in ("gradient", "active_set"):
        R = model.inverse_transform(encode(model, long, algorithm, debias=True))
        errors[algorithm] = np.sum((R - long) ** 2) / np.sum(long**2)
    assert errors["active_set"] <= 1.1 * errors["gradient"]
    assert errors["active_set"] < 0.05


def test_an_unknown_algorithm_is_refused(data):
    with pytest.raises(ValueError, match="transform_algorithm"):
        ShiftSemiNMF(n_components=2, transform_algorithm="fast").fit(data.data[:5])


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda X: np.where(np.arange(X.shape[2]) == 5, np.nan, X), "NaN"),
        (lambda X: np.where(np.arange(X.shape[2]) == 5, np.inf, X), "infinity"),
        (lambda X: np.concatenate([X, X[:, :1]], axis=1), "channel|features"),
        (lambda X: X[:, :, :10], "atom_length|fewer"),
    ],
    ids=["nan", "inf", "channels", "too short"],
)
def test_bad_input_is_refused_before_the_encode(model, data, change, message):
    model.set_params(transform_algorithm="active_set")
    with pytest.raises(ValueError, match=message):
        model.transform(change(data.data[:3]))


def test_the_tails_are_the_products_the_end_cuts_off():
    W = np.random.RandomState(0).normal(size=(3, 2, 5))
    tails = _active_set.cut_tails(W)
    for k1, k2, u1, u2 in [(0, 1, 2, 4), (2, 2, 1, 1), (1, 0, 4, 0), (0, 0, 0, 0)]:
        n = min(5 - u1, 5 - u2)
        expected = np.sum(W[k1, :, u1 : u1 + n] * W[k2, :, u2 : u2 + n])
        assert np.isclose(tails[k1, k2, u1, u2], expected)


def test_the_matrix_near_the_end_is_that_of_the_cut_primitives():
    # Every entry of A'A between two codes, from the explicit columns of A
    # (each primitive placed at its start and cut at the sample's end).
    W = np.random.RandomState(1).normal(size=(2, 3, 6))
    T, end = 20, 17
    table, reach = _active_set.hessian_table(W, 0.0, 1.0)
    gram = (
        table,
        reach,
        _active_set.cut_tails(W),
        end,
        _active_set.column_sums(W),
        0.0,
    )

    def column(k, t):
        a = np.zeros((3, T + 6))
        a[:, t : t + 6] = W[k]
        return a[:, :end].ravel()

    for k1, t1, k2, t2 in [
        (0, 16, 1, 14),
        (1, 12, 1, 12),
        (0, 5, 1, 8),
        (1, 11, 0, 16),
    ]:
        expected = column(k1, t1) @ column(k2, t2)
        assert np.isclose(_active_set._entry(gram, k1, t1, k2, t2), expected)


def test_open_codes_no_single_code_can_lower_the_objective(open_model, ragged):
    X = ragged[:10]
    H = encode(open_model, X, "active_set")
    assert_no_single_code_can_lower_the_objective(open_model, X, H)
    if open_model.boundary == "open_end":
        # Some events lie where the end cuts their primitive: the case is tested.
        n, _, t = np.nonzero(H)
        assert np.any(t > data_lengths(X)[n] - open_model.atom_length)


@pytest.mark.parametrize("slow_speed", [None, 0.3])
def test_open_codes_are_no_worse_than_the_gradient_encode(
    open_model, ragged, slow_speed
):
    X = ragged
    open_model.set_params(slow_speed=slow_speed)
    exact = objective(open_model, X, encode(open_model, X, "active_set"))
    steps = objective(open_model, X, encode(open_model, X, "gradient"))
    open_model.set_params(slow_speed=None)
    assert exact.mean() <= steps.mean() * (1 + 1e-4)
    assert not np.allclose(exact, steps)


def test_open_codes_do_not_depend_on_threads_or_neighbours(open_model, ragged):
    X = ragged[:10]
    H = encode(open_model, X, "active_set")
    two = encode(open_model.set_params(n_jobs=2), X[::-1], "active_set")[::-1]
    open_model.set_params(n_jobs=None)
    np.testing.assert_array_equal(two, H)
    # A still sample has no codes; one that moves for a few steps, fewer
    # than a primitive's length, has codes only before its end.
    still = X[:3].copy()
    still[0] = 0.0
    still[1, :, 10:] = 0.0
    H = encode(open_model, still, "active_set")
    assert not H[0].any()
    assert H[1].any() and not H[1][:, 10:].any()


# The end point's term (end_weight) couples every code of a sample with every
# other through the end point of their reconstruction.


@pytest.fixture(scope="module", params=["inside", "open_end"])
def end_model(request, ragged):
    return ShiftSemiNMF(
        n_components=4, atom_length=16, boundary=request.param, end_weight=0.1,
        random_state=0,
    ).fit(ragged)  # fmt: skip


def test_end_point_codes_no_single_code_can_lower_the_objective(end_model, ragged):
    X = ragged[:10]
    H = encode(end_model, X, "active_set")
    assert_no_single_code_can_lower_the_objective(end_model, X, H)
    # The term is in the objective: without it the codes would be others.
    plain = encode(copy.deepcopy(end_model).set_params(end_weight=0.0), X, "active_set")
    assert not np.array_equal(H > 0, plain > 0)


def test_end_point_codes_are_no_worse_than_the_gradient_encode(end_model, ragged):
    exact = objective(end_model, ragged, encode(end_model, ragged, "active_set"))
    steps = objective(end_model, ragged, encode(end_model, ragged, "gradient"))
    # Coupled through the end point, the codes of a sample have more local
    # minima, and each encode reaches its own: one of these 40 samples ends
    # 5 % higher by the exact solves (inside); over all, they end no higher.
    assert np.mean(exact <= steps * (1 + 1e-9)) >= 0.5
    assert exact.mean() <= steps.mean() * (1 + 1e-3)
