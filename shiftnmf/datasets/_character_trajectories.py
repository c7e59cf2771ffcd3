"""Loader for the Character Trajectories handwriting data set (UCI data set 175).

The file layouts are parsed in :mod:`._character_trajectories_formats`; this
module finds the files, resolves the arguments and assembles the result.
"""

import numbers
import os

import numpy as np
from sklearn.utils import Bunch

from .._sklearn_compat import Number, StrOptions, validate_params
from .._validation import pad_trajectories
from ._base import (
    DataNotFoundError,
    _check_data_home,
    _fetch_remote,
    _load_descr,
    _RemoteFile,
    trajectories_to_frame,
)
from ._character_trajectories_formats import (
    _SPLITS,
    _UEA_KEY,
    CHANNEL_NAMES,
    MAT_FILENAME,
    _arff_paths,
    _core_span,
    _read_uci,
    _read_uea,
)

__all__ = [
    "character_trajectories_channels",
    "character_trajectories_classes",
    "fetch_character_trajectories",
    "read_character_trajectories_mat",
]

_INDEX_FILENAME = "{split}_indices.csv"
_INDEX_FOLDER = "uea_to_uci_index"
_MAT = _RemoteFile(
    MAT_FILENAME, "Character Trajectories data", b"MATLAB", "a MATLAB file"
)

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


@validate_params(
    {
        "data_home": [str, os.PathLike, None],
        "channels": "no_validation",  # resolved below, with its own words
        "classes": "no_validation",
        "subset": [StrOptions(set(_SPLITS))],
        "trim": ["boolean"],
        "download_if_missing": ["boolean"],
        "return_X_y": ["boolean"],
        "as_frame": ["boolean"],
        "url": [str, None],
        "sha256": [str, None],
        "timeout": [Number(numbers.Real, 0, None, closed="neither")],
    },
    prefer_skip_nested_validation=True,
)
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
        Files found there are used as they are, without a checksum. A folder
        passed here must exist (a mistyped one is reported before any
        download); the default one is created for a download, and a failed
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
        When a ``data_home`` passed does not exist, or the data (or, for a UCI
        split, the index map) is not in ``data_home`` and
        ``download_if_missing`` is False.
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
    expected_sha256 = _resolve_sha256(sha256, url)
    home = _check_data_home(data_home)

    folders = _search_folders(home)
    layout, folder = _locate(home, folders, subset, trim, download_if_missing)
    if layout is None:
        urls = _DEFAULT_URLS if url is None else (url,)
        _fetch_remote(
            _MAT,
            urls,
            home,
            sha256=expected_sha256,
            timeout=timeout,
            advice=f"Without network access, get {MAT_FILENAME} (from the UCI zip "
            f"{_DEFAULT_URLS[0]}) or the UEA files {_ARFF_PATTERN} by other means "
            "and pass the folder that holds them as data_home (or set "
            "SHIFTNMF_DATA).",
        )
        layout, folder = "uci", home
    if layout == "uci":
        cells, codes, key = _read_uci(folder / MAT_FILENAME)
        if subset != "all":
            index = _read_index(home, folders, subset, len(cells))
            cells = [cells[i] for i in index]
            codes = codes[index]
        cells, offsets = _trim(cells, trim)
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
        frame = trajectories_to_frame(
            X, target, lengths=lengths, channel_names=channel_names
        )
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
        DESCR=_load_descr("character_trajectories.rst"),
    )


