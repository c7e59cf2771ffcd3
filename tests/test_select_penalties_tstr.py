"""Tests of select_penalties(criterion="tstr"): penalties chosen for generation."""

import numpy as np
import pandas as pd
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin

from shiftnmf import ResidualNoise, ShiftSemiNMF, generate, make_generator
from shiftnmf.datasets import make_rhythmic_motion
from shiftnmf.model_selection import PenaltyChoiceWarning, select_penalties
from shiftnmf.model_selection._penalties import _choose, default_fold_repeats

pytestmark = pytest.mark.filterwarnings(
    "ignore:.*primitives have no activations:UserWarning",
    "ignore:The chosen fit.*is poor:shiftnmf.model_selection.PenaltyChoiceWarning",
    "ignore::sklearn.exceptions.ConvergenceWarning",
    "ignore:select_penalties chose an end:shiftnmf.model_selection.GridEdgeWarning",
    # The class of one series refused below: StratifiedKFold warns of it first.
    "ignore:The least populated class:UserWarning",
)

FAST = {"n_components": 4, "atom_length": 16, "max_iter": 60}


@pytest.fixture(scope="module")
def rhythmic():
    return make_rhythmic_motion(n_per_class=10, random_state=0)


def _table(error, tstr, share=None, candidates=None):
    """A results table; every row its own candidate, or ``candidates[i]``'s."""
    error = np.asarray(error, dtype=float)
    candidates = np.arange(len(error)) if candidates is None else candidates
    return pd.DataFrame(
        {
            "n_components": np.asarray(candidates) + 1,
            "atom_length": 16,
            "alpha_fraction": 0.05,
            "competition": 0.0,
            "mean_error": error,
            "share_nonzero": np.full(len(error), 0.05) if share is None else share,
            "events_per_series": np.full(len(error), 5.0),
            "mean_tstr": np.asarray(tstr, dtype=float),
        }
    )


def test_choose_takes_the_best_tstr_within_the_error_limit():
    # Candidate 0 has the lowest error, 2 the best TSTR but too large an
    # error, 1 the best TSTR within the limit.
    table = _table([0.01, 0.04, 0.2], [0.5, 0.8, 0.9])
    assert _choose(table, 0.1, None, "tstr", 0.05) == 1
    assert table["chosen"].tolist() == [False, True, False]
    # The error criterion ignores the TSTR column.
    assert _choose(_table([0.01, 0.04, 0.2], [0.5, 0.8, 0.9]), 0.1, None,
                   "error", 0.05) == 0  # fmt: skip
    # Ties in TSTR go to the lower error.
    assert _choose(_table([0.03, 0.02, 0.04], [0.8, 0.8, 0.8]), 0.1, None,
                   "tstr", 0.05) == 1  # fmt: skip
    # A dense candidate is not chosen for its TSTR.
    dense = _table([0.01, 0.02], [0.9, 0.6], share=np.array([0.3, 0.05]))
    assert _choose(dense, 0.1, None, "tstr", 0.05) == 1


def test_choose_falls_back_to_the_lowest_error_when_none_is_good_enough():
    table = _table([0.3, 0.2, 0.4], [0.9, 0.5, 0.95])
    assert _choose(table, 0.1, None, "tstr", 0.05) == 1
    # None sparse enough: the sparsest, whatever the criterion.
    dense = _table([0.01, 0.02], [0.9, 0.6], share=np.array([0.3, 0.2]))
    assert _choose(dense, 0.1, None, "tstr", 0.05) == 1


def test_a_choice_by_error_or_sparsity_takes_that_candidates_best_generator():
    # Rows 0-1 and 2-3 are two candidates, each judged with two generators.
    table = _table([0.3, 0.3, 0.2, 0.2], [0.9, 0.5, 0.4, 0.7], candidates=[0, 0, 1, 1])
    table["min_energy_ratio"] = [1.0, 1.0, 1.0, 0.5]
    table["max_energy_ratio"] = 1.0
    # None within the error limit: candidate 1 by its error; of its two
    # generators the better TSTR loses half a class's energy.
    assert _choose(table, 0.1, None, "tstr", 0.05, 0.2) == 2
    assert _choose(table, 0.1, None, "tstr", 0.05, None) == 3
    # None sparse enough: the sparsest candidate, 0, with its better TSTR.
    dense = table.assign(share_nonzero=[0.3, 0.3, 0.4, 0.4])
    assert _choose(dense, 0.1, None, "tstr", 0.05, 0.2) == 0


