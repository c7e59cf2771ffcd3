"""``slow_speed``: a lower L1 weight where a sample moves slowly.

The weight's scale is checked against its definition written out step by
step, the objective of a fit against the equations, and the behaviour it is
for: a small, slow event that the uniform weight leaves out is kept.
"""

import copy

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.primitives import _tiles
from shiftnmf.primitives._encoding import encode_in_one_piece
from shiftnmf.primitives._long_samples import window_sizes
from shiftnmf.primitives._rows import last_starts
from shiftnmf.primitives._slow_strokes import row_peaks, slow_field
from shiftnmf.primitives._solver import debias

from ._reference import competition as reference_competition
from ._reference import reconstruct as reference_reconstruct

L = 16


@pytest.fixture(scope="module")
def planted():
    return make_motion_primitives(
        n_samples=40, n_components=3, n_timesteps=120, atom_length=L,
        n_events=3, random_state=0,
    )  # fmt: skip


@pytest.fixture(scope="module")
def fitted(planted):
    model = ShiftSemiNMF(
        n_components=3, atom_length=L, slow_speed=0.3, random_state=0,
        fit_transform_codes="fit",
    )  # fmt: skip
    return model, model.fit_transform(planted.data)


def reference_scale(V, atom_length, slow_speed, slow_floor):
    """``g[n, t]`` of the definition, one sample and step at a time."""
    N, _, T = V.shape
    g = np.ones((N, T))
    for n in range(N):
        speed = [np.linalg.norm(V[n, :, t]) for t in range(T)]
        peak = max(speed)
        if peak == 0:
            continue
        for t in range(T):
            mean = sum(speed[t : t + atom_length]) / atom_length
            g[n, t] = min(1.0, max(slow_floor, mean / (slow_speed * peak)))
    return g


def weighted_objective(V, H, model):
    """F of codes ``H`` of ``V`` under ``model``'s terms, from the equations,
    with ``slow_speed=0.3`` and ``slow_floor=0.2``."""
    R = reference_reconstruct(H, model.components_)
    scale = reference_scale(V, L, 0.3, 0.2)
    return (
        0.5 * np.sum((V - R) ** 2)
        + model.alpha_ * np.einsum("nt,nkt->", scale, H)
        + model.competition * reference_competition(H, model._width())
    )


def test_the_field_is_the_definition_written_out():
    rng = np.random.default_rng(0)
    V = rng.standard_normal((3, 2, 40)) * np.linspace(1, 0.01, 40)
    V[2] = 0  # a sample that never moves keeps the uniform weight
    before = V.copy()
    field = slow_field(V, 8, 0.6, 0.3, 0.2)
    np.testing.assert_allclose(field, 0.6 * (reference_scale(V, 8, 0.3, 0.2) - 1))
    np.testing.assert_array_equal(V, before)
    assert field.dtype == np.float64
    assert slow_field(V.astype(np.float32), 8, 0.6, 0.3, 0.2).dtype == np.float64
    # The weight falls with the speed and stops at the floor.
    assert field[0, 0] == 0 and field[0, -1] == pytest.approx(0.6 * (0.2 - 1))
    np.testing.assert_array_equal(field[2], 0)
    # Against a peak twice the sample's own, as for a part of a longer sample:
    # the same field with a slow speed twice as high.
    peak = 2 * np.linalg.norm(V, axis=1).max(axis=1)
    np.testing.assert_allclose(
        slow_field(V, 8, 0.6, 0.3, 0.2, peak), slow_field(V, 8, 0.6, 0.6, 0.2)
    )


def test_rows_share_their_samples_peak():
    rng = np.random.default_rng(1)
    V = rng.standard_normal((5, 2, 30))
    V[3] *= 5
    sample = np.array([0, 1, 0, 1, 2])
    own = np.linalg.norm(V, axis=1).max(axis=1)
    expected = [max(own[0], own[2]), max(own[1], own[3])]
    np.testing.assert_allclose(
        row_peaks(V, sample),
        [expected[0], expected[1], expected[0], expected[1], own[4]],
    )


