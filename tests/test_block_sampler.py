"""BlockSampler: new codes of ongoing activities as mosaics of training blocks,
checked against what the stationary bootstrap must keep and must not copy."""

import numpy as np
import pytest

from shiftnmf import (
    BlockSampler,
    ResidualNoise,
    ShiftSemiNMF,
    generate,
    make_generator,
)
from shiftnmf.datasets import make_rhythmic_motion
from shiftnmf.generation import _blocks

SOURCES = ["anchored", "random", "matched"]


def _stationary_codes(n_samples=30, n_components=3, n_timesteps=80, seed=0):
    """Events at random steps with random amplitudes; each primitive 1 is
    followed by a primitive 2 three steps later, as one movement of two parts."""
    rng = np.random.RandomState(seed)
    H = np.zeros((n_samples, n_components, n_timesteps))
    for n in range(n_samples):
        times = rng.choice(n_timesteps, size=6, replace=False)
        H[n, 0, times] = rng.uniform(0.5, 2.0, size=6)
        pairs = rng.choice(n_timesteps - 3, size=3, replace=False)
        H[n, 1, pairs] = 1.0 + n
        H[n, 2, pairs + 3] = 1.0 + n
    return H


@pytest.fixture(scope="module")
def codes():
    H = _stationary_codes()
    y = np.repeat([0, 1], 15)
    H[y == 1] *= 3.0  # the classes differ in size
    return H, y


def test_block_plan_tiles_the_window_with_geometric_lengths():
    rng = np.random.RandomState(0)
    for _ in range(100):
        starts, lengths, sources = _blocks.block_plan(rng, (5, 84), 8.0)
        # The blocks follow each other without gap or overlap, over the window.
        assert starts[0] == 5 and starts[-1] + lengths[-1] == 85
        np.testing.assert_array_equal(starts[1:], starts[:-1] + lengths[:-1])
        assert ((sources >= 5) & (sources <= 84)).all()
    # On a long window (where cutting the last block does not matter) the
    # lengths are geometric: mean B, and P(length = 1) = 1 / B.
    _, lengths, sources = _blocks.block_plan(rng, (0, 79_999), 8.0)
    assert abs(lengths.mean() - 8.0) < 0.2
    assert abs(np.mean(lengths == 1) - 1 / 8.0) < 0.01
    # Sources uniform over the window.
    assert abs(sources.mean() / 80_000 - 0.5) < 0.02


def test_copied_blocks_are_the_source_shifted_and_wrapped_round_the_window():
    H = np.zeros((2, 2, 20))
    H[1, 0, [2, 5, 9]] = [1.0, 2.0, 3.0]
    H[1, 1, 18] = 4.0
    events = _blocks.series_events(H)
    window = (2, 18)  # 17 steps
    # One block over the whole window from step 5 of series 1: a rotation.
    plan = (np.array([2]), np.array([17]), np.array([5]))
    k, t, a = _blocks.copy_blocks(events, np.array([1]), plan, window)
    got = sorted(zip(t.tolist(), k.tolist(), a.tolist(), strict=True))
    assert got == [(2, 0, 2.0), (6, 0, 3.0), (15, 1, 4.0), (16, 0, 1.0)]
    # Two blocks: steps 2-5 of the new series from 9-12, then 6-18 from 17-...
    plan = (np.array([2, 6]), np.array([4, 13]), np.array([9, 17]))
    k, t, a = _blocks.copy_blocks(events, np.array([1, 1]), plan, window)
    got = sorted(zip(t.tolist(), k.tolist(), a.tolist(), strict=True))
    # Block 1: step 9 -> 2. Block 2 reads 17, 18, 2, ..., 12: 18 -> 7,
    # 2 -> 8, 5 -> 11, 9 -> 15.
    assert got == [(2, 0, 3.0), (7, 1, 4.0), (8, 0, 1.0), (11, 0, 2.0), (15, 0, 3.0)]


@pytest.mark.parametrize("source", SOURCES)
def test_every_generated_event_is_an_event_of_its_class(codes, source):
    H, y = codes
    sampler = BlockSampler(block_length=10, source=source, random_state=0)
    sampler.fit(H, y)
    generated, labels = sampler.sample(40, y=[0, 1] * 20)
    np.testing.assert_array_equal(labels, [0, 1] * 20)
    for c in (0, 1):
        members = H[y == c]
        known = {(k, members[n, k, t]) for n, k, t in np.argwhere(members)}
        for series in generated[labels == c]:
            k, t = np.nonzero(series)
            assert {(kk, series[kk, tt]) for kk, tt in zip(k, t, strict=True)} <= known
            w = sampler.window_[c]
            assert t.min() >= w[0] and t.max() <= w[1]


