"""Tests of shiftnmf.model_selection and its plot."""

import logging
import pickle
import sys

import numpy as np
import pandas as pd
import pytest
from sklearn.model_selection import GridSearchCV, KFold
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from shiftnmf import ActivityAligner, IntegrateFireSampler, ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.model_selection import (
    GridEdgeWarning,
    elbow_rule,
    match_primitives,
    primitive_similarity,
    reconstruction_scorer,
    relative_decrease_rule,
    select_n_components,
)

pytestmark = pytest.mark.filterwarnings(
    # Candidates above the true K leave primitives unused; that is expected here.
    "ignore:.*primitives have no activations:UserWarning",
    "ignore::sklearn.exceptions.ConvergenceWarning",
    # Small grids end at the true K; the warning is tested on its own below.
    "ignore::shiftnmf.model_selection.GridEdgeWarning",
)


@pytest.fixture(scope="module")
def small():
    return make_motion_primitives(
        n_samples=24,
        n_components=2,
        n_timesteps=80,
        n_events=3,
        n_classes=2,
        random_state=0,
    )


def _fast(**params):
    return ShiftSemiNMF(atom_length=16, max_iter=30, random_state=0, **params)


# ----------------------------------------------------------------- scorer


def test_scorer_on_bare_model_is_its_score(small):
    model = _fast(n_components=2).fit(small.data)
    assert reconstruction_scorer(model, small.data) == model.score(small.data)


def test_scorer_pushes_X_through_the_steps_before_the_model(small):
    double = FunctionTransformer(lambda X: 2 * X)
    pipe = make_pipeline(double, _fast(n_components=2)).fit(small.data)
    expected = pipe[-1].score(2 * small.data)
    assert reconstruction_scorer(pipe, small.data) == pytest.approx(expected)
    assert reconstruction_scorer(pipe, small.data) != pytest.approx(
        pipe[-1].score(small.data)
    )
    nested = make_pipeline(make_pipeline(double, "passthrough"), pipe[-1])
    assert reconstruction_scorer(nested, small.data) == pytest.approx(expected)


def test_scorer_ignores_the_steps_after_the_model(small):
    pipe = make_pipeline(
        _fast(n_components=2), ActivityAligner(), IntegrateFireSampler(random_state=0)
    ).fit(small.data, small.target)
    assert reconstruction_scorer(pipe, small.data) == pipe[0].score(small.data)


def test_scorer_rejects_estimators_without_shift_nmf(small):
    with pytest.raises(TypeError, match="Pipeline with a ShiftSemiNMF"):
        reconstruction_scorer(make_pipeline(FunctionTransformer()), small.data)


def test_grid_search_over_a_pipeline(small):
    pipe = make_pipeline(FunctionTransformer(), _fast())
    search = GridSearchCV(
        pipe,
        {"shiftseminmf__n_components": [1, 2]},
        scoring=reconstruction_scorer,
        refit=elbow_rule(0.05),
        cv=2,
        error_score="raise",
    ).fit(small.data)
    assert set(search.cv_results_["param_shiftseminmf__n_components"]) == {1, 2}
    assert np.all(search.cv_results_["mean_test_score"] < 0)
    assert search.best_estimator_[-1].n_components in (1, 2)


# ------------------------------------------------------------- elbow rule


def _results(n_components, scores, **params):
    results = {
        "param_n_components": np.ma.masked_array(n_components, dtype=object),
        "mean_test_score": np.asarray(scores, dtype=float),
    }
    results.update({f"param_{k}": np.ma.masked_array(v) for k, v in params.items()})
    return results


def test_elbow_rule_relative_to_first_error():
    # Errors 100, 40, 10, 8, 7.5: the step 3 -> 4 gains 2 % of 100, below 5 %.
    results = _results([4, 1, 3, 5, 2], [-8, -100, -10, -7.5, -40])
    assert elbow_rule(0.05)(results) == 2  # the K = 3 candidate
    assert elbow_rule(0.01)(results) == 0  # K = 4: 4 -> 5 gains 0.5 %


