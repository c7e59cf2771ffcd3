"""Reading trajectories from, and writing them to, data files.

``load_data`` reads the Character Trajectories data set or a ``.npz``, ``.csv``
(the long format) or ``.mat`` (the UCI layout) file; ``write_trajectories``
writes ``.csv`` or ``.npz``, atomically.
"""

from pathlib import Path

import numpy as np
import pandas as pd

from .. import pad_trajectories
from .._files import atomic_write
from ..datasets import (
    DataNotFoundError,
    DownloadError,
    character_trajectories_channels,
    character_trajectories_classes,
    fetch_character_trajectories,
    read_character_trajectories_mat,
    trajectories_to_frame,
)
from ._common import CHARACTER_TRAJECTORIES, UserError

_LABEL_COLUMNS = ("letter", "label")
_DATA_HOME_ADVICE = (
    "Pass --data-home DIR (the folder that holds the files, or the data set "
    "folder with uci_rebuilt/ and uea/ inside) or set SHIFTNMF_DATA."
)


def _read_npz(path):
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {key: archive[key] for key in archive.files}
    except (OSError, ValueError) as exc:
        raise UserError(f"Cannot read {path} as a .npz file: {exc}") from None
    if "X" in arrays:
        X = arrays["X"]
    elif len(arrays) == 1:
        (X,) = arrays.values()
    else:
        raise UserError(
            f"{path} holds the arrays {sorted(arrays)}; name the trajectories 'X' "
            "(and optional labels 'y')."
        )
    y = arrays.get("y") if "X" in arrays else None
    if X.ndim not in (2, 3) or not np.issubdtype(X.dtype, np.number) or X.size == 0:
        raise UserError(
            f"{path}: the trajectories must be a numeric array of shape (n_samples, "
            f"n_channels, n_timesteps) or (n_samples, n_timesteps); got {X.dtype} "
            f"of shape {X.shape}."
        )
    if y is not None and y.shape != (X.shape[0],):
        raise UserError(
            f"{path}: 'y' must hold one label per sample ({X.shape[0]}); got shape "
            f"{y.shape}."
        )
    X = X.astype(np.float64) if X.ndim == 3 else X[:, None, :].astype(np.float64)
    bad = np.argwhere(~np.isfinite(X))
    if bad.size:
        n, c, t = bad[0]
        raise UserError(
            f"{path}: sample {n}, channel {c}, time step {t} is {X[n, c, t]}; "
            "trajectories must be finite (pad short ones with zeros)."
        )
    return X, y, channel_names_for(X.shape[1])


def channel_names_for(n_channels):
    """Names for channels that came without names.

    The Character Trajectories names where the count fits them (the plotting
    functions' default too), else numbered.
    """
    names = character_trajectories_channels()
    if n_channels <= len(names):
        return names[:n_channels]
    return [f"channel {c}" for c in range(n_channels)]


def _read_csv(path):
    try:
        frame = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        raise UserError(f"{path} holds no table (not even a header).") from None
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        # The parser's messages end in a newline; one line is wanted.
        raise UserError(f"Cannot read {path} as CSV: {str(exc).strip()}") from None
    if frame.empty:
        raise UserError(f"{path} has a header but no rows.")
    missing = [c for c in ("sample", "t") if c not in frame.columns]
    if missing:
        raise UserError(
            f"{path} has no column {missing}; the long format has the columns "
            "sample, t, one per channel, and optionally letter."
        )
    label = next((c for c in _LABEL_COLUMNS if c in frame.columns), None)
    channels = [c for c in frame.columns if c not in ("sample", "t", label)]
    if not channels:
        raise UserError(f"{path} has no channel columns besides sample and t.")
    not_numeric = [
        c for c in channels + ["t"] if not pd.api.types.is_numeric_dtype(frame[c])
    ]
    if not_numeric:
        raise UserError(f"{path}: the columns {not_numeric} must be numeric.")
    values = frame[channels].to_numpy(dtype=np.float64)
    bad = np.argwhere(~np.isfinite(values))
    if bad.size:
        row, column = bad[0]
        raise UserError(
            f"{path}: sample {frame['sample'].iloc[row]!r} has the value "
            f"{values[row, column]} in column {channels[column]!r} at t = "
            f"{frame['t'].iloc[row]} (line {row + 2}); a missing cell, NaN or "
            "inf is not allowed inside a trajectory, and a shorter trajectory "
            "simply has fewer rows."
        )
    if label is not None and frame[label].isna().any():
        row = int(np.flatnonzero(frame[label].isna().to_numpy())[0])
        raise UserError(
            f"{path}: sample {frame['sample'].iloc[row]!r} has no {label} at line "
            f"{row + 2}; give every row its class."
        )
    frame = frame.sort_values(["sample", "t"], kind="stable")
    trajectories, labels = [], []
    for sample, rows in frame.groupby("sample", sort=False):
        if not np.array_equal(rows["t"].to_numpy(), np.arange(len(rows))):
            raise UserError(
                f"{path}: sample {sample!r} must have the time steps t = 0, 1, ..., "
                "each once."
            )
        trajectories.append(rows[channels].to_numpy(dtype=np.float64).T)
        if label is not None:
            values = rows[label].unique()
            if len(values) != 1:
                raise UserError(f"{path}: sample {sample!r} has more than one {label}.")
            labels.append(values[0])
    X, _ = pad_trajectories(trajectories, dtype=np.float64)
    return X, np.asarray(labels) if label is not None else None, channels