def read_character_trajectories_mat(path, *, channels=("x velocity", "y velocity")):
    """Read a file in the layout of the UCI file ``mixoutALL_shifted.mat``.

    Each cell is trimmed of its zero padding, as by
    :func:`fetch_character_trajectories`; use that function for the data set
    itself, and this one for another file of the same layout (a subset, new
    recordings).

    Parameters
    ----------
    path : str or path-like
        A MATLAB file with the variables ``mixout`` (cells of shape
        ``(3, T_i)``) and ``consts`` (a struct with the 1-based class codes
        ``charlabels`` and the letters ``key``).
    channels : int, str or sequence of int or str, default=("x velocity", \
"y velocity")
        Channels to return, as for :func:`fetch_character_trajectories`.

    Returns
    -------
    data : :class:`~sklearn.utils.Bunch`
        With ``data`` (the trajectories, zero-padded at the end), ``target``
        (the letters), ``lengths``, ``offsets`` (the removed leading zeros),
        ``target_names`` (the file's key) and ``channel_names``.

    Raises
    ------
    ValueError
        If the file is not a MATLAB file of this layout, a cell holds NaN or
        inf values, or for an unknown channel.

    See Also
    --------
    fetch_character_trajectories : The data set, downloaded when missing.

    Examples
    --------
    >>> from shiftnmf.datasets import read_character_trajectories_mat
    >>> letters = read_character_trajectories_mat("letters.mat")  # doctest: +SKIP
    >>> letters.data.shape, letters.channel_names  # doctest: +SKIP
    ((2858, 2, 182), ['x velocity', 'y velocity'])
    """
    index = _resolve_channels(channels)
    cells, codes, key = _read_uci(path)
    for i, cell in enumerate(cells):
        if not np.isfinite(cell).all():
            raise ValueError(f"{path}: mixout cell {i} holds NaN or inf values.")
    cells, offsets = _trim(cells)
    X, lengths = pad_trajectories([cell[index] for cell in cells], dtype=np.float64)
    return Bunch(
        data=X,
        target=np.asarray(key)[codes - 1],
        lengths=lengths,
        offsets=offsets,
        target_names=np.asarray(key),
        channel_names=[CHANNEL_NAMES[c] for c in index],
    )


def character_trajectories_channels(channels="all"):
    """Names of Character Trajectories channels, as the loaders resolve them.

    Parameters
    ----------
    channels : int, str or sequence of int or str, default="all"
        Channels by index (0, 1, 2) or name (``"x velocity"``, ``"y
        velocity"``, ``"pen force"``, or short ``"x"``, ``"y"``, ``"force"``),
        or ``"all"``.

    Returns
    -------
    names : list of str
        The full name of each channel, in the order given.

    Raises
    ------
    ValueError
        For an unknown channel, an index out of range or a channel given twice.
    TypeError
        For channels that are neither int nor str.

    Examples
    --------
    >>> from shiftnmf.datasets import character_trajectories_channels
    >>> character_trajectories_channels()
    ['x velocity', 'y velocity', 'pen force']
    >>> character_trajectories_channels(["force", 0])
    ['pen force', 'x velocity']
    """
    return [CHANNEL_NAMES[c] for c in _resolve_channels(channels)]


def character_trajectories_classes(classes=None):
    """Letters of Character Trajectories classes, as the loader resolves them.

    Parameters
    ----------
    classes : int, str or sequence of str, default=None
        ``None`` for all 20 letters, an int ``k`` for the first ``k`` letters of
        the key, a letter, or a list of letters.

    Returns
    -------
    letters : list of str
        The letters, in key order.

    Raises
    ------
    ValueError
        For an unknown letter or an int outside ``[1, 20]``.
    TypeError
        For classes that are neither an int, a letter nor a list of letters.

    Examples
    --------
    >>> from shiftnmf.datasets import character_trajectories_classes
    >>> "".join(character_trajectories_classes())
    'abcdeghlmnopqrsuvwyz'
    >>> character_trajectories_classes(3), character_trajectories_classes(["e", "a"])
    (['a', 'b', 'c'], ['a', 'e'])
    """
    return _resolve_classes(classes, _UEA_KEY)


def _trim(cells, trim=True):
    """The UCI cells without their zero padding, and their leading zeros.

    With ``trim=False`` the cells are returned as they are.
    """
    spans = np.array([_core_span(cell) for cell in cells], dtype=np.intp)
    spans = spans.reshape(-1, 2)
    if trim:
        cells = [cell[:, a:b] for cell, (a, b) in zip(cells, spans, strict=True)]
    return cells, spans[:, 0]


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
