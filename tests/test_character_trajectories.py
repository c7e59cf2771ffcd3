"""Tests of fetch_character_trajectories.

Small files in the real UCI and UEA layouts are written to tmp_path; the shared
real copy (see conftest.py) checks the published facts. No test touches the
network: downloads go to a loopback HTTP server or a file:// URL.
"""

import hashlib
import http.server
import socket
import threading
import time
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.io

from shiftnmf.datasets import (
    DataNotFoundError,
    DownloadError,
    character_trajectories_channels,
    character_trajectories_classes,
    fetch_character_trajectories,
    read_character_trajectories_mat,
    trajectories_to_frame,
)
from shiftnmf.datasets import _character_trajectories as ct

KEY = tuple("abcdeghlmnopqrsuvwyz")
MAT = "mixoutALL_shifted.mat"
N_ATTRIBUTES = 16
# UCI index of each UEA row; together a permutation of the 8 synthetic samples.
TRAIN_ROWS = [5, 0, 3, 6]
TEST_ROWS = [1, 7, 2, 4]
SHORT_X_SAMPLE = 3  # its x channel ends in values that round to 0 at 6 decimals


def _make_synthetic():
    """UCI-style cells around known cores, with the pitfalls of the real data."""
    rng = np.random.default_rng(0)
    codes = np.array([1, 2, 3, 1, 2, 3, 20, 6])
    cores, cells, leads = [], [], []
    for i in range(codes.size):
        length = int(rng.integers(6, 13))
        core = rng.uniform(0.1, 2.0, (3, length)) * rng.choice([-1.0, 1.0], (3, length))
        if i == 1:
            # The core starts where any channel is non-zero, not only x.
            core[0, 0] = 0.0
        if i == 2:
            core[2, length // 2] = 0.0  # zero force inside the stroke stays
        if i == SHORT_X_SAMPLE:
            core[0, -3:] = [3e-7, 2e-7, 4e-15]
        lead, trail = int(rng.integers(1, 6)), int(rng.integers(1, 5))
        cell = np.zeros((3, lead + length + trail))
        cell[:, lead : lead + length] = core
        cores.append(core)
        cells.append(cell)
        leads.append(lead)
    return cores, cells, codes, np.array(leads)


CORES, CELLS, CODES, LEADS = _make_synthetic()
LETTERS = np.array([KEY[c - 1] for c in CODES])


def write_mat(path, cells=CELLS, codes=CODES, field_order=None):
    """Write ``cells`` in the layout of the UCI mixoutALL_shifted.mat."""
    mixout = np.empty((1, len(cells)), dtype=object)
    for i, cell in enumerate(cells):
        mixout[0, i] = cell
    key = np.empty((1, len(KEY)), dtype=object)
    for i, letter in enumerate(KEY):
        key[0, i] = letter
    fields = {
        "dt": 0.005,
        "datanorm": np.ones((3, 1)),
        "key": key,
        "charlabels": np.asarray(codes, dtype=float)[None, :],
    }
    # The real struct has more fields than these, in an unknown order.
    order = field_order or list(fields)
    scipy.io.savemat(path, {"mixout": mixout, "consts": {f: fields[f] for f in order}})


def write_arff(path, rows, codes, dim):
    """Write one UEA per-channel file: 6 decimals, cut zero tails, '?' padding."""
    lines = [f"@relation CharacterTrajectories_channel_{dim}", ""]
    lines += [f"@attribute channel_{dim}_{j} numeric" for j in range(N_ATTRIBUTES)]
    lines += ["@attribute target {" + ",".join(map(str, range(1, 21))) + "}", ""]
    lines.append("@data")
    for row, code in zip(rows, codes, strict=True):
        values = np.round(row, 6)
        nonzero = np.flatnonzero(values)
        values = values[: nonzero[-1] + 1]
        cells = [f"{v:.6f}" for v in values] + ["?"] * (N_ATTRIBUTES - values.size)
        lines.append(",".join(cells) + f",{code}")
    Path(path).write_text("\n".join(lines) + "\n")


def write_uea(folder, cores=CORES, codes=CODES):
    for split, rows in [("TRAIN", TRAIN_ROWS), ("TEST", TEST_ROWS)]:
        for dim in (1, 2, 3):
            write_arff(
                folder / f"CharacterTrajectoriesDimension{dim}_{split}.arff",
                [cores[i][dim - 1] for i in rows],
                codes[rows],
                dim,
            )


def write_index(folder):
    folder.mkdir(parents=True, exist_ok=True)
    for split, rows in [("train", TRAIN_ROWS), ("test", TEST_ROWS)]:
        (folder / f"{split}_indices.csv").write_text("".join(f"{i}\n" for i in rows))


@pytest.fixture
def uci_dir(tmp_path):
    write_mat(tmp_path / MAT)
    return tmp_path


@pytest.fixture
def uea_dir(tmp_path):
    write_uea(tmp_path)
    return tmp_path


def load(folder, **kwargs):
    return fetch_character_trajectories(
        data_home=folder, download_if_missing=False, **kwargs
    )


# --- UCI layout -----------------------------------------------------------------


def test_uci_layout_trims_to_core(uci_dir):
    bunch = load(uci_dir, channels="all")
    longest = max(core.shape[1] for core in CORES)
    assert bunch.data.shape == (8, 3, longest)
    assert bunch.data.dtype == np.float64
    np.testing.assert_array_equal(bunch.lengths, [c.shape[1] for c in CORES])
    for i, core in enumerate(CORES):
        np.testing.assert_array_equal(bunch.data[i, :, : core.shape[1]], core)
        assert not bunch.data[i, :, core.shape[1] :].any()
    np.testing.assert_array_equal(bunch.offsets, LEADS)
    np.testing.assert_array_equal(bunch.target, LETTERS)
    assert bunch.target_names.tolist() == list(KEY)
    assert bunch.channel_names == ["x velocity", "y velocity", "pen force"]
    assert bunch.layout == "uci"
    assert bunch.frame is None


def test_default_channels_are_the_two_velocities(uci_dir):
    both = load(uci_dir)
    every = load(uci_dir, channels="all")
    assert both.channel_names == ["x velocity", "y velocity"]
    np.testing.assert_array_equal(both.data, every.data[:, :2])


def test_trim_false_keeps_the_uci_windows(uci_dir):
    bunch = load(uci_dir, channels="all", trim=False)
    np.testing.assert_array_equal(bunch.lengths, [c.shape[1] for c in CELLS])
    for i, cell in enumerate(CELLS):
        np.testing.assert_array_equal(bunch.data[i, :, : cell.shape[1]], cell)
    np.testing.assert_array_equal(bunch.offsets, LEADS)


@pytest.mark.parametrize(
    "field_order",
    [["key", "charlabels", "dt", "datanorm"], ["datanorm", "charlabels", "key"]],
)
def test_uci_struct_fields_are_read_by_name(tmp_path, field_order):
    write_mat(tmp_path / MAT, field_order=field_order)
    np.testing.assert_array_equal(load(tmp_path).target, LETTERS)


def test_uci_file_without_key_is_rejected(tmp_path):
    write_mat(tmp_path / MAT, field_order=["dt", "charlabels"])
    with pytest.raises(ValueError, match="'key'"):
        load(tmp_path)


def test_uci_labels_must_index_the_key(tmp_path):
    write_mat(tmp_path / MAT, codes=np.r_[CODES[:-1], 21])
    with pytest.raises(ValueError, match="1-based codes"):
        load(tmp_path)


# --- UEA layout -----------------------------------------------------------------


def test_uea_layout_reads_the_official_split(uea_dir):
    train = load(uea_dir, channels="all", subset="train")
    test = load(uea_dir, channels="all", subset="test")
    every = load(uea_dir, channels="all")
    for bunch, rows in [(train, TRAIN_ROWS), (test, TEST_ROWS)]:
        assert bunch.layout == "uea"
        assert bunch.offsets is None
        np.testing.assert_array_equal(bunch.target, LETTERS[rows])
        np.testing.assert_array_equal(bunch.lengths, [CORES[i].shape[1] for i in rows])
        for r, i in enumerate(rows):
            t = CORES[i].shape[1]
            np.testing.assert_allclose(
                bunch.data[r, :, :t], CORES[i], rtol=0, atol=5e-7 + 1e-12
            )
    # "all" is the train rows followed by the test rows.
    np.testing.assert_array_equal(every.target, LETTERS[TRAIN_ROWS + TEST_ROWS])


def test_uea_short_channel_is_zero_padded_to_the_sample_length(uea_dir):
    text = (uea_dir / "CharacterTrajectoriesDimension1_TRAIN.arff").read_text()
    row = TRAIN_ROWS.index(SHORT_X_SAMPLE)
    x_row = text.split("@data\n")[1].splitlines()[row]
    length = CORES[SHORT_X_SAMPLE].shape[1]
    # The file really drops the x tail (this test would be vacuous otherwise).
    assert x_row.count("?") == N_ATTRIBUTES - (length - 3)

    bunch = load(uea_dir, channels="all", subset="train")
    assert bunch.lengths[row] == length
    np.testing.assert_array_equal(bunch.data[row, 0, length - 3 :], 0.0)
    np.testing.assert_allclose(
        bunch.data[row, 1:, :length], CORES[SHORT_X_SAMPLE][1:], atol=5e-7 + 1e-12
    )


def test_arff_with_missing_value_inside_a_series_is_rejected(uea_dir):
    path = uea_dir / "CharacterTrajectoriesDimension2_TEST.arff"
    header, data = path.read_text().split("@data\n")
    rows = data.splitlines()
    values = rows[0].split(",")
    values[2] = "?"
    rows[0] = ",".join(values)
    path.write_text(header + "@data\n" + "\n".join(rows) + "\n")
    with pytest.raises(ValueError, match="inside the series"):
        load(uea_dir, subset="test")


def test_arff_files_with_different_labels_are_rejected(tmp_path):
    write_uea(tmp_path)
    codes = CODES.copy()
    codes[TRAIN_ROWS[0]] = 17
    write_arff(
        tmp_path / "CharacterTrajectoriesDimension3_TRAIN.arff",
        [CORES[i][2] for i in TRAIN_ROWS],
        codes[TRAIN_ROWS],
        3,
    )
    with pytest.raises(ValueError, match="labels"):
        load(tmp_path, subset="train")


# --- the two layouts ------------------------------------------------------------


@pytest.mark.parametrize("index_folder", [".", "uea_to_uci_index"])
@pytest.mark.parametrize("subset", ["train", "test"])
def test_both_layouts_give_the_same_split(tmp_path, subset, index_folder):
    uci, uea = tmp_path / "uci", tmp_path / "uea"
    uci.mkdir()
    uea.mkdir()
    write_mat(uci / MAT)
    write_index(uci / index_folder)
    write_uea(uea)
    a = load(uci, channels="all", subset=subset)
    b = load(uea, channels="all", subset=subset)
    assert (a.layout, b.layout) == ("uci", "uea")
    np.testing.assert_array_equal(a.target, b.target)
    np.testing.assert_array_equal(a.lengths, b.lengths)
    np.testing.assert_allclose(a.data, b.data, rtol=0, atol=5e-7 + 1e-12)


def test_uci_split_without_index_map_says_what_to_place(uci_dir):
    with pytest.raises(FileNotFoundError, match="train_indices.csv"):
        load(uci_dir, subset="train")


@pytest.mark.parametrize("content", ["index\n5\n0\n", "5\n0\n5\n", "5\n8\n"])
def test_bad_index_map_is_rejected(uci_dir, content):
    (uci_dir / "train_indices.csv").write_text(content)
    with pytest.raises(ValueError, match="distinct 0-based indices below 8"):
        load(uci_dir, subset="train")


def test_folder_with_both_layouts(tmp_path):
    write_mat(tmp_path / MAT)
    write_uea(tmp_path)
    # Full-precision UCI data for "all"; the ARFF files for a split when the
    # index map is missing.
    assert load(tmp_path).layout == "uci"
    assert load(tmp_path, subset="test").layout == "uea"
    write_index(tmp_path)
    assert load(tmp_path, subset="test").layout == "uci"


@pytest.mark.parametrize("top", [".", "character_trajectories"])
def test_data_set_folder_with_the_shared_layout(tmp_path, top):
    # The shared copy: the UCI file in uci_rebuilt/, the UEA files and the index
    # map in uea/; pointing at the folder above them (or above that) finds both.
    folder = tmp_path / top
    (folder / "uci_rebuilt").mkdir(parents=True)
    (folder / "uea").mkdir()
    write_mat(folder / "uci_rebuilt" / MAT)
    write_uea(folder / "uea")
    write_index(folder / "uea" / "uea_to_uci_index")
    assert load(tmp_path).layout == "uci"
    split = load(tmp_path, subset="test")
    assert split.layout == "uci"
    np.testing.assert_array_equal(split.target, LETTERS[TEST_ROWS])
    (folder / "uci_rebuilt" / MAT).unlink()
    assert load(tmp_path).layout == "uea"


def test_folder_of_the_uea_archive_zip(tmp_path):
    folder = tmp_path / "Multivariate_arff" / "CharacterTrajectories"
    folder.mkdir(parents=True)
    write_uea(folder)
    assert load(tmp_path, subset="train").layout == "uea"


def test_trim_false_needs_the_uci_file(uea_dir):
    with pytest.raises(FileNotFoundError, match="trim=False needs"):
        load(uea_dir, trim=False)


def test_missing_data_names_the_files_and_creates_nothing(tmp_path):
    with pytest.raises(FileNotFoundError, match=MAT) as info:
        load(tmp_path)
    assert "CharacterTrajectoriesDimension" in str(info.value)
    assert str(tmp_path) in str(info.value)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("download_if_missing", [False, True])
def test_a_mistyped_data_home_is_reported_before_any_download(
    tmp_path, monkeypatch, download_if_missing
):
    def no_download(*args, **kwargs):
        raise AssertionError("no download into a folder that is not there")

    monkeypatch.setattr(ct, "_fetch_remote", no_download)
    home = tmp_path / "shiftnmf_dta"
    with pytest.raises(FileNotFoundError, match="does not exist") as info:
        fetch_character_trajectories(
            data_home=home, download_if_missing=download_if_missing
        )
    assert f"{home} (data_home)" in str(info.value)
    a_file = tmp_path / "file"
    a_file.write_text("")
    with pytest.raises(FileNotFoundError, match="is a file, not a folder"):
        fetch_character_trajectories(data_home=a_file)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_data_home_defaults(uci_dir, tmp_path, monkeypatch):
    monkeypatch.setenv("SHIFTNMF_DATA", str(uci_dir))
    assert fetch_character_trajectories(download_if_missing=False).data.shape[0] == 8
    monkeypatch.delenv("SHIFTNMF_DATA")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    with pytest.raises(FileNotFoundError, match="shiftnmf_data"):
        fetch_character_trajectories(download_if_missing=False)


# --- options --------------------------------------------------------------------


@pytest.mark.parametrize(
    "channels, index",
    [
        ("pen force", [2]),
        ("force", [2]),
        (2, [2]),
        (np.int64(1), [1]),
        ("X_Velocity", [0]),
        (["y", 0], [1, 0]),
        (("x velocity", "pen force"), [0, 2]),
        ("all", [0, 1, 2]),
    ],
)
def test_channels_by_index_or_name(uci_dir, channels, index):
    bunch = load(uci_dir, channels=channels)
    every = load(uci_dir, channels="all")
    np.testing.assert_array_equal(bunch.data, every.data[:, index])
    assert bunch.channel_names == [every.channel_names[i] for i in index]


@pytest.mark.parametrize(
    "channels, error, match",
    [
        (3, ValueError, "out of range"),
        (-1, ValueError, "out of range"),
        ("z velocity", ValueError, "'z velocity'"),
        ([0, "x"], ValueError, "twice"),
        ([], ValueError, "at least one"),
        (True, TypeError, "True"),
        (1.0, TypeError, "float"),
    ],
)
def test_bad_channels(uci_dir, channels, error, match):
    with pytest.raises(error, match=match):
        load(uci_dir, channels=channels)


@pytest.mark.parametrize(
    "classes, names",
    [
        (2, ["a", "b"]),
        (20, list(KEY)),
        ("g", ["g"]),
        (["z", "a"], ["a", "z"]),
        (np.array(["c", "b"]), ["b", "c"]),
    ],
)
def test_classes(uci_dir, classes, names):
    bunch = load(uci_dir, classes=classes)
    assert bunch.target_names.tolist() == names
    keep = np.isin(LETTERS, names)
    np.testing.assert_array_equal(bunch.target, LETTERS[keep])
    np.testing.assert_array_equal(bunch.offsets, LEADS[keep])
    np.testing.assert_array_equal(
        bunch.lengths, [c.shape[1] for c, k in zip(CORES, keep, strict=True) if k]
    )


@pytest.mark.parametrize(
    "classes, error, match",
    [
        ("f", ValueError, r"\['f'\]"),
        (["a", "x"], ValueError, r"\['x'\]"),
        ("abc", ValueError, "as a list"),
        (0, ValueError, r"\[1, 20\]"),
        (21, ValueError, r"\[1, 20\]"),
        ([], ValueError, "at least one"),
        ([1, 2], TypeError, "letters"),
    ],
)
def test_bad_classes(uci_dir, classes, error, match):
    with pytest.raises(error, match=match):
        load(uci_dir, classes=classes)


def test_classes_without_samples(uci_dir):
    with pytest.raises(ValueError, match="No samples"):
        load(uci_dir, classes=["q"])


@pytest.mark.parametrize("subset", ["validation", "TRAIN", None])
def test_bad_subset(uci_dir, subset):
    with pytest.raises(ValueError, match="subset"):
        load(uci_dir, subset=subset)


def test_inputs_are_not_mutated(uci_dir):
    channels, classes = ["y", 0], ["z", "a"]
    load(uci_dir, channels=channels, classes=classes)
    assert channels == ["y", 0]
    assert classes == ["z", "a"]


def test_return_X_y(uci_dir):
    bunch = load(uci_dir)
    X, y = load(uci_dir, return_X_y=True)
    np.testing.assert_array_equal(X, bunch.data)
    np.testing.assert_array_equal(y, bunch.target)


def test_as_frame_is_long_and_keeps_only_true_lengths(uci_dir):
    bunch = load(uci_dir, as_frame=True)
    frame = bunch.frame
    assert list(frame.columns) == ["sample", "t", "x velocity", "y velocity", "letter"]
    assert len(frame) == int(bunch.lengths.sum())
    padded = load(uci_dir)
    for i, t in enumerate(bunch.lengths):
        rows = frame[frame["sample"] == i]
        assert rows["t"].tolist() == list(range(t))
        np.testing.assert_array_equal(rows["y velocity"], padded.data[i, 1, :t])
        assert set(rows["letter"]) == {LETTERS[i]}
    pd.testing.assert_frame_equal(bunch.data, frame.drop(columns="letter"))
    pd.testing.assert_series_equal(bunch.target, frame["letter"])
    X, y = load(uci_dir, as_frame=True, return_X_y=True)
    pd.testing.assert_frame_equal(X, bunch.data)


def test_descr_names_source_licence_and_papers(uci_dir):
    descr = load(uci_dir).DESCR
    for needle in [
        "UCI",
        "10.24432/C58G7V",
        "CC BY 4.0",
        "Williams, M. Toussaint and A. J. Storkey",
        "ICANN",
        "IJCAI",
        "Neural\n  Information Processing Systems 20",
    ]:
        assert needle in descr


# --- downloads (loopback only) --------------------------------------------------


class _Handler(http.server.BaseHTTPRequestHandler):
    routes = {}

    def do_GET(self):
        route = self.routes.get(self.path)
        if route is None:
            self.send_error(404)
            return
        body, announced = route
        self.send_response(200)
        self.send_header("Content-Length", str(announced))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    folder = tmp_path_factory.mktemp("remote")
    write_mat(folder / MAT)
    mat = (folder / MAT).read_bytes()
    archive = folder / "character+trajectories.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr("trajectories.names", "description")
        zf.writestr(f"CharacterTrajectories/{MAT}", mat)
    _Handler.routes = {
        f"/{MAT}": (mat, len(mat)),
        "/ct.zip": (archive.read_bytes(), archive.stat().st_size),
        "/truncated.mat": (mat[:1000], len(mat)),
        "/page.html": (b"<html>moved</html>", 18),
    }
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield {
        "base": f"http://127.0.0.1:{httpd.server_address[1]}",
        "sha256": hashlib.sha256(mat).hexdigest(),
        "mat_file": folder / MAT,
    }
    httpd.shutdown()
    httpd.server_close()


@pytest.fixture
def closed_port_url():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return f"http://127.0.0.1:{port}/{MAT}"


def fetch(home, **kwargs):
    return fetch_character_trajectories(data_home=home, **kwargs)


def test_download_mat_with_checksum(tmp_path, server, monkeypatch):
    # The configured data home is created for a download.
    home = tmp_path / "new" / "home"
    monkeypatch.setenv("SHIFTNMF_DATA", str(home))
    bunch = fetch_character_trajectories(
        url=f"{server['base']}/{MAT}", sha256=server["sha256"]
    )
    np.testing.assert_array_equal(bunch.target, LETTERS)
    assert sorted(p.name for p in home.iterdir()) == [MAT]
    assert load(home).data.shape == bunch.data.shape


def test_download_zip_extracts_the_mat(tmp_path, server):
    bunch = fetch(tmp_path, url=f"{server['base']}/ct.zip", sha256=server["sha256"])
    assert bunch.layout == "uci"
    assert sorted(p.name for p in tmp_path.iterdir()) == [MAT]
    assert hashlib.sha256((tmp_path / MAT).read_bytes()).hexdigest() == server["sha256"]


def test_download_from_file_url(tmp_path, server):
    bunch = fetch(tmp_path, url=server["mat_file"].as_uri(), sha256=None)
    np.testing.assert_array_equal(bunch.target, LETTERS)


def test_checksum_mismatch_says_what_to_do_and_saves_nothing(tmp_path, server):
    with pytest.raises(OSError, match="SHA-256") as info:
        fetch(tmp_path, url=f"{server['base']}/ct.zip", sha256="0" * 64)
    message = str(info.value)
    assert f"sha256={server['sha256']!r}" in message
    assert "sha256=None" in message
    assert list(tmp_path.iterdir()) == []


def test_truncated_download_leaves_no_partial_file(tmp_path, server):
    with pytest.raises(ConnectionError, match="incomplete"):
        fetch(tmp_path, url=f"{server['base']}/truncated.mat", sha256=None)
    assert list(tmp_path.iterdir()) == []


def test_non_matlab_download_is_rejected(tmp_path, server):
    with pytest.raises(OSError, match="MATLAB"):
        fetch(tmp_path, url=f"{server['base']}/page.html", sha256=None)
    assert list(tmp_path.iterdir()) == []


def test_no_network_gives_a_clear_error(tmp_path, closed_port_url):
    with pytest.raises(ConnectionError) as info:
        fetch(tmp_path, url=closed_port_url)
    message = str(info.value)
    assert isinstance(info.value, OSError)
    assert MAT in message and str(tmp_path) in message
    assert "data_home" in message and "download_if_missing" not in message
    assert info.value.__cause__ is None
    assert list(tmp_path.iterdir()) == []


def test_failed_download_creates_no_folder(tmp_path, closed_port_url, monkeypatch):
    monkeypatch.delenv("SHIFTNMF_DATA", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "new"))
    with pytest.raises(ConnectionError):
        fetch_character_trajectories(url=closed_port_url)
    assert list(tmp_path.iterdir()) == []


