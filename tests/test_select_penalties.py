"""Tests of select_penalties and alpha_max (shiftnmf.model_selection)."""

import logging
import warnings

import numpy as np
import pandas as pd
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_rhythmic_motion
from shiftnmf.model_selection import (
    GridEdgeWarning,
    PenaltyChoiceWarning,
    alpha_max,
    select_penalties,
)
from shiftnmf.model_selection._grid import widen

pytestmark = pytest.mark.filterwarnings(
    "ignore:.*primitives have no activations:UserWarning",
    # Short fits of few primitives are poor; the warning is tested on its own.
    "ignore:The chosen fit.*is poor:shiftnmf.model_selection.PenaltyChoiceWarning",
    "ignore::sklearn.exceptions.ConvergenceWarning",
    # Small grids often choose an end; the warning is tested on its own below.
    "ignore:select_penalties chose an end:shiftnmf.model_selection.GridEdgeWarning",
)


@pytest.fixture(scope="module")
def rhythmic():
    return make_rhythmic_motion(random_state=0)


@pytest.fixture(scope="module")
def tiny():
    return make_rhythmic_motion(n_per_class=4, random_state=1)


def test_alpha_max_is_where_all_codes_vanish(tiny):
    X = tiny.data
    top = alpha_max(X, 16)
    # First principles: the largest window norm, by brute force.
    brute = max(
        np.linalg.norm(X[n, :, t : t + 16])
        for n in range(len(X))
        for t in range(X.shape[2] - 15)
    )
    assert top == pytest.approx(brute)
    # Above it the codes are all zero, below it they are not, for any
    # unit-norm primitives (here the true ones, fitted for one iteration).
    for weight, nonzero in ((1.01 * top, False), (0.5 * top, True)):
        model = ShiftSemiNMF(
            n_components=4,
            atom_length=16,
            alpha=weight,
            competition=0.07,
            max_iter=1,
            random_state=0,
        ).fit(X)
        model.components_ = tiny.components.copy()
        assert (model.transform(X) > 0).any() == nonzero
    # It scales with the data, so a fraction of it carries across scales.
    assert alpha_max(100 * X, 16) == pytest.approx(100 * top)
    assert alpha_max(list(X[:, :, :50]), 16) == pytest.approx(
        alpha_max(X[:, :, :50], 16)
    )


def test_alpha_max_bad_input():
    with pytest.raises(ValueError, match="atom_length must be"):
        alpha_max(np.ones((2, 1, 5)), 6)
    with pytest.raises(ValueError, match="NaN"):
        alpha_max(np.full((2, 1, 5), np.nan), 2)
    with pytest.raises(ValueError, match="X must be"):
        alpha_max(np.ones(5), 2)


def _search(data, **params):
    return select_penalties(
        data.data,
        estimator=ShiftSemiNMF(n_components=4, atom_length=16, n_init=3),
        alpha_fractions=[0.02, 0.1, 0.4],
        competition_list=[0.0, 0.2],
        random_state=0,
        **params,
    )


@pytest.mark.parametrize("target", ["events", "share"])
def test_picks_the_planted_sparsity(rhythmic, target):
    events = np.count_nonzero(rhythmic.activations) / len(rhythmic.data)
    share = np.count_nonzero(rhythmic.activations) / rhythmic.activations.size
    # A target 10 % above the planted sparsity: what a user who knows roughly
    # how many steps and cycles their movements have would ask for.
    limits = (
        {"max_events_per_series": 1.1 * events, "max_share_nonzero": None}
        if target == "events"
        else {"max_share_nonzero": 1.1 * share}
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PenaltyChoiceWarning)
        results = _search(rhythmic, **limits)
    assert not [w for w in caught if w.category is PenaltyChoiceWarning]
    chosen = results[results["chosen"]].iloc[0]
    assert chosen["events_per_series"] == pytest.approx(events, rel=0.1)
    assert chosen["mean_error"] < 0.05
    # Denser candidates exist (they fit better): the target made the choice.
    assert (~results["sparse_enough"]).any()
    best = results.attrs["best_params"]
    assert best["alpha"] == pytest.approx(
        chosen["alpha_fraction"] * alpha_max(rhythmic.data, 16)
    )