def test_elbow_rule_relative_to_previous_error():
    results = _results([1, 2, 3, 4, 5], [-100, -40, -10, -8, -7.5])
    # 10 -> 8 is 20 % of 10 and 8 -> 7.5 is 6 % of 8: at 5 % every step pays.
    assert elbow_rule(0.05, relative_to="previous")(results) == 4
    assert elbow_rule(0.1, relative_to="previous")(results) == 3
    assert elbow_rule(0.25, relative_to="previous")(results) == 2


def test_relative_decrease_rule_is_per_primitive_and_relative_to_the_current():
    results = _results([1, 2, 3, 4, 5], [-100, -40, -10, -8, -7.5])
    # Decreases relative to the current error: 60 %, 75 %, 20 %, 6 %.
    assert relative_decrease_rule(0.3)(results) == 2
    assert relative_decrease_rule(0.1)(results) == 3
    # Per added primitive: with a step of 2, a 40 % decrease is 20 % each.
    results = _results([2, 4, 6], [-100, -60, -50])
    assert relative_decrease_rule(0.25)(results) == 0
    assert relative_decrease_rule(0.1)(results) == 1
    assert elbow_rule(0.25, relative_to="previous")(results) == 1
    assert repr(relative_decrease_rule(0.1)) == (
        "relative_decrease_rule(rel_tol=0.1, score='score')"
    )
    with pytest.raises(ValueError, match="rel_tol"):
        relative_decrease_rule(-1)


@pytest.mark.parametrize(
    "rule, n_components, scores, edge",
    [
        (elbow_rule(0.05), [5, 10, 15], [-100, -50, -20], "largest"),
        (relative_decrease_rule(0.01), [5, 10, 15], [-100, -50, -20], "largest"),
        (elbow_rule(0.05), [5, 10, 15], [-100, -99, -98], "smallest"),
        (elbow_rule(0.05), [1, 2, 3], [-100, -99, -98], None),
        (elbow_rule(0.05), [5, 10, 15], [-100, -50, -49], None),
    ],
)
def test_rules_warn_at_the_edge_of_the_grid(rule, n_components, scores, edge):
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rule(_results(n_components, scores))
    messages = [str(w.message) for w in caught if w.category is GridEdgeWarning]
    if edge is None:
        assert messages == []
    else:
        assert len(messages) == 1 and f"the {edge} candidate" in messages[0]
        assert issubclass(GridEdgeWarning, UserWarning)


def test_elbow_rule_stops_where_error_rises_and_takes_last_if_all_pay():
    assert elbow_rule(0.05)(_results([1, 2, 3], [-50, -20, -21])) == 1
    assert elbow_rule(0.05)(_results([1, 2, 3], [-50, -20, -5])) == 2


def test_elbow_rule_uses_the_best_candidate_per_k_and_skips_nan():
    # Two restarts per K; K = 2's bad restart (-60) must not hide its good one.
    results = _results(
        [1, 1, 2, 2, 3, 3],
        [-100, -90, -60, -10, np.nan, -9.8],
        random_state=[0, 1, 0, 1, 0, 1],
    )
    assert elbow_rule(0.05)(results) == 3


def test_elbow_rule_finds_a_prefixed_key():
    results = {
        "param_model__n_components": np.ma.masked_array([1, 2, 3], dtype=object),
        "mean_test_score": np.array([-10.0, -2.0, -1.9]),
    }
    assert elbow_rule()(results) == 1


def test_elbow_rule_multimetric_and_pickling():
    results = {
        "param_n_components": np.ma.masked_array([1, 2], dtype=object),
        "mean_test_rec": np.array([-10.0, -2.0]),
    }
    rule = elbow_rule(0.05, score="rec")
    assert pickle.loads(pickle.dumps(rule))(results) == 1
    assert "rel_tol=0.05" in repr(rule)
    with pytest.raises(ValueError, match="elbow_rule\\(score=name\\).*'rec'"):
        elbow_rule()(results)