def test_unresponsive_server_times_out(tmp_path):
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(1)  # connections queue, nobody ever answers
        url = f"http://127.0.0.1:{listener.getsockname()[1]}/{MAT}"
        start = time.monotonic()
        with pytest.raises(ConnectionError, match="timed out"):
            fetch(tmp_path, url=url, timeout=0.2)
        assert time.monotonic() - start < 5


def test_default_urls_fall_back_and_use_the_reference_checksum(
    tmp_path, server, monkeypatch
):
    urls = (f"{server['base']}/moved.zip", f"{server['base']}/{MAT}")
    monkeypatch.setattr(ct, "_DEFAULT_URLS", urls)
    monkeypatch.setattr(ct, "_MAT_SHA256", "f" * 64)
    with pytest.raises(OSError, match="SHA-256"):
        fetch(tmp_path)
    monkeypatch.setattr(ct, "_MAT_SHA256", server["sha256"])
    assert fetch(tmp_path).layout == "uci"
    # "auto" knows no checksum for a URL of the user's own.
    (tmp_path / "c").mkdir()
    assert fetch(tmp_path / "c", url=f"{server['base']}/ct.zip").layout == "uci"


def test_default_urls_all_failing(tmp_path, closed_port_url, monkeypatch):
    monkeypatch.setattr(ct, "_DEFAULT_URLS", (closed_port_url, closed_port_url + "x"))
    with pytest.raises(ConnectionError) as info:
        fetch(tmp_path)
    assert str(info.value).count(closed_port_url) >= 2


