"""Parsers of the two file layouts of the Character Trajectories data set.

* the UCI file ``mixoutALL_shifted.mat``: 2858 cells of shape ``(3, T_i)`` with
  zero padding at both ends, and a struct ``consts`` with the 1-based class codes
  ``charlabels`` and the letters ``key``;
* the UEA/UCR archive files ``CharacterTrajectoriesDimension{1,2,3}_{TRAIN,TEST}.arff``:
  one file per channel and split, padding removed, ``?`` after the end of a series.

ARFF parsing uses :func:`scipy.io.arff.loadarff`. These per-channel files are plain
dense numeric attributes plus one nominal target, which it reads exactly; what it
cannot read, relational attributes, only occurs in the archive's combined
multivariate files, which are not used here.
"""

import numpy as np
import scipy.io
from scipy.io import arff

MAT_FILENAME = "mixoutALL_shifted.mat"
_ARFF_FILENAME = "CharacterTrajectoriesDimension{dim}_{split}.arff"
_SPLITS = {"all": ("train", "test"), "train": ("train",), "test": ("test",)}
# The UEA files carry only the 1-based class codes, which follow the UCI key.
_UEA_KEY = tuple("abcdeghlmnopqrsuvwyz")
CHANNEL_NAMES = ("x velocity", "y velocity", "pen force")


def _arff_paths(home, subset):
    return [
        home / _ARFF_FILENAME.format(dim=dim, split=split.upper())
        for split in _SPLITS[subset]
        for dim in (1, 2, 3)
    ]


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