def test_choose_passes_over_candidates_that_lose_the_energy():
    table = _table([0.01, 0.02, 0.03], [0.9, 0.8, 0.7])
    table["min_energy_ratio"] = [0.5, 0.9, 0.95]
    table["max_energy_ratio"] = [0.9, 1.1, 1.3]
    # Candidate 0 loses half the energy of a class, 2 adds 30 % to one.
    assert _choose(table, 0.1, None, "tstr", 0.05, 0.2) == 1
    assert _choose(table, 0.1, None, "tstr", 0.05, 0.5) == 0
    assert _choose(table, 0.1, None, "tstr", 0.05, None) == 0
    # None within the band: the best TSTR all the same.
    assert _choose(table, 0.1, None, "tstr", 0.05, 0.01) == 0
    # The error criterion looks at neither.
    assert _choose(table, 0.1, None, "error", 0.05, 0.2) == 0


def test_choose_prefers_series_recognised_as_often_as_real_ones():
    table = _table([0.01, 0.02, 0.03], [0.9, 0.8, 0.7])
    table["min_energy_ratio"] = [1.0, 1.0, 0.5]
    table["max_energy_ratio"] = 1.0
    table["mean_trtr"] = 0.8
    # Candidate 0's series are prototypes, recognised more easily than real
    # ones; 2's as often, but they lose half a class's energy.
    table["mean_recognised"] = [0.95, 0.83, 0.8]
    assert _choose(table, 0.1, None, "tstr", 0.05, 0.2, 0.05) == 1
    assert _choose(table, 0.1, None, "tstr", 0.05, 0.2, 0.2) == 0
    assert _choose(table, 0.1, None, "tstr", 0.05, 0.2, None) == 0
    # The energy comes first: within the band, none is within 0.01.
    assert _choose(table, 0.1, None, "tstr", 0.05, 0.2, 0.01) == 0
    assert _choose(table, 0.1, None, "tstr", 0.05, None, 0.01) == 2
    # Recognised far less often than real ones is off the gap too.
    table["mean_recognised"] = [0.5, 0.6, 0.8]
    assert _choose(table, 0.1, None, "tstr", 0.05, None, 0.05) == 2
    # A candidate that generated nothing is never within it.
    table["mean_recognised"] = [np.nan, 0.6, 0.9]
    table["mean_trtr"] = [np.nan, 0.8, 0.8]
    assert _choose(table, 0.1, None, "tstr", 0.05, None, 0.25) == 1


def _rhythm_search(data):
    return select_penalties(
        data.data,
        data.target,
        estimator=ShiftSemiNMF(**FAST),
        alpha_fractions=[0.02, 0.1, 0.9],
        competition_list=[0.07],
        max_error=1.0,
        criterion="tstr",
        generator="rhythm",
        cv=2,
        random_state=0,
    )


def test_tstr_columns_and_the_choice_follow_the_rule(rhythmic):
    results = _rhythm_search(rhythmic)
    assert {"mean_tstr", "std_tstr", "mean_trtr", "mean_recognised"} <= set(
        results.columns
    )
    # At 0.9 of alpha_max some class has no events: nothing to generate it
    # from, so no TSTR, and that candidate is not chosen for one.
    drawn = results["mean_tstr"].notna().to_numpy()
    assert drawn.tolist() == [True, True, False]
    assert results.loc[drawn, ["mean_tstr", "mean_trtr"]].stack().between(0, 1).all()
    assert results.loc[drawn, "mean_trtr"].min() > 0.5
    good = results["sparse_enough"] & (results["mean_error"] <= 1.0)
    assert good.any()
    faithful = good & results["min_energy_ratio"].between(0.8, 1.2)
    faithful &= results["max_energy_ratio"].between(0.8, 1.2)
    pool = faithful if faithful.any() else good
    gap = (results["mean_recognised"] - results["mean_trtr"]).abs()
    realistic = pool & (gap <= 0.05)
    pool = realistic if realistic.any() else pool
    chosen = results[results["chosen"]].iloc[0]
    assert chosen["mean_tstr"] == results.loc[pool, "mean_tstr"].max()
    # The same seed gives the same table.
    again = _rhythm_search(rhythmic)
    pd.testing.assert_frame_equal(results, again)