def test_existing_file_is_not_downloaded_again(tmp_path, server, closed_port_url):
    fetch(tmp_path, url=f"{server['base']}/{MAT}", sha256=None)
    assert fetch(tmp_path, url=closed_port_url).data.shape[0] == 8


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"sha256": "abc"}, ValueError, "64 hexadecimal"),
        ({"sha256": 5}, TypeError, "sha256"),
        ({"timeout": 0}, ValueError, "timeout"),
        ({"url": 5}, TypeError, "url"),
        ({"trim": "yes"}, TypeError, "trim"),
        ({"data_home": 5}, TypeError, "data_home"),
    ],
)
def test_bad_download_arguments(tmp_path, kwargs, error, match):
    kwargs = {"data_home": tmp_path, **kwargs}
    with pytest.raises(error, match=match):
        fetch_character_trajectories(**kwargs)


# --- the shared real copy -------------------------------------------------------

COUNTS = {
    "a": (85, 86), "b": (70, 71), "c": (71, 71), "d": (78, 79), "e": (93, 93),
    "g": (69, 69), "h": (63, 64), "l": (87, 87), "m": (62, 63), "n": (65, 65),
    "o": (70, 71), "p": (65, 66), "q": (62, 62), "r": (59, 60), "s": (66, 67),
    "u": (65, 66), "v": (77, 78), "w": (62, 63), "y": (68, 69), "z": (85, 86),
}  # fmt: skip


