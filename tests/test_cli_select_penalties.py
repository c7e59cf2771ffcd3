"""Tests of ``shiftnmf select-penalties``."""

import numpy as np
import pandas as pd
import pytest

from shiftnmf._cli import main
from shiftnmf.datasets import make_rhythmic_motion

pytestmark = pytest.mark.filterwarnings(
    "ignore::sklearn.exceptions.ConvergenceWarning",
    "ignore:.*primitives have no activations:UserWarning",
)

FAST = ["--k", "2", "--atom-length", "16", "--max-iter", "15", "--cv", "2"]


@pytest.fixture
def npz(tmp_path):
    data = make_rhythmic_motion(n_per_class=3, n_channels=2, random_state=0)
    path = tmp_path / "data.npz"
    np.savez(path, X=data.data, y=data.target)
    return path


def test_prints_the_table_and_the_choice(tmp_path, npz, capsys):
    table = tmp_path / "penalties.csv"
    argv = ["select-penalties", str(npz), *FAST, "--alpha-fractions", "0.02,0.1"]
    argv += ["--grid-extensions", "0"]
    assert main([*argv, "--competition", "0.07", "--out", str(table)]) == 0
    captured = capsys.readouterr()
    assert "held-out rel. error" in captured.out
    assert "alpha/alpha_max" in captured.out
    assert "chosen: K = 2, L = 16, alpha = " in captured.out
    assert "--n-components 2 --atom-length 16 --alpha " in captured.out
    frame = pd.read_csv(table)
    assert frame["alpha_fraction"].tolist() == [0.02, 0.1]
    assert frame["chosen"].sum() == 1
    # Progress: one line per fit on stderr, none with --quiet.
    assert "2 candidates x 2 folds = 4 fits" in captured.err
    assert captured.err.count("shiftnmf: select_penalties: fit ") == 4
    assert main([*argv, "--competition", "0.07", "-q"]) == 0
    assert "select_penalties: fit" not in capsys.readouterr().err


def test_warns_when_no_candidate_is_sparse_enough(npz, capsys):
    argv = ["select-penalties", str(npz), *FAST, "--alpha-fractions", "0.02"]
    assert main([*argv, "--competition", "0", "--max-events", "0.5"]) == 0
    err = capsys.readouterr().err
    assert "shiftnmf: warning: No candidate is sparse enough" in err
    assert "Traceback" not in err


def test_widens_the_grid_past_a_chosen_end(tmp_path, npz, capsys):
    table = tmp_path / "penalties.csv"
    argv = ["select-penalties", str(npz), *FAST, "--alpha-fractions", "0.02,0.1"]
    argv += ["--competition", "0.07", "--grid-extensions", "1", "--out", str(table)]
    assert main(argv) == 0
    err = capsys.readouterr().err
    # The smallest fraction was chosen: the grid went on to half of it, once.
    assert "widened the grid past its chosen end: alpha_fraction 0.01" in err
    assert pd.read_csv(table)["alpha_fraction"].tolist() == [0.02, 0.1, 0.01]


@pytest.mark.parametrize(
    "extra, code, message",
    [
        (["--grid-extensions", "-1"], 2, "must be at least 0"),
        (["--alpha-fractions", "a,b"], 2, "not a comma-separated list"),
        (["--competition", "-1"], 2, "no negative value"),
        (["--alpha-fractions", "1.5"], 1, "alpha_fractions must hold"),
        (["--max-share-nonzero", "2"], 1, "max_share_nonzero"),
    ],
)
def test_bad_arguments_are_named(npz, capsys, extra, code, message):
    argv = ["select-penalties", str(npz), *FAST, *extra]
    if code == 2:
        with pytest.raises(SystemExit) as exit_info:
            main(argv)
        assert exit_info.value.code == 2
    else:
        assert main(argv) == 1
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