def test_the_fit_minimises_the_weighted_objective(planted, fitted):
    model, H = fitted
    objective = model.objective_
    assert np.all(np.diff(objective) <= 1e-10 * np.abs(objective[:-1]))
    V = planted.data
    F = weighted_objective(V, H, model)
    assert objective[-1] == pytest.approx(F, rel=1e-9)
    scale = reference_scale(V, L, 0.3, 0.2)
    # Some events lie where the weight is lowered, so F is not the uniform one.
    uniform = F + model.alpha_ * np.einsum("nt,nkt->", 1 - scale, H)
    assert uniform > F * (1 + 1e-6)


def test_a_small_slow_event_is_kept(fitted):
    model = fitted[0]
    W = model.components_
    V = np.zeros((1, W.shape[1], 120))
    V[0, :, 10 : 10 + L] += 3.0 * W[0]
    V[0, :, 70 : 70 + L] += 0.2 * W[1]  # below alpha = 0.6: not worth an event
    late = slice(62, 79)
    uniform = copy.deepcopy(model).set_params(slow_speed=None)
    assert not uniform.transform(V)[0, :, late].any()
    codes = model.transform(V)[0]
    assert codes[1, late].max() > 0.1
    assert codes[0, 5:16].max() > 2.5


def test_debiasing_drops_the_lowered_weight(planted, fitted):
    model = fitted[0]
    V = planted.data[:5].astype(np.float64)
    W = model.components_.astype(np.float64)
    H = model.transform(V)
    terms = model._terms(V)
    uniform = ShiftSemiNMF(atom_length=L)._terms(V)
    options = dict(max_iter=1000, tol=1e-12)
    np.testing.assert_allclose(
        debias(V, W, H, terms, **options), debias(V, W, H, uniform, **options)
    )


def test_results_do_not_depend_on_n_jobs(planted, fitted):
    model = fitted[0]
    one = model.transform(planted.data)
    two = model.set_params(n_jobs=2).transform(planted.data)
    model.set_params(n_jobs=None)
    np.testing.assert_array_equal(one, two)


def test_the_exact_encode_finds_the_weighted_minimum(planted):
    # Without the competition F is convex: the active-set encode's codes must
    # be the minimum of the weighted objective that an independent bounded
    # quasi-Newton solve finds.
    from scipy.optimize import minimize

    model = ShiftSemiNMF(
        n_components=3, atom_length=L, competition=0.0, slow_speed=0.3,
        transform_algorithm="active_set", debias=False, random_state=0,
    ).fit(planted.data)  # fmt: skip
    X = planted.data[:3]
    H = model.transform(X)
    W = model.components_
    K, T = H.shape[1:]
    last = T - L
    bounds = [(0, None) if t <= last else (0, 0) for k in range(K) for t in range(T)]
    weight = model.alpha_ * reference_scale(X, L, 0.3, 0.2)
    assert H.any() and (weight < model.alpha_ * 0.99).any()
    for n in range(len(X)):

        def f_and_grad(flat, v=X[n], w=weight[n]):
            h = flat.reshape(K, T)
            residual = reference_reconstruct(h[None], W)[0] - v
            g = np.zeros((K, T))
            for t in range(last + 1):
                g[:, t] = np.einsum("kdl,dl->k", W, residual[:, t : t + L]) + w[t]
            return 0.5 * np.sum(residual**2) + np.sum(w * h), g.ravel()

        ours = f_and_grad(H[n].ravel())[0]
        reference = minimize(
            f_and_grad, np.zeros(K * T), jac=True, method="L-BFGS-B",
            bounds=bounds, options=dict(maxiter=5000, ftol=1e-15, gtol=1e-12),
        )  # fmt: skip
        assert ours <= reference.fun * (1 + 1e-9)
        np.testing.assert_allclose(
            H[n], reference.x.reshape(K, T), atol=1e-4 * H[n].max()
        )


def test_the_exact_encode_keeps_the_small_slow_event(fitted):
    model = copy.deepcopy(fitted[0]).set_params(transform_algorithm="active_set")
    W = model.components_
    V = np.zeros((1, W.shape[1], 120))
    V[0, :, 10 : 10 + L] += 3.0 * W[0]
    V[0, :, 70 : 70 + L] += 0.2 * W[1]
    assert model.transform(V)[0, 1, 62:79].max() > 0.1
    assert not model.set_params(slow_speed=None).transform(V)[0, :, 62:79].any()