@pytest.fixture(scope="module")
def real_uci(real_uci_dir):
    return load(real_uci_dir, channels="all")


@pytest.fixture(scope="module")
def real_uea(shared_data_dir):
    return load(shared_data_dir / "uea", channels="all")


def _counts(target):
    letters, counts = np.unique(target, return_counts=True)
    return dict(zip(letters.tolist(), counts.tolist(), strict=True))


@pytest.mark.parametrize("layout", ["uci", "uea"])
def test_real_sizes_classes_and_lengths(request, layout):
    # Only the layout under test is needed: the UCI one can be downloaded.
    bunch = request.getfixturevalue(f"real_{layout}")
    assert bunch.layout == layout
    assert bunch.data.shape == (2858, 3, 182)
    assert bunch.target_names.tolist() == list(KEY)
    assert _counts(bunch.target) == {k: a + b for k, (a, b) in COUNTS.items()}
    lengths = bunch.lengths
    assert (lengths.min(), lengths.max(), np.median(lengths)) == (60, 182, 122)
    assert lengths.sum() == 342_939
    assert round(lengths.mean(), 2) == 119.99
    past_end = np.arange(182) >= lengths[:, None]
    assert not bunch.data.transpose(1, 0, 2)[:, past_end].any()
    assert np.isfinite(bunch.data).all()


