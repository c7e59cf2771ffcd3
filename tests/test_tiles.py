"""Long samples fitted as tiles: the layout, its exactness, and fits through it."""

import tracemalloc

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.metrics import match_primitives
from shiftnmf.primitives import _solver, _tiles
from shiftnmf.primitives._convolution import (
    codes_major,
    dense_codes,
    find_events,
    residual,
)

from . import _reference

L, WIDTH = 16, 32.0


def untile(H_rows, tiles, n_samples, n_timesteps):
    """The samples' codes ``(N, K, T)`` from their rows' codes."""
    H = np.zeros((n_samples, H_rows.shape[1], n_timesteps + tiles.n_timesteps))
    for row, (n, a) in enumerate(zip(tiles.sample, tiles.offset, strict=True)):
        span = tiles.core if row >= tiles.n_short else tiles.n_timesteps
        H[n, :, a : a + span] += H_rows[row, :, :span]
    return H[:, :, :n_timesteps]


def random_row_codes(tiles, last_start, K, rng, density=0.05):
    """Sparse non-negative codes of the rows, where the rows allow them."""
    n_rows, T = tiles.sample.size, tiles.n_timesteps
    H = rng.random((n_rows, K, T)) * (rng.random((n_rows, K, T)) < density)
    return np.where(np.arange(T) <= last_start[:, None, None], H, 0.0)


@pytest.fixture
def layout():
    """Two long samples and two short ones, as tiles, with data and codes."""
    rng = np.random.default_rng(0)
    lengths = np.array([900, 70, 1500, 100])
    X = np.zeros((4, 2, 1500))
    for n, length in enumerate(lengths):
        X[n, :, :length] = rng.standard_normal((2, length))
    tiles = _tiles.plan(lengths, L, WIDTH)
    last_start = _tiles.row_last_starts(tiles, lengths, L, inside=True)
    W = _solver.unit_normalize(rng.standard_normal((3, 2, L)))
    H_rows = random_row_codes(tiles, last_start, 3, rng)
    return X, lengths, tiles, last_start, W, H_rows


def test_no_tiles_without_long_samples():
    assert _tiles.plan(np.array([100, 182, 8 * 2 * L]), L, WIDTH) is None


def test_cores_tile_each_sample_and_passes_hold_no_neighbours(layout):
    _, lengths, tiles, _, _, _ = layout
    assert tiles.n_timesteps == 100 and tiles.core == 100 - L + 1  # the short max
    assert tiles.n_short == 2
    np.testing.assert_array_equal(tiles.sample[:2], [1, 3])
    for n in (0, 2):
        rows = np.flatnonzero(tiles.sample == n)
        offsets = np.sort(tiles.offset[rows])
        np.testing.assert_array_equal(offsets, np.arange(offsets.size) * tiles.core)
        assert offsets[-1] < lengths[n] <= offsets[-1] + tiles.core
    tiled = np.flatnonzero(tiles.tiled)
    for row in tiled:
        for neighbour, sign in ((tiles.before[row], -1), (tiles.after[row], 1)):
            if neighbour >= 0:
                assert tiles.sample[neighbour] == tiles.sample[row]
                assert tiles.offset[neighbour] == tiles.offset[row] + sign * tiles.core
    for rows, inner in tiles.passes:
        index = np.arange(tiles.sample.size)[rows]
        assert np.all(tiles.tiled[index[inner]])
        assert not np.isin(tiles.before[index], index).any()
        assert not np.isin(tiles.after[index], index).any()


def test_rows_hold_the_samples_data_and_codes_stay_in_the_cores(layout):
    X, lengths, tiles, last_start, _, _ = layout
    V = _tiles.tile_rows(X, tiles, X.dtype)
    for row, (n, a) in enumerate(zip(tiles.sample, tiles.offset, strict=True)):
        b = min(a + tiles.n_timesteps, X.shape[2])
        np.testing.assert_array_equal(V[row, :, : b - a], X[n, :, a:b])
    assert np.all(last_start[tiles.tiled] <= tiles.core - 1)
    # With boundary="inside" the last primitive of a sample ends at its end.
    for n in (0, 2):
        rows = tiles.sample == n
        assert np.max(tiles.offset[rows] + last_start[rows]) == lengths[n] - L


def test_fold_gives_each_row_the_whole_samples_residual(layout):
    X, _, tiles, _, W, H_rows = layout
    V = _tiles.tile_rows(X, tiles, X.dtype)
    E = _tiles.fold(residual(V, find_events(codes_major(H_rows)), W), V, tiles)
    H = untile(H_rows, tiles, 4, X.shape[2])
    E_whole = _reference.reconstruct(H, W) - X
    for row, (n, a) in enumerate(zip(tiles.sample, tiles.offset, strict=True)):
        b = min(a + tiles.n_timesteps, X.shape[2])
        np.testing.assert_allclose(E[row, :, : b - a], E_whole[n, :, a:b], atol=1e-12)
    expected = 0.5 * np.sum(E_whole**2)
    assert _tiles.squared_error(E, tiles) == pytest.approx(expected, rel=1e-12)


