"""Input validation for trajectory and activation arrays.

Conventions used everywhere in shiftnmf:

* trajectories are ``(n_samples, n_channels, n_timesteps)``; a 2-D array
  ``(n_samples, n_timesteps)`` is one channel; a list of ``(n_channels, T_i)``
  arrays of different lengths is zero-padded at the end to the longest;
* activations are ``(n_samples, n_components, n_timesteps)``; a 2-D array is one
  component.
"""

import numpy as np
from sklearn.utils.validation import validate_data

__all__ = ["pad_trajectories", "unpad_trajectories"]


def _is_trajectory_list(X):
    if not isinstance(X, (list, tuple)) or len(X) == 0:
        return False
    return all(getattr(x, "ndim", None) == 2 for x in X)


def pad_trajectories(trajectories, *, dtype=None):
    """Zero-pad a list of variable-length trajectories into one 3-D array.

    Parameters
    ----------
    trajectories : list of array-like of shape (n_channels, T_i)
        The trajectories; all must have the same number of channels.
    dtype : dtype, default=None
        Output dtype; by default the common float type of the inputs.

    Returns
    -------
    X : ndarray of shape (n_samples, n_channels, max(T_i))
        Trajectory ``i`` in ``X[i, :, :T_i]``, zeros after it.
    lengths : ndarray of shape (n_samples,)
        The original lengths ``T_i``.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf import pad_trajectories
    >>> X, lengths = pad_trajectories([np.ones((2, 3)), np.ones((2, 5))])
    >>> X.shape, lengths.tolist()
    ((2, 2, 5), [3, 5])
    """
    arrays, lengths, float_dtype = checked_trajectory_list(trajectories)
    X = np.zeros(
        (len(arrays), arrays[0].shape[0], int(lengths.max())),
        dtype=float_dtype if dtype is None else dtype,
    )
    for i, x in enumerate(arrays):
        X[i, :, : x.shape[1]] = x
    return X, lengths


def checked_trajectory_list(trajectories):
    """The arrays of a list of trajectories, their lengths and common float dtype.

    Raises a ValueError for an empty list, an entry that is not 2-D, or
    entries with different numbers of channels.
    """
    arrays = [np.asarray(x) for x in trajectories]
    if len(arrays) == 0:
        raise ValueError("Cannot pad an empty list of trajectories.")
    for i, x in enumerate(arrays):
        if x.ndim != 2:
            raise ValueError(
                f"Trajectory {i} has ndim={x.ndim}; each trajectory in a list must "
                "be a 2-D array of shape (n_channels, n_timesteps)."
            )
    n_channels = arrays[0].shape[0]
    for i, x in enumerate(arrays):
        if x.shape[0] != n_channels:
            raise ValueError(
                f"Trajectory {i} has {x.shape[0]} channels but trajectory 0 has "
                f"{n_channels}; all trajectories must have the same channels."
            )
    dtype = np.result_type(np.float32, *[x.dtype for x in arrays])
    if not np.issubdtype(dtype, np.floating):
        dtype = np.float64
    lengths = np.array([x.shape[1] for x in arrays], dtype=np.intp)
    return arrays, lengths, dtype


def check_trajectories(X):
    """``X`` as a float 3-D array (lists zero-padded, 2-D as one channel) and
    the lengths of a list's trajectories (None for an array).

    For functions that take trajectories outside an estimator; raises a
    ValueError for another shape, no sample or no step, or NaN or infinity.
    """
    lengths = None
    if _is_trajectory_list(X):
        X, lengths = pad_trajectories(X)
    X = np.asarray(X, dtype=float)
    if X.ndim == 2:
        X = X[:, None, :]
    if X.ndim != 3 or X.shape[0] == 0 or X.shape[2] == 0:
        raise ValueError(
            "X must be (n_samples, n_channels, n_timesteps), (n_samples, "
            f"n_timesteps) or a list of (n_channels, T_i) arrays; got shape {X.shape}."
        )
    if not np.isfinite(X).all():
        raise ValueError("X holds NaN or infinite values.")
    return X, lengths