def test_relative_alpha_carries_across_scales(tiny):
    params = {
        "estimator": ShiftSemiNMF(n_components=4, atom_length=16),
        "alpha_fractions": [0.05, 0.2],
        "competition_list": [0.07],
        "random_state": 0,
    }
    base = select_penalties(tiny.data, **params)
    for factor in (0.01, 100.0):
        scaled = select_penalties(factor * tiny.data, **params)
        np.testing.assert_allclose(scaled["alpha"], factor * base["alpha"])
        np.testing.assert_allclose(
            scaled["events_per_series"], base["events_per_series"], rtol=0.1
        )
        np.testing.assert_allclose(
            scaled["mean_error"], base["mean_error"], rtol=0.2, atol=1e-3
        )


def test_warns_when_sparse_but_poor(tiny):
    with pytest.warns(PenaltyChoiceWarning, match="is poor: its held-out relative"):
        results = select_penalties(
            tiny.data,
            estimator=ShiftSemiNMF(atom_length=4, max_iter=50),
            n_components_list=[1],
            alpha_fractions=[0.2],
            competition_list=[0.07],
            random_state=0,
        )
    assert results["mean_error"].iloc[0] > 0.05


def test_warns_when_dense(tiny):
    with pytest.warns(PenaltyChoiceWarning, match="No candidate is sparse enough"):
        results = select_penalties(
            tiny.data,
            estimator=ShiftSemiNMF(n_components=4, atom_length=16),
            alpha_fractions=[0.01, 0.02],
            competition_list=[0.0],
            max_events_per_series=1.0,
            random_state=0,
        )
    assert not results["sparse_enough"].any()
    # The sparsest candidate is reported.
    chosen = results[results["chosen"]].iloc[0]
    assert chosen["share_nonzero"] == results["share_nonzero"].min()


def test_logs_every_fit(tiny, caplog):
    with caplog.at_level(logging.INFO, logger="shiftnmf.model_selection"):
        select_penalties(
            tiny.data,
            estimator=ShiftSemiNMF(n_components=2, atom_length=16, max_iter=5),
            alpha_fractions=[0.1],
            competition_list=[0.0, 0.07],
            cv=2,
            random_state=0,
        )
    lines = [
        r.getMessage() for r in caplog.records if "select_penalties" in r.getMessage()
    ]
    assert len(lines) == 4
    assert "fit 4/4" in lines[-1] and "events per series" in lines[-1]


def test_same_seed_same_table(tiny):
    params = {
        "estimator": ShiftSemiNMF(n_components=2, atom_length=16, max_iter=20),
        "alpha_fractions": [0.1],
        "competition_list": [0.07],
        "random_state": 3,
    }
    a = select_penalties(tiny.data, **params)
    b = select_penalties(tiny.data, **params)
    np.testing.assert_array_equal(a.to_numpy(), b.to_numpy())


def test_does_not_mutate_input(tiny):
    X = tiny.data.copy()
    estimator = ShiftSemiNMF(n_components=2, atom_length=16, max_iter=5)
    select_penalties(
        X,
        estimator=estimator,
        alpha_fractions=[0.1],
        competition_list=[0.0],
        cv=2,
        random_state=0,
    )
    np.testing.assert_array_equal(X, tiny.data)
    assert estimator.alpha == 0.6 and estimator.n_components == 2


@pytest.mark.parametrize(
    "params, message",
    [
        ({"alpha_fractions": []}, "alpha_fractions must hold"),
        ({"alpha_fractions": [1.0]}, "alpha_fractions must hold"),
        ({"alpha_fractions": [-0.1]}, "alpha_fractions must hold"),
        ({"competition_list": [-1.0]}, "competition_list must hold"),
        ({"n_components_list": [0]}, "n_components_list must hold"),
        ({"atom_length_list": [2.5]}, "atom_length_list must hold"),
        ({"max_share_nonzero": 1.5}, "max_share_nonzero"),
        ({"max_events_per_series": 0}, "max_events_per_series"),
        ({"max_error": -1}, "max_error"),
        ({"cv": 1}, "cv"),
    ],
)
def test_bad_input_is_named(tiny, params, message):
    with pytest.raises(ValueError, match=message):
        select_penalties(tiny.data, **params)


def test_bad_estimator_and_data(tiny):
    with pytest.raises(TypeError, match="ShiftSemiNMF"):
        select_penalties(tiny.data, estimator=object())
    with pytest.raises(ValueError, match="all zeros"):
        select_penalties(np.zeros((6, 2, 40)), estimator=ShiftSemiNMF(atom_length=8))