@pytest.mark.parametrize("source", SOURCES)
def test_density_amplitudes_and_energy_are_those_of_the_class(codes, source):
    H, y = codes
    # Matched joins follow dense stretches with dense ones: here, where every
    # series' events cluster by chance, 5 to 16 % more pairs over three seeds.
    low, high = (0.9, 1.1) if source != "matched" else (0.9, 1.2)
    sampler = BlockSampler(source=source, random_state=0).fit(H, y)
    for c in (0, 1):
        generated, _ = sampler.sample(600, y=c)
        real = H[y == c]
        for part in range(3):
            ratio = (
                np.count_nonzero(generated[:, part])
                / len(generated)
                / (np.count_nonzero(real[:, part]) / len(real))
            )
            assert low < ratio < high
        energy = (generated**2).sum() / len(generated) / ((real**2).sum() / len(real))
        assert low - 0.05 < energy < high + 0.05


@pytest.mark.parametrize("source", SOURCES)
def test_blocks_keep_events_that_belong_together(codes, source):
    H, y = codes
    # In the training codes every primitive 1 has its primitive 2 three
    # steps later, with the same amplitude.
    for B, least in ((40, 0.85), (4, 0.2)):
        sampler = BlockSampler(block_length=B, source=source, random_state=1)
        sampler.fit(H, y)
        generated, _ = sampler.sample(300, y=0)
        first = np.nonzero(generated[:, 1, :-3])
        kept = generated[:, 2, 3:][first] == generated[:, 1, :-3][first]
        # A pair is split only where a block ends within its three steps.
        assert kept.mean() > least
        assert kept.mean() < 1.0 if B == 4 else True


@pytest.mark.parametrize("source", SOURCES)
def test_generated_series_mix_several_training_series(codes, source):
    H, y = codes
    sampler = BlockSampler(source=source, random_state=0).fit(H, y)
    generated, _ = sampler.sample(200, y=0)
    real = H[y == 0]
    # The amplitude of primitive 1 names the training series it came from.
    owners = [np.unique(g[1][g[1] > 0]) for g in generated]
    assert np.mean([len(o) for o in owners if len(o)]) > 1.5
    # Few events sit where they sat in any one training series.
    shares = [
        max(np.mean(r[np.nonzero(g)] == g[np.nonzero(g)]) for r in real)
        for g in generated
        if g.any()
    ]
    assert np.mean(shares) < 0.5


def test_same_random_state_same_codes_and_nothing_mutated(codes):
    H, y = codes
    H0, y0 = H.copy(), y.copy()
    a = BlockSampler(random_state=3).fit(H, y).sample(10, y=1)[0]
    b = BlockSampler(random_state=3).fit(H, y).sample(10, y=1)[0]
    c = BlockSampler(random_state=4).fit(H, y).sample(10, y=1)[0]
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    np.testing.assert_array_equal(H, H0)
    np.testing.assert_array_equal(y, y0)


def test_two_dimensional_codes_are_one_primitive():
    H = _stationary_codes(n_components=3)[:, 0]
    sampler = BlockSampler(random_state=0).fit(H, [0] * len(H))
    generated, _ = sampler.sample(5)
    assert generated.shape == (5, 1, H.shape[1])


def test_bad_input_raises_clear_errors(codes):
    H, y = codes
    with pytest.raises(ValueError, match="requires y"):
        BlockSampler().fit(H, None)
    with pytest.raises(ValueError, match="[Nn]egative"):
        BlockSampler().fit(-H, y)
    bad = H.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        BlockSampler().fit(bad, y)
    bad[0, 0, 0] = np.inf
    with pytest.raises(ValueError, match="infinity"):
        BlockSampler().fit(bad, y)
    with pytest.raises(ValueError, match="dim"):
        BlockSampler().fit(H[..., None], y)
    with pytest.raises(ValueError, match="inconsistent|samples"):
        BlockSampler().fit(H, y[:-1])
    with pytest.raises(ValueError, match="no events"):
        BlockSampler().fit(np.where((y == 1)[:, None, None], H, 0.0), y)
    with pytest.raises(ValueError, match="block_length"):
        BlockSampler(block_length=0).fit(H, y)
    with pytest.raises(ValueError, match="source"):
        BlockSampler(source="nearest").fit(H, y)
    with pytest.raises(ValueError, match="context_length"):
        BlockSampler(context_length=0).fit(H, y)
    sampler = BlockSampler().fit(H, y)
    with pytest.raises(ValueError, match="7"):
        sampler.sample(3, y=7)
    with pytest.raises(ValueError, match="n_samples"):
        sampler.sample(0)


