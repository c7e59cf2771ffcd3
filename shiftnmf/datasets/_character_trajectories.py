"""Loader for the Character Trajectories handwriting data set (UCI data set 175).

The data comes in two layouts, and the loader reads both:

* the UCI file ``mixoutALL_shifted.mat``: 2858 cells of shape ``(3, T_i)`` with
  zero padding at both ends, and a struct ``consts`` with the 1-based class codes
  ``charlabels`` and the letters ``key``;
* the UEA/UCR archive files ``CharacterTrajectoriesDimension{1,2,3}_{TRAIN,TEST}.arff``:
  one file per channel and split, padding removed, ``?`` after the end of a series.

ARFF parsing uses :func:`scipy.io.arff.loadarff`. These per-channel files are plain
dense numeric attributes plus one nominal target, which it reads exactly and fast
(about 0.1 s a file); what it cannot read, relational attributes, only occurs in
the archive's combined multivariate files, which are not used here.
"""

import contextlib
import hashlib
import http.client
import numbers
import os
import shutil
import tempfile
import urllib.error
import urllib.request
import zipfile
from pathlib import Path, PurePosixPath

import numpy as np
import pandas as pd
import scipy.io
from scipy.io import arff
from sklearn.utils import Bunch

from .._validation import pad_trajectories

__all__ = ["fetch_character_trajectories"]

MAT_FILENAME = "mixoutALL_shifted.mat"
_ARFF_FILENAME = "CharacterTrajectoriesDimension{dim}_{split}.arff"
_INDEX_FILENAME = "{split}_indices.csv"
_INDEX_FOLDER = "uea_to_uci_index"
_SPLITS = {"all": ("train", "test"), "train": ("train",), "test": ("test",)}

# The current UCI archive first; the legacy direct link is the fallback for when
# the archive URL moves again.
_DEFAULT_URLS = (
    "https://archive.ics.uci.edu/static/public/175/character+trajectories.zip",
    "https://archive.ics.uci.edu/ml/machine-learning-databases/"
    "character-trajectories/mixoutALL_shifted.mat",
)
# SHA-256 of mixoutALL_shifted.mat as two independent third parties report it; it
# could not be checked against a download. It is compared with the .mat file and
# not with the zip, because a re-packed archive changes the zip's bytes but not
# the data.
_MAT_SHA256 = "00ab9af03f74167b5ddee9d5f3e7ed3da8df0bc49d2e9c4078c51857fdc13ebe"

# The UEA files carry only the 1-based class codes, which follow the UCI key.
_UEA_KEY = tuple("abcdeghlmnopqrsuvwyz")
CHANNEL_NAMES = ("x velocity", "y velocity", "pen force")
_CHANNEL_ALIASES = {"x": 0, "y": 1, "force": 2}

# Sub-folders searched below data_home, in order: the shared copy's layout
# (uci_rebuilt/ and uea/, possibly inside a character_trajectories/ folder) and the
# folder of the UEA archive's zip. A data set folder may hold the UCI file in one
# sub-folder and the UEA files and index map in another.
_SUBFOLDERS = (
    ".",
    "uci_rebuilt",
    "uea",
    "character_trajectories",
    "character_trajectories/uci_rebuilt",
    "character_trajectories/uea",
    "CharacterTrajectories",
    "Multivariate_arff/CharacterTrajectories",
)
_ARFF_PATTERN = "CharacterTrajectoriesDimension{1,2,3}_{TRAIN,TEST}.arff"


class DataNotFoundError(FileNotFoundError):
    """The data set is in none of the searched folders and was not downloaded.

    ``problem`` says what is missing where, without advice, so that the command
    line can add advice in its own terms (options instead of arguments).
    """

    def __init__(self, problem, advice):
        super().__init__(f"{problem} {advice}")
        self.problem = problem


class DownloadError(ConnectionError):
    """No URL delivered the data set; ``problem`` as for DataNotFoundError."""

    def __init__(self, problem, advice):
        super().__init__(f"{problem}\n{advice}")
        self.problem = problem


# Errors that mean "this URL did not deliver", as opposed to local disk errors.
_NETWORK_ERRORS = (
    urllib.error.URLError,
    http.client.HTTPException,
    TimeoutError,
    ConnectionError,
)