@pytest.mark.parametrize(
    "subset, n, length_range, mean", [("train", 1422, (60, 180), 120.16),
                                      ("test", 1436, (61, 182), 119.82)]
)  # fmt: skip
def test_real_official_split(shared_data_dir, subset, n, length_range, mean):
    bunch = load(shared_data_dir / "uea", subset=subset)
    column = 0 if subset == "train" else 1
    assert bunch.data.shape[0] == n
    assert _counts(bunch.target) == {k: c[column] for k, c in COUNTS.items()}
    assert (bunch.lengths.min(), bunch.lengths.max()) == length_range
    assert round(bunch.lengths.mean(), 2) == mean


def test_real_value_ranges(real_uea):
    # The published figures are over the values present in the ARFF files, which
    # end each channel at its last non-zero value; the loader pads the short
    # channels with zeros, so the stats are taken up to that point.
    table = {
        0: (-4.283235, 3.768750, 0.130648, 1.004360, 342_749),
        1: (-4.041203, 4.305066, -0.072812, 1.004864, None),
        2: (-3.705147, 2.329233, -0.296646, 1.003795, 342_939),
    }
    data = real_uea.data
    for c, (low, high, mean, std, count) in table.items():
        nonzero = data[:, c] != 0
        ends = 182 - np.argmax(nonzero[:, ::-1], axis=1)
        values = data[:, c][np.arange(182) < ends[:, None]]
        assert values.min() == pytest.approx(low, abs=1e-9)
        assert values.max() == pytest.approx(high, abs=1e-9)
        assert values.mean() == pytest.approx(mean, abs=1e-6)
        assert values.std() == pytest.approx(std, abs=1e-6)
        if count is not None:
            assert values.size == count