def test_a_list_of_generators_is_judged_on_the_same_fits(rhythmic):
    """Each generator's rows are those of a search with it alone (the fits and
    seeds are shared), and the choice is made over candidates and generators."""
    search = {
        "alpha_fractions": [0.02, 0.1],
        "competition_list": [0.07],
        "max_error": 1.0,
        "criterion": "tstr",
        "cv": 2,
        "random_state": 0,
    }
    X, y = rhythmic.data, rhythmic.target
    both = select_penalties(X, y, estimator=ShiftSemiNMF(**FAST),
                            generator=["rhythm", "blocks"], **search)  # fmt: skip
    assert both["generator"].tolist() == ["rhythm", "blocks"] * 2
    for name in ("rhythm", "blocks"):
        alone = select_penalties(X, y, estimator=ShiftSemiNMF(**FAST),
                                 generator=name, **search)  # fmt: skip
        assert (alone["generator"] == name).all()
        rows = both[both["generator"] == name].reset_index(drop=True)
        columns = ["alpha", "mean_error", "mean_tstr", "std_tstr", "mean_trtr"]
        pd.testing.assert_frame_equal(rows[columns], alone[columns])
    chosen = both[both["chosen"]].iloc[0]
    assert chosen["mean_tstr"] == both["mean_tstr"].max()
    assert both.attrs["best_generator"] == chosen["generator"]
    assert both.attrs["best_params"]["alpha"] == chosen["alpha"]


@pytest.mark.parametrize("generator", [[], ["modes", "modes"], ["modes", "gan"]])
def test_a_bad_list_of_generators_is_refused(rhythmic, generator):
    with pytest.raises(ValueError, match="generator must be a generator's name"):
        select_penalties(
            rhythmic.data,
            rhythmic.target,
            criterion="tstr",
            generator=generator,
            estimator=ShiftSemiNMF(**FAST),
        )


class _Recorder(ClassifierMixin, BaseEstimator):
    """Nearest class mean on the raw series; keeps what it was trained on."""

    trained_on = []

    def fit(self, X, y):
        X = np.asarray(X).reshape(len(X), -1)
        self.classes_ = np.unique(y)
        self.means_ = np.stack([X[np.asarray(y) == c].mean(axis=0)
                                for c in self.classes_])  # fmt: skip
        _Recorder.trained_on.append(X.copy())
        return self

    def predict(self, X):
        X = np.asarray(X).reshape(len(X), -1)
        distance = ((X[:, None, :] - self.means_[None]) ** 2).sum(axis=-1)
        return self.classes_[distance.argmin(axis=1)]


@pytest.mark.parametrize("noise", [False, True])
def test_tstr_is_that_of_the_generator_on_the_training_fold(rhythmic, noise):
    """Recomputed by hand for explicit folds: the generator (and with
    ``noise`` the residuals' noise) learns from the training fold only, the
    classifier from its draws, and it is scored on the held-out fold."""
    X, y = rhythmic.data, rhythmic.target
    # Folds whose held-out parts are no training part of the other, so
    # that a swap of the two would show.
    third = np.arange(len(X)) % 3
    folds = [(np.flatnonzero(third != 0), np.flatnonzero(third == 0)),
             (np.flatnonzero(third != 1), np.flatnonzero(third == 1))]  # fmt: skip
    _Recorder.trained_on = []
    X_before, y_before = X.copy(), y.copy()
    results = select_penalties(
        X,
        y,
        estimator=ShiftSemiNMF(**FAST),
        alpha_fractions=[0.05],
        competition_list=[0.07],
        criterion="tstr",
        generator="modes",
        classifier=_Recorder(),
        noise=noise,
        cv=folds,
        random_state=0,
    )
    np.testing.assert_array_equal(X, X_before)
    np.testing.assert_array_equal(y, y_before)
    # Per split, one classifier on drawn series, none of them a real one,
    # and two on exactly the real training fold (TRTR and the judge of the
    # generated series): never on a held-out series.
    real = {x.tobytes() for x in X}
    trained = [{row.tobytes() for row in t} for t in _Recorder.trained_on]
    assert len(trained) == 6
    train_folds = [{X[i].tobytes() for i in train} for train, _ in folds]
    assert sorted(t == f for t in trained for f in train_folds).count(True) == 4
    assert sum(not t & real for t in trained) == 2
    seeds = np.random.RandomState(0).randint(np.iinfo(np.int32).max, size=2)
    tstr, trtr, low, high, recognised = [], [], [], [], []
    alpha = results["alpha"].iloc[0]
    for (train, test), seed in zip(folds, seeds, strict=True):
        nmf = ShiftSemiNMF(**FAST, alpha=alpha, competition=0.07,
                           random_state=int(seed)).fit(X[train])  # fmt: skip
        pipe = make_generator("modes", primitives=nmf, random_state=int(seed))
        H = nmf.transform(X[train])
        pipe[1:].fit(H, y[train])
        residual_noise = None
        if noise:
            residual_noise = ResidualNoise(random_state=int(seed)).fit(
                X[train] - nmf.inverse_transform(H), y[train]
            )
        drawn, y_drawn = generate(
            pipe, len(train), y=y[train], noise=residual_noise, random_state=int(seed)
        )
        assert np.abs(drawn).sum() > 0
        # The classifier was trained on these very series.
        assert {row.tobytes() for row in drawn.reshape(len(drawn), -1)} in trained
        # The energy: 50 series per class, drawn with the next seed.
        many = np.repeat(np.unique(y), 50)
        more, y_more = generate(pipe, len(many), y=many, noise=residual_noise,
                                random_state=int(seed) + 1)  # fmt: skip
        ratios = [
            np.mean(np.sum(more[y_more == c] ** 2, axis=(1, 2)))
            / np.mean(np.sum(X[train][y[train] == c] ** 2, axis=(1, 2)))
            for c in np.unique(y)
        ]
        low.append(min(ratios))
        high.append(max(ratios))
        tstr.append(_Recorder().fit(drawn, y_drawn).score(X[test], y[test]))
        trtr.append(_Recorder().fit(X[train], y[train]).score(X[test], y[test]))
        recognised.append(_Recorder().fit(X[train], y[train]).score(more, y_more))
    assert results["mean_tstr"].iloc[0] == pytest.approx(np.mean(tstr))
    assert results["mean_trtr"].iloc[0] == pytest.approx(np.mean(trtr))
    assert results["min_energy_ratio"].iloc[0] == pytest.approx(np.mean(low))
    assert results["max_energy_ratio"].iloc[0] == pytest.approx(np.mean(high))
    assert results["mean_recognised"].iloc[0] == pytest.approx(np.mean(recognised))
    assert 0 < np.mean(low) <= np.mean(high)