_DESCR = """\
.. _character_trajectories_dataset:

Character Trajectories data set
-------------------------------

**Data Set Characteristics:**

:Number of Instances: 2858 (official UEA split: 1422 train, 1436 test)
:Number of Classes: 20 single-stroke lower-case letters
    ``a b c d e g h l m n o p q r s u v w y z`` (no f, i, j, k, t, x)
:Channels: x velocity, y velocity, pen force (pen-tip, 200 Hz, dt = 0.005 s)
:Series length: 60 to 182 time steps without padding (mean 120.0)
:Creator: Ben H. Williams, School of Informatics, University of Edinburgh
:Source: UCI Machine Learning Repository, data set 175 "Character Trajectories",
    https://archive.ics.uci.edu/dataset/175/character+trajectories,
    DOI 10.24432/C58G7V
:Licence: CC BY 4.0. Credit the creator and the UCI repository, and cite the
    papers below.

All characters were written by one writer on a WACOM tablet, each as a single
pen-down stroke segmented with a pen-force threshold. The signals were
differentiated, Gaussian smoothed (sigma = 2 samples) and normalised, so the values
are dimensionless with a standard deviation of about 1 per channel; force has
negative values. Cumulative sums of the velocity channels give the pen path (up to
scale).

In the UCI file ``mixoutALL_shifted.mat`` each character sits in a zero-padded
window whose offset was chosen so that its velocity profile best matches the mean
profile of the set: the number of leading zeros is an alignment shift, not part of
the movement. The UEA/UCR archive version (Bagnall et al., "The UEA multivariate
time series classification archive, 2018") has that padding removed, values rounded
to 6 decimals, and defines the official train/test split. The UCI samples are
ordered by class in two sessions; shuffle before any split other than the official
one.

.. rubric:: References

* B. H. Williams, M. Toussaint and A. J. Storkey. Extracting motion primitives
  from natural handwriting data. In ICANN, volume 2, pages 634-643, 2006.
* B. H. Williams, M. Toussaint and A. J. Storkey. A primitive based generative
  model to infer timing information in unpartitioned handwriting data. In IJCAI,
  pages 1119-1124, 2007.
* B. H. Williams, M. Toussaint and A. J. Storkey. Modelling motion primitives and
  their timing in biologically executed movements. In Advances in Neural
  Information Processing Systems 20, pages 1609-1616, 2008.
"""


