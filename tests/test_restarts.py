"""Fitting from several initialisations and keeping the best run."""

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.primitives import _restarts
from shiftnmf.primitives._rows import training_rows


@pytest.fixture(scope="module")
def problem():
    X = make_motion_primitives(n_samples=20, noise=0.05, random_state=0).data
    rows = training_rows(X, X.dtype, 16, 32, inside=True)
    terms = ShiftSemiNMF(atom_length=16)._terms(X)
    return rows, terms


def test_the_run_with_the_lowest_objective_is_kept(problem):
    rows, terms = problem
    options = dict(max_iter=15, tol=1e-4, reseed=True)
    best = _restarts.fit(rows, terms, 4, np.random.RandomState(0), n_init=3, **options)
    # The same generator, drawn from in turn, gives the three runs one by one.
    rng = np.random.RandomState(0)
    runs = [_restarts.fit(rows, terms, 4, rng, n_init=1, **options) for _ in range(3)]
    finals = [run.objective[-1] for run in runs]
    assert len(set(finals)) == 3  # the initialisations differ
    kept = runs[int(np.argmin(finals))]
    np.testing.assert_array_equal(best.W, kept.W)
    for field, other in zip(best.codes, kept.codes, strict=True):
        np.testing.assert_array_equal(field, other)
    assert best.objective == kept.objective and best.n_iter == kept.n_iter


def test_verbose_prints_each_initialisation_and_the_objective(problem, capsys):
    rows, terms = problem
    _restarts.fit(
        rows, terms, 4, np.random.RandomState(0), n_init=2, max_iter=4, tol=0.0,
        reseed=False, verbose=2,
    )  # fmt: skip
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "Initialisation 1 of 2" and lines[3] == "Initialisation 2 of 2"
    assert lines[1].startswith("Iteration    2: objective ")
    assert lines[2].startswith("Iteration    4: objective ") and len(lines) == 6


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_initial_primitives_have_unit_norm_and_the_data_dtype(dtype):
    W = _restarts.initial_primitives(np.random.RandomState(0), 5, 3, 8, dtype)
    assert W.shape == (5, 3, 8) and W.dtype == dtype
    np.testing.assert_allclose(np.sum(W.astype(float) ** 2, axis=(1, 2)), 1, rtol=1e-6)