def _grid_edge_messages(tiny, **grid):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", GridEdgeWarning)
        results = select_penalties(
            tiny.data,
            estimator=ShiftSemiNMF(max_iter=30),
            max_share_nonzero=0.1,
            random_state=0,
            **grid,
        )
    chosen = results[results["chosen"]].iloc[0]
    return chosen, [str(w.message) for w in caught if w.category is GridEdgeWarning]


def test_warns_when_the_choice_is_an_end_of_the_grid(tiny):
    # Two lengths, one of each other list: the longer primitives explain more
    # of the held-out series, so the largest L wins and is named.
    chosen, messages = _grid_edge_messages(
        tiny,
        n_components_list=[4],
        atom_length_list=[8, 16],
        alpha_fractions=[0.1],
        competition_list=[0.07],
    )
    assert len(messages) == 1
    end = "largest" if chosen["atom_length"] == 16 else "smallest"
    assert f"L {chosen['atom_length']:g} is the {end} candidate" in messages[0]
    assert "K " not in messages[0] and "alpha" not in messages[0]


def test_no_grid_edge_warning_for_an_inner_choice_or_competition_zero(tiny):
    # The smallest alpha fraction is too dense for the target, the largest
    # explains less: the middle one is chosen, and competition 0 is no end.
    chosen, messages = _grid_edge_messages(
        tiny,
        n_components_list=[4],
        atom_length_list=[16],
        alpha_fractions=[0.0001, 0.1, 0.9],
        competition_list=[0.0],
    )
    assert chosen["alpha_fraction"] == 0.1
    assert messages == []


def _chosen(n_components, atom_length, alpha_fraction, competition):
    """A chosen row of the helper's results, as ``widen`` reads it."""
    return {
        "n_components": n_components,
        "atom_length": atom_length,
        "alpha_fraction": alpha_fraction,
        "competition": competition,
    }


def test_grid_widens_each_list_its_own_way():
    candidates = [(k, 16, a, c) for k in (2, 4) for a in (0.3, 0.6) for c in (0.0, 0.1)]
    new, added = widen(_chosen(4, 16, 0.6, 0.1), candidates)
    # K doubles, the fraction doubles below 1 (else halfway to it), the
    # competition doubles; only the candidates not measured are new.
    assert added == [("n_components", 8), ("alpha_fraction", 0.8), ("competition", 0.2)]
    assert len(new) == 3 * 3 * 3 - len(candidates)
    assert not set(new) & set(candidates)
    _, added = widen(_chosen(2, 16, 0.3, 0.0), candidates)
    # Nothing is smaller than no competition; L is never widened.
    assert added == [("n_components", 1), ("alpha_fraction", 0.15)]
    ones = [(k, L, 0.3, 0.0) for k in (1, 2) for L in (8, 16)]
    assert widen(_chosen(1, 8, 0.3, 0.0), ones) == ([], [])


def test_widens_past_the_largest_k_and_measures_only_new_candidates(tiny, caplog):
    params = dict(
        estimator=ShiftSemiNMF(atom_length=8, max_iter=30),
        n_components_list=[1, 2],
        alpha_fractions=[0.1],
        competition_list=[0.07],
        max_share_nonzero=None,
        cv=2,
        random_state=0,
    )
    with caplog.at_level("INFO", logger="shiftnmf.model_selection"):
        widened = select_penalties(tiny.data, grid_extensions=2, **params)
    fits = [r for r in caplog.records if "select_penalties: fit " in r.getMessage()]
    given = select_penalties(tiny.data, **params)  # the grid as given
    # More primitives explain more: the largest K wins, and the grid goes on.
    assert given.attrs["widened"] == [] and len(given) == 2
    assert widened.attrs["widened"][0] == [("n_components", 4)]
    assert 1 <= len(widened.attrs["widened"]) <= 2
    assert len(widened) == 2 + len(widened.attrs["widened"])
    assert len(fits) == 2 * len(widened)  # each candidate fitted once per fold
    # The given candidates keep their measures: the same folds and seeds.
    pd.testing.assert_frame_equal(
        widened.iloc[:2].drop(columns=["sparse_enough", "chosen"]),
        given.drop(columns=["sparse_enough", "chosen"]),
    )
    assert widened["chosen"].iloc[2:].any()


def test_grid_extensions_must_not_be_negative(tiny):
    with pytest.raises(ValueError, match="grid_extensions"):
        select_penalties(tiny.data, grid_extensions=-1)
