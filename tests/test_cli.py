"""Tests of the ``shiftnmf`` command line."""

import os
import socket
import subprocess
import sys

import joblib
import numpy as np
import pandas as pd
import pytest
import scipy.io
from sklearn.pipeline import make_pipeline

import shiftnmf
from shiftnmf import (
    ActivityAligner,
    BlockSampler,
    IntegrateFireSampler,
    ShiftSemiNMF,
    WritingModeSampler,
)
from shiftnmf._cli import main
from shiftnmf._cli._files_io import load_data, write_trajectories
from shiftnmf.datasets import (
    fetch_character_trajectories,
    make_motion_primitives,
    make_rhythmic_motion,
)

pytestmark = pytest.mark.filterwarnings(
    "ignore::sklearn.exceptions.ConvergenceWarning",
    "ignore:.*primitives have no activations:UserWarning",
)

FAST = ["--atom-length", "8", "--max-iter", "15"]


@pytest.fixture(scope="module")
def data():
    return make_motion_primitives(
        n_samples=12, n_components=2, n_timesteps=40, atom_length=8, n_events=2,
        n_classes=2, random_state=0,
    )  # fmt: skip


@pytest.fixture
def npz(tmp_path, data):
    path = tmp_path / "data.npz"
    np.savez(path, X=data.data, y=data.target)
    return path


def _error_of(capsys):
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return captured.err


# -------------------------------------------------------------- help, demo