def test_real_uci_windows_and_offsets(real_uci_dir, real_uci):
    full = load(real_uci_dir, trim=False)
    assert (full.lengths.min(), full.lengths.max(), np.median(full.lengths)) == (
        109,
        205,
        174,
    )
    assert round(full.lengths.mean(), 2) == 170.50
    assert (real_uci.offsets.min(), real_uci.offsets.max()) == (3, 90)
    np.testing.assert_array_equal(full.offsets, real_uci.offsets)
    # Two sessions, each sorted by class: 40 runs of labels in UCI order.
    assert np.count_nonzero(real_uci.target[1:] != real_uci.target[:-1]) + 1 == 40


@pytest.mark.parametrize("subset", ["train", "test"])
def test_real_layouts_agree(shared_data_dir, tmp_path, subset):
    index = shared_data_dir / "uea" / "uea_to_uci_index" / f"{subset}_indices.csv"
    # Links, not copies: the real data stays in the shared folder.
    (tmp_path / MAT).symlink_to(shared_data_dir / "uci_rebuilt" / MAT)
    (tmp_path / index.name).symlink_to(index)
    uci = load(tmp_path, channels="all", subset=subset)
    uea = load(shared_data_dir / "uea", channels="all", subset=subset)
    assert uci.layout == "uci"
    np.testing.assert_array_equal(uci.target, uea.target)
    np.testing.assert_array_equal(uci.lengths, uea.lengths)
    assert uci.data.shape == uea.data.shape
    assert np.abs(uci.data - uea.data).max() <= 5e-7 + 1e-12