@pytest.mark.parametrize(
    "results, match",
    [
        ({"mean_test_score": np.zeros(2)}, "ends in 'n_components'"),
        (
            {
                "param_a__n_components": np.ma.masked_array([1, 2]),
                "param_b__n_components": np.ma.masked_array([1, 2]),
                "mean_test_score": np.zeros(2),
            },
            "exactly one",
        ),
        (_results([1, 2], [1.0, 2.0]), "negated error"),
        (_results([1, 2], [np.nan, np.nan]), "NaN"),
        (
            {
                "param_n_components": np.ma.masked_array([1, 2], mask=[0, 1]),
                "mean_test_score": np.zeros(2),
            },
            "every candidate",
        ),
    ],
)
def test_elbow_rule_rejects_unsuitable_results(results, match):
    with pytest.raises(ValueError, match=match):
        elbow_rule()(results)


@pytest.mark.parametrize("rel_tol", [-0.1, np.inf, "0.1", True])
def test_elbow_rule_validates_rel_tol(rel_tol):
    with pytest.raises(ValueError, match="rel_tol"):
        elbow_rule(rel_tol)


def test_elbow_rule_validates_options():
    with pytest.raises(ValueError, match="relative_to"):
        elbow_rule(relative_to="last")
    with pytest.raises(TypeError, match="score"):
        elbow_rule(score=1)


# ------------------------------------------------------------ similarity


def test_similarity_is_shift_invariant_and_keeps_the_sign():
    rng = np.random.RandomState(0)
    a = np.zeros((1, 2, 20))
    a[0, :, 3:9] = rng.standard_normal((2, 6))
    shifted = np.roll(a, 7, axis=-1)
    similarity = primitive_similarity(a, np.concatenate([shifted, -shifted, 3 * a]))
    assert similarity[0, 0] == pytest.approx(1.0)
    assert similarity[0, 2] == pytest.approx(1.0)
    assert similarity[0, 1] < 0.9
    assert np.all(np.abs(similarity) <= 1 + 1e-12)


def test_similarity_of_different_lengths_and_of_zero_primitives():
    a = np.zeros((2, 1, 10))
    a[0, 0, 2:5] = [1.0, 2.0, 1.0]
    b = a[:, :, 1:7]
    similarity = primitive_similarity(a, b)
    assert similarity.shape == (2, 2)
    assert similarity[0, 0] == pytest.approx(1.0)
    assert np.all(similarity[1] == 0) and np.all(similarity[:, 1] == 0)


def test_similarity_validates_shapes():
    with pytest.raises(ValueError, match="same channels"):
        primitive_similarity(np.ones((1, 2, 4)), np.ones((1, 3, 4)))
    with pytest.raises(ValueError, match="shape"):
        primitive_similarity(np.ones(4), np.ones((1, 1, 4)))


def test_match_primitives_recovers_a_permutation():
    W = make_motion_primitives(n_samples=1, n_components=5, random_state=1).components
    order = np.array([3, 0, 4, 1, 2])
    index_a, index_b, similarity = match_primitives(W, W[order])
    np.testing.assert_array_equal(index_a, np.arange(5))
    np.testing.assert_array_equal(order[index_b], np.arange(5))
    np.testing.assert_allclose(similarity, 1.0)
    # Fewer learned than true: every learned primitive still finds its partner.
    index_a, index_b, _ = match_primitives(W, W[[4, 1]])
    assert sorted(zip(index_a, index_b, strict=True)) == [(1, 1), (4, 0)]


# --------------------------------------------------- choosing a known K