def test_row_penalties_sum_to_the_samples_and_the_field_is_their_gradient(layout):
    X, _, tiles, _, _, H_rows = layout
    terms = _solver.Terms.build(tiles.n_timesteps, L, 0.3, 0.2, WIDTH, None)
    events = find_events(codes_major(H_rows))
    parts = _tiles.row_penalties(events, tiles, terms)
    H = untile(H_rows, tiles, 4, X.shape[2])
    expected = 0.3 * H.sum() + 0.2 * _reference.competition(H, WIDTH)
    total = parts.own.sum() + 0.5 * parts.cross.sum()  # neighbours counted once
    assert total == pytest.approx(expected, rel=1e-12)
    # The field is d(penalty)/dH minus the row's own part: perturb one code of
    # a tile near its edge and compare with the change of the cross term.
    row = int(np.flatnonzero(tiles.before >= 0)[0])
    for t in (0, 5, tiles.core - 3):
        bumped = H_rows.copy()
        bumped[row, 1, t] += 1e-3
        again = _tiles.row_penalties(find_events(codes_major(bumped)), tiles, terms)
        change = again.cross[row] - parts.cross[row]
        assert change == pytest.approx(1e-3 * parts.field[row, t], rel=1e-9, abs=1e-15)
    # Only a competition reach into the tile feels its neighbours.
    m = int(WIDTH) - 1
    assert np.all(parts.field[:, m : tiles.core - m] == 0)
    # A pass's penalties are those rows' of the whole.
    rows, _ = tiles.passes[1]
    part = _tiles.row_penalties(events, tiles, terms, rows)
    np.testing.assert_allclose(part.own, parts.own[rows], rtol=1e-12)
    np.testing.assert_allclose(part.field, parts.field[rows], rtol=1e-12)


def test_the_field_can_come_from_the_neighbours_events_alone(layout):
    """The second pass reads its neighbours, the first pass's rows, from their
    own events: the same field as from the events of all rows."""
    _, _, tiles, last_start, _, H_rows = layout
    terms = _solver.Terms.build(tiles.n_timesteps, L, 0.3, 0.2, WIDTH, None)
    (first, _), (second, _) = tiles.passes
    H_new = H_rows.copy()
    H_new[first] = random_row_codes(tiles, last_start, 3, np.random.default_rng(5))[
        first
    ]
    H_joined = H_rows.copy()
    H_joined[first] = H_new[first]
    joined = _tiles.row_penalties(
        find_events(codes_major(H_joined)), tiles, terms, second, own=False
    )
    apart = _tiles.row_penalties(
        find_events(codes_major(H_rows)), tiles, terms, second, own=False,
        neighbours=find_events(codes_major(H_new[first])),
    )  # fmt: skip
    assert np.any(joined.field != 0)
    np.testing.assert_array_equal(apart.field, joined.field)
    np.testing.assert_array_equal(apart.cross, joined.cross)


def test_pass_data_is_the_sample_less_the_neighbours(layout):
    X, _, tiles, _, W, H_rows = layout
    V = _tiles.tile_rows(X, tiles, X.dtype)
    events = find_events(codes_major(H_rows))
    E = _tiles.fold(residual(V, events, W), V, tiles)
    own = residual(np.zeros_like(V), events, W)  # each row's own R
    for rows, inner in tiles.passes:
        data = _tiles.pass_data(
            V[rows], E[rows], find_events(codes_major(H_rows[rows])), W, inner.start
        )
        expected = V[rows].copy()
        expected[inner] = own[rows][inner] - E[rows][inner]  # V - R_neighbours
        np.testing.assert_allclose(data, expected, atol=1e-12)


@pytest.mark.parametrize("slow_speed", [0.0, 0.3])
def test_a_tiled_code_step_keeps_its_state_exact(layout, slow_speed):
    """After both passes, E and pen are those of the new codes, from scratch."""
    X, _, tiles, last_start, W, H_rows = layout
    V = _tiles.tile_rows(X, tiles, X.dtype)
    terms = _solver.Terms.build(
        tiles.n_timesteps, L, 0.3, 0.2, WIDTH, None, slow_speed=slow_speed,
        slow_floor=0.2,
    )  # fmt: skip
    slow = terms.slow_field(V, tiles)
    previous = _solver.evaluate(V, codes_major(H_rows), W, terms, tiles)
    rng = np.random.default_rng(1)
    H_now = random_row_codes(tiles, last_start, 3, rng)
    state = _solver.evaluate(V, codes_major(H_now), W, terms, tiles)
    n_rows = V.shape[0]
    momentum, step = np.full(n_rows, 2.0), np.full(n_rows, 0.05)
    # Taken first: the step brings the state's residual up to date in place.
    before = _solver._objective(state, tiles)
    new, _, _ = _solver.tiled_codes_step(
        V, state, previous, momentum, W, step, terms, last_start, tiles, slow
    )
    codes = codes_major(dense_codes(new.events, 3, V.shape[2]))
    fresh = _solver.evaluate(V, codes, W, terms, tiles)
    np.testing.assert_allclose(new.E, fresh.E, atol=1e-12)
    assert new.pen.sum() == pytest.approx(fresh.pen.sum(), rel=1e-12)
    np.testing.assert_allclose(new.own, fresh.own, rtol=1e-12, atol=1e-12)
    assert _solver._objective(new, tiles) < before


