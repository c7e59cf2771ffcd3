"""BasicMotions itself, and how the tests find it (fail in CI, skip elsewhere).

The real files come from the folder named by ``SHIFTNMF_BASIC_MOTIONS`` (see
tests/conftest.py); they are never part of the repository.
"""

import numpy as np
import pytest

from shiftnmf.datasets import load_basic_motions
from tests import conftest


def test_the_real_files_have_the_archives_layout(basic_motions_dir):
    data = load_basic_motions(basic_motions_dir, download_if_missing=False)
    assert data.data.shape == (80, 6, 100)
    assert np.isfinite(data.data).all()
    assert data.target_names.tolist() == ["Standing", "Running", "Walking", "Badminton"]
    for split in ("train", "test"):
        names, counts = np.unique(data.target[data.subset == split], return_counts=True)
        assert sorted(names) == sorted(data.target_names) and set(counts) == {10}
    # Standing holds almost no movement; running the most (the DESCR's claim).
    energy = {c: np.mean(data.data[data.target == c] ** 2) for c in data.target_names}
    assert energy["Standing"] < energy["Walking"] < energy["Running"]


def test_the_splits_are_disjoint_and_match_all(basic_motions_dir):
    X_all, y_all = load_basic_motions(basic_motions_dir, return_X_y=True)
    X_train, y_train = load_basic_motions(
        basic_motions_dir, subset="train", return_X_y=True
    )
    X_test, _ = load_basic_motions(basic_motions_dir, subset="test", return_X_y=True)
    np.testing.assert_array_equal(X_all, np.concatenate([X_train, X_test]))
    np.testing.assert_array_equal(y_all[:40], y_train)
    assert not any(np.array_equal(a, b) for a in X_train for b in X_test)


@pytest.fixture
def not_named(monkeypatch, tmp_path):
    monkeypatch.delenv("SHIFTNMF_BASIC_MOTIONS", raising=False)
    monkeypatch.setenv("SHIFTNMF_DATA", str(tmp_path / "empty_home"))


@pytest.mark.parametrize("value", ["true", "1"])
def test_ci_fails_when_the_folder_is_not_named(not_named, monkeypatch, value):
    monkeypatch.setenv("CI", value)
    with pytest.raises(pytest.fail.Exception, match="SHIFTNMF_BASIC_MOTIONS is not"):
        conftest.basic_motions_folder()


@pytest.mark.parametrize("ci", ["true", ""])
def test_a_named_folder_without_the_files_fails(monkeypatch, tmp_path, ci):
    monkeypatch.setenv("CI", ci)
    monkeypatch.setenv("SHIFTNMF_BASIC_MOTIONS", str(tmp_path))
    with pytest.raises(pytest.fail.Exception, match="BasicMotions unusable from"):
        conftest.basic_motions_folder()


def test_elsewhere_a_missing_data_set_skips_with_one_line(not_named, monkeypatch):
    monkeypatch.setenv("CI", "")
    with pytest.raises(pytest.skip.Exception) as info:
        conftest.basic_motions_folder()
    reason = str(info.value.msg)
    assert reason.startswith("BasicMotions unavailable") and "\n" not in reason
    assert "empty_home" in reason