@pytest.mark.parametrize("seed, true_k", [(300, 3), (301, 4)])
def test_select_n_components_recovers_known_k(seed, true_k):
    data = make_motion_primitives(
        n_samples=60, n_components=true_k, noise=0.01, random_state=seed
    )
    results = select_n_components(
        data.data,
        range(1, true_k + 3),
        # The method's kernel (w = 2L): with the default narrow one, K + 2
        # primitives of these planted sets come out nearly as reproducible as
        # the true K (0.96 against 0.99), and stability tells K less clearly.
        estimator=ShiftSemiNMF(
            atom_length=16, competition=0.07, competition_width=None
        ),
        cv=4,
        n_init=2,
        random_state=0,
    )
    assert results["n_components"].tolist() == list(range(1, true_k + 3))
    assert abs(results.attrs["stability"] - true_k) <= 1
    assert abs(results.attrs["elbow"] - true_k) <= 1
    # Relative to the small error left once the true primitives are found,
    # extra ones still pay by the paper's rule: it never stops early.
    assert results.attrs["relative_decrease"] >= true_k
    assert results.attrs["best_n_components"] == results.attrs["stability"]
    assert (
        results.loc[results["chosen"], "n_components"].item()
        == (results.attrs["stability"])
    )
    stability = results.set_index("n_components")["stability"]
    # Too many primitives are not reproducible, although they fit held-out data
    # about as well: the error alone does not tell K.
    assert stability[true_k + 2] < stability[true_k] - 0.05
    error = results.set_index("n_components")["mean_error"]
    assert error[true_k + 2] < 1.1 * error[true_k]


def test_grid_search_elbow_recovers_known_k():
    true_k = 3
    data = make_motion_primitives(
        n_samples=60, n_components=true_k, noise=0.01, random_state=303
    )
    search = GridSearchCV(
        ShiftSemiNMF(atom_length=16),
        # Two restarts per K: the rule takes each K's better one, which keeps
        # a poor local optimum from looking like a gain of the next K.
        {"n_components": list(range(1, true_k + 3)), "random_state": [0, 1]},
        scoring=reconstruction_scorer,
        refit=elbow_rule(0.05),
        cv=KFold(3, shuffle=True, random_state=0),
        error_score="raise",
    ).fit(data.data)
    assert abs(search.best_params_["n_components"] - true_k) <= 1
    assert search.best_estimator_.n_components == search.best_params_["n_components"]
    # The raw best score would not stop at the true K.
    best_by_score = search.cv_results_["params"][
        int(np.argmax(search.cv_results_["mean_test_score"]))
    ]
    assert best_by_score["n_components"] > true_k


# ----------------------------------------------- select_n_components API


def test_select_n_components_is_reproducible_and_parallel_safe(small):
    kwargs = dict(estimator=_fast(), cv=2, random_state=3)
    first = select_n_components(small.data, [1, 2], **kwargs)
    again = select_n_components(small.data, [2, 1], n_jobs=2, **kwargs)
    pd.testing.assert_frame_equal(first, again)
    assert first.attrs == again.attrs
    other = select_n_components(small.data, [1, 2], **{**kwargs, "random_state": 4})
    assert not np.allclose(first["mean_error"], other["mean_error"])


def test_select_n_components_with_a_pipeline_labels_and_splitter(small):
    pipe = make_pipeline(_fast(), ActivityAligner(), IntegrateFireSampler())
    results = select_n_components(
        small.data,
        [1, 2],
        small.target,
        estimator=pipe,
        cv=KFold(2),
        criterion="elbow",
    )
    assert results.attrs["criterion"] == "elbow"
    assert results["chosen"].sum() == 1
    assert results.attrs["best_n_components"] == results.attrs["elbow"]


def test_select_n_components_accepts_variable_length_lists(small):
    trajectories = [x[:, : 40 + i] for i, x in enumerate(small.data)]
    results = select_n_components(trajectories, [1, 2], estimator=_fast(), cv=2)
    assert np.all(results["mean_error"] > 0)


def test_select_n_components_warns_at_the_edge_and_records_every_rule(small):
    with pytest.warns(GridEdgeWarning, match="n_components=3, the largest"):
        results = select_n_components(
            small.data,
            [2, 3],
            estimator=_fast(),
            cv=2,
            criterion="relative_decrease",
            relative_decrease_tol=0.0,
            random_state=0,
        )
    assert results.attrs["relative_decrease"] == 3
    assert results.attrs["best_n_components"] == 3
    assert {"elbow", "stability", "relative_decrease"} <= set(results.attrs)