def test_make_generator_blocks_generates_every_class():
    data = make_rhythmic_motion(n_per_class=6, random_state=0)
    primitives = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0)
    pipe = make_generator("blocks", primitives=primitives, random_state=0)
    pipe.fit(data.data, data.target)
    X, labels = generate(
        pipe, 9, y=np.repeat(np.unique(data.target), 3), random_state=0
    )
    assert X.shape == (9,) + data.data.shape[1:]
    for c in np.unique(labels):
        assert np.abs(X[labels == c]).sum(axis=(1, 2)).min() > 0
    # The identity alignment leaves every series where it was.
    assert np.all(pipe[1].offsets_ == 0) and np.all(pipe[1].stretches_ == 1)


def _two_event_codes():
    """Primitive 0 early, primitive 1 late, in every series; an event's
    amplitude names its series."""
    rng = np.random.RandomState(0)
    H = np.zeros((20, 2, 80))
    for n in range(20):
        H[n, 0, rng.randint(10, 21)] = 1.0 + n
        H[n, 1, rng.randint(50, 61)] = 1.0 + n
    return H, np.zeros(20, dtype=int)


def test_anchored_blocks_without_a_neighborhood_keep_every_event_at_its_time():
    H, y = _two_event_codes()
    anchored = BlockSampler(block_length=6, neighborhood=0, random_state=0)
    generated, _ = anchored.fit(H, y).sample(200)
    assert np.all(anchored.reach_ == 0)
    for g in generated:
        for k, t in zip(*np.nonzero(g), strict=True):
            # The same event, at the same step, in the training series whose
            # amplitude it has.
            assert H[int(g[k, t]) - 1, k, t] == g[k, t]
    assert set(np.nonzero(generated[:, 0])[1]) <= set(range(10, 21))
    assert set(np.nonzero(generated[:, 1])[1]) <= set(range(50, 61))
    # Series still mix: both events rarely come from one training series.
    both = [g for g in generated if g[0].any() and g[1].any()]
    assert np.mean([g[0].max() == g[1].max() for g in both]) < 0.3
    # Unanchored blocks move the events over the whole window.
    free = BlockSampler(block_length=6, source="random", random_state=0).fit(H, y)
    free, _ = free.sample(200)
    assert np.nonzero(free[:, 0])[1].max() > 30


@pytest.mark.parametrize("neighborhood, reach", [(0.25, 2), (0.5, 4), (1.0, 8)])
def test_anchored_blocks_move_events_by_at_most_their_reach(neighborhood, reach):
    H, y = _two_event_codes()
    sampler = BlockSampler(block_length=8, neighborhood=neighborhood, random_state=0)
    generated, _ = sampler.fit(H, y).sample(300)
    assert sampler.reach_.tolist() == [reach]
    moves = []
    for g in generated:
        for k, t in zip(*np.nonzero(g), strict=True):
            # The event of the series its amplitude names, copied from within
            # the reach of its own step.
            source = int(round(g[k, t])) - 1
            moves.append(t - np.flatnonzero(H[source, k])[0])
    moves = np.array(moves)
    assert np.abs(moves).max() <= reach
    # Every move within the reach happens, both ways.
    assert set(moves.tolist()) == set(range(-reach, reach + 1))
    # Moved blocks still keep every event's primitive: none lands where the
    # other primitive's events are.
    assert set(np.nonzero(generated[:, 0])[1]) <= set(range(10 - reach, 21 + reach))
    assert set(np.nonzero(generated[:, 1])[1]) <= set(range(50 - reach, 61 + reach))


def test_a_moved_block_stays_within_the_window_and_is_never_wrapped():
    rng = np.random.RandomState(0)
    for reach in (1, 3, 20):
        for _ in range(200):
            starts, lengths, sources = _blocks.block_plan(
                rng, (5, 84), 8.0, anchored=True, reach=reach
            )
            assert (sources >= 5).all() and (sources + lengths <= 85).all()
            assert (np.abs(sources - starts) <= reach).all()
    # Reach 0 is the plain anchored plan, draw for draw.
    a = _blocks.block_plan(np.random.RandomState(1), (0, 99), 6.0, True, 0)
    b = _blocks.block_plan(np.random.RandomState(1), (0, 99), 6.0, True)
    for x, z in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, z)
    np.testing.assert_array_equal(a[0], a[2])