def fetch_character_trajectories(
    *,
    data_home=None,
    channels=("x velocity", "y velocity"),
    classes=None,
    subset="all",
    trim=True,
    download_if_missing=True,
    return_X_y=False,
    as_frame=False,
    url=None,
    sha256="auto",
    timeout=30.0,
):
    """Load the Character Trajectories handwriting data set (UCI data set 175).

    2858 single-stroke handwritten letters of 20 classes, recorded as pen-tip
    x velocity, y velocity and pen force at 200 Hz; see the ``DESCR`` of the
    result for the source, licence (CC BY 4.0) and the papers to cite.

    =================   ===========================
    Samples total       2858 (1422 train, 1436 test)
    Classes             20 letters
    Channels            3 (2 by default)
    Series length       60 to 182 (trimmed)
    =================   ===========================

    Parameters
    ----------
    data_home : str or path-like, default=None
        Folder that holds the data, or where it is downloaded to. By default the
        environment variable ``SHIFTNMF_DATA``, else ``~/shiftnmf_data``. The
        folder may hold the UCI file ``mixoutALL_shifted.mat`` or the six UEA
        files ``CharacterTrajectoriesDimension{1,2,3}_{TRAIN,TEST}.arff`` (or
        both: the full-precision UCI file is preferred when it can serve the
        request), directly or in the sub-folders ``uci_rebuilt/`` and ``uea/``
        (the layout of a data set folder holding both copies, also inside a
        ``character_trajectories/`` folder) or
        ``Multivariate_arff/CharacterTrajectories/`` (the UEA archive's zip).
        Files found there are used as they are, without a checksum. A failed
        download leaves no folder behind.
    channels : int, str or sequence of int or str, default=("x velocity", \
"y velocity")
        Channels to return, by index (0, 1, 2) or name (``"x velocity"``,
        ``"y velocity"``, ``"pen force"``, or short ``"x"``, ``"y"``,
        ``"force"``), or ``"all"``. The default is the two velocity channels,
        the data the motion-primitive papers model.
    classes : int, str or sequence of str, default=None
        Letters to keep: ``None`` for all 20; an int ``k`` for the first ``k``
        letters of the key ``a b c d e g h l m n ...`` (``classes=5`` and
        ``classes=10`` give the 5- and 10-class subsets); a letter; or a list of
        letters. ``target_names`` keeps the key order.
    subset : {"all", "train", "test"}, default="all"
        The official UEA train/test split, or all samples. With the UCI file the
        split needs the UEA-to-UCI index map, the files ``train_indices.csv`` and
        ``test_indices.csv`` (one 0-based UCI index per line, in UEA row order),
        in ``data_home`` or ``data_home/uea_to_uci_index``.
    trim : bool, default=True
        Remove the leading and trailing zeros of each UCI cell so that every
        letter starts at ``t = 0`` (the UEA form); the number of removed
        leading zeros is returned as ``offsets``. The UCI leading zeros encode an
        alignment of each letter against the mean of the whole set, which a
        shift-invariant model should not be given. ``trim=False`` keeps the UCI
        windows and needs the UCI file.
    download_if_missing : bool, default=True
        Download ``mixoutALL_shifted.mat`` from UCI into ``data_home`` when it
        holds no usable data; if False, raise :class:`FileNotFoundError`
        instead.
    return_X_y : bool, default=False
        Return ``(data, target)`` instead of a Bunch.
    as_frame : bool, default=False
        Return the data as a long ("tidy") :class:`pandas.DataFrame`, one row per
        sample and time step within its true length (see Returns).
    url : str, default=None
        Download from this URL instead of UCI (a zip that contains
        ``mixoutALL_shifted.mat``, or the file itself; ``file://`` works). By
        default the UCI archive, then the legacy UCI direct link.
    sha256 : str or None, default="auto"
        Expected SHA-256 (hex) of the downloaded ``mixoutALL_shifted.mat`` (of the
        extracted file when the download is a zip). ``"auto"`` uses the reference
        checksum for the UCI URLs and none for other URLs; ``None`` skips the
        check. The reference checksum comes from third parties and could not be
        verified, so a mismatch raises an error that tells how to proceed.
    timeout : float, default=30.0
        Seconds to wait on the network before giving up on a URL.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        Dictionary-like object with the attributes:

        data : ndarray of shape (n_samples, n_channels, n_timesteps)
            The trajectories, zero-padded at the end to the longest one. With
            ``as_frame=True``, a DataFrame with columns ``sample``, ``t`` and one
            column per channel, one row per time step within each true length.
        target : ndarray of str of shape (n_samples,)
            The letters. With ``as_frame=True``, a Series ``letter`` aligned with
            the rows of ``data``.
        lengths : ndarray of int of shape (n_samples,)
            True length of each trajectory (with ``trim=False``: the UCI window).
        offsets : ndarray of int of shape (n_samples,) or None
            Leading zeros of each UCI cell (the alignment shift); None when the
            UEA files were read, which do not keep it.
        target_names : ndarray of str
            The selected letters in key order.
        channel_names : list of str
            Names of the returned channels.
        frame : DataFrame or None
            With ``as_frame=True``, ``data`` with the column ``letter``; else None.
        layout : {"uci", "uea"}
            Which files were read. Sample order is the file order: UCI order
            (two sessions, each sorted by class) for ``"uci"`` with
            ``subset="all"``, UEA row order for the splits, and the UEA train
            rows followed by the test rows for ``"uea"`` with ``subset="all"``.
        DESCR : str
            Description of the data set.

    (data, target) : tuple if ``return_X_y`` is True
        ``data`` and ``target`` as described above.

    Raises
    ------
    FileNotFoundError
        When the data (or, for a UCI split, the index map) is not in
        ``data_home`` and ``download_if_missing`` is False.
    ConnectionError
        When the data is not in ``data_home`` and no URL could be downloaded
        (no network, timeout, HTTP error).
    OSError
        When a download does not match ``sha256`` or is not a MATLAB file.
    ValueError
        For an unknown channel, class or subset, or a malformed data file.
    TypeError
        For arguments of the wrong type.

    Examples
    --------
    >>> from shiftnmf.datasets import fetch_character_trajectories
    >>> letters = fetch_character_trajectories(classes=5)  # doctest: +SKIP
    >>> letters.data.shape  # doctest: +SKIP
    (797, 2, 155)
    >>> letters.target_names.tolist()  # doctest: +SKIP
    ['a', 'b', 'c', 'd', 'e']
    >>> train = fetch_character_trajectories(subset="train")  # doctest: +SKIP
    >>> train.data.shape, int(train.lengths.min())  # doctest: +SKIP
    ((1422, 2, 180), 60)
    """
    channel_index = _resolve_channels(channels)
    if not isinstance(subset, str) or subset not in _SPLITS:
        raise ValueError(
            f"subset must be one of 'all', 'train', 'test'; got {subset!r}."
        )
    for name, value in [
        ("trim", trim),
        ("download_if_missing", download_if_missing),
        ("return_X_y", return_X_y),
        ("as_frame", as_frame),
    ]:
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"{name} must be a bool; got {value!r}.")
    if url is not None and not isinstance(url, str):
        raise TypeError(f"url must be a str or None; got {type(url).__name__}.")
    expected_sha256 = _resolve_sha256(sha256, url)
    if (
        not isinstance(timeout, numbers.Real)
        or isinstance(timeout, bool)
        or not timeout > 0
    ):
        raise ValueError(f"timeout must be a positive number; got {timeout!r}.")
    home = _get_data_home(data_home)

    folders = _search_folders(home)
    layout, folder = _locate(home, folders, subset, trim, download_if_missing)
    if layout is None:
        urls = _DEFAULT_URLS if url is None else (url,)
        _download(urls, home, expected_sha256, timeout)
        layout, folder = "uci", home
    if layout == "uci":
        cells, codes, key = _read_uci(folder / MAT_FILENAME)
        if subset != "all":
            index = _read_index(home, folders, subset, len(cells))
            cells = [cells[i] for i in index]
            codes = codes[index]
        spans = np.array([_core_span(cell) for cell in cells], dtype=np.intp)
        spans = spans.reshape(-1, 2)
        offsets = spans[:, 0]
        if trim:
            cells = [cell[:, a:b] for cell, (a, b) in zip(cells, spans, strict=True)]
    else:
        cells, codes = _read_uea(folder, subset)
        key = _UEA_KEY
        offsets = None

    class_names = _resolve_classes(classes, key)
    letters = np.asarray(key)[codes - 1]
    keep = np.flatnonzero(np.isin(letters, class_names))
    if keep.size == 0:
        raise ValueError(
            f"No samples of classes {class_names} in subset {subset!r} of the "
            f"data in {home}."
        )
    X, lengths = pad_trajectories(
        [cells[i][channel_index] for i in keep], dtype=np.float64
    )
    target = letters[keep]
    channel_names = [CHANNEL_NAMES[c] for c in channel_index]

    frame = None
    if as_frame:
        frame = _long_frame(X, lengths, target, channel_names)
        X = frame.drop(columns="letter")
        target = frame["letter"]
    if return_X_y:
        return X, target
    return Bunch(
        data=X,
        target=target,
        lengths=lengths,
        offsets=None if offsets is None else offsets[keep],
        target_names=np.asarray(class_names),
        channel_names=channel_names,
        frame=frame,
        layout=layout,
        DESCR=_DESCR,
    )


