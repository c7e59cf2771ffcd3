"""What a fit holds in memory: long samples start without dense codes, and the
codes leave the solver as events."""

import tracemalloc
import warnings

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.primitives import _restarts, _solver, _tiles
from shiftnmf.primitives._convolution import (
    codes_major,
    dense_codes,
    event_samples,
    find_events,
)
from shiftnmf.primitives._rows import training_rows

L, WIDTH, K = 16, 32.0, 20


@pytest.fixture(scope="module")
def long_rows():
    """A recording of 100,000 steps laid out as tiles, and the model's terms."""
    X = make_motion_primitives(
        n_samples=1, n_timesteps=100_000, atom_length=L, n_events=3000,
        noise=0.01, random_state=0,
    ).data  # fmt: skip
    rows = training_rows(X, X.dtype, L, WIDTH, inside=True)
    assert rows.tiles is not None
    terms = ShiftSemiNMF(n_components=K, atom_length=L)._terms(rows.V, 0.1)
    # Bytes of the rows' codes as a dense float64 array, (n_rows, K, T).
    dense = rows.V.shape[0] * K * rows.V.shape[2] * 8
    return X, rows, terms, dense


def traced_peak(function):
    """The result of ``function()`` and the peak of NumPy's memory during it."""
    # A first, untraced call compiles the kernels (with an empty numba cache
    # the compiler's own allocations would be traced too).
    function()
    tracemalloc.start()
    try:
        result = function()
        return result, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_a_tiled_fit_starts_without_dense_codes(long_rows):
    _, rows, terms, dense = long_rows
    run, peak = traced_peak(
        lambda: _restarts.fit(
            rows,
            terms,
            K,
            np.random.RandomState(0),
            n_init=1,
            max_iter=0,
            tol=0,
            reseed=False,
        )  # fmt: skip
    )
    # The start holds arrays of the data's size (the residual), not codes at
    # every step: noise codes cost several dense arrays (six on main).
    assert peak < dense / 3, (peak, dense)
    assert run.codes.k.size == 0
    assert run.objective[0] == pytest.approx(
        0.5 * np.sum(rows.V[:, :, : rows.tiles.core] ** 2)
    )