def _read_mat(path, channels):
    try:
        data = read_character_trajectories_mat(path, channels=channels)
    except NotImplementedError as exc:
        # scipy raises this for MATLAB v7.3 (HDF5) files.
        raise UserError(f"Cannot read {path}: {exc}") from None
    return data.data, data.target, data.channel_names


def load_data(spec, *, data_home=None, classes=None, channels=None):
    """Trajectories, labels (or None) and channel names named by ``spec``.

    ``spec`` is ``character-trajectories`` (the loader, with ``data_home`` and
    ``classes``) or a ``.npz``, ``.csv`` or ``.mat`` file.
    """
    channels = ("x velocity", "y velocity") if channels is None else channels
    try:
        character_trajectories_channels(channels)
    except ValueError as exc:
        raise UserError(f"--channels: {exc}") from None
    if spec == CHARACTER_TRAJECTORIES:
        return _load_character_trajectories(data_home, classes, channels)
    if classes is not None:
        raise UserError("--classes only applies to character-trajectories.")
    path = Path(spec)
    if path.is_dir():
        raise UserError(
            f"{spec} is a folder, not a data file. For the Character Trajectories "
            f"files in it, run with {CHARACTER_TRAJECTORIES} --data-home {spec}."
        )
    if not path.is_file():
        raise UserError(
            f"No data file {spec!r} (and it is not {CHARACTER_TRAJECTORIES!r})."
        )
    if path.stat().st_size == 0:
        raise UserError(f"{spec} is empty.")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return _read_npz(path)
    if suffix == ".csv":
        return _read_csv(path)
    if suffix == ".mat":
        return _read_mat(path, channels)
    raise UserError(
        f"Unknown data file type {path.suffix!r} of {spec}; use .npz, .csv or .mat."
    )


def _load_character_trajectories(data_home, classes, channels):
    letters = character_trajectories_classes()

    # Checked here so that the message names the option, not the argument.
    if isinstance(classes, int) and not 1 <= classes <= len(letters):
        raise UserError(f"--classes {classes}: give a number from 1 to {len(letters)}.")
    if isinstance(classes, list):
        unknown = [c for c in classes if c not in letters]
        if unknown:
            raise UserError(
                f"--classes: unknown letter(s) {','.join(unknown)}; the letters "
                f"are {','.join(letters)}."
            )
    if data_home is not None and not Path(data_home).expanduser().is_dir():
        raise UserError(
            f"The data folder {data_home} (--data-home) does not exist or is not a "
            "folder; check its spelling, or create it to download the data into it."
        )
    try:
        data = fetch_character_trajectories(
            data_home=data_home, classes=classes, channels=channels
        )
    except (DataNotFoundError, DownloadError) as exc:
        raise UserError(f"{exc.problem} {_DATA_HOME_ADVICE}") from None
    return data.data, data.target, list(data.channel_names)


def write_trajectories(path, X, y, channel_names=None):
    """Write trajectories to ``.csv`` (the loader's long format) or ``.npz``.

    The CSV has the columns ``sample``, ``t``, one per channel (named by
    ``channel_names``, by default as the Character Trajectories channels) and
    ``letter``. Zeros are written as ``0.0``, never ``-0.0``. The file is
    written atomically.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    # Adding 0.0 turns -0.0 into 0.0 and leaves every other value as it is.
    X = np.asarray(X, dtype=np.float64) + 0.0
    if suffix == ".npz":
        # The temporary name ends in .npz, so savez adds no second suffix.
        with atomic_write(path) as temporary:
            np.savez(temporary, X=X, y=np.asarray(y))
        return path
    if suffix != ".csv":
        raise UserError(f"Cannot write {path.suffix!r} files; use .csv or .npz.")
    if channel_names is None:
        channel_names = channel_names_for(X.shape[1])
    frame = trajectories_to_frame(X, y, channel_names=channel_names)
    with atomic_write(path) as temporary:
        frame.to_csv(temporary, index=False)
    return path


def load_data_args(args):
    return load_data(
        args.data,
        data_home=args.data_home,
        classes=parse_classes(args.classes),
        channels=args.channels,
    )


def parse_classes(text):
    if text is None:
        return None
    return int(text) if text.isdigit() else text.split(",")
