"""Dask arrays, chunk by chunk, for the optional ``distributed`` extra.

Every sample is encoded (and reconstructed) on its own, so an array chunked
along its samples maps onto its chunks: each becomes one task that calls the
estimator's public in-memory method on a NumPy block, wherever dask runs it.
The model travels with the tasks (it holds only the small primitives).
Learning from a batch needs only sums over its samples
(:class:`~shiftnmf.primitives._online.BatchStats`), so each chunk is encoded
and summarised where it lies (:func:`~shiftnmf.primitives._online.batch_stats`)
and only the sums, a few MB, travel and are added up in a tree. The
estimator passes what these functions need of its state (its layout, its
channels); they set none of it. dask is imported only once a dask array is
seen, never with the package.
"""

import sys

import numpy as np
from sklearn.utils.validation import check_array

from . import _alpha_max, _online

# Partial sums combined per task in the reduction tree of batch_stats.
_FAN_IN = 8


def is_dask_array(X):
    """Whether ``X`` is a dask array (without importing dask if it is not loaded)."""
    if "dask.array" not in sys.modules:
        return False
    import dask.array as da

    return isinstance(X, da.Array)


def _float_dtype(X):
    return X.dtype if X.dtype in (np.float32, np.float64) else np.dtype(np.float64)


def _check_shape(X, layout, name, *, n_rows, what, shape):
    """ValueError unless ``X`` has the dimensions of a model fitted on ``layout``."""
    two_d = layout == "2d"
    if X.ndim != (2 if two_d else 3):
        raise ValueError(
            f"{name} was fitted on "
            f"{'2-D' if two_d else '3-D'} input; got a {X.ndim}-D dask array of "
            f"{what}. Expected {shape}."
        )
    if X.shape[1] != n_rows:
        raise ValueError(
            f"The dask array of {what} has {X.shape[1]} on axis 1, but "
            f"{name} expects {n_rows}: {shape}."
        )


def check_batch(X, atom_length, name, *, fitted=None):
    """Check a dask batch's shape for partial_fit.

    ``fitted`` is ``(layout, n_features_in_)`` of the model fitted already
    (None: ``X`` is the first batch). ``name`` is the estimator's, for the
    messages. Returns ``(layout, n_features, n_channels, dtype)``.
    """
    if fitted is None:
        if X.ndim not in (2, 3):
            raise ValueError(
                "Expected trajectories of shape (n_samples, n_channels, n_timesteps) "
                f"or (n_samples, n_timesteps); got a dask array with ndim={X.ndim}."
            )
        layout, n_features = "2d" if X.ndim == 2 else "3d", X.shape[1]
    else:
        layout, n_features = fitted
        _check_shape(
            X, layout, name, n_rows=n_features, what="trajectories",
            shape=_trajectory_shape(layout),
        )  # fmt: skip
    if X.shape[-1] < atom_length:
        raise ValueError(
            f"Trajectories have n_timesteps = {X.shape[-1]}, fewer than "
            f"atom_length = {atom_length}; each series must be at least "
            "as long as a primitive."
        )
    return layout, n_features, 1 if X.ndim == 2 else X.shape[1], _float_dtype(X)


def _chunk_stats(block, W, terms, name, options):
    # The batch's shape was checked; its values are checked here, where they are.
    X = check_array(
        block, allow_nd=True, dtype=[np.float64, np.float32], estimator=name,
        input_name="X",
    )  # fmt: skip
    X3 = X[:, None, :] if X.ndim == 2 else X
    return _online.batch_stats(X3, W.astype(X3.dtype, copy=False), terms, **options)


def batch_stats(X, W, terms, name, **options):
    """The :class:`~shiftnmf.primitives._online.BatchStats` of dask batch ``X``.

    Each chunk is encoded with primitives ``W`` as
    :func:`~shiftnmf.primitives._online.batch_stats` does with ``terms`` and
    ``options``; ``name`` is the estimator's, for the messages.
    """
    import dask

    blocks = _whole_samples(X).to_delayed().ravel()
    parts = [
        dask.delayed(_chunk_stats)(block, W, terms, name, options) for block in blocks
    ]
    while len(parts) > 1:
        parts = [
            dask.delayed(_online.BatchStats.combine)(parts[i : i + _FAN_IN])
            for i in range(0, len(parts), _FAN_IN)
        ]
    return parts[0].compute()


def alpha_max(X, atom_length):
    """:func:`~shiftnmf.primitives._alpha_max.alpha_max` of dask array ``X``.

    Each chunk's largest window norm is computed where it lies; only one
    number per chunk travels.
    """
    import dask

    X = _whole_samples(X if X.ndim == 3 else X[:, None, :])
    blocks = X.to_delayed().ravel()
    parts = [dask.delayed(_alpha_max.alpha_max)(block, atom_length) for block in blocks]
    return max(dask.compute(*parts))


def _trajectory_shape(layout):
    if layout == "2d":
        return "(n_samples, n_timesteps) with the time steps seen in fit"
    return "(n_samples, n_channels, n_timesteps) with the channels seen in fit"


def _whole_samples(X):
    """``X`` with every axis but the first in one chunk (samples stay whole)."""
    return X.rechunk({axis: -1 for axis in range(1, X.ndim)})


def transform(estimator, X, layout):
    """The codes of dask array ``X``: a dask array ``(N, K, T)``, chunked as ``X``.

    Each chunk is encoded by the fitted ``estimator``'s ``transform``;
    ``layout`` is the one it was fitted on.
    """
    _check_shape(
        X, layout, type(estimator).__name__, n_rows=estimator.n_features_in_,
        what="trajectories", shape=_trajectory_shape(layout),
    )  # fmt: skip
    X = _whole_samples(X)
    K = estimator.n_components
    chunks = (X.chunks[0], (K,), X.chunks[-1])
    new_axis = [1] if X.ndim == 2 else None
    return X.map_blocks(
        estimator.transform, dtype=_float_dtype(X), chunks=chunks, new_axis=new_axis,
        meta=np.empty((0, 0, 0), _float_dtype(X)),
    )  # fmt: skip


def inverse_transform(estimator, H, layout):
    """The trajectories of dask activations ``H``, chunked as ``H`` along samples.

    Each chunk goes through the fitted ``estimator``'s ``inverse_transform``;
    ``layout`` is the one it was fitted on.
    """
    K = estimator.n_components
    if H.ndim != 3 or H.shape[1] != K:
        raise ValueError(
            "Activations must have shape (n_samples, n_components="
            f"{K}, n_timesteps); got a dask array of shape {H.shape}."
        )
    H = _whole_samples(H)
    dtype = _float_dtype(H)
    if layout == "2d":
        chunks, drop_axis, meta = (H.chunks[0], H.chunks[2]), 1, np.empty((0, 0))
    else:
        D = estimator.components_.shape[1]
        chunks, drop_axis = (H.chunks[0], (D,), H.chunks[2]), None
        meta = np.empty((0, 0, 0))
    return H.map_blocks(
        estimator.inverse_transform, dtype=dtype, chunks=chunks,
        drop_axis=drop_axis, meta=meta.astype(dtype),
    )  # fmt: skip