@pytest.fixture(scope="module")
def recording():
    """One long recording of planted primitives (160 events over 4000 steps)."""
    return make_motion_primitives(
        n_samples=1, n_timesteps=4000, atom_length=L, n_events=160, noise=0.01,
        random_state=1,
    )  # fmt: skip


def tiled_fit(X, max_iter=40, seed=0, competition=0.05, start="noise"):
    """A fit of the rows of ``X``'s tiles, from small noise codes or zero."""
    lengths = np.full(X.shape[0], X.shape[2])
    tiles = _tiles.plan(lengths, L, WIDTH)
    last_start = _tiles.row_last_starts(tiles, lengths, L, inside=True)
    V = _tiles.tile_rows(X, tiles, X.dtype)
    terms = _solver.Terms.build(tiles.n_timesteps, L, 0.1, competition, WIDTH, None)
    rng = np.random.default_rng(seed)
    W0 = _solver.unit_normalize(rng.standard_normal((4, X.shape[1], L)))
    H0 = None
    if start == "noise":
        H0 = 1e-3 * np.abs(rng.standard_normal((V.shape[0], 4, V.shape[2])))
    W, H, objective, _, _ = _solver.fit(
        V, W0, H0, terms, max_iter=max_iter, tol=0, last_start=last_start,
        tiles=tiles,
    )  # fmt: skip
    return W, untile(H, tiles, X.shape[0], X.shape[2]), np.array(objective)


def best_tiled_fit(X, max_iter, seeds=(0, 1, 2), start="noise"):
    """The fit of lowest objective over a few initialisations (as n_init)."""
    return min(
        (tiled_fit(X, max_iter, seed, start=start) for seed in seeds),
        key=lambda fit: fit[2][-1],
    )


@pytest.mark.parametrize("start", ["noise", "zero"])
def test_tiled_fit_reports_the_whole_samples_objective_and_never_raises_it(
    recording, start
):
    X = recording.data
    W, H, objective = tiled_fit(X, start=start)
    assert np.all(np.diff(objective) <= 1e-10 * objective[:-1])
    expected = _reference.objective(X, H, W, 0.1, 0.05, WIDTH)
    assert objective[-1] == pytest.approx(expected, rel=1e-10)