def test_the_neighborhood_is_for_anchored_blocks_only():
    H, y = _two_event_codes()
    for source in ("random", "matched"):
        sampler = BlockSampler(source=source, neighborhood=1.0).fit(H, y)
        assert np.all(sampler.reach_ == 0)
    for bad in (-0.1, np.nan, np.inf, "wide"):
        with pytest.raises(ValueError, match="neighborhood"):
            BlockSampler(neighborhood=bad).fit(H, y)


def test_dense_codes_of_basic_motions_keep_their_energy(basic_motions_dir):
    # The real data set, in CI; see tests/conftest.py.
    from shiftnmf.datasets import load_basic_motions

    X, y = load_basic_motions(basic_motions_dir, subset="train", return_X_y=True)
    X = X / X.std(axis=(0, 2), keepdims=True)
    nmf = ShiftSemiNMF(
        n_components=16, atom_length=16, alpha=0.02, alpha_scale="max",
        competition=0.0, random_state=0,
    ).fit(X)  # fmt: skip
    H = nmf.transform(X)
    assert np.count_nonzero(H) / len(H) > 50  # dense: tens of events per series
    rebuilt = nmf.inverse_transform(H)
    noise = ResidualNoise(random_state=0).fit(X - rebuilt, y)
    sampler = BlockSampler(random_state=0).fit(H, y)
    for c in np.unique(y):
        codes, _ = sampler.sample(200, y=c)
        generated = nmf.inverse_transform(codes)
        ratio = np.mean(generated**2) / np.mean(rebuilt[y == c] ** 2)
        # Blocks keep the class's events; only their overlaps at the joins
        # are new.
        assert 0.75 < ratio < 1.25, (c, ratio)
        # With what the codes leave out added back, every class's energy is
        # within 20 % of the real class's (issue 25's target; measured
        # 0.85-0.95, where the codes alone give Standing 0.34).
        noisy = generated + noise.sample(200, y=c)[0]
        real = np.mean(noisy**2) / np.mean(X[y == c] ** 2)
        assert 0.8 < real < 1.2, (c, real)


def test_matched_joins_keep_the_rhythm_that_random_starts_break():
    # One primitive every 10 steps from a random phase: blocks of 4 steps on
    # average from random starts break the period at almost every join;
    # matched joins continue it.
    rng = np.random.RandomState(0)
    H = np.zeros((30, 1, 100))
    for n in range(30):
        H[n, 0, rng.randint(10) :: 10] = rng.uniform(0.5, 2.0)
    y = np.zeros(30, dtype=int)

    def on_period(source):
        sampler = BlockSampler(block_length=4, source=source, random_state=0)
        generated, _ = sampler.fit(H, y).sample(100)
        gaps = np.concatenate([np.diff(np.flatnonzero(g[0])) for g in generated])
        return np.mean(gaps == 10)

    assert on_period("matched") > 0.9
    assert on_period("random") < 0.5


@pytest.mark.parametrize("source", SOURCES)
def test_series_shorter_than_the_smoothing_are_sampled(source):
    # Matched joins smooth over 7 steps; a 5-step series must still work.
    H = np.zeros((6, 2, 5))
    H[np.arange(6), np.arange(6) % 2, np.arange(6) % 5] = 1.0
    sampler = BlockSampler(block_length=1, source=source, random_state=0)
    generated, _ = sampler.fit(H, [0] * 6).sample(20)
    assert generated.shape == (20, 2, 5) and generated.any()


def test_make_generator_blocks_local_copies_from_a_quarter_block_about():
    data = make_rhythmic_motion(n_per_class=6, random_state=0)
    primitives = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0)
    pipe = make_generator("blocks-local", primitives=primitives, random_state=0)
    pipe.fit(data.data, data.target)
    sampler = pipe[-1]
    assert sampler.source == "anchored" and sampler.neighborhood == 0.25
    np.testing.assert_array_equal(
        sampler.reach_, np.floor(0.25 * sampler.block_length_).astype(int)
    )
    assert sampler.reach_.min() >= 1  # windows of 100 steps or so: blocks of 12
    X, labels = generate(pipe, 6, y=np.repeat(np.unique(data.target), 2))
    assert X.shape == (6,) + data.data.shape[1:] and np.all(np.abs(X).sum(axis=(1, 2)))
