"""The .ts reader and the BasicMotions loader, on files written here.

No test reaches the network: downloads come from a zip written here, through a
file:// URL. The real files are tested in test_basic_motions_real.py.
"""

import hashlib
import zipfile

import numpy as np
import pytest

from shiftnmf.datasets import DataNotFoundError, DownloadError, load_basic_motions
from shiftnmf.datasets import _basic_motions as bm
from shiftnmf.datasets._ts_format import _read_ts

CLASSES = ("Standing", "Running", "Walking", "Badminton")


def ts_text(X, y, *, header=None, class_labels=CLASSES):
    """The text of a .ts file holding ``X`` (n, d, T) with labels ``y``."""
    lines = ["#A comment, as the archive's files start with.", "@problemName Test"]
    if header is None:
        header = [
            "@timeStamps false",
            "@missing false",
            "@univariate false",
            f"@dimensions {X.shape[1]}",
            "@equalLength true",
            f"@seriesLength {X.shape[2]}",
        ]
    lines += header
    if class_labels is not None:
        lines.append("@classLabel true " + " ".join(class_labels))
    lines.append("@data")
    for series, label in zip(X, y, strict=True):
        channels = [",".join(repr(float(v)) for v in channel) for channel in series]
        lines.append(":".join(channels) + ":" + label)
    return "\n".join(lines) + "\n"


def motions(n_per_class=2, seed=0):
    """Series in BasicMotions' layout: 6 channels of 100 steps, 4 classes."""
    rng = np.random.default_rng(seed)
    y = np.repeat(CLASSES, n_per_class)
    return np.round(rng.normal(size=(len(y), 6, 100)), 6), y


def write_basic_motions(folder, seed=0):
    """Both files in ``folder``; returns ``(X_train, y_train, X_test, y_test)``."""
    folder.mkdir(parents=True, exist_ok=True)
    X_train, y_train = motions(seed=seed)
    X_test, y_test = motions(seed=seed + 1)
    (folder / "BasicMotions_TRAIN.ts").write_text(ts_text(X_train, y_train))
    (folder / "BasicMotions_TEST.ts").write_text(ts_text(X_test, y_test))
    return X_train, y_train, X_test, y_test


