"""``shiftnmf fit``: alpha as the weight or relative to the data; the kernel width;
the pen-space weights of the fit and of the refit; the boundary rule; the
encode of the saved model."""

import joblib
import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf._cli import main
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.model_selection import alpha_max
from shiftnmf.primitives import _tiles

pytestmark = pytest.mark.filterwarnings(
    "ignore::sklearn.exceptions.ConvergenceWarning",
    "ignore:.*primitives have no activations:UserWarning",
)

FAST = ["-k", "2", "--atom-length", "8", "--max-iter", "15", "--quiet"]


@pytest.fixture(scope="module")
def X():
    return make_motion_primitives(
        n_samples=12, n_components=2, n_timesteps=40, atom_length=8, n_events=2,
        random_state=0,
    ).data  # fmt: skip


def fit(tmp_path, X, name, *options):
    data, out = tmp_path / f"{name}.npz", tmp_path / f"{name}.joblib"
    np.savez(data, X=X)
    assert main(["fit", str(data), *FAST, "--out", str(out), *options]) == 0
    return joblib.load(out)


def test_max_reads_alpha_as_a_fraction_of_alpha_max(tmp_path, X, capsys):
    model = fit(tmp_path, X, "relative", "--alpha", "0.05", "--alpha-scale", "max")
    assert model.alpha_scale == "max" and model.alpha == 0.05
    assert model.alpha_ == pytest.approx(0.05 * alpha_max(X, 8), rel=1e-12)
    # The same fraction on data 100 times larger: the same codes, 100 times larger.
    large = fit(tmp_path, 100 * X, "large", "--alpha", "0.05", "--alpha-scale", "max")
    assert large.alpha_ == pytest.approx(100 * model.alpha_, rel=1e-12)
    np.testing.assert_allclose(
        large.transform(100 * X), 100 * model.transform(X), rtol=1e-5, atol=1e-8
    )
    capsys.readouterr()
    main(["fit", str(tmp_path / "relative.npz"), *FAST[:-1], "--alpha", "0.05",
          "--alpha-scale", "max", "--out", str(tmp_path / "m.joblib")])  # fmt: skip
    out = capsys.readouterr().out
    assert f"alpha 0.05 of alpha_max = {model.alpha_:.4g}" in out


def test_absolute_is_the_default_and_the_weight_itself(tmp_path, X, capsys):
    default = fit(tmp_path, X, "default", "--alpha", "0.3")
    absolute = fit(
        tmp_path, X, "absolute", "--alpha", "0.3", "--alpha-scale", "absolute"
    )
    for model in (default, absolute):
        assert model.alpha_scale == "absolute" and model.alpha_ == 0.3
    np.testing.assert_array_equal(default.components_, absolute.components_)


def test_an_unknown_scale_is_refused(tmp_path, X, capsys):
    data = tmp_path / "x.npz"
    np.savez(data, X=X)
    with pytest.raises(SystemExit) as info:
        main(["fit", str(data), "--alpha-scale", "relative", "--out", "m.joblib"])
    assert info.value.code == 2
    assert "invalid choice: 'relative'" in capsys.readouterr().err


def test_competition_width_default_steps_and_the_methods_width(tmp_path, X):
    assert fit(tmp_path, X, "narrow").competition_width == 8.0
    method = fit(tmp_path, X, "method", "--competition-width", "method")
    assert method.competition_width is None and method._width() == 16
    wide = fit(tmp_path, X, "wide", "--competition-width", "12")
    assert wide.competition_width == 12.0


@pytest.mark.parametrize("width", ["paper", "0.5"])
def test_competition_width_bad_values_are_refused(tmp_path, X, capsys, width):
    data = tmp_path / "x.npz"
    np.savez(data, X=X)
    with pytest.raises(SystemExit):
        main(["fit", str(data), *FAST, "--competition-width", width])
    assert "--competition-width" in capsys.readouterr().err


def test_pen_weights_default_and_given(tmp_path, X):
    plain = fit(tmp_path, X, "plain")
    assert plain.debias_end_weight == plain.debias_path_weight == 0.0
    assert plain.end_weight == plain.path_weight == 0.0
    pen = fit(
        tmp_path, X, "pen", "--debias-end-weight", "0.03",
        "--debias-path-weight", "0.001",
    )  # fmt: skip
    assert pen.debias_end_weight == 0.03
    assert pen.debias_path_weight == 0.001
    path = fit(tmp_path, X, "path", "--path-weight", "0.001", "--end-weight", "0.03")
    assert path.path_weight == 0.001
    assert path.end_weight == 0.03
    # The term is in the fit's objective, not only in the refit.
    assert not np.allclose(path.components_, plain.components_)


@pytest.mark.parametrize("option", ["--end-weight", "--path-weight"])
def test_pen_weights_on_a_long_recording_are_an_error(tmp_path, capsys, option):
    # Long enough to be fitted as tiles, which the pen-space term cannot be.
    data = tmp_path / "long.npz"
    np.savez(data, X=np.random.RandomState(0).randn(1, 2, 400))
    status = main(["fit", str(data), *FAST, option, "0.001", "--out", "m"])
    assert status == 1
    err = capsys.readouterr().err
    assert "error:" in err and "path_weight" in err and "Traceback" not in err