def test_tstr_needs_labels_and_known_options(rhythmic):
    X = rhythmic.data
    with pytest.raises(ValueError, match="criterion='tstr' needs the class labels"):
        select_penalties(X, criterion="tstr", estimator=ShiftSemiNMF(**FAST))
    # A class of one series cannot be in the training part of every fold.
    lonely = np.r_[rhythmic.target[:-1], 9]
    with pytest.raises(
        ValueError, match=r"split \d has no series of class\(es\) \[9\]"
    ):
        select_penalties(X, lonely, criterion="tstr", estimator=ShiftSemiNMF(**FAST))
    for params, name in (
        ({"criterion": "likelihood"}, "criterion"),
        ({"criterion": "tstr", "generator": "gan"}, "generator"),
        ({"criterion": "tstr", "classifier": "svm"}, "classifier"),
        ({"criterion": "tstr", "noise": "yes"}, "noise"),
        ({"criterion": "tstr", "max_energy_deviation": 0}, "max_energy_deviation"),
        ({"criterion": "tstr", "max_recognition_gap": 0}, "max_recognition_gap"),
        ({"criterion": "tstr", "max_recognition_gap": 1.5}, "max_recognition_gap"),
    ):
        with pytest.raises(ValueError, match=name):
            select_penalties(X, rhythmic.target, estimator=ShiftSemiNMF(**FAST),
                             **params)  # fmt: skip


@pytest.mark.parametrize("limit", ["max_energy_deviation", "max_recognition_gap"])
def test_a_choice_off_the_energy_or_the_recognition_is_warned_of(rhythmic, limit):
    with pytest.warns(PenaltyChoiceWarning, match=f"{limit}=1e-09"):
        select_penalties(
            rhythmic.data,
            rhythmic.target,
            estimator=ShiftSemiNMF(**FAST),
            alpha_fractions=[0.05],
            competition_list=[0.07],
            max_error=1.0,
            criterion="tstr",
            cv=2,
            random_state=0,
            **{limit: 1e-9},
        )


def test_default_folds_are_drawn_twice_for_generation_on_small_data(rhythmic):
    """cv=None: 3 folds, twice over for criterion="tstr" on at most 500
    series (their measures vary by more than the candidates' gaps), once for
    criterion="error" or on more series; an int is that many folds, once."""
    assert default_fold_repeats("tstr", 500) == 2
    assert default_fold_repeats("tstr", 501) == 1
    assert default_fold_repeats("error", 40) == 1
    search = {
        "estimator": ShiftSemiNMF(**FAST),
        "alpha_fractions": [0.1],
        "competition_list": [0.07],
        "max_error": 1.0,
        "random_state": 0,
    }
    X, y = rhythmic.data, rhythmic.target
    tstr = select_penalties(X, y, criterion="tstr", generator="rhythm", **search)
    assert tstr.attrs["n_splits"] == 6
    once = select_penalties(X, y, criterion="tstr", generator="rhythm", cv=3, **search)
    assert once.attrs["n_splits"] == 3
    assert select_penalties(X, y, **search).attrs["n_splits"] == 3