def _get_data_home(data_home):
    if data_home is None:
        data_home = os.environ.get("SHIFTNMF_DATA") or Path("~", "shiftnmf_data")
    if not isinstance(data_home, (str, os.PathLike)):
        raise TypeError(
            f"data_home must be a str or path-like; got {type(data_home).__name__}."
        )
    return Path(data_home).expanduser()


def _resolve_channels(channels):
    if isinstance(channels, str) and channels == "all":
        return [0, 1, 2]
    if isinstance(channels, (str, numbers.Integral)):
        channels = [channels]
    try:
        requested = list(channels)
    except TypeError:
        raise TypeError(
            "channels must be an int, a str or a sequence of them; got "
            f"{type(channels).__name__}."
        ) from None
    if not requested:
        raise ValueError("channels must name at least one channel.")
    index = []
    for channel in requested:
        if isinstance(channel, numbers.Integral) and not isinstance(
            channel, (bool, np.bool_)
        ):
            if not 0 <= channel < len(CHANNEL_NAMES):
                raise ValueError(
                    f"Channel index {channel} is out of range; the channels are "
                    f"0 = {CHANNEL_NAMES[0]!r}, 1 = {CHANNEL_NAMES[1]!r}, "
                    f"2 = {CHANNEL_NAMES[2]!r}."
                )
            index.append(int(channel))
        elif isinstance(channel, str):
            name = channel.strip().lower().replace("_", " ")
            if name in CHANNEL_NAMES:
                index.append(CHANNEL_NAMES.index(name))
            elif name in _CHANNEL_ALIASES:
                index.append(_CHANNEL_ALIASES[name])
            else:
                raise ValueError(
                    f"Unknown channel {channel!r}; use an index 0-2 or one of "
                    f"{list(CHANNEL_NAMES) + list(_CHANNEL_ALIASES)}."
                )
        else:
            raise TypeError(
                f"Channels are given by int index or str name; got {channel!r}."
            )
    if len(set(index)) != len(index):
        raise ValueError(f"channels lists a channel twice: {requested!r}.")
    return index