def unpad_trajectories(X, lengths):
    """Split a padded 3-D array back into a list of ``(n_channels, T_i)`` arrays.

    Parameters
    ----------
    X : ndarray of shape (n_samples, n_channels, n_timesteps)
        Padded trajectories (or activations).
    lengths : array-like of int of shape (n_samples,)
        Length to keep for each sample.

    Returns
    -------
    trajectories : list of ndarray
        ``X[i, :, :lengths[i]]`` for every sample (views, not copies).

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf import pad_trajectories, unpad_trajectories
    >>> X, lengths = pad_trajectories([np.ones((1, 2)), np.ones((1, 4))])
    >>> [x.shape for x in unpad_trajectories(X, lengths)]
    [(1, 2), (1, 4)]
    """
    X = np.asarray(X)
    if X.ndim != 3:
        raise ValueError(f"X must be 3-D (n_samples, n_channels, T); got {X.ndim}-D.")
    lengths = check_lengths(lengths, X.shape[0], X.shape[2])
    return [X[i, :, : int(t)] for i, t in enumerate(lengths)]


def check_labels(name, y, n_samples):
    """``y`` as an array of one label per trajectory, or a ValueError naming it."""
    y = np.asarray(y)
    if y.shape != (n_samples,):
        raise ValueError(
            f"{name} must have one label per trajectory, shape ({n_samples},); got "
            f"{y.shape}."
        )
    return y


def check_lengths(lengths, n_samples, n_timesteps, *, minimum=0):
    """``lengths`` as whole numbers in ``[minimum, n_timesteps]``, one per sample."""
    lengths = np.asarray(lengths)
    if lengths.shape != (n_samples,):
        raise ValueError(
            f"lengths must have shape ({n_samples},), one per trajectory; got "
            f"{lengths.shape}."
        )
    integral = np.issubdtype(lengths.dtype, np.integer) or (
        np.issubdtype(lengths.dtype, np.floating)
        and np.all(np.isfinite(lengths))
        and np.all(lengths == np.round(lengths))
    )
    if not integral or lengths.dtype == bool:
        raise ValueError(f"lengths must be whole numbers; got {lengths!r}.")
    if np.any(lengths < minimum) or np.any(lengths > n_timesteps):
        raise ValueError(
            f"lengths must lie in [{minimum}, {n_timesteps}] (the number of time "
            f"steps); got {lengths!r}."
        )
    return lengths.astype(np.intp)


def validate_trajectories(estimator, X, *, reset, min_timesteps=1, fitted_layout=None):
    """Validate trajectories for ``estimator`` and return them as a 3-D array.

    With ``reset=False``, ``fitted_layout`` is the layout the estimator was
    fitted on: 2-D and 3-D input may not be mixed.

    Returns
    -------
    X3 : ndarray of shape (n_samples, n_channels, n_timesteps)
        float64 or float32 (float32 input is kept as float32).
    layout : {"2d", "3d", "list"}
        How the caller passed X; estimators return results in the same layout.
    lengths : ndarray of shape (n_samples,) or None
        The original lengths for list input.
    """
    lengths = None
    if _is_trajectory_list(X):
        X, lengths = pad_trajectories(X)
        layout = "list"
    else:
        layout = None
    ndim = np.ndim(X) if isinstance(X, (list, tuple)) else getattr(X, "ndim", None)
    if ndim is not None and ndim not in (2, 3):
        # Before validate_data, whose feature count would misread the axes.
        _wrong_trajectory_ndim(ndim)
    if not reset and ndim in (2, 3):
        fitted_2d = fitted_layout == "2d"
        if fitted_2d and ndim == 3:
            raise ValueError(
                f"{type(estimator).__name__} was fitted on a 2-D array (one channel, "
                "n_features = n_timesteps); got a 3-D array. Pass 2-D data, or refit "
                "on 3-D data (n_samples, n_channels, n_timesteps)."
            )
        if not fitted_2d and ndim == 2:
            raise ValueError(
                f"{type(estimator).__name__} was fitted on 3-D trajectories "
                "(n_samples, n_channels, n_timesteps); got a 2-D array. Use "
                "X[:, None, :] for one-channel data."
            )
        if ndim == 3 and X.shape[1] != estimator.n_features_in_:
            raise ValueError(
                f"X has {X.shape[1]} channels, but {type(estimator).__name__} was "
                f"fitted with {estimator.n_features_in_} channels."
            )
    X = validate_data(
        estimator,
        X,
        reset=reset,
        allow_nd=True,
        dtype=[np.float64, np.float32],
    )
    if X.ndim == 2:
        layout = layout or "2d"
        X3 = X[:, None, :]
    elif X.ndim == 3:
        layout = layout or "3d"
        X3 = X
    else:
        _wrong_trajectory_ndim(X.ndim)
    check_min_timesteps(
        np.array([X3.shape[2]]) if lengths is None else lengths,
        min_timesteps,
        listed=lengths is not None,
    )
    return X3, layout, lengths