def test_help_lists_the_commands(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    for command in ("demo", "fit", "select-k", "generate"):
        assert command in out


def test_demo_through_python_m(tmp_path):
    # Run as a user would, without a terminal: progress still goes to stderr.
    result = subprocess.run(
        [sys.executable, "-m", "shiftnmf", "demo", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert result.returncode == 0, result.stderr
    assert "Iteration" in result.stderr and "Iteration" not in result.stdout
    summary = (tmp_path / "summary.txt").read_text()
    assert summary in result.stdout
    assert "events per sample" in summary and "iterations" in summary
    line = next(x for x in summary.splitlines() if x.startswith("recovered"))
    assert float(line.split("mean ")[1].split(",")[0]) > 0.95
    line = next(x for x in summary.splitlines() if x.startswith("generated"))
    assert float(line.split("spikes each, ")[1].split("%")[0]) >= 80
    generated = np.load(tmp_path / "generated.npz")
    assert generated["X"].shape == (15, 2, 100)
    assert sorted(set(generated["y"].tolist())) == [0, 1, 2]
    for figure in ("primitives.png", "alignment.png", "generated.png"):
        assert (tmp_path / figure).stat().st_size > 0


# --------------------------------------------------------------------- fit


def test_fit_npz_saves_a_loadable_model(tmp_path, npz, data, capsys):
    out = tmp_path / "model.joblib"
    argv = ["fit", str(npz), "-k", "2", *FAST, "--out", str(out)]
    assert main(argv) == 0
    assert "saved to" in capsys.readouterr().out
    model = joblib.load(out)
    assert isinstance(model, ShiftSemiNMF)
    assert model.n_components == 2 and model.atom_length == 8
    assert model.transform(data.data).shape == (12, 2, 40)
    # Same seed, same model.
    again = tmp_path / "again.joblib"
    assert main([*argv[:-1], str(again), "--quiet"]) == 0
    assert capsys.readouterr().out == ""
    np.testing.assert_array_equal(joblib.load(again).components_, model.components_)


def test_fit_shows_progress_unless_quiet(tmp_path, npz, capsys):
    # capsys is no terminal, as in logs and CI: progress shows all the same.
    argv = ["fit", str(npz), "-k", "2", *FAST, "--tol", "0"]
    assert main([*argv, "--out", str(tmp_path / "m.joblib")]) == 0
    captured = capsys.readouterr()
    assert "Iteration   10" in captured.err and "Iteration" not in captured.out
    assert "shiftnmf: fit: 2 primitives of length 8 on 12 samples" in captured.err
    assert main([*argv, "--quiet", "--out", str(tmp_path / "m.joblib")]) == 0
    assert capsys.readouterr().err == ""


def test_npz_with_a_single_array(tmp_path, data):
    path = tmp_path / "one.npz"
    np.savez(path, trajectories=data.data[:, 0])
    X, y, _ = load_data(str(path))
    assert X.shape == (12, 1, 40) and y is None


def test_csv_round_trip_with_variable_lengths(tmp_path, data):
    path = tmp_path / "data.csv"
    X = data.data.copy()
    X[0, :, 30:] = 0.0
    write_trajectories(path, X, data.target, ["vx", "vy"])
    frame = pd.read_csv(path)
    frame = frame[~((frame["sample"] == 0) & (frame["t"] >= 30))]
    frame.sample(frac=1, random_state=0).to_csv(path, index=False)
    X_read, y_read, names = load_data(str(path))
    np.testing.assert_allclose(X_read, X)
    np.testing.assert_array_equal(y_read, data.target)
    assert names == ["vx", "vy"]


def test_csv_of_the_loader_frame(tmp_path, real_uci_dir):
    letters = fetch_character_trajectories(
        data_home=real_uci_dir, classes=["c"], as_frame=True
    )
    path = tmp_path / "c.csv"
    letters.frame.to_csv(path, index=False)
    X, y, names = load_data(str(path))
    padded = fetch_character_trajectories(data_home=real_uci_dir, classes=["c"])
    np.testing.assert_allclose(X, padded.data)
    assert set(y) == {"c"} and names == padded.channel_names


def _uci_mat(path, data):
    cells = np.empty((1, len(data.data)), dtype=object)
    for i, x in enumerate(data.data):
        # UCI cells: three channels, zero padding at both ends.
        cells[0, i] = np.pad(np.vstack([x, x[:1]]), ((0, 0), (3, 2)))
    consts = {"charlabels": (data.target + 1)[None], "key": np.array(["a", "b"])}
    scipy.io.savemat(path, {"mixout": cells, "consts": consts})


def test_mat_in_the_uci_layout(tmp_path, data):
    path = tmp_path / "letters.mat"
    _uci_mat(path, data)
    X, y, names = load_data(str(path))
    np.testing.assert_allclose(X, data.data, atol=1e-12)
    np.testing.assert_array_equal(y, np.array(["a", "b"])[data.target])
    assert names == ["x velocity", "y velocity"]
    X, _, _ = load_data(str(path), channels=["force"])
    np.testing.assert_allclose(X[:, 0], data.data[:, 0], atol=1e-12)


def test_fit_character_trajectories(tmp_path, real_uci_dir, capsys):
    out = tmp_path / "ct.joblib"
    home = str(real_uci_dir)
    argv = ["fit", "character-trajectories", "--data-home", home]
    argv += ["--classes", "c", "-k", "3", "--max-iter", "3", "--out", str(out)]
    assert main(argv) == 0
    assert "on 142 samples" in capsys.readouterr().out
    assert joblib.load(out).components_.shape == (3, 2, 32)


def test_data_home_may_be_the_data_set_folder(tmp_path, shared_data_dir, capsys):
    # The folder holding uci_rebuilt/ and uea/, as the shared copy is laid out.
    out = tmp_path / "ct.joblib"
    argv = ["fit", "character-trajectories", "--data-home", str(shared_data_dir)]
    argv += ["--classes", "c", "-k", "3", "--max-iter", "3", "--out", str(out)]
    assert main([*argv, "-q"]) == 0
    assert joblib.load(out).n_features_in_ > 0


# ---------------------------------------------------------------- select-k


def test_select_k_prints_the_table(tmp_path, npz, capsys):
    table = tmp_path / "k.csv"
    argv = ["select-k", str(npz), "--k", "1:2", *FAST, "--cv", "2"]
    assert main([*argv, "--out", str(table)]) == 0
    out = capsys.readouterr().out
    assert "stability" in out and "chosen n_components =" in out
    assert "held-out error" in out and "in squared units of the data" in out
    for rule in ("stability", "elbow", "relative-decrease"):
        assert f"\n  {rule} " in out
    frame = pd.read_csv(table)
    assert frame["n_components"].tolist() == [1, 2]
    assert "mean_error" in frame.columns


def test_select_k_says_when_the_choice_is_the_end_of_the_grid(npz, capsys):
    argv = ["select-k", str(npz), "--k", "1,2", *FAST, "--cv", "2"]
    assert main([*argv, "--criterion", "relative-decrease"]) == 0
    captured = capsys.readouterr()
    # The data has 2 primitives; the rule keeps paying up to the grid's end.
    assert "criterion relative-decrease" in captured.out
    assert "note: K = 2 is the largest candidate" in captured.out
    assert "--k 1:5:1" in captured.out
    assert "GridEdgeWarning" not in captured.err


def test_select_k_prints_disagreeing_criteria(npz, capsys, monkeypatch):
    from shiftnmf._cli import _select_k

    results = pd.DataFrame(
        {"n_components": [2, 4, 6], "mean_error": [9.0, 5.0, 4.0],
         "std_error": 0.1, "stability": [0.9, 0.95, 0.7], "std_stability": 0.01,
         "chosen": [False, True, False]}
    )  # fmt: skip
    results.attrs = {
        "criterion": "stability", "best_n_components": 4, "stability": 4,
        "elbow": 4, "relative_decrease": 6,
    }  # fmt: skip
    monkeypatch.setattr(
        _select_k, "select_n_components", lambda *args, **kwargs: results
    )
    assert main(["select-k", str(npz), "--k", "2:6:2"]) == 0
    out = capsys.readouterr().out
    assert "the criteria disagree:" in out
    assert "  stability 4: the largest K whose primitives come out the same" in out
    assert "  relative-decrease 6: the paper's rule" in out
    assert "note:" not in out


def test_select_k_logs_its_fits_unless_quiet(npz, capsys):
    argv = ["select-k", str(npz), "--k", "1,2", *FAST, "--cv", "2"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert "2 candidates x 2 folds x 1 restart(s) = 4 fits" in captured.err
    assert captured.err.count("shiftnmf: select_n_components: fit ") == 4
    assert "select_n_components" not in captured.out
    assert main([*argv, "-q"]) == 0
    assert capsys.readouterr().err == ""


# ---------------------------------------------------------------- generate


@pytest.fixture
def pipeline_file(tmp_path, data):
    model = make_pipeline(
        ShiftSemiNMF(n_components=2, atom_length=8, max_iter=15, random_state=0),
        ActivityAligner(),
        IntegrateFireSampler(random_state=0),
    ).fit(data.data, np.array(["a", "b"])[data.target])
    path = tmp_path / "pipeline.joblib"
    joblib.dump(model, path)
    return path


def test_generate_writes_csv_npz_and_png(tmp_path, pipeline_file):
    expected, _ = shiftnmf.generate(
        joblib.load(pipeline_file), 3, y="b", random_state=5
    )
    csv = tmp_path / "new.csv"
    argv = ["generate", str(pipeline_file), "--class", "b", "--n", "3", "--quiet"]
    assert main([*argv, "--out", str(csv), "--random-state", "5"]) == 0
    X, y, _ = load_data(str(csv))
    assert set(y) == {"b"}
    # The CSV keeps the values to their printed digits.
    np.testing.assert_allclose(X, expected, rtol=1e-6, atol=1e-12)

    npz, png = tmp_path / "new.npz", tmp_path / "new.png"
    argv += ["--random-state", "5"]
    assert main([*argv, "--out", str(npz), "--figure", str(png)]) == 0
    with np.load(npz) as saved:
        np.testing.assert_array_equal(saved["X"], expected)
        np.testing.assert_array_equal(saved["y"], ["b"] * 3)
    assert png.stat().st_size > 0


def test_generate_figure_without_matplotlib_fails_before_writing(
    tmp_path, pipeline_file, monkeypatch, capsys
):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    out, png = tmp_path / "new.csv", tmp_path / "new.png"
    argv = ["generate", str(pipeline_file), "--class", "a", "--out", str(out)]
    assert main([*argv, "--figure", str(png)]) == 1
    err = _error_of(capsys)
    assert "--figure needs matplotlib" in err and "pip install" in err
    assert not out.exists() and not png.exists()


def test_generate_needs_a_pipeline_with_a_sampler(tmp_path, npz, capsys):
    model = tmp_path / "model.joblib"
    assert main(["fit", str(npz), "-k", "2", *FAST, "--out", str(model), "-q"]) == 0
    status = main(["generate", str(model), "--class", "a", "--out", "x.csv"])
    assert status == 1
    assert "IntegrateFireSampler" in _error_of(capsys)


@pytest.mark.parametrize(
    "generator, extra, expected",
    [
        ("paper", [], {"boundary": "cut", "debias": False}),
        ("paper", ["--boundary", "open_end"], {"boundary": "open_end"}),
        # Typed at the estimator's default, an option is still the user's.
        ("paper", ["--boundary", "inside"], {"boundary": "inside", "debias": False}),
        (
            "modes",
            [],
            {"boundary": "open_end", "slow_speed": 0.3, "debias_end_weight": 0.03},
        ),
        (
            "modes",
            ["--slow-speed", "none", "--boundary", "inside"],
            {"boundary": "inside", "slow_speed": None, "debias_end_weight": 0.03},
        ),
    ],
)
def test_fit_generative_keeps_the_options_given(
    tmp_path, npz, generator, extra, expected
):
    model = tmp_path / "pipe.joblib"
    argv = ["fit", str(npz), "-k", "2", *FAST, "--generative", "--out", str(model)]
    assert main([*argv, "--generator", generator, *extra, "-q"]) == 0
    params = joblib.load(model)[0].get_params()
    assert {name: params[name] for name in expected} == expected


def test_fit_generative_says_which_preset_options_it_took(tmp_path, npz, capsys):
    model = tmp_path / "pipe.joblib"
    argv = ["fit", str(npz), "-k", "2", *FAST, "--generative", "--out", str(model)]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert (
        "the modes generator's lower layer: boundary='open_end', slow_speed=0.3, "
        "debias_end_weight=0.03" in err
    )
    typed = ["--boundary", "inside", "--slow-speed", "none", "--debias-end-weight", "0"]
    assert main([*argv, *typed]) == 0
    assert "generator's lower layer" not in capsys.readouterr().err


@pytest.mark.parametrize(
    "generator, sampler",
    [
        (None, WritingModeSampler),
        ("paper", IntegrateFireSampler),
        ("blocks", BlockSampler),
    ],
)
def test_fit_generative_then_generate_from_the_command_line(
    tmp_path, npz, generator, sampler
):
    model = tmp_path / "pipe.joblib"
    argv = ["fit", str(npz), "-k", "2", *FAST, "--generative", "--out", str(model)]
    if generator is not None:
        argv += ["--generator", generator]
    assert main([*argv, "-q"]) == 0
    fitted = joblib.load(model)
    assert isinstance(fitted[-1], sampler)
    # The lower layer is in the generator's own configuration.
    assert fitted[0].reseed is (generator != "paper")
    assert fitted[0].debias is (generator != "paper")
    out = tmp_path / "new.npz"
    argv = ["generate", str(model), "--class", "1", "--n", "4", "--out", str(out)]
    assert main([*argv, "-q"]) == 0
    with np.load(out) as saved:
        assert saved["X"].shape == (4, 2, 40)
        assert set(saved["y"].tolist()) == {1}


def test_fit_generative_with_noise_then_generate_with_and_without(tmp_path, npz):
    model = tmp_path / "pipe.joblib"
    argv = ["fit", str(npz), "-k", "2", *FAST, "--generative", "--noise"]
    assert main([*argv, "--out", str(model), "-q"]) == 0
    fitted = joblib.load(model)
    assert fitted.residual_noise_.classes_.tolist() == [0, 1]
    noisy, clean = tmp_path / "noisy.npz", tmp_path / "clean.npz"
    argv = ["generate", str(model), "--class", "1", "--n", "4", "-q"]
    assert main([*argv, "--random-state", "5", "--out", str(noisy)]) == 0
    assert main([*argv, "--random-state", "5", "--no-noise", "--out", str(clean)]) == 0
    seed = np.random.SeedSequence(5).spawn(1)[0].generate_state(1)[0]
    drawn, _ = fitted.residual_noise_.sample(4, y=1, random_state=int(seed))
    with np.load(noisy) as a, np.load(clean) as b:
        np.testing.assert_allclose(a["X"] - b["X"], drawn, atol=1e-12)


def test_noise_needs_the_generative_model(tmp_path, npz, capsys):
    argv = ["fit", str(npz), "-k", "2", *FAST, "--noise", "--out", "m.joblib"]
    assert main(argv) == 1
    assert "--noise is part of the generative model" in _error_of(capsys)


def test_fit_generative_needs_labels(tmp_path, data, capsys):
    path = tmp_path / "unlabelled.npz"
    np.savez(path, X=data.data)
    argv = ["fit", str(path), "-k", "2", *FAST, "--generative", "--out", "m"]
    assert main(argv) == 1
    assert "needs class labels" in _error_of(capsys)


def test_generate_rejects_unknown_classes(tmp_path, pipeline_file, capsys):
    out = tmp_path / "x.csv"
    argv = ["generate", str(pipeline_file), "--class", "z", "--out", str(out)]
    assert main(argv) == 1
    assert "['a', 'b']" in _error_of(capsys)
    assert not out.exists()


# ------------------------------------------------------------- user errors


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["fit"],
        ["fit", "data.npz", "-k", "0", "--out", "m"],
        ["fit", "data.npz", "-k", "two", "--out", "m"],
        ["select-k", "data.npz", "--k", "5"],
        ["select-k", "data.npz", "--k", "5:a"],
        ["select-k", "data.npz", "--k", "3,3"],
        ["select-k", "data.npz", "--k", "1:4", "--criterion", "best"],
        ["generate", "m.joblib", "--out", "x.csv"],
    ],
)
def test_bad_arguments_exit_with_status_2(argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    assert "usage: shiftnmf" in _error_of(capsys)


def _file(tmp_path, name, content):
    path = tmp_path / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return str(path)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda tmp: str(tmp / "missing.npz"), "No data file"),
        (lambda tmp: _file(tmp, "x.txt", "1,2"), "Unknown data file type '.txt'"),
        (lambda tmp: _file(tmp, "x.npz", b"not a zip"), "Cannot read"),
        (lambda tmp: _file(tmp, "x.mat", b"not a mat file"), "Could not read"),
        (lambda tmp: _file(tmp, "x.csv", "a,b\n1,2\n"), "no column ['sample', 't']"),
        (lambda tmp: _file(tmp, "x.csv", "sample,t\n0,0\n"), "no channel columns"),
        (
            lambda tmp: _file(tmp, "x.csv", "sample,t,vx\n0,0,1\n0,2,1\n"),
            "t = 0, 1, ...",
        ),
        (lambda tmp: _file(tmp, "x.csv", "sample,t,vx\n0,0,a\n"), "must be numeric"),
    ],
)
def test_unreadable_data_is_a_clean_error(tmp_path, make, message, capsys):
    out = tmp_path / "m.joblib"
    argv = ["fit", make(tmp_path), "-k", "2", "--out", str(out)]
    assert main(argv) == 1
    err = _error_of(capsys)
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize(
    "make, message",
    [
        # A row with a field too many, and one with a field too few.
        (
            lambda tmp: _file(tmp, "x.csv", "sample,t,vx\n0,0,1\n0,1,1,5\n"),
            "Expected 3 fields in line 3, saw 4",
        ),
        (
            lambda tmp: _file(tmp, "x.csv", "sample,t,vx,vy\n0,0,1,2\n0,1,1\n"),
            "in column 'vy' at t = 1 (line 3)",
        ),
        (
            lambda tmp: _file(tmp, "x.csv", "sample,t,vx\n0,0,1\n0,1,nan\n0,2,1\n"),
            "has the value nan in column 'vx' at t = 1",
        ),
        (
            lambda tmp: _file(tmp, "x.csv", "sample,t,vx,letter\n0,0,1,a\n0,1,1,\n"),
            "has no letter at line 3",
        ),
        (lambda tmp: _file(tmp, "x.csv", "sample,t,vx\n"), "a header but no rows"),
        (lambda tmp: _file(tmp, "x.csv", "\n"), "holds no table"),
        (lambda tmp: _file(tmp, "x.csv", b""), "is empty"),
        (lambda tmp: _file(tmp, "x.npz", b""), "is empty"),
        (lambda tmp: _file(tmp, "x.mat", b""), "is empty"),
        (lambda tmp: str(tmp), "is a folder, not a data file"),
    ],
)
def test_bad_data_files_are_one_line_errors(tmp_path, make, message, capsys):
    spec = make(tmp_path)
    out = tmp_path / "m.joblib"
    assert main(["fit", spec, "-k", "2", "--out", str(out)]) == 1
    err = _error_of(capsys)
    assert message in err and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_nan_inside_npz_and_mat_trajectories(tmp_path, data, capsys):
    X = data.data.copy()
    X[2, 1, 7] = np.nan
    np.savez(tmp_path / "nan.npz", X=X)
    cells = np.empty((1, 2), dtype=object)
    cells[0, 0] = np.ones((3, 10))
    cells[0, 1] = np.full((3, 10), np.nan)
    key = np.empty((1, 1), dtype=object)
    key[0, 0] = "a"
    scipy.io.savemat(
        tmp_path / "nan.mat",
        {"mixout": cells, "consts": {"charlabels": np.ones((1, 2)), "key": key}},
    )
    for name, message in [
        ("nan.npz", "sample 2, channel 1, time step 7 is nan"),
        ("nan.mat", "mixout cell 1 holds NaN"),
    ]:
        out = tmp_path / "m.joblib"
        assert main(["fit", str(tmp_path / name), "-k", "2", "--out", str(out)]) == 1
        err = _error_of(capsys)
        assert message in err and len(err.splitlines()) == 1, err
        assert not out.exists()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--classes", "a,f"], "--classes: unknown letter(s) f; the letters are a,b"),
        (["--classes", "25"], "--classes 25: give a number from 1 to 20"),
        (["--channels", "x,speed"], "--channels: Unknown channel 'speed'"),
    ],
)
def test_bad_character_trajectories_options(tmp_path, extra, message, capsys):
    argv = ["fit", "character-trajectories", "--data-home", str(tmp_path), *extra]
    assert main([*argv, "-k", "2", "--out", str(tmp_path / "m.joblib")]) == 1
    err = _error_of(capsys)
    assert message in err and len(err.splitlines()) == 1, err
    assert list(tmp_path.iterdir()) == []