@pytest.fixture(scope="module")
def loud_then_quiet():
    """One long recording whose first fifth moves four times as fast as the rest.

    Its later tiles and windows do not hold its peak speed: measured against
    their own, their slow parts would be others.
    """
    d = make_motion_primitives(
        n_samples=1, n_components=3, n_timesteps=4000, atom_length=L,
        n_events=160, noise=0.01, random_state=1,
    )  # fmt: skip
    V = d.data.copy()
    V[:, :, :800] *= 4.0
    return V


def test_a_recording_fitted_as_tiles_minimises_the_whole_samples_objective(
    loud_then_quiet,
):
    V = loud_then_quiet
    assert _tiles.plan(np.array([V.shape[2]]), L, 2.0 * L) is not None
    model = ShiftSemiNMF(
        n_components=3, atom_length=L, slow_speed=0.3, max_iter=30, tol=0,
        random_state=0, fit_transform_codes="fit",
    )  # fmt: skip
    H = model.fit_transform(V)
    objective = model.objective_
    assert np.all(np.diff(objective) <= 1e-10 * np.abs(objective[:-1]))
    assert objective[-1] == pytest.approx(weighted_objective(V, H, model), rel=1e-9)
    scale = reference_scale(V, L, 0.3, 0.2)
    # Events lie where only the whole sample's peak lowers the weight.
    quiet = np.zeros_like(scale, dtype=bool)
    quiet[:, 1000:] = True
    assert (H.sum(axis=1) * (scale < 0.99) * quiet).sum() > 0


def test_a_tiled_fit_does_not_depend_on_threads_and_runs_in_float32(
    loud_then_quiet,
):
    V = loud_then_quiet[:, :, :2000]
    options = dict(
        n_components=3, atom_length=L, slow_speed=0.3, max_iter=10, tol=0,
        random_state=0,
    )  # fmt: skip
    one = ShiftSemiNMF(**options).fit(V)
    two = ShiftSemiNMF(n_jobs=2, **options).fit(V)
    np.testing.assert_array_equal(one.components_, two.components_)
    np.testing.assert_array_equal(one.objective_, two.objective_)
    single = ShiftSemiNMF(**options).fit(V.astype(np.float32))
    assert single.components_.dtype == np.float32
    assert single.objective_[-1] == pytest.approx(one.objective_[-1], rel=1e-3)


def test_a_recording_encoded_in_windows_weighs_as_in_one_piece(loud_then_quiet):
    V = loud_then_quiet
    letters = make_motion_primitives(
        n_samples=40, n_components=3, atom_length=L, noise=0.01, random_state=1
    ).data
    model = ShiftSemiNMF(
        n_components=3, atom_length=L, slow_speed=0.3, debias=False, random_state=0
    ).fit(letters)
    core, margin = window_sizes(L, model._width())
    assert V.shape[2] > 2 * (core + 2 * margin)  # so transform uses windows
    H = model.transform(V)
    whole = encode_in_one_piece(
        V, model.components_, model._terms(V), last_starts(V, L, inside=True),
        max_iter=model.transform_max_iter, tol=model.transform_tol, debias=False,
    )  # fmt: skip

    ours, in_one_piece = (weighted_objective(V, c, model) for c in (H, whole))
    assert ours < 1.002 * in_one_piece
    quiet = slice(1500, None)  # windows that never see the loud part
    np.testing.assert_allclose(
        H[0, :, quiet].sum(), whole[0, :, quiet].sum(), rtol=1e-3
    )


@pytest.mark.parametrize(
    "params",
    [
        {"slow_speed": 0.0},
        {"slow_speed": -0.3},
        {"slow_speed": np.nan},
        {"slow_floor": 0.0},
        {"slow_floor": 1.5},
        {"slow_floor": np.nan},
    ],
)
def test_bad_values_raise_value_error(planted, params):
    with pytest.raises(ValueError):
        ShiftSemiNMF(**{"atom_length": L, "slow_speed": 0.3, **params}).fit(
            planted.data[:5]
        )
