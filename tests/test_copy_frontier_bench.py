"""The reference generators of ``benchmarks/bench_copy_frontier.py``.

The benchmark reads the library's generators against these, so each must
draw what its name says: replays are copies, noise of a typical
nearest-neighbour size leaves the copies, every draw is renormalised as
:func:`~shiftnmf.metrics.pen_shapes` normalises a path.
"""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from shiftnmf.metrics import copy_rate

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture(scope="module")
def bench():
    sys.path.insert(0, str(BENCHMARKS))
    try:
        spec = importlib.util.spec_from_file_location(
            "bench_copy_frontier", BENCHMARKS / "bench_copy_frontier.py"
        )
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(BENCHMARKS))
    return module


def _letters(rng, n=60, n_points=12):
    # Shapes in the layout of pen_shapes: x then y, centred, unit rms radius.
    t = np.linspace(0, 2 * np.pi, n_points, endpoint=False)
    radius = 1 + 0.2 * rng.standard_normal((n, 1))
    lift = 0.3 * rng.standard_normal((n, 1))
    xy = np.stack([radius * np.cos(t), np.sin(t) + lift], axis=1)
    xy = xy + 0.05 * rng.standard_normal(xy.shape)
    return xy.reshape(n, -1)


def test_every_reference_draws_renormalised_shapes(bench):
    rng = np.random.RandomState(0)
    letters = _letters(rng)
    before = letters.copy()
    for name, draw in bench.REFERENCES.items():
        shapes = bench.renormalised(draw(letters, 25, rng))
        assert shapes.shape == (25, letters.shape[1]), name
        xy = shapes.reshape(25, 2, -1)
        np.testing.assert_allclose(xy.mean(axis=2), 0, atol=1e-12, err_msg=name)
        radius = np.sqrt((xy**2).sum(axis=1).mean(axis=1))
        np.testing.assert_allclose(radius, 1, err_msg=name)
    np.testing.assert_array_equal(letters, before)


def test_replays_are_copies_and_wide_noise_is_not(bench):
    rng = np.random.RandomState(1)
    train, test = _letters(rng), _letters(rng)
    replayed = bench.REFERENCES["training letters replayed"](train, 40, rng)
    assert copy_rate(replayed, train, test) == 1.0
    noisy = bench.REFERENCES["noise 1"](train, 40, rng)
    assert copy_rate(noisy, train, test) < copy_rate(replayed, train, test)


def test_halves_split_every_class(bench):
    y = np.repeat([0, 1, 2], [10, 7, 4])
    first, second = bench.halves(y, np.random.RandomState(0))
    assert not (first & second).any() and (first | second).all()
    assert [int(first[y == c].sum()) for c in range(3)] == [5, 3, 2]