PEN_OPTIONS = [
    "--end-weight", "--path-weight", "--debias-end-weight", "--debias-path-weight",
]  # fmt: skip


BAD_VALUES = [
    *((option, weight) for option in PEN_OPTIONS
      for weight in ("-0.1", "nan", "inf", "heavy")),
    *(("--slow-speed", value) for value in ("0", "-0.3", "nan", "inf", "fast")),
    *(("--slow-floor", value) for value in ("0", "1.5", "nan", "low")),
]  # fmt: skip


@pytest.mark.parametrize("option, value", BAD_VALUES)
def test_bad_weights_and_speeds_are_refused(tmp_path, X, capsys, option, value):
    data = tmp_path / "x.npz"
    np.savez(data, X=X)
    with pytest.raises(SystemExit) as info:
        main(["fit", str(data), *FAST, option, value, "--out", "m"])
    assert info.value.code == 2
    assert option in capsys.readouterr().err


def test_boundary_default_and_given(tmp_path, X):
    assert fit(tmp_path, X, "default").boundary == ShiftSemiNMF().boundary
    cut = fit(tmp_path, X, "cut", "--boundary", "cut")
    assert cut.boundary == "cut"
    assert fit(tmp_path, X, "inside", "--boundary", "inside").boundary == "inside"
    open_end = fit(tmp_path, X, "open_end", "--boundary", "open_end")
    assert open_end.boundary == "open_end"


@pytest.mark.parametrize(
    "option, value, choices",
    [
        ("--boundary", "open", ("'inside'", "'open_end'", "'cut'")),
        ("--transform-algorithm", "fast", ("'gradient'", "'active_set'")),
        ("--init", "zeros", ("'noise'", "'subsample'")),
        ("--init-size", "0", ("--init-size",)),
        ("--init-size", "a tenth", ("--init-size",)),
    ],
)
def test_an_unknown_choice_is_refused(tmp_path, X, capsys, option, value, choices):
    data = tmp_path / "x.npz"
    np.savez(data, X=X)
    with pytest.raises(SystemExit) as info:
        main(["fit", str(data), *FAST, option, value, "--out", "m"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert option in err and all(choice in err for choice in choices)


def test_transform_algorithm_default_and_given(tmp_path, X):
    default = fit(tmp_path, X, "default")
    assert default.transform_algorithm == ShiftSemiNMF().transform_algorithm
    exact = fit(tmp_path, X, "exact", "--transform-algorithm", "active_set")
    assert exact.transform_algorithm == "active_set"
    assert exact.transform(X).shape == default.transform(X).shape


def test_init_default_and_given(tmp_path, X):
    default = fit(tmp_path, X, "default")
    assert (default.init, default.init_size) == ("noise", None)
    argv = ("--init", "subsample", "--init-size", "5")
    start = fit(tmp_path, X, "subsample", *argv)
    assert (start.init, start.init_size) == ("subsample", 5)
    # Twelve samples, five in the subset: not the noise start.
    assert not np.array_equal(start.components_, default.components_)


def test_active_set_with_a_cut_boundary_fits(tmp_path, X):
    argv = ["--boundary", "cut", "--transform-algorithm", "active_set"]
    model = fit(tmp_path, X, "cut", *argv)
    assert model.boundary == "cut" and model.transform_algorithm == "active_set"


def test_active_set_with_a_pen_path_term_is_a_one_line_error(tmp_path, X, capsys):
    data = tmp_path / "x.npz"
    np.savez(data, X=X)
    argv = ["--path-weight", "0.001", "--transform-algorithm", "active_set"]
    out = tmp_path / "m.joblib"
    assert main(["fit", str(data), *FAST, *argv, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "error:" in err and "pen-path" in err and "Traceback" not in err
    assert not out.exists()


def test_slow_speed_default_given_and_none(tmp_path, X):
    plain = fit(tmp_path, X, "plain")
    assert plain.slow_speed is None and plain.slow_floor == ShiftSemiNMF().slow_floor
    slow = fit(tmp_path, X, "slow", "--slow-speed", "0.3", "--slow-floor", "0.1")
    assert slow.slow_speed == 0.3 and slow.slow_floor == 0.1
    assert fit(tmp_path, X, "none", "--slow-speed", "none").slow_speed is None


def test_slow_speed_fits_a_long_recording(tmp_path):
    long = np.random.RandomState(0).randn(1, 2, 400)
    model = fit(tmp_path, long, "long", "--slow-speed", "0.3")
    # Fitted as tiles, whose weight is measured against the recording's peak.
    assert _tiles.plan(np.array([400]), 8, model._width()) is not None
    assert model.slow_speed == 0.3 and np.isfinite(model.objective_[-1])
    assert model.transform(long).shape == (1, 2, 400)