def _resolve_classes(classes, key):
    if classes is None:
        return list(key)
    if isinstance(classes, numbers.Integral) and not isinstance(
        classes, (bool, np.bool_)
    ):
        if not 1 <= classes <= len(key):
            raise ValueError(
                f"classes={classes} asks for the first {classes} letters of the "
                f"key; it must lie in [1, {len(key)}]."
            )
        return list(key[:classes])
    # A string is one letter: reading "all" or "abc" as letters would silently
    # pick the wrong classes.
    requested = [classes] if isinstance(classes, str) else classes
    try:
        requested = list(requested)
    except TypeError:
        raise TypeError(
            "classes must be None, an int, a letter or a list of letters; got "
            f"{type(classes).__name__}."
        ) from None
    if not requested:
        raise ValueError("classes must name at least one letter.")
    not_str = [c for c in requested if not isinstance(c, str)]
    if not_str:
        raise TypeError(f"classes must be letters (str); got {not_str!r}.")
    unknown = sorted(set(requested) - set(key))
    if unknown:
        raise ValueError(
            f"Unknown class letter(s) {unknown}; the classes are "
            f"{' '.join(key)}. Pass several letters as a list, e.g. ['a', 'b']."
        )
    chosen = set(requested)
    return [letter for letter in key if letter in chosen]


def _resolve_sha256(sha256, url):
    if sha256 is None:
        return None
    if not isinstance(sha256, str):
        raise TypeError(
            f"sha256 must be a hex str, 'auto' or None; got {type(sha256).__name__}."
        )
    if sha256 == "auto":
        return _MAT_SHA256 if url is None or url in _DEFAULT_URLS else None
    digest = sha256.strip().lower()
    if len(digest) != 64 or any(c not in "0123456789abcdef" for c in digest):
        raise ValueError(
            f"sha256 must be 64 hexadecimal digits, 'auto' or None; got {sha256!r}."
        )
    return digest


def _arff_paths(home, subset):
    return [
        home / _ARFF_FILENAME.format(dim=dim, split=split.upper())
        for split in _SPLITS[subset]
        for dim in (1, 2, 3)
    ]


def _search_folders(home):
    """The existing folders at and below ``home`` that may hold the data."""
    return [home / sub for sub in _SUBFOLDERS if (home / sub).is_dir()]


def _find_index_file(folders, split):
    name = _INDEX_FILENAME.format(split=split)
    for folder in folders:
        for path in (folder / name, folder / _INDEX_FOLDER / name):
            if path.is_file():
                return path
    return None


