"""Activation codes as a table of events: which primitive fires where, how strongly.

Activations are sparse: most entries of an ``(n_samples, n_components,
n_timesteps)`` code are zero. A long table with one row per non-zero entry is the
form that timing analyses (onset histograms, inter-onset intervals, per-class
statistics) and pandas group-bys work with directly.
"""

import numbers

import numpy as np
import pandas as pd
from sklearn.utils import check_array

from ._sklearn_compat import Number, validate_params
from ._validation import _is_trajectory_list, pad_trajectories

__all__ = ["activations_to_events", "events_to_activations"]

_INDEX_COLUMNS = ("sample", "primitive", "onset")
# Where activations_to_events records the shape of the code it read, so that
# events_to_activations can rebuild samples, primitives or time steps at the end
# that have no events.
_SHAPE_ATTR = "activations_shape"


@validate_params(
    {
        "H": ["array-like", list],
        "y": ["array-like", None],
        "threshold": [Number(numbers.Real, 0, np.inf, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def activations_to_events(H, y=None, *, threshold=0.0):
    """List the non-zero activations of a code as a tidy table of events.

    Parameters
    ----------
    H : array-like of shape (n_samples, n_components, n_timesteps)
        Non-negative activations. A 2-D array ``(n_samples, n_timesteps)`` is one
        component; a list of ``(n_components, T_i)`` arrays is read as
        variable-length codes.
    y : array-like of shape (n_samples,), default=None
        Labels of the samples; when given, the table gets a ``label`` column.
    threshold : float, default=0.0
        Only activations strictly greater than ``threshold`` become events.

    Returns
    -------
    events : pandas.DataFrame
        One row per activation above ``threshold``, sorted by ``sample``, then
        ``onset``, then ``primitive``, with the columns

        - ``sample`` (int): index of the sample;
        - ``primitive`` (int): index of the component;
        - ``onset`` (int): time index at which the primitive starts;
        - ``amplitude`` (float): the activation value;
        - ``label``: ``y[sample]``, only when ``y`` is given.

        ``events.attrs["activations_shape"]`` holds the shape of the (padded)
        code, which :func:`events_to_activations` uses by default.

    See Also
    --------
    events_to_activations : The inverse transformation.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf import activations_to_events
    >>> H = np.zeros((2, 2, 5))
    >>> H[0, 1, 3] = 0.5
    >>> H[1, 0, 0] = 2.0
    >>> activations_to_events(H, y=["a", "b"])
       sample  primitive  onset  amplitude label
    0       0          1      3        0.5     a
    1       1          0      0        2.0     b
    """
    if _is_trajectory_list(H):
        H, _ = pad_trajectories(H)
    H = check_array(
        H,
        dtype=[np.float64, np.float32],
        allow_nd=True,
        ensure_2d=False,
        ensure_min_samples=0,
        ensure_min_features=0,
        input_name="H",
    )
    if H.ndim == 2:
        H = H[:, None, :]
    elif H.ndim != 3:
        raise ValueError(
            "H must have shape (n_samples, n_components, n_timesteps), or "
            f"(n_samples, n_timesteps) for one component; got shape {H.shape}."
        )
    if H.size and H.min() < 0:
        raise ValueError(
            f"H must be non-negative; its smallest value is {H.min():.3g}."
        )
    if y is not None:
        y = np.asarray(y)
        if y.shape != (H.shape[0],):
            raise ValueError(
                f"y must have shape ({H.shape[0]},), one label per sample of H; "
                f"got shape {y.shape}."
            )

    sample, primitive, onset = np.nonzero(H > threshold)
    order = np.lexsort((primitive, onset, sample))
    sample, primitive, onset = sample[order], primitive[order], onset[order]
    events = pd.DataFrame(
        {
            "sample": sample.astype(np.int64),
            "primitive": primitive.astype(np.int64),
            "onset": onset.astype(np.int64),
            "amplitude": H[sample, primitive, onset],
        }
    )
    if y is not None:
        events["label"] = y[sample]
    events.attrs[_SHAPE_ATTR] = tuple(int(n) for n in H.shape)
    return events


@validate_params(
    {
        "events": [pd.DataFrame],
        "n_samples": [Number(numbers.Integral, 0, None, closed="left"), None],
        "n_components": [Number(numbers.Integral, 0, None, closed="left"), None],
        "n_timesteps": [Number(numbers.Integral, 0, None, closed="left"), None],
    },
    prefer_skip_nested_validation=True,
)
def events_to_activations(events, n_samples=None, n_components=None, n_timesteps=None):
    """Rebuild the activation array from a table of events.

    Parameters
    ----------
    events : pandas.DataFrame
        Table with the integer columns ``sample``, ``primitive``, ``onset`` and
        the non-negative column ``amplitude``, as made by
        :func:`activations_to_events`; other columns are ignored. Each
        ``(sample, primitive, onset)`` may occur once.
    n_samples, n_components, n_timesteps : int, default=None
        Shape of the result. When not given, taken from
        ``events.attrs["activations_shape"]`` if :func:`activations_to_events`
        recorded it there, else one more than the largest index in the table
        (which drops trailing samples, components or time steps without events).

    Returns
    -------
    H : ndarray of shape (n_samples, n_components, n_timesteps)
        Zeros except ``H[sample, primitive, onset] = amplitude`` for every event;
        float32 if ``amplitude`` is float32, else float64.

    See Also
    --------
    activations_to_events : The inverse transformation.

    Examples
    --------
    >>> import numpy as np
    >>> import pandas as pd
    >>> from shiftnmf import events_to_activations
    >>> events = pd.DataFrame(
    ...     {"sample": [0, 1], "primitive": [1, 0], "onset": [3, 0],
    ...      "amplitude": [0.5, 2.0]}
    ... )
    >>> H = events_to_activations(events, n_timesteps=5)
    >>> H.shape
    (2, 2, 5)
    >>> H[0, 1].tolist()
    [0.0, 0.0, 0.0, 0.5, 0.0]
    """
    if not isinstance(events, pd.DataFrame):
        raise TypeError(
            f"events must be a pandas DataFrame; got {type(events).__name__}."
        )
    missing = [c for c in (*_INDEX_COLUMNS, "amplitude") if c not in events.columns]
    if missing:
        raise ValueError(
            f"events is missing the column(s) {missing}; it needs 'sample', "
            "'primitive', 'onset' and 'amplitude'."
        )
    index = [_integer_column(events, name) for name in _INDEX_COLUMNS]
    column = events["amplitude"]
    if not pd.api.types.is_numeric_dtype(column) or pd.api.types.is_bool_dtype(column):
        raise ValueError(
            f"Column 'amplitude' must be numeric; got dtype {column.dtype}."
        )
    dtype = np.float32 if column.dtype == np.float32 else np.float64
    # A missing value of a nullable column becomes NaN and fails the next check.
    amplitude = column.to_numpy(dtype=dtype, na_value=np.nan)
    if not np.all(np.isfinite(amplitude)):
        raise ValueError("Column 'amplitude' must be finite (no NaN or inf).")
    if np.any(amplitude < 0):
        raise ValueError(
            "Column 'amplitude' must be non-negative; its smallest value is "
            f"{amplitude.min():.3g}."
        )

    recorded = events.attrs.get(_SHAPE_ATTR)
    shape = []
    for axis, (name, size, values) in enumerate(
        zip(_INDEX_COLUMNS, (n_samples, n_components, n_timesteps), index, strict=True)
    ):
        if size is None:
            if recorded is not None:
                size = recorded[axis]
            else:
                size = int(values.max()) + 1 if values.size else 0
        if values.size and values.max() >= size:
            raise ValueError(
                f"Column {name!r} has index {int(values.max())}, out of range for "
                f"a size of {size} along that axis."
            )
        shape.append(int(size))

    flat = np.ravel_multi_index(index, shape)
    if np.unique(flat).size != flat.size:
        raise ValueError(
            "events holds the same (sample, primitive, onset) more than once; "
            "combine duplicates first, e.g. with "
            "events.groupby(['sample', 'primitive', 'onset'], as_index=False)"
            "['amplitude'].sum()."
        )
    H = np.zeros(shape, dtype=dtype)
    H[tuple(index)] = amplitude
    return H


def _integer_column(events, name):
    column = events[name]
    if column.isna().any():
        raise ValueError(f"Column {name!r} has missing values.")
    if pd.api.types.is_integer_dtype(column):
        values = column.to_numpy(dtype=np.int64)
    elif pd.api.types.is_float_dtype(column):
        # Integer columns become float after a merge or a CSV round trip with
        # missing values; accept them while they still hold whole numbers.
        values = column.to_numpy(dtype=np.float64)
        if not (np.all(np.isfinite(values)) and np.all(values == np.round(values))):
            raise ValueError(f"Column {name!r} must hold integer indices.")
        values = values.astype(np.int64)
    else:
        raise ValueError(
            f"Column {name!r} must hold integer indices; got dtype {column.dtype}."
        )
    if values.size and values.min() < 0:
        raise ValueError(
            f"Column {name!r} must hold indices >= 0; found {int(values.min())}."
        )
    return values.astype(np.intp)