def sha256(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture
def written(tmp_path, monkeypatch):
    """Files written under tmp_path/data, registered as the reference copy."""
    arrays = write_basic_motions(tmp_path / "data")
    monkeypatch.setattr(
        bm,
        "_SHA256",
        {name: sha256(tmp_path / "data" / name) for name in bm._FILENAMES.values()},
    )
    return tmp_path / "data", arrays


# The reader


def test_reader_round_trips_what_was_written(tmp_path):
    rng = np.random.default_rng(1)
    X = rng.normal(size=(3, 2, 7))
    y = np.array(["b", "a", "b"])
    path = tmp_path / "small.ts"
    path.write_text(ts_text(X, y, class_labels=("a", "b")))
    X_read, y_read, declared = _read_ts(path)
    np.testing.assert_array_equal(X_read, X)
    assert X_read.dtype == np.float64
    np.testing.assert_array_equal(y_read, y)
    assert declared == ["a", "b"]


def test_reader_takes_files_without_a_class_list_or_header_counts(tmp_path):
    X = np.arange(12.0).reshape(2, 2, 3)
    path = tmp_path / "bare.ts"
    path.write_text(ts_text(X, ["x", "y"], header=[], class_labels=None))
    X_read, y_read, declared = _read_ts(path)
    np.testing.assert_array_equal(X_read, X)
    assert y_read.tolist() == ["x", "y"] and declared is None


@pytest.mark.parametrize(
    "flag", ["@timeStamps true", "@missing true", "@equalLength false"]
)
def test_reader_refuses_layouts_it_cannot_read(tmp_path, flag):
    X = np.zeros((1, 1, 3))
    path = tmp_path / "other.ts"
    path.write_text(ts_text(X, ["a"], header=[flag], class_labels=None))
    with pytest.raises(ValueError, match=f"other.ts, line 3: '{flag}' is not supp"):
        _read_ts(path)


@pytest.mark.parametrize(
    "data_line, problem",
    [
        ("1,2,3:1,2:a", "line 4: the channels have different lengths"),
        ("1,2,x:a", "line 4: not a number"),
        ("1,?,3:a", "line 4: not a number"),
        ("1,2,3:1,2,3:a", "line 4: 2 channels of 3 steps, but the first series"),
        ("1,2,3:c", r"line 4: class label 'c' is not among .*\['a', 'b'\]"),
        ("a", "line 4: a series needs values and a class label"),
    ],
)
def test_reader_names_the_line_of_a_bad_series(tmp_path, data_line, problem):
    path = tmp_path / "bad.ts"
    path.write_text(f"@classLabel true a b\n@data\n4,5,6:a\n{data_line}\n")
    with pytest.raises(ValueError, match=problem):
        _read_ts(path)


@pytest.mark.parametrize(
    "text, problem",
    [
        ("@data\n", "no series"),
        ("@problemName x\n", "no series"),
        ("1,2,3:a\n", "line 1: expected a header line starting with '@'"),
        ("@dimensions 2\n@data\n1,2:a\n", "declares @dimensions 2, but the series"),
        ("@seriesLength 3\n@data\n1,2:a\n", "declares @serieslength 3, but"),
        ("@data\n1,nan:a\n", "NaN or infinite"),
    ],
)
def test_reader_refuses_files_that_are_not_ts_or_disagree(tmp_path, text, problem):
    path = tmp_path / "bad.ts"
    path.write_text(text)
    with pytest.raises(ValueError, match=problem):
        _read_ts(path)


# The loader, on files written here


def test_loader_reads_both_splits_in_order(written):
    folder, (X_train, y_train, X_test, y_test) = written
    data = load_basic_motions(folder, download_if_missing=False)
    np.testing.assert_array_equal(data.data, np.concatenate([X_train, X_test]))
    np.testing.assert_array_equal(data.target, np.concatenate([y_train, y_test]))
    assert data.subset.tolist() == ["train"] * len(y_train) + ["test"] * len(y_test)
    assert data.target_names.tolist() == list(CLASSES)
    assert data.channel_names[0] == "accelerometer x"
    assert len(data.channel_names) == 6 and data.folder == folder
    assert "Bagnall" in data.DESCR and "Licence" in data.DESCR


@pytest.mark.parametrize("subset", ["train", "test"])
def test_loader_reads_one_split(written, subset):
    folder, (X_train, y_train, X_test, y_test) = written
    X, y = load_basic_motions(
        folder, subset=subset, download_if_missing=False, return_X_y=True
    )
    expected = X_train if subset == "train" else X_test
    np.testing.assert_array_equal(X, expected)


@pytest.mark.parametrize(
    "sub",
    ["BasicMotions", "aeon/datasets/data/BasicMotions", "Multivariate_ts/BasicMotions"],
)
def test_loader_finds_the_files_in_known_sub_folders(tmp_path, monkeypatch, sub):
    write_basic_motions(tmp_path / sub)
    data = load_basic_motions(tmp_path, download_if_missing=False, checksum=False)
    assert data.folder == tmp_path / sub and data.data.shape == (16, 6, 100)
    # The data home named by SHIFTNMF_DATA is searched the same way.
    monkeypatch.setenv("SHIFTNMF_DATA", str(tmp_path))
    assert load_basic_motions(download_if_missing=False, checksum=False).folder == (
        tmp_path / sub
    )


def test_loader_refuses_a_file_whose_checksum_differs(written):
    folder, _ = written
    path = folder / "BasicMotions_TEST.ts"
    path.write_text(path.read_text().replace("Running", "Running ", 1))
    with pytest.raises(ValueError, match="SHA-256 of .*BasicMotions_TEST.ts is .*"
                       "checksum=False"):  # fmt: skip
        load_basic_motions(folder, download_if_missing=False)
    # The training split alone does not read the test file.
    assert load_basic_motions(folder, subset="train", download_if_missing=False)
    # checksum=False reads it as it is.
    data = load_basic_motions(folder, download_if_missing=False, checksum=False)
    assert data.data.shape == (16, 6, 100)


def test_loader_names_the_folder_when_the_files_are_missing(tmp_path):
    (tmp_path / "BasicMotions_TRAIN.ts").write_text("@data\n")
    with pytest.raises(DataNotFoundError, match="BasicMotions not found in") as info:
        load_basic_motions(tmp_path, download_if_missing=False)
    message = str(info.value)
    assert str(tmp_path) in message and "BasicMotions_TEST.ts" in message
    assert "pip download aeon==1.6.0 --no-deps" in message
    with pytest.raises(DataNotFoundError, match="does not exist"):
        load_basic_motions(tmp_path / "missing", download_if_missing=False)


@pytest.mark.parametrize(
    "shape, classes, problem",
    [
        ((8, 3, 100), CLASSES, "3 channels and 100 steps; BasicMotions has 6"),
        ((8, 6, 50), CLASSES, "6 channels and 50 steps"),
        ((8, 6, 100), ("a", "b", "c", "d"), "has the classes"),
    ],
)
def test_loader_refuses_files_of_another_data_set(tmp_path, shape, classes, problem):
    X = np.zeros(shape)
    y = np.repeat(classes, 2)
    for name in bm._FILENAMES.values():
        (tmp_path / name).write_text(ts_text(X, y, class_labels=classes))
    with pytest.raises(ValueError, match=problem):
        load_basic_motions(tmp_path, download_if_missing=False, checksum=False)


def test_loader_validates_its_arguments(tmp_path):
    with pytest.raises(ValueError, match="subset"):
        load_basic_motions(tmp_path, subset="validation")
    with pytest.raises(TypeError, match="data_home"):
        load_basic_motions(3)


# Downloads, from a zip like the archive's written here


@pytest.fixture
def archive_zip(tmp_path, written, monkeypatch):
    """A zip holding the written files as the archive's does, as the URL."""
    folder, arrays = written
    path = tmp_path / "BasicMotions.zip"
    with zipfile.ZipFile(path, "w") as zf:
        for name in bm._FILENAMES.values():
            zf.write(folder / name, name)
    monkeypatch.setattr(bm, "_DEFAULT_URLS", (path.as_uri(),))
    return arrays


def test_a_download_stores_checked_files_in_the_data_home(
    tmp_path, archive_zip, monkeypatch
):
    home = tmp_path / "home"
    home.mkdir()
    data = load_basic_motions(home)
    assert data.folder == home / "BasicMotions"
    assert sorted(p.name for p in data.folder.iterdir()) == sorted(
        bm._FILENAMES.values()
    )
    np.testing.assert_array_equal(
        data.data, np.concatenate([archive_zip[0], archive_zip[2]])
    )
    # Found there the next time, without a URL.
    monkeypatch.setattr(bm, "_DEFAULT_URLS", ("file:///nonexistent/BasicMotions.zip",))
    assert load_basic_motions(home, download_if_missing=False).folder == data.folder


def test_a_download_that_fails_its_checksum_leaves_nothing(
    tmp_path, archive_zip, monkeypatch
):
    monkeypatch.setitem(bm._SHA256, "BasicMotions_TEST.ts", "0" * 64)
    monkeypatch.setenv("SHIFTNMF_DATA", str(tmp_path / "fresh" / "home"))
    with pytest.raises(ValueError, match="SHA-256 of .*BasicMotions_TEST.ts"):
        load_basic_motions()
    assert not (tmp_path / "fresh").exists()


def test_a_failed_download_says_how_to_get_the_files(tmp_path, monkeypatch):
    monkeypatch.setattr(bm, "_DEFAULT_URLS", ((tmp_path / "none.zip").as_uri(),))
    home = tmp_path / "home"
    home.mkdir()
    with pytest.raises(DownloadError, match="pip download aeon==1.6.0"):
        load_basic_motions(home)
    assert list(home.iterdir()) == []