@pytest.mark.parametrize("k, n", [(5, 797), (10, 1491)])
def test_real_class_subsets(real_uci_dir, k, n):
    bunch = load(real_uci_dir, classes=k)
    assert bunch.target_names.tolist() == list(KEY[:k])
    assert bunch.data.shape[:2] == (n, 2)


def test_real_as_frame(shared_data_dir):
    bunch = load(shared_data_dir / "uea", subset="test", as_frame=True)
    frame = bunch.frame
    assert len(frame) == bunch.lengths.sum()
    assert frame["sample"].nunique() == 1436
    assert frame.groupby("sample")["letter"].nunique().eq(1).all()


@pytest.mark.parametrize(
    "content", ["", "@relation x\n@attribute a numeric\n", "not an arff file\n"]
)
def test_broken_arff_file_is_a_value_error(uea_dir, content):
    path = uea_dir / "CharacterTrajectoriesDimension2_TRAIN.arff"
    path.write_text(content)
    with pytest.raises(ValueError, match=f"Could not read {path}"):
        load(uea_dir, subset="train")


# --- the public helpers ---------------------------------------------------------


def test_read_mat_is_the_trimmed_uci_file(tmp_path):
    path = tmp_path / "letters.mat"
    write_mat(path)
    letters = read_character_trajectories_mat(path, channels="all")
    fetched = fetch_character_trajectories(data_home=_copy_as_mat(path), channels="all")
    np.testing.assert_array_equal(letters.data, fetched.data)
    np.testing.assert_array_equal(letters.target, LETTERS)
    np.testing.assert_array_equal(letters.offsets, LEADS)
    assert letters.target_names.tolist() == list(KEY)
    assert letters.channel_names == ["x velocity", "y velocity", "pen force"]