def _wrong_trajectory_ndim(ndim):
    # "Reshape your data" is the wording scikit-learn's checks expect for 1-D.
    one_series = (
        " Reshape your data: X[None, :] is one series of one channel."
        if ndim == 1
        else ""
    )
    raise ValueError(
        "Expected trajectories of shape (n_samples, n_channels, n_timesteps) "
        f"or (n_samples, n_timesteps); got an array with ndim={ndim}.{one_series}"
    )


def check_min_timesteps(lengths, min_timesteps, *, listed):
    """Raise a ValueError if a series (of ``lengths``) is shorter than a primitive.

    ``listed``: the lengths are those of the entries of a list.
    """
    n_timesteps = int(lengths.min())
    if n_timesteps < min_timesteps:
        where = f" (trajectory {int(np.argmin(lengths))})" if listed else ""
        raise ValueError(
            f"Trajectories have n_timesteps = {n_timesteps}{where} "
            f"(n_features = {n_timesteps} for 2-D input), fewer than "
            f"atom_length = {min_timesteps}; each series must be at least as long "
            "as a primitive."
        )


def data_lengths(X3):
    """Each sample's length up to its last non-zero step, ``(n_samples,)``.

    The zero padding of a list's shorter entries, and any still end of a
    recording, hold nothing to explain. ``X3`` is a 3-D array or a list of
    ``(n_channels, T_i)`` arrays.
    """
    if isinstance(X3, list):
        return np.array([data_lengths(x[None])[0] for x in X3], dtype=np.intp)
    moving = np.any(X3 != 0, axis=1)
    last = X3.shape[2] - 1 - np.argmax(moving[:, ::-1], axis=1)
    return np.where(moving.any(axis=1), last + 1, 0)


def validate_activations(estimator, H, *, reset, y=None):
    """Validate non-negative activations and return them as a 3-D array.

    ``H`` is ``(n_samples, n_components, n_timesteps)``; a 2-D array is one
    component. Negative values raise a ``ValueError``. When ``y`` is given it is
    validated together with ``H`` and returned as well.

    Returns
    -------
    H3 : ndarray of shape (n_samples, n_components, n_timesteps)
    y : ndarray or None
    """
    name = type(estimator).__name__
    if y is None:
        H = validate_data(
            estimator, H, reset=reset, allow_nd=True, dtype=[np.float64, np.float32]
        )
    else:
        H, y = validate_data(
            estimator,
            H,
            y,
            reset=reset,
            allow_nd=True,
            dtype=[np.float64, np.float32],
        )
    if H.ndim == 2:
        H = H[:, None, :]
    elif H.ndim != 3:
        raise ValueError(
            f"Expected activations of shape (n_samples, n_components, n_timesteps) "
            f"or (n_samples, n_timesteps); got an array with ndim={H.ndim}."
        )
    if H.size and H.min() < 0:
        raise ValueError(
            f"Negative values in data passed to {name}: activations must be >= 0 "
            f"(smallest value found: {H.min():.3g})."
        )
    return H, y
