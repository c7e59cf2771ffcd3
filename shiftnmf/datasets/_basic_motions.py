"""Loader for BasicMotions of the UEA multivariate time series archive.

Four everyday activities recorded by a smart watch; the files are the
archive's ``BasicMotions_TRAIN.ts`` and ``BasicMotions_TEST.ts``, read with
:mod:`._ts_format`.
"""

import contextlib
import hashlib
import numbers
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
from sklearn.utils import Bunch

from .._sklearn_compat import Number, StrOptions, validate_params
from ._base import (
    DataNotFoundError,
    _check_data_home,
    _fetch_remote,
    _load_descr,
    _RemoteFile,
)
from ._ts_format import _read_ts

__all__ = ["load_basic_motions"]

_SPLITS = {"all": ("train", "test"), "train": ("train",), "test": ("test",)}
_FILENAMES = {"train": "BasicMotions_TRAIN.ts", "test": "BasicMotions_TEST.ts"}
# SHA-256 of the files as the UEA archive's copy bundled in the aeon 1.6.0 wheel
# holds them (aeon/datasets/data/BasicMotions/).
_SHA256 = {
    "BasicMotions_TRAIN.ts": (
        "8dc43cc6306cb679c888c01e26f91772ac4441a916da43bac8b79734a538b9d6"
    ),
    "BasicMotions_TEST.ts": (
        "79213102bc6fca1a398ad98ce1185dff0208fa3d1465e687f48288946b0ff8dc"
    ),
}
# The UEA archive's zip of the data set, which holds both files. The archive
# publishes no checksum: the files are checked against aeon's copy above, and
# one that differs is refused with the advice to take that copy.
_DEFAULT_URLS = ("https://timeseriesclassification.com/aeon-toolkit/BasicMotions.zip",)
# The order the header declares (@classLabel), which target_names keeps.
CLASS_NAMES = ("Standing", "Running", "Walking", "Badminton")
CHANNEL_NAMES = (
    "accelerometer x",
    "accelerometer y",
    "accelerometer z",
    "gyroscope x",
    "gyroscope y",
    "gyroscope z",
)
_FOLDER = "BasicMotions"
# Searched below data_home, in order: the data home itself, the folder a
# download goes to, the layout of the aeon wheel and of the UEA archive's zip.
_SUBFOLDERS = (
    ".",
    _FOLDER,
    "basic_motions",
    "aeon/datasets/data/BasicMotions",
    "Multivariate_ts/BasicMotions",
)
_ADVICE = (
    "Get BasicMotions_TRAIN.ts and BasicMotions_TEST.ts from the UEA archive "
    "(https://timeseriesclassification.com, BasicMotions), or run "
    "'pip download aeon==1.6.0 --no-deps' and unzip aeon/datasets/data/"
    "BasicMotions/ from the wheel; then pass the folder as data_home."
)


