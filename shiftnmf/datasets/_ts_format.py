"""Reader of the ``.ts`` files of the UEA/UCR time series archive (equal length).

A ``.ts`` file holds ``#`` comment lines, a header of ``@`` lines
(``@problemName``, ``@timeStamps``, ``@missing``, ``@univariate``,
``@dimensions``, ``@equalLength``, ``@seriesLength``, ``@classLabel``) and,
after ``@data``, one series per line: the channels separated by ``:``, the
values of a channel by ``,``, the class label last. Only series of equal
length without time stamps or missing values are read, the layout of
BasicMotions; anything else is refused with a ``ValueError`` naming the file
and the line, rather than read wrongly.
"""

from pathlib import Path

import numpy as np

_TRUE, _FALSE = "true", "false"
# Header flags whose other value this reader cannot honour.
_REQUIRED_FLAGS = {"@timestamps": _FALSE, "@missing": _FALSE, "@equallength": _TRUE}


def _read_ts(path):
    """Read an equal-length ``.ts`` file.

    Parameters
    ----------
    path : str or path-like
        The file.

    Returns
    -------
    X : ndarray of shape (n_series, n_channels, n_timesteps)
        The series, as float64.
    y : ndarray of str of shape (n_series,)
        The class label of each series.
    class_labels : list of str or None
        The labels the header declares (``@classLabel true ...``), in its
        order; None when it declares none.

    Raises
    ------
    ValueError
        When the file is not an equal-length ``.ts`` file without time stamps
        and missing values, or a series disagrees with the header or with the
        other series (number of channels, length, label).
    """
    header, class_labels, rows, labels = {}, None, [], []
    in_data = False
    with open(path, encoding="utf-8") as f:
        for number, raw in enumerate(f, start=1):
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            where = f"{path}, line {number}"
            if not in_data:
                if not line.startswith("@"):
                    raise ValueError(
                        f"{where}: expected a header line starting with '@' before "
                        f"@data; got {line[:40]!r}. Is this a .ts file?"
                    )
                key, _, value = line.partition(" ")
                key, value = key.lower(), value.strip()
                if key == "@data":
                    in_data = True
                elif key == "@classlabel":
                    flag, *names = value.split()
                    if flag.lower() == _TRUE:
                        class_labels = names
                else:
                    header[key] = value
                    required = _REQUIRED_FLAGS.get(key)
                    if required is not None and value.lower() != required:
                        raise ValueError(
                            f"{where}: '{line}' is not supported; this reader "
                            "takes series of equal length without time stamps "
                            "or missing values."
                        )
                continue
            *channels, label = line.split(":")
            if not channels:
                raise ValueError(f"{where}: a series needs values and a class label.")
            try:
                values = [[float(v) for v in c.split(",")] for c in channels]
            except ValueError as exc:
                raise ValueError(f"{where}: not a number ({exc}).") from None
            lengths = {len(c) for c in values}
            if len(lengths) != 1:
                raise ValueError(
                    f"{where}: the channels have different lengths {sorted(lengths)}."
                )
            if rows and (len(values), len(values[0])) != (
                len(rows[0]),
                len(rows[0][0]),
            ):
                raise ValueError(
                    f"{where}: {len(values)} channels of {len(values[0])} steps, "
                    f"but the first series has {len(rows[0])} of {len(rows[0][0])}."
                )
            label = label.strip()
            if class_labels is not None and label not in class_labels:
                raise ValueError(
                    f"{where}: class label {label!r} is not among those the header "
                    f"declares, {class_labels}."
                )
            rows.append(values)
            labels.append(label)
    if not rows:
        raise ValueError(f"{path}: no series (no @data line, or no line after it).")
    X = np.array(rows, dtype=np.float64)
    if not np.isfinite(X).all():
        raise ValueError(f"{path}: the series hold NaN or infinite values.")
    _check_declared(path, header, X.shape)
    return X, np.array(labels), class_labels


def _check_declared(path, header, shape):
    """Compare the header's ``@dimensions`` and ``@seriesLength`` with the data."""
    for key, actual in (("@dimensions", shape[1]), ("@serieslength", shape[2])):
        declared = header.get(key)
        if declared is not None and declared != str(actual):
            raise ValueError(
                f"{Path(path)}: the header declares {key} {declared}, but the series "
                f"have {actual}."
            )