@pytest.mark.parametrize("start", ["noise", "zero"])
def test_tiled_fit_recovers_planted_primitives_across_the_tiles(recording, start):
    X = recording.data
    W, H, _ = best_tiled_fit(X, max_iter=150, start=start)
    _, _, similarity = match_primitives(recording.components, W)
    assert similarity.min() > 0.95, similarity
    # Events across the tiles' edges are reconstructed as well as the others.
    tiles = _tiles.plan(np.array([X.shape[2]]), L, WIDTH)
    E = (_reference.reconstruct(H, W) - X)[0]
    steps = np.arange(X.shape[2])
    near = np.abs((steps + L // 2) % tiles.core - L // 2) < L
    energy = (E**2).sum(axis=0)
    assert energy[near].mean() < 1.5 * energy[~near].mean()


@pytest.mark.parametrize("start", ["noise", "zero"])
def test_where_the_tiles_are_cut_barely_changes_the_fit(recording, start):
    X = recording.data
    shifted = np.concatenate([np.zeros((1, X.shape[1], 37)), X], axis=2)
    W, _, objective = best_tiled_fit(X, max_iter=150, start=start)
    W_shifted, _, objective_shifted = best_tiled_fit(shifted, 150, start=start)
    assert objective_shifted[-1] == pytest.approx(objective[-1], rel=0.01)
    assert match_primitives(W, W_shifted)[2].min() > 0.98


def test_fit_on_a_long_recording_matches_the_segmented_data(recording):
    """A recording and the same data cut into pieces reach the same quality."""
    X = recording.data
    pieces = X[0].reshape(X.shape[1], 20, -1).transpose(1, 0, 2)
    # The method's kernel: with the default narrow one, this recording's fit
    # ends in codes that a fresh encoding improves on by 15 %.
    options = dict(
        n_components=4, atom_length=L, alpha=0.1, competition=0.07,
        competition_width=WIDTH, n_init=5, random_state=0,
    )  # fmt: skip
    whole = ShiftSemiNMF(**options).fit(X)
    cut = ShiftSemiNMF(**options).fit(pieces)
    # The pieces cannot hold the primitives across their cuts: the whole
    # recording fits at least as well.
    assert whole.objective_[-1] < 1.02 * cut.objective_[-1]
    assert match_primitives(recording.components, whole.components_)[2].min() > 0.95
    np.testing.assert_allclose(
        whole.reconstruction_err_,
        np.linalg.norm(X - whole.inverse_transform(whole._encode(X, debias=False))),
        rtol=0.05,
    )


def test_fit_takes_a_mix_of_long_and_short_samples(recording):
    X = recording.data
    short = [X[0, :, a : a + 150] for a in range(0, 1500, 150)]
    mixed = short + [X[0, :, 1500:]]
    # The method's kernel, as in the test above: with the default narrow one
    # and the zero start of the tiled rows, one primitive of this recording is
    # found only to 0.92.
    options = dict(
        n_components=4, atom_length=L, alpha=0.1, competition=0.07,
        competition_width=WIDTH, n_init=5, random_state=0,
    )  # fmt: skip
    model = ShiftSemiNMF(**options).fit(mixed)
    assert model.n_features_in_ == 2
    assert match_primitives(recording.components, model.components_)[2].min() > 0.95
    H = model.transform(mixed)
    assert H.shape == (11, 4, 2500)
    again = ShiftSemiNMF(**options).fit(mixed)
    np.testing.assert_array_equal(again.components_, model.components_)


def test_tiled_fit_does_not_depend_on_threads():
    # Long enough for each pass to span two blocks of rows, one per thread.
    X = make_motion_primitives(
        n_samples=1, n_timesteps=30000, atom_length=L, n_events=1000, random_state=2
    ).data
    options = dict(n_components=4, atom_length=L, max_iter=30, random_state=0)
    one = ShiftSemiNMF(**options).fit(X)
    two = ShiftSemiNMF(**options, n_jobs=2).fit(X)
    np.testing.assert_array_equal(one.components_, two.components_)
    np.testing.assert_array_equal(one.objective_, two.objective_)


def test_tiled_fit_in_float32(recording):
    X = recording.data.astype(np.float32)
    options = dict(n_components=4, atom_length=L, alpha=0.1, random_state=0)
    model = ShiftSemiNMF(**options).fit(X)
    assert model.components_.dtype == np.float32
    assert np.all(np.diff(model.objective_) <= 1e-5 * model.objective_[:-1])


def test_fit_on_a_list_does_not_pad_its_short_entries_to_the_longest():
    rng = np.random.default_rng(0)
    short = [rng.standard_normal((2, 100)) for _ in range(200)]
    mixed = short + [rng.standard_normal((2, 100_000))]
    padded_mb = len(mixed) * 2 * 100_000 * 8 / 2**20  # 305 MB
    tracemalloc.start()
    model = ShiftSemiNMF(n_components=4, atom_length=L, max_iter=2).fit(mixed)
    peak_mb = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    assert peak_mb < padded_mb / 5, peak_mb
    assert model.n_iter_ == 2 and model.n_features_in_ == 2


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda x: x.__setitem__((0, 2000), np.nan), "NaN"),
        (lambda x: x.__setitem__((1, 5), np.inf), "infinity"),
    ],
)
def test_fit_on_a_list_with_long_entries_rejects_bad_values(change, message):
    rng = np.random.default_rng(0)
    long = rng.standard_normal((2, 5000))
    change(long)
    with pytest.raises(ValueError, match=message):
        ShiftSemiNMF(n_components=4, atom_length=L).fit(
            [rng.standard_normal((2, 90)), long]
        )


def test_fit_on_a_list_with_long_entries_checks_channels_and_lengths():
    rng = np.random.default_rng(0)
    long = rng.standard_normal((2, 5000))
    model = ShiftSemiNMF(n_components=4, atom_length=L)
    with pytest.raises(ValueError, match="channels"):
        model.fit([rng.standard_normal((3, 90)), long])
    with pytest.raises(ValueError, match="atom_length"):
        model.fit([rng.standard_normal((2, 10)), long])
    moving_briefly = np.zeros((2, 90))
    moving_briefly[:, :5] = 1.0
    with pytest.raises(ValueError, match="last non-zero step"):
        model.fit([moving_briefly, long])
    original = long.copy()
    model.set_params(max_iter=2).fit([rng.standard_normal((2, 90)), long])
    np.testing.assert_array_equal(long, original)  # nothing the caller passed moves