def test_the_first_iterations_of_a_tiled_fit_hold_no_dense_codes(long_rows):
    X, _, _, dense = long_rows
    model = ShiftSemiNMF(n_components=K, atom_length=L, max_iter=3, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, peak = traced_peak(lambda: model.fit(X))
    # Their codes are events at about a quarter of the entries (16 bytes each):
    # the three sets a step holds (previous, current and new codes) come to
    # about two dense arrays; main's start held seven.
    assert peak < 3 * dense, (peak, dense)
    assert np.all(np.diff(model.objective_) <= 0)


def test_the_noise_start_is_one_argument_away(long_rows):
    _, rows, terms, _ = long_rows
    options = dict(n_init=1, max_iter=5, tol=0, reseed=False)
    noise = _restarts.fit(
        rows, terms, K, np.random.RandomState(0), initial_codes="noise", **options
    )
    # The method's start: noise primitives, then noise codes at every entry.
    rng = np.random.RandomState(0)
    W0 = _restarts.initial_primitives(rng, K, rows.V.shape[1], L, rows.V.dtype)
    H0 = _restarts._initial_codes(rng, rows.V, K)
    W, H, objective, _, _ = _solver.fit(
        rows.V, W0, H0, terms, max_iter=5, tol=0, last_start=rows.last_start,
        tiles=rows.tiles, reseed_interval=0,
    )  # fmt: skip
    np.testing.assert_array_equal(noise.W, W)
    np.testing.assert_array_equal(dense_codes(noise.codes, K, rows.V.shape[2]), H)
    assert noise.objective == objective
    zero = _restarts.fit(rows, terms, K, np.random.RandomState(0), **options)
    assert zero.objective[0] != noise.objective[0]
    # Short samples start from the noise codes as they did.
    short = training_rows(rows.V[:40], rows.V.dtype, L, WIDTH, inside=True)
    assert short.tiles is None
    runs = [
        _restarts.fit(short, terms, K, np.random.RandomState(1), **start, **options)
        for start in ({}, {"initial_codes": "noise"})
    ]
    assert runs[0].objective == runs[1].objective


def test_zero_codes_take_their_first_primitive_step_from_the_first_codes(long_rows):
    _, rows, terms, _ = long_rows
    W0 = _restarts.initial_primitives(np.random.RandomState(0), K, 2, L, np.float64)
    state = _solver.evaluate(rows.V, None, W0, terms, rows.tiles)
    assert state.events.k.size == 0
    assert _solver._first_primitive_step(state, rows.V.shape[2], terms) is None
    W, events, objective, _, _ = _solver.fit(
        rows.V, W0, None, terms, max_iter=1, tol=0, last_start=rows.last_start,
        tiles=rows.tiles, dense=False,
    )  # fmt: skip
    # The primitives moved in the first iteration, and F went down.
    assert not np.array_equal(W, W0) and objective[1] < objective[0]
    assert events.k.size > 0


def test_the_primitives_curvature_bound_reads_events_as_dense_codes():
    rng = np.random.default_rng(0)
    H = rng.random((7, 3, 50)) * (rng.random((7, 3, 50)) < 0.2)
    terms = _solver.Terms.build(50, 8, 0.1, 0.0, 16.0, None)
    n_fft = _solver._fft_length(50, 8)
    spectra = np.fft.rfft(H, n=n_fft, axis=2)
    expected = np.max(np.sum(np.abs(spectra) ** 2, axis=(0, 1)))
    bound = _solver.primitives_lipschitz(find_events(codes_major(H)), 3, 50, terms)
    assert bound == pytest.approx(expected, rel=1e-12)
    # Each sample's events in any order (as the code step writes them) give
    # the same bound.
    events = find_events(codes_major(H))
    order = np.lexsort((rng.random(events.k.size), event_samples(events)))
    shuffled = type(events)(
        events.k[order], events.t[order], events.value[order], events.start
    )
    assert _solver.primitives_lipschitz(shuffled, 3, 50, terms) == bound


def test_the_solver_returns_the_codes_as_events_or_dense():
    X = make_motion_primitives(n_samples=12, atom_length=L, random_state=0).data
    terms = ShiftSemiNMF(n_components=4, atom_length=L)._terms(X, 0.1)
    rng = np.random.RandomState(0)
    W0 = _restarts.initial_primitives(rng, 4, X.shape[1], L, X.dtype)
    H0 = _restarts._initial_codes(rng, X, 4)
    options = dict(max_iter=10, tol=0)
    W, H, objective, _, _ = _solver.fit(X, W0, H0, terms, **options)
    W_e, events, objective_e, _, _ = _solver.fit(
        X, W0, H0, terms, dense=False, **options
    )
    np.testing.assert_array_equal(W, W_e)
    assert objective == objective_e
    # In find_events' order: the same events, in the same order, as the dense codes'.
    for field, other in zip(events, find_events(codes_major(H)), strict=True):
        np.testing.assert_array_equal(field, other)


def test_every_row_of_a_tiled_fit_starts_at_zero_codes():
    """In a list with a long entry the short samples are rows beside the tiles;
    all start at zero, so F starts at the data's ``1/2 ||V||^2``."""
    rng = np.random.default_rng(0)
    samples = [rng.standard_normal((2, 90)), rng.standard_normal((2, 3000))]
    rows = training_rows(samples, np.float64, L, WIDTH, inside=True)
    assert rows.tiles is not None and rows.tiles.n_short == 1
    terms = ShiftSemiNMF(n_components=4, atom_length=L)._terms(rows.V, 0.1)
    run = _restarts.fit(
        rows, terms, 4, np.random.RandomState(0), n_init=1, max_iter=0, tol=0,
        reseed=False,
    )  # fmt: skip
    expected = 0.5 * sum(np.sum(x**2) for x in samples)
    assert run.objective[0] == pytest.approx(expected, rel=1e-12)


def test_dense_rows_are_dropped_from_the_codes_before(long_rows):
    _, rows, _, _ = long_rows
    tiles = rows.tiles
    rng = np.random.default_rng(0)
    n_rows, T = rows.V.shape[0], rows.V.shape[2]
    # Rows 0 and 3 hold codes at half their cores' entries, the others a few.
    H = np.zeros((n_rows, K, T))
    density = np.full(n_rows, 0.01)
    density[[0, 3]] = 0.5
    core = rng.random((n_rows, K, tiles.core)) < density[:, None, None]
    H[:, :, : tiles.core] = core * rng.random(core.shape)
    events = find_events(codes_major(H))
    kept, dense = _tiles.dense_rows_dropped(events, K, tiles, fraction=0.2)
    assert np.flatnonzero(dense).tolist() == [0, 3]
    H_kept = dense_codes(kept, K, T)
    np.testing.assert_array_equal(H_kept[dense], 0)
    np.testing.assert_array_equal(H_kept[~dense], H[~dense])
    # Without dense rows the events are handed back as they are.
    sparse = find_events(codes_major(np.where(dense[:, None, None], 0, H)))
    same, none = _tiles.dense_rows_dropped(sparse, K, tiles, fraction=0.2)
    assert same is sparse and not none.any()


def test_dropped_codes_before_are_let_go(long_rows, monkeypatch):
    X, _, _, dense = long_rows
    model = ShiftSemiNMF(n_components=K, atom_length=L, max_iter=4, random_state=0)
    found = _tiles.dense_rows_dropped

    def peak(fraction):
        monkeypatch.setattr(
            _solver, "dense_rows_dropped",
            lambda events, n_components, tiles: found(
                events, n_components, tiles, fraction
            ),
        )  # fmt: skip
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return traced_peak(lambda: model.fit(X))[1], model.objective_.copy()

    # Every row dropped (no momentum at all), against none.
    dropped, F_dropped = peak(0.0)
    kept, F_kept = peak(np.inf)
    # The codes of the first iterations are events at 13-20 % of the cores'
    # entries, 16 bytes each: the set no longer held is some fifth of a dense
    # float64 array of the codes (a leftover reference would keep it all).
    assert kept - dropped > dense / 8, (kept, dropped, dense)
    assert np.all(np.diff(F_dropped) <= 0) and np.all(np.diff(F_kept) <= 0)
    assert not np.array_equal(F_dropped, F_kept)


def test_events_in_their_own_maps_give_the_same_fit(monkeypatch):
    X = make_motion_primitives(
        n_samples=1, n_timesteps=6000, atom_length=L, n_events=200, noise=0.01,
        random_state=0,
    ).data  # fmt: skip

    def fit():
        model = ShiftSemiNMF(n_components=4, atom_length=L, max_iter=20, random_state=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return model.fit(X)

    heap = fit()
    # Every array of events mapped, however small.
    monkeypatch.setattr(_solver, "_MAPPED_BYTES", 0)
    mapped = fit()
    np.testing.assert_array_equal(mapped.objective_, heap.objective_)
    np.testing.assert_array_equal(mapped.components_, heap.components_)
    array = _solver._mapped(1000, np.int32)
    assert array.dtype == np.int32 and array.shape == (1000,)
    assert array.flags.writeable and array.flags.c_contiguous
    assert _solver._mapped(0, np.float64).shape == (0,)