def test_select_n_components_verbose(small, capsys):
    select_n_components(small.data, [1, 2], estimator=_fast(), cv=2, verbose=1)
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 4 and lines[-1].startswith("[select_n_components] fit 4/4")


def test_select_n_components_logs_every_fit_without_verbose(small, capsys, caplog):
    with caplog.at_level(logging.INFO, logger="shiftnmf.model_selection"):
        select_n_components(small.data, [1, 2], estimator=_fast(), cv=2)
    messages = [r.getMessage() for r in caplog.records]
    assert len(messages) == 4
    assert messages[-1].startswith("select_n_components: fit 4/4: K=2, split 2/2")
    assert capsys.readouterr().out == ""


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(n_components_list=[2]), ValueError, "at least two distinct"),
        (dict(n_components_list=[2, 2]), ValueError, "at least two distinct"),
        (dict(n_components_list=[0, 2]), ValueError, "positive integers"),
        (dict(n_components_list=[1.5, 2]), ValueError, "positive integers"),
        (dict(n_components_list=3), TypeError, "sequence of int"),
        (dict(criterion="best"), ValueError, "criterion"),
        (dict(n_init=0), ValueError, "n_init"),
        (dict(stability_tol=-1), ValueError, "stability_tol"),
        (dict(rel_tol=-1), ValueError, "rel_tol"),
        (dict(relative_decrease_tol=-1), ValueError, "relative_decrease_tol"),
        (dict(cv=1), ValueError, "n_splits"),
        (dict(estimator=FunctionTransformer()), TypeError, "ShiftSemiNMF"),
    ],
)
def test_select_n_components_validates(small, kwargs, error, match):
    kwargs = {"n_components_list": [1, 2], "estimator": _fast(), **kwargs}
    with pytest.raises(error, match=match):
        select_n_components(small.data, **kwargs)


# ------------------------------------------------------------------ plot


def test_plot_model_selection_from_table_and_from_cv_results(small):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shiftnmf.plotting import plot_model_selection

    table = select_n_components(small.data, [1, 2], estimator=_fast(), cv=2)
    ax, stability_ax = plot_model_selection(table)
    assert stability_ax is not None
    np.testing.assert_allclose(stability_ax.lines[0].get_ydata(), table["stability"])
    chosen_line = ax.lines[-1]
    assert chosen_line.get_xdata()[0] == table.attrs["best_n_components"]

    search = GridSearchCV(
        _fast(),
        {"n_components": [1, 2], "random_state": [0, 1]},
        scoring=reconstruction_scorer,
        cv=2,
        error_score="raise",
    ).fit(small.data)
    fig, given = plt.subplots()
    ax, stability_ax = plot_model_selection(search.cv_results_, ax=given)
    assert ax is given and stability_ax is None
    errors = -search.cv_results_["mean_test_score"]
    best = [errors[:2].min(), errors[2:].min()]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), best)
    plt.close("all")


def test_plot_model_selection_rejects_bad_input():
    pytest.importorskip("matplotlib")
    from shiftnmf.plotting import plot_model_selection

    with pytest.raises(ValueError, match="mean_error"):
        plot_model_selection(pd.DataFrame({"n_components": [1]}))
    with pytest.raises(ValueError, match="n_components"):
        plot_model_selection({"mean_test_score": [0.0]})
    with pytest.raises(TypeError, match="DataFrame"):
        plot_model_selection([1, 2])


def test_plot_without_matplotlib_names_the_extra(monkeypatch):
    from shiftnmf.plotting import plot_model_selection

    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    table = pd.DataFrame({"n_components": [1, 2], "mean_error": [2.0, 1.0]})
    with pytest.raises(ImportError, match=r"shiftnmf\[plot\]"):
        plot_model_selection(table)