def _locate(home, folders, subset, trim, download_if_missing):
    """``(layout, folder)`` to read, or ``(None, None)`` to download the UCI file."""
    mat_folder = next((f for f in folders if (f / MAT_FILENAME).is_file()), None)
    arff_folder = next(
        (f for f in folders if all(p.is_file() for p in _arff_paths(f, subset))),
        None,
    )
    has_index = subset == "all" or all(
        _find_index_file(folders, split) is not None for split in _SPLITS[subset]
    )
    # With the UCI file but no index map, a split falls back to the ARFF files;
    # when they are missing too, reading the UCI file raises the index error.
    if mat_folder is not None and (has_index or not (arff_folder and trim)):
        return "uci", mat_folder
    if arff_folder is not None and trim:
        return "uea", arff_folder
    if download_if_missing:
        return None, None
    problem = (
        f"Character Trajectories data not found in {home} or its sub-folders "
        f"{', '.join(s + '/' for s in _SUBFOLDERS[1:3])}...: it needs "
        f"{MAT_FILENAME} (UCI layout) or the UEA files {_ARFF_PATTERN}."
    )
    if arff_folder is not None:
        # Only Python can ask for untrimmed series, so this speaks Python.
        problem += (
            f" trim=False needs {MAT_FILENAME}: the UEA files hold the trimmed "
            "series only."
        )
    raise DataNotFoundError(
        problem,
        "Place the files there, pass data_home=FOLDER, or call with "
        "download_if_missing=True to download them.",
    )


def _read_uci(path):
    """Return the cells, the 1-based class codes and the key of the UCI file."""
    try:
        mat = scipy.io.loadmat(path)
    except (scipy.io.matlab.MatReadError, ValueError) as exc:
        raise ValueError(f"Could not read {path} as a MATLAB file: {exc}") from exc
    missing = [name for name in ("mixout", "consts") if name not in mat]
    if missing:
        raise ValueError(
            f"{path} is not the Character Trajectories file: it has no variable "
            f"{missing}."
        )
    consts = mat["consts"]
    fields = consts.dtype.names or ()
    missing = [name for name in ("charlabels", "key") if name not in fields]
    if consts.size != 1 or missing:
        raise ValueError(
            f"{path}: 'consts' must be a 1x1 struct with the fields 'charlabels' "
            f"and 'key'; missing fields: {missing}."
        )
    consts = consts.ravel()[0]
    key = tuple(
        "".join(np.asarray(letter).ravel().tolist())
        for letter in np.asarray(consts["key"]).ravel()
    )
    labels = np.asarray(consts["charlabels"], dtype=np.float64).ravel()
    codes = labels.astype(np.intp)
    if np.any(codes != labels) or np.any(codes < 1) or np.any(codes > len(key)):
        raise ValueError(
            f"{path}: consts.charlabels must hold 1-based codes into the "
            f"{len(key)} letters of consts.key."
        )
    cells = [np.asarray(cell, dtype=np.float64) for cell in mat["mixout"].ravel()]
    if len(cells) != len(codes):
        raise ValueError(
            f"{path}: {len(cells)} cells in 'mixout' but {len(codes)} labels."
        )
    for i, cell in enumerate(cells):
        if cell.ndim != 2 or cell.shape[0] != len(CHANNEL_NAMES):
            raise ValueError(
                f"{path}: mixout cell {i} has shape {cell.shape}; expected "
                f"({len(CHANNEL_NAMES)}, T)."
            )
    return cells, codes, key


def _core_span(cell):
    """Start and end of the columns between the first and last non-zero one."""
    nonzero = np.flatnonzero(np.any(cell != 0, axis=0))
    if nonzero.size == 0:
        return 0, 0
    return nonzero[0], nonzero[-1] + 1


def _read_index(home, folders, subset, n_cells):
    path = _find_index_file(folders, subset)
    if path is None:
        name = _INDEX_FILENAME.format(split=subset)
        raise FileNotFoundError(
            f"subset={subset!r} with {MAT_FILENAME} needs the UEA-to-UCI index "
            f"map: place {name} (one 0-based UCI index per line, in UEA row "
            f"order) in {home} or {home / _INDEX_FOLDER}. Or place the UEA files "
            f"CharacterTrajectoriesDimension{{1,2,3}}_{subset.upper()}.arff in "
            f"{home}, which carry the official split."
        )
    try:
        index = np.loadtxt(path, dtype=np.float64, ndmin=1, delimiter=",")
    except ValueError:
        index = None
    if (
        index is None
        or index.ndim != 1
        or np.any(index != np.round(index))
        or np.any(index < 0)
        or np.any(index >= n_cells)
        or np.unique(index).size != index.size
    ):
        raise ValueError(
            f"{path} must list distinct 0-based indices below {n_cells}, one per line."
        )
    return index.astype(np.intp)