def _copy_as_mat(path):
    home = path.parent / "home"
    home.mkdir()
    (home / MAT).write_bytes(path.read_bytes())
    return home


def test_read_mat_rejects_non_finite_cells(tmp_path):
    cells = [cell.copy() for cell in CELLS]
    cells[1][0, 2] = np.inf
    write_mat(tmp_path / "bad.mat", cells=cells)
    with pytest.raises(ValueError, match="mixout cell 1 holds NaN or inf"):
        read_character_trajectories_mat(tmp_path / "bad.mat")


def test_channel_and_class_names_resolve_as_the_loader_does():
    assert character_trajectories_channels("y") == ["y velocity"]
    assert character_trajectories_classes("b") == ["b"]
    assert tuple(character_trajectories_classes()) == KEY
    with pytest.raises(ValueError, match="Unknown channel 'speed'"):
        character_trajectories_channels(["x", "speed"])
    with pytest.raises(ValueError, match="Unknown class letter"):
        character_trajectories_classes(["a", "f"])


def test_trajectories_to_frame_without_lengths_keeps_every_step():
    X = np.arange(12.0).reshape(2, 2, 3)
    frame = trajectories_to_frame(X)
    assert list(frame.columns) == ["sample", "t", "channel 0", "channel 1"]
    assert frame["t"].tolist() == [0, 1, 2, 0, 1, 2]
    np.testing.assert_array_equal(frame["channel 1"], X[:, 1].ravel())


@pytest.mark.parametrize(
    "kwargs", [{"channel_names": ["vx"]}, {"lengths": [1, 2, 3]}, {"X": np.zeros(3)}]
)
def test_trajectories_to_frame_checks_its_shapes(kwargs):
    kwargs = {"X": np.zeros((2, 2, 3)), **kwargs}
    with pytest.raises(ValueError, match="X must have shape|channel_names must"):
        trajectories_to_frame(**kwargs)


def test_the_errors_keep_the_problem_apart_from_the_advice():
    error = DownloadError("No network.", "Copy the file.")
    assert error.problem == "No network." and "Copy the file." in str(error)
    assert isinstance(DataNotFoundError("x", "y"), FileNotFoundError)
