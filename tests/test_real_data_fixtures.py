"""The real-data fixtures of conftest.py: fail in CI, fetch or skip elsewhere."""

import socket
import tempfile
from pathlib import Path

import pytest

from shiftnmf.datasets import _character_trajectories as ct
from tests import conftest
from tests.test_character_trajectories import MAT, write_index, write_mat, write_uea


@pytest.fixture
def no_shared_copy(tmp_path, monkeypatch):
    monkeypatch.setenv("SHIFTNMF_SHARED_DATA", str(tmp_path / "no_shared_copy"))


@pytest.fixture
def offline(monkeypatch):
    # A port nobody listens on: downloads fail at once, without the network.
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setattr(ct, "_DEFAULT_URLS", (f"http://127.0.0.1:{port}/{MAT}",))


def _layout(tmp_path):
    """What the session fixture passes to real_data: a fresh layout each call."""

    def get():
        layout = Path(tempfile.mkdtemp(dir=tmp_path))
        return layout, conftest.from_data_home(layout)

    return get


@pytest.mark.parametrize("value", ["true", "1", "yes"])
def test_ci_fails_without_the_shared_copy(tmp_path, no_shared_copy, monkeypatch, value):
    monkeypatch.setenv("CI", value)
    with pytest.raises(pytest.fail.Exception, match="CI is set"):
        conftest.real_data(conftest._UCI, _layout(tmp_path))


def test_ci_uses_the_shared_copy_and_never_skips(tmp_path, monkeypatch):
    shared = tmp_path / "shared" / "data" / "character_trajectories"
    (shared / "uci_rebuilt").mkdir(parents=True)
    (shared / "uea").mkdir()
    write_mat(shared / "uci_rebuilt" / MAT)
    write_uea(shared / "uea")
    write_index(shared / "uea" / "uea_to_uci_index")
    monkeypatch.setenv("CI", "true")
    # Either the data set folder or a shared/data folder holding it.
    for folder in (shared, shared.parent):
        monkeypatch.setenv("SHIFTNMF_SHARED_DATA", str(folder))
        required = (*conftest._UCI, *conftest._UEA)
        assert conftest.real_data(required, _layout(tmp_path)) == shared


@pytest.mark.parametrize("value", ["", "0", "false"])
def test_elsewhere_skips_with_one_line_when_the_data_cannot_be_had(
    tmp_path, no_shared_copy, offline, monkeypatch, value
):
    monkeypatch.setenv("CI", value)
    home = tmp_path / "data_home"
    monkeypatch.setenv("SHIFTNMF_DATA", str(home))
    with pytest.raises(pytest.skip.Exception) as info:
        conftest.real_data(conftest._UCI, _layout(tmp_path))
    reason = str(info.value.msg)
    assert reason.startswith("real data unavailable") and "\n" not in reason
    assert str(home) in reason and "no download" in reason
    assert not home.exists()


def test_elsewhere_takes_the_data_from_the_data_home(
    tmp_path, no_shared_copy, offline, monkeypatch
):
    monkeypatch.delenv("CI", raising=False)
    home = tmp_path / "data_home"
    home.mkdir()
    write_mat(home / MAT)
    monkeypatch.setenv("SHIFTNMF_DATA", str(home))
    layout = conftest.real_data(conftest._UCI, _layout(tmp_path))
    assert (layout / "uci_rebuilt" / MAT).resolve() == home / MAT
    # The UEA files are never downloaded: without them the test is skipped.
    with pytest.raises(pytest.skip.Exception, match="lacks Character"):
        conftest.real_data((*conftest._UCI, *conftest._UEA), _layout(tmp_path))
    write_uea(home)
    write_index(home / "uea_to_uci_index")
    layout = conftest.real_data((*conftest._UCI, *conftest._UEA), _layout(tmp_path))
    assert ct.fetch_character_trajectories(data_home=layout / "uea").layout == "uea"