def _read_uea(home, subset):
    """Return the cells and 1-based class codes of the UEA files of ``subset``."""
    cells, codes = [], []
    paths = _arff_paths(home, subset)
    for start in range(0, len(paths), 3):
        split_paths = paths[start : start + 3]
        channels = [_read_arff_channel(path) for path in split_paths]
        n_rows = {values.shape[0] for values, _ in channels}
        if len(n_rows) != 1:
            raise ValueError(
                f"{[p.name for p in split_paths]} must hold the same samples; "
                f"they have {sorted(n_rows)} rows."
            )
        labels = channels[0][1]
        for path, (_, other) in zip(split_paths[1:], channels[1:], strict=True):
            if not np.array_equal(labels, other):
                raise ValueError(
                    f"The labels in {path.name} differ from {split_paths[0].name}."
                )
        n_columns = max(values.shape[1] for values, _ in channels)
        stacked = np.full((labels.size, len(channels), n_columns), np.nan)
        for c, (values, _) in enumerate(channels):
            stacked[:, c, : values.shape[1]] = values
        valid = ~np.isnan(stacked)
        # Values of a channel that rounded to 0 at the end of a series were cut by
        # the UEA converter, so a sample lasts as long as its longest channel.
        lengths = np.max(
            np.where(valid.any(axis=2), n_columns - np.argmax(valid[..., ::-1], 2), 0),
            axis=1,
        )
        stacked[~valid] = 0.0
        cells.extend(stacked[i, :, :t] for i, t in enumerate(lengths))
        codes.append(labels)
    return cells, np.concatenate(codes)


def _read_arff_channel(path):
    """Return the values (NaN after the end of a series) and codes of one file."""
    try:
        data, meta = arff.loadarff(path)
    except (arff.ArffError, ValueError, NotImplementedError) as exc:
        raise ValueError(f"Could not read {path} as an ARFF file: {exc}") from exc
    except (StopIteration, IndexError):
        # scipy's parser runs off the end of a header without @data.
        raise ValueError(
            f"Could not read {path} as an ARFF file: it ends before its @data line."
        ) from None
    types = dict(zip(meta.names(), meta.types(), strict=True))
    numeric = [name for name, kind in types.items() if kind == "numeric"]
    nominal = [name for name, kind in types.items() if kind == "nominal"]
    if not numeric or len(nominal) != 1:
        raise ValueError(
            f"{path} is not a UEA per-channel file: expected numeric attributes "
            f"and one nominal class attribute; got {types}."
        )
    values = np.empty((data.shape[0], len(numeric)), dtype=np.float64)
    for j, name in enumerate(numeric):
        values[:, j] = data[name]
    valid = ~np.isnan(values)
    ends = np.where(
        valid.any(axis=1), values.shape[1] - np.argmax(valid[:, ::-1], axis=1), 0
    )
    gaps = np.flatnonzero(valid.sum(axis=1) != ends)
    if gaps.size:
        raise ValueError(
            f"{path}: row {gaps[0]} has missing values ('?') inside the series; "
            "they may only pad its end."
        )
    try:
        codes = np.array([int(label) for label in data[nominal[0]]], dtype=np.intp)
    except ValueError:
        raise ValueError(
            f"{path}: the class attribute {nominal[0]!r} must hold the codes 1-20."
        ) from None
    if np.any(codes < 1) or np.any(codes > len(_UEA_KEY)):
        raise ValueError(
            f"{path}: the class attribute {nominal[0]!r} must hold the codes 1-20."
        )
    return values, codes