def test_broken_arff_file_is_a_one_line_error(tmp_path, capsys):
    for split in ("TRAIN", "TEST"):
        for dim in (1, 2, 3):
            name = f"CharacterTrajectoriesDimension{dim}_{split}.arff"
            (tmp_path / name).write_text("@relation x\n@attribute a numeric\n")
    argv = ["fit", "character-trajectories", "--data-home", str(tmp_path)]
    assert main([*argv, "-k", "2", "--out", str(tmp_path / "m.joblib")]) == 1
    err = _error_of(capsys)
    assert "CharacterTrajectoriesDimension1_TRAIN.arff" in err
    assert len(err.splitlines()) == 1, err
    assert not (tmp_path / "m.joblib").exists()


def test_missing_character_trajectories_speaks_in_options(
    tmp_path, monkeypatch, capsys
):
    from shiftnmf.datasets import _character_trajectories as ct

    # A port nobody listens on: the download fails at once, without network.
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setattr(ct, "_DEFAULT_URLS", (f"http://127.0.0.1:{port}/x.mat",))
    # The default data home, which a download may create.
    monkeypatch.delenv("SHIFTNMF_DATA", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    argv = ["fit", "character-trajectories", "-k", "2"]
    assert main([*argv, "--out", str(tmp_path / "m.joblib")]) == 1
    err = _error_of(capsys)
    assert "--data-home" in err and "SHIFTNMF_DATA" in err
    assert "download_if_missing" not in err and "data_home" not in err
    assert len(err.splitlines()) == 1, err
    assert list(tmp_path.iterdir()) == []


def test_mistyped_data_home_is_reported_before_any_download(
    tmp_path, monkeypatch, capsys
):
    from shiftnmf.datasets import _character_trajectories as ct

    def no_download(*args, **kwargs):
        raise AssertionError("no download into a folder that is not there")

    monkeypatch.setattr(ct, "_fetch_remote", no_download)
    home = tmp_path / "shard" / "data"
    argv = ["fit", "character-trajectories", "--data-home", str(home), "-k", "2"]
    assert main([*argv, "--out", str(tmp_path / "m.joblib")]) == 1
    err = _error_of(capsys)
    assert f"The data folder {home} (--data-home) does not exist" in err
    assert len(err.splitlines()) == 1 and len(err) < 300, err
    assert list(tmp_path.iterdir()) == []


def test_npz_with_unnamed_arrays_is_a_clean_error(tmp_path, data, capsys):
    path = tmp_path / "two.npz"
    np.savez(path, a=data.data, b=data.data)
    assert main(["fit", str(path), "-k", "2", "--out", str(tmp_path / "m")]) == 1
    assert "name the trajectories 'X'" in _error_of(capsys)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--alpha", "-1"], "alpha"),
        (["--atom-length", "100"], "atom_length"),
        (["--classes", "a"], "--classes only applies"),
    ],
)
def test_invalid_settings_are_clean_errors(tmp_path, npz, extra, message, capsys):
    argv = ["fit", str(npz), "-k", "2", *extra, "--out", str(tmp_path / "m")]
    assert main(argv) == 1
    assert message in _error_of(capsys)