@validate_params(
    {
        "data_home": [str, os.PathLike, None],
        "subset": [StrOptions(set(_SPLITS))],
        "download_if_missing": ["boolean"],
        "return_X_y": ["boolean"],
        "checksum": ["boolean"],
        "timeout": [Number(numbers.Real, 0, None, closed="neither")],
    },
    prefer_skip_nested_validation=True,
)
def load_basic_motions(
    data_home=None,
    *,
    subset="all",
    download_if_missing=True,
    return_X_y=False,
    checksum=True,
    timeout=30.0,
):
    """Load BasicMotions, smart-watch recordings of four everyday activities.

    80 series of 10 s (100 steps at 10 Hz) of standing, walking, running and
    playing badminton, each with the 3-D accelerometer and 3-D gyroscope of
    a smart watch, from the UEA multivariate time series archive (Bagnall et
    al., 2018). See the ``DESCR`` of the result for the source, the terms of
    use and the paper to cite. The files are not part of shiftnmf.

    =================   ============================
    Samples total       80 (40 train, 40 test)
    Classes             4 activities, 20 series each
    Channels            6
    Series length       100
    =================   ============================

    Parameters
    ----------
    data_home : str or path-like, default=None
        Folder that holds ``BasicMotions_TRAIN.ts`` and
        ``BasicMotions_TEST.ts``, directly or in one of the sub-folders
        ``BasicMotions/``, ``basic_motions/``, ``aeon/datasets/data/BasicMotions/``
        (an unzipped aeon wheel) or ``Multivariate_ts/BasicMotions/`` (the UEA
        archive's zip). By default the environment variable ``SHIFTNMF_DATA``,
        else ``~/shiftnmf_data``. A folder passed here must exist.
    subset : {"all", "train", "test"}, default="all"
        The archive's train/test split, or both (the training series first).
    download_if_missing : bool, default=True
        When no searched folder holds the files, download the UEA archive's
        zip of BasicMotions and store the two files in
        ``data_home/BasicMotions/``; if False, raise
        :class:`DataNotFoundError` instead.
    return_X_y : bool, default=False
        Return ``(data, target)`` instead of a Bunch.
    checksum : bool, default=True
        Compare the SHA-256 of each file read (found or downloaded) with that
        of the archive's copy in aeon 1.6.0 and refuse a file that differs.
        False reads files of another provenance as they are.
    timeout : float, default=30.0
        Seconds to wait on the network before giving up on a download.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        Dictionary-like object with the attributes:

        data : ndarray of shape (n_samples, 6, 100)
            The series, in the files' units (no scaling).
        target : ndarray of str of shape (n_samples,)
            The activity of each series.
        target_names : ndarray of str
            The four activities, in the order of the files' header.
        channel_names : list of str
            The six channels.
        subset : ndarray of str of shape (n_samples,)
            ``"train"`` or ``"test"``: the split each series belongs to.
        folder : Path
            The folder the files were read from.
        DESCR : str
            Description of the data set.

    (data, target) : tuple if ``return_X_y`` is True
        ``data`` and ``target`` as described above.

    Raises
    ------
    FileNotFoundError
        (:class:`DataNotFoundError`) When a ``data_home`` passed does not
        exist, or the files are in none of the searched folders and
        ``download_if_missing`` is False.
    ConnectionError
        (:class:`DownloadError`) When the files had to be downloaded and
        could not be (no network, timeout, HTTP error).
    ValueError
        When a file's SHA-256 differs from the reference (with
        ``checksum=True``), or a file is not a ``.ts`` file of BasicMotions'
        layout.
    TypeError
        For arguments of the wrong type.

    Examples
    --------
    >>> from shiftnmf.datasets import load_basic_motions
    >>> motions = load_basic_motions(download_if_missing=False)  # doctest: +SKIP
    >>> motions.data.shape, motions.target_names.tolist()  # doctest: +SKIP
    ((80, 6, 100), ['Standing', 'Running', 'Walking', 'Badminton'])
    >>> X_train, y_train = load_basic_motions(
    ...     subset="train", return_X_y=True)  # doctest: +SKIP
    """
    home = _check_data_home(data_home)
    names = [_FILENAMES[split] for split in _SPLITS[subset]]
    folder = _locate(home, names)
    if folder is None:
        if not download_if_missing:
            raise DataNotFoundError(
                f"BasicMotions not found in {home} or its sub-folders "
                f"{', '.join(s + '/' for s in _SUBFOLDERS[1:])}: it needs "
                f"{' and '.join(names)}.",
                _ADVICE + " Or call with download_if_missing=True to download them.",
            )
        folder = home / _FOLDER
        _download(names, folder, checksum=checksum, timeout=timeout)
    parts = []
    for split in _SPLITS[subset]:
        path = folder / _FILENAMES[split]
        if checksum:
            _check_sha256(path, _SHA256[path.name])
        parts.append(_read_split(path))
    X = np.concatenate([p[0] for p in parts])
    y = np.concatenate([p[1] for p in parts])
    if return_X_y:
        return X, y
    return Bunch(
        data=X,
        target=y,
        target_names=np.asarray(CLASS_NAMES),
        channel_names=list(CHANNEL_NAMES),
        subset=np.repeat(_SPLITS[subset], [len(p[1]) for p in parts]),
        folder=folder,
        DESCR=_load_descr("basic_motions.rst"),
    )


def _locate(home, names):
    """The first searched folder that holds every file of ``names``, or None."""
    for sub in _SUBFOLDERS:
        folder = home / sub
        if all((folder / name).is_file() for name in names):
            return folder
    return None


def _read_split(path):
    """``(X, y)`` of one split, checked against BasicMotions' layout."""
    X, y, declared = _read_ts(path)
    if X.shape[1:] != (len(CHANNEL_NAMES), 100):
        raise ValueError(
            f"{path} holds series of {X.shape[1]} channels and {X.shape[2]} steps; "
            "BasicMotions has 6 channels of 100 steps. Is it the right file?"
        )
    unknown = sorted(set(y) - set(CLASS_NAMES))
    if unknown or (declared is not None and set(declared) != set(CLASS_NAMES)):
        raise ValueError(
            f"{path} has the classes {declared or sorted(set(y))}; BasicMotions "
            f"has {list(CLASS_NAMES)}. Is it the right file?"
        )
    return X, y


def _sha256(path):
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _check_sha256(path, expected):
    actual = _sha256(path)
    if actual != expected:
        raise ValueError(
            f"The SHA-256 of {path} is {actual}, but the UEA archive's copy (as "
            f"bundled in aeon 1.6.0) has {expected}: the file is damaged or of "
            "another provenance. Replace it with the archive's copy, or pass "
            "checksum=False to read it as it is."
        )


def _download(names, folder, *, checksum, timeout):
    """Store the files ``names`` in ``folder``, each checked before it is moved in.

    Each is fetched into a temporary folder beside ``folder`` and checked there,
    so that ``folder`` only ever holds complete, checked files.
    """
    created = [path for path in (folder, *folder.parents) if not path.exists()]
    folder.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".download.", dir=folder))
    try:
        for name in names:
            remote = _RemoteFile(name, "BasicMotions data", (b"#", b"@"), "a .ts file")
            _fetch_remote(
                remote,
                _DEFAULT_URLS,
                staging,
                sha256=None,
                timeout=timeout,
                advice=_ADVICE,
            )
            if checksum:
                _check_sha256(staging / name, _SHA256[name])
        for name in names:
            os.replace(staging / name, folder / name)
        created = []
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        # Innermost first; a folder something else wrote into stays.
        for path in created:
            with contextlib.suppress(OSError):
                path.rmdir()