def _download(urls, home, sha256, timeout):
    """Store ``mixoutALL_shifted.mat`` from the first URL that delivers it.

    The folders it creates for that are removed again when no URL delivers.
    """
    created = [folder for folder in (home, *home.parents) if not folder.exists()]
    home.mkdir(parents=True, exist_ok=True)
    failures = []
    try:
        for url in urls:
            try:
                _download_one(url, home, sha256, timeout)
            except _NETWORK_ERRORS as exc:
                failures.append(f"{url}: {exc}")
            else:
                created = []
                return
    finally:
        # Innermost first; a folder something else wrote into stays.
        for folder in created:
            with contextlib.suppress(OSError):
                folder.rmdir()
    raise DownloadError(
        f"Could not download {MAT_FILENAME} (Character Trajectories data) into "
        f"{home}: " + "; ".join(failures) + ".",
        f"Without network access, get {MAT_FILENAME} (from the UCI zip "
        f"{_DEFAULT_URLS[0]}) or the UEA files {_ARFF_PATTERN} by other means and "
        "pass the folder that holds them as data_home (or set SHIFTNMF_DATA).",
    )


def _download_one(url, home, sha256, timeout):
    # Everything is written to temporary files in the target folder and moved in
    # place with os.replace, so an interrupted or rejected download never leaves
    # a partial mixoutALL_shifted.mat behind.
    temporary = []

    def new_temporary():
        fd, name = tempfile.mkstemp(prefix=MAT_FILENAME + ".", suffix=".part", dir=home)
        os.close(fd)
        temporary.append(Path(name))
        return temporary[-1]

    try:
        download = new_temporary()
        _stream(url, download, timeout)
        if zipfile.is_zipfile(download):
            mat = new_temporary()
            _extract_mat(download, mat, url)
        else:
            mat = download
        _check_mat(mat, url, sha256, home)
        os.replace(mat, home / MAT_FILENAME)
    finally:
        for path in temporary:
            path.unlink(missing_ok=True)


def _stream(url, path, timeout):
    with (
        urllib.request.urlopen(url, timeout=timeout) as response,
        open(path, "wb") as out,
    ):
        expected = response.headers.get("Content-Length")
        received = 0
        while chunk := response.read(1 << 20):
            out.write(chunk)
            received += len(chunk)
    # http.client returns a short body without an error when the connection
    # drops, so the length has to be checked here.
    if expected is not None and received != int(expected):
        raise ConnectionError(
            f"incomplete download: {received} of {expected} bytes received"
        )


def _extract_mat(archive, path, url):
    try:
        with zipfile.ZipFile(archive) as zf:
            members = [
                m for m in zf.namelist() if PurePosixPath(m).name == MAT_FILENAME
            ]
            if not members:
                raise OSError(
                    f"The zip archive downloaded from {url} holds no {MAT_FILENAME}."
                )
            with zf.open(members[0]) as src, open(path, "wb") as dst:
                shutil.copyfileobj(src, dst)
    except zipfile.BadZipFile as exc:
        raise OSError(
            f"The zip archive downloaded from {url} is corrupt: {exc}"
        ) from exc


def _check_mat(path, url, sha256, home):
    with open(path, "rb") as f:
        head = f.read(40)
    if not head.startswith(b"MATLAB"):
        raise OSError(
            f"{url} did not deliver a MATLAB file (it starts with {head!r}); "
            f"{MAT_FILENAME} was not saved. Check the URL, or place the file in "
            f"{home} yourself."
        )
    if sha256 is None:
        return
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    actual = digest.hexdigest()
    if actual != sha256:
        raise OSError(
            f"The SHA-256 of {MAT_FILENAME} downloaded from {url} is {actual}, but "
            f"{sha256} was expected, so the file was not saved. The default "
            "checksum is a third-party reference that could not be verified: a "
            "mismatch may mean the upstream file changed, not that the download "
            f"is corrupt. If you trust the source, call again with "
            f"sha256={actual!r} (or sha256=None to skip the check), or place a "
            f"copy you trust in {home}."
        )


def _long_frame(X, lengths, target, channel_names):
    sample, t = np.nonzero(np.arange(X.shape[2]) < lengths[:, None])
    columns = {"sample": sample, "t": t}
    for c, name in enumerate(channel_names):
        columns[name] = X[sample, c, t]
    columns["letter"] = target[sample]
    return pd.DataFrame(columns)