def test_missing_model_and_unwritable_output(tmp_path, npz, capsys):
    out = str(tmp_path / "x.csv")
    argv = ["generate", str(tmp_path / "nope.joblib"), "--class", "a", "--out", out]
    assert main(argv) == 1
    assert "No model file" in _error_of(capsys)
    out = tmp_path / "no" / "such" / "dir" / "m.joblib"
    assert main(["fit", str(npz), "-k", "2", *FAST, "--out", str(out)]) == 1
    assert str(out.parent) in _error_of(capsys)


def test_generate_with_the_real_generator(tmp_path, pipeline_file, capsys):
    out = tmp_path / "real.npz"
    argv = ["generate", str(pipeline_file), "--class", "a", "--n", "4"]
    assert main([*argv, "--out", str(out)]) == 0
    assert "wrote 4 samples of class a" in capsys.readouterr().out
    with np.load(out) as saved:
        X, y = saved["X"], saved["y"]
    assert X.shape == (4, 2, 40) and set(y) == {"a"}
    expected, _ = shiftnmf.generate(
        joblib.load(pipeline_file), 4, y="a", random_state=0
    )
    np.testing.assert_array_equal(X, expected)


def test_warnings_are_one_line_messages(tmp_path, npz):
    argv = ["fit", str(npz), "-k", "2", "--atom-length", "8", "--max-iter", "2"]
    result = subprocess.run(
        # Quiet: no progress, but warnings still show.
        [sys.executable, "-m", "shiftnmf", *argv, "-q", "--out", str(tmp_path / "m")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0
    assert result.stderr.startswith("shiftnmf: warning: ShiftSemiNMF did not converge")
    assert len(result.stderr.splitlines()) == 1


# ------------------------------------------------------------ model files


def _one_line_error(capsys):
    err = _error_of(capsys)
    assert len(err.splitlines()) == 1, err
    return err


@pytest.mark.parametrize(
    "name, content, message",
    [
        ("random.joblib", bytes(range(256)) * 8, "not a joblib/pickle model file"),
        ("empty.joblib", b"", "is empty"),
        ("table.csv", b"sample,t,x\n0,0,1\n", "not a joblib/pickle model file"),
        ("empty.zip", b"PK\x05\x06" + bytes(18), "not a joblib/pickle model file"),
        ("random.skops", bytes(range(256)), "not a skops model file"),
    ],
)
def test_generate_from_a_bad_model_file(tmp_path, name, content, message, capsys):
    if name.endswith(".skops"):
        pytest.importorskip("skops.io")
    model = tmp_path / name
    model.write_bytes(content)
    out = tmp_path / "new.csv"
    assert main(["generate", str(model), "--class", "a", "--out", str(out)]) == 1
    err = _one_line_error(capsys)
    assert err.startswith("shiftnmf generate: error: ")
    assert str(model) in err and message in err
    assert not out.exists()


def test_generate_from_a_truncated_model(tmp_path, pipeline_file, capsys):
    content = pipeline_file.read_bytes()
    pipeline_file.write_bytes(content[: len(content) // 2])
    out = tmp_path / "new.csv"
    argv = ["generate", str(pipeline_file), "--class", "a", "--out", str(out)]
    assert main(argv) == 1
    assert "damaged" in _one_line_error(capsys)
    assert not out.exists()


def test_fit_to_skops_without_skops_is_refused_before_the_fit(
    tmp_path, npz, monkeypatch, capsys
):
    def no_fit(*args, **kwargs):
        raise AssertionError("the fit must not start")

    monkeypatch.setattr(ShiftSemiNMF, "fit", no_fit)
    monkeypatch.setitem(sys.modules, "skops", None)
    monkeypatch.setitem(sys.modules, "skops.io", None)
    out = tmp_path / "m.skops"
    assert main(["fit", str(npz), "-k", "2", "--out", str(out)]) == 1
    err = _one_line_error(capsys)
    assert "--out" in err and "skops" in err and "pip install" in err
    assert not out.exists()


def test_generate_from_skops_without_skops_fails_before_writing(
    tmp_path, monkeypatch, capsys
):
    model = tmp_path / "m.skops"
    model.write_bytes(b"PK")
    monkeypatch.setitem(sys.modules, "skops", None)
    monkeypatch.setitem(sys.modules, "skops.io", None)
    out = tmp_path / "new.csv"
    assert main(["generate", str(model), "--class", "a", "--out", str(out)]) == 1
    err = _one_line_error(capsys)
    assert "needs skops" in err and "pip install" in err
    assert not out.exists()


# ------------------------------------------------------------------ writes


def test_unwritable_output_is_refused_before_the_work(
    tmp_path, npz, pipeline_file, monkeypatch, capsys
):
    # Tests may run as root, whom read-only modes do not stop: a "folder" that
    # is a regular file stops everyone.
    blocker = tmp_path / "file"
    blocker.write_text("")

    def no_fit(*args, **kwargs):
        raise AssertionError("the fit must not start")

    monkeypatch.setattr(ShiftSemiNMF, "fit", no_fit)
    out = blocker / "m.joblib"
    assert main(["fit", str(npz), "-k", "2", "--out", str(out)]) == 1
    assert f"Cannot write {out}" in _one_line_error(capsys)
    csv, png = str(blocker / "x.csv"), str(blocker / "x.png")
    for extra in (["--out", csv], ["--out", "x.csv", "--figure", png]):
        argv = ["generate", str(pipeline_file), "--class", "a", *extra]
        assert main(argv) == 1
        assert "is not a folder" in _one_line_error(capsys)
    assert main(["demo", "--out", str(blocker)]) == 1
    assert "it is a file" in _one_line_error(capsys)


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_interrupted_generate_keeps_the_old_output(
    tmp_path, pipeline_file, suffix, monkeypatch, capsys
):
    out = tmp_path / f"new{suffix}"
    out.write_text("old content")

    def write_half_then_fail(self_or_file, *args, **kwargs):
        target = args[0] if suffix == ".csv" else self_or_file
        with open(target, "w") as f:
            f.write("half")
        raise KeyboardInterrupt

    if suffix == ".csv":
        monkeypatch.setattr(pd.DataFrame, "to_csv", write_half_then_fail)
    else:
        monkeypatch.setattr(np, "savez", write_half_then_fail)
    argv = ["generate", str(pipeline_file), "--class", "a", "--out", str(out)]
    assert main(argv) == 130
    assert "interrupted" in _error_of(capsys)
    assert out.read_text() == "old content"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "new" + suffix,
        "pipeline.joblib",
    ]


def test_csv_output_names_the_channels_and_writes_no_negative_zero(tmp_path):
    X = np.zeros((1, 2, 3))
    X[0, 0] = [-0.0, 1.5, -2.0]
    out = write_trajectories(tmp_path / "x.csv", X, ["a"])
    text = out.read_text()
    assert text.splitlines()[0] == "sample,t,x velocity,y velocity,letter"
    assert "-0.0" not in text and "-2.0" in text


# ------------------------------------------------------------------ figures


def test_generate_figure_from_a_fitted_model(tmp_path, npz, capsys):
    model = tmp_path / "pipe.joblib"
    argv = ["fit", str(npz), "-k", "2", *FAST, "--generative", "--out", str(model)]
    assert main([*argv, "-q"]) == 0
    pipe = joblib.load(model)
    assert pipe.channel_names_ == ["x velocity", "y velocity"]
    assert len(pipe.example_trajectories_) == len(pipe.example_labels_) > 0
    out, png = tmp_path / "new.csv", tmp_path / "new.png"
    argv = ["generate", str(model), "--class", "1", "--n", "7", "--out", str(out)]
    assert main([*argv, "--figure", str(png)]) == 0
    printed = capsys.readouterr().out
    assert f"figure of their pen paths: {png}" in printed
    assert png.stat().st_size > 0
    assert pd.read_csv(out).columns.tolist()[2:4] == ["x velocity", "y velocity"]


@pytest.mark.parametrize(
    "n_channels, space, expected",
    [
        (6, "auto", "channels over time"),
        (1, "auto", "channels over time"),
        (2, "velocity", "channels over time"),
        (2, "auto", "pen paths"),
    ],
)
def test_generate_figure_shows_what_the_channels_are(
    tmp_path, n_channels, space, expected, capsys
):
    """A recording that is not pen velocities (six unnamed channels, or one)
    is drawn over time: its running sum is no pen path."""
    data = make_rhythmic_motion(n_per_class=3, n_channels=max(n_channels, 2),
                                random_state=0)  # fmt: skip
    path = tmp_path / "data.npz"
    np.savez(path, X=data.data[:, :n_channels], y=data.target)
    model = tmp_path / "pipe.joblib"
    argv = ["fit", str(path), "-k", "2", *FAST, "--generative", "--out", str(model)]
    assert main([*argv, "-q"]) == 0
    png = tmp_path / "new.png"
    argv = ["generate", str(model), "--class", "1", "--n", "2", "--figure", str(png)]
    assert main([*argv, "--out", str(tmp_path / "new.npz"),
                 "--figure-space", space]) == 0  # fmt: skip
    assert f"figure of their {expected}: {png}" in capsys.readouterr().out
    assert png.stat().st_size > 0


def test_generate_pen_figure_of_one_channel_is_refused(tmp_path, capsys):
    data = make_rhythmic_motion(n_per_class=3, n_channels=2, random_state=0)
    path = tmp_path / "data.npz"
    np.savez(path, X=data.data[:, :1], y=data.target)
    model = tmp_path / "pipe.joblib"
    argv = ["fit", str(path), "-k", "2", *FAST, "--generative", "--out", str(model)]
    assert main([*argv, "-q"]) == 0
    argv = ["generate", str(model), "--class", "1", "--out", str(tmp_path / "n.npz")]
    argv += ["--figure", str(tmp_path / "n.png"), "--figure-space", "pen"]
    assert main(argv) == 1
    assert "use --figure-space velocity" in _error_of(capsys)


def test_generate_from_a_writing_mode_pipeline(tmp_path, data):
    pipe = shiftnmf.make_generator(
        primitives=ShiftSemiNMF(
            n_components=2, atom_length=8, max_iter=15, random_state=0
        ),
        random_state=0,
    ).fit(data.data, np.array(["a", "b"])[data.target])
    model = tmp_path / "modes.joblib"
    joblib.dump(pipe, model)
    out = tmp_path / "a.npz"
    argv = ["generate", str(model), "--class", "a", "--n", "3", "--out", str(out)]
    assert main([*argv, "-q"]) == 0
    with np.load(out) as saved:
        assert saved["X"].shape == (3, 2, 40)
