"""From pen-tip velocities to pen positions, for plotting and shape comparisons."""

from numbers import Real

import numpy as np

from ._sklearn_compat import Number, StrOptions, validate_params
from ._validation import _is_trajectory_list, check_lengths

__all__ = ["velocity_to_position"]

_AFTER_END = ("hold", "nan")


@validate_params(
    {
        "X": ["array-like", list],
        "lengths": ["array-like", None],
        "dt": [Number(Real, 0, None, closed="neither")],
        "after_end": [StrOptions(set(_AFTER_END))],
    },
    prefer_skip_nested_validation=True,
)
def velocity_to_position(X, lengths=None, *, dt=1.0, after_end="hold"):
    """Integrate velocity trajectories into positions (cumulative sum over time).

    ``P[..., t] = dt * sum(V[..., :t + 1])``: the pen starts at the origin just
    before the first step, and each channel is integrated on its own (x
    velocity to x position, and so on).

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps) or \
            (n_samples, n_timesteps), or list of (n_channels, T_i) arrays
        Velocities, zero-padded at the end (as the loaders return them and
        :meth:`ShiftSemiNMF.inverse_transform` produces them). A 2-D array is one
        channel.
    lengths : array-like of int of shape (n_samples,), default=None
        True length of each trajectory; the steps from ``lengths[i]`` on are
        padding and are not integrated, whatever values they hold. None means
        every step is data (zero padding then simply holds the last position).
        Not allowed with list input, whose lengths are known.
    dt : float, default=1.0
        Time step; Character Trajectories is sampled at 200 Hz, but its
        velocities are normalised, so positions are only defined up to scale
        and ``dt=1`` is as good as ``0.005``.
    after_end : {"hold", "nan"}, default="hold"
        What the positions after the end of a trajectory are: held at the last
        position (the pen stays where it stopped), or NaN (plotting libraries
        then draw nothing there). A trajectory of length 0 holds the origin.

    Returns
    -------
    P : ndarray of the same shape as X, or list of (n_channels, T_i) arrays
        Positions; floating point (float32 stays float32). List input gives a
        list of the same lengths.

    See Also
    --------
    generate : Draws new velocity trajectories from a fitted pipeline.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf import velocity_to_position
    >>> V = np.array([[[1.0, 1.0, 0.0, 9.0], [0.0, 2.0, 2.0, 9.0]]])
    >>> velocity_to_position(V, lengths=[3])
    array([[[1., 2., 2., 2.],
            [0., 2., 4., 4.]]])
    >>> velocity_to_position(V, lengths=[3], after_end="nan")[0, 0]
    array([ 1.,  2.,  2., nan])
    """
    if _is_trajectory_list(X):
        if lengths is not None:
            raise ValueError(
                "lengths must be None for a list of trajectories: each array's own "
                "length is used."
            )
        return [_integrate(np.asarray(x)[None], None, dt, after_end)[0] for x in X]
    V = np.asarray(X)
    if not (np.issubdtype(V.dtype, np.integer) or np.issubdtype(V.dtype, np.floating)):
        raise ValueError(
            f"X must be a real numeric array or a list of (n_channels, T_i) arrays; "
            f"got dtype {V.dtype}."
        )
    if V.ndim not in (2, 3):
        raise ValueError(
            "X must have shape (n_samples, n_channels, n_timesteps) or (n_samples, "
            f"n_timesteps); got an array with ndim={V.ndim}."
        )
    V3 = V[:, None, :] if V.ndim == 2 else V
    if lengths is not None:
        lengths = check_lengths(lengths, V3.shape[0], V3.shape[2])
    P = _integrate(V3, lengths, dt, after_end)
    return P[:, 0, :] if V.ndim == 2 else P


def _integrate(V3, lengths, dt, after_end):
    dtype = V3.dtype if np.issubdtype(V3.dtype, np.floating) else np.float64
    V3 = V3.astype(dtype, copy=False)
    inside = None
    if lengths is not None:
        inside = np.arange(V3.shape[2]) < lengths[:, None, None]
    # NaN or inf would silently spoil every later position of the path.
    if not np.all(np.isfinite(V3 if inside is None else np.where(inside, V3, 0))):
        raise ValueError("X contains NaN or infinity inside the trajectories.")
    if inside is None:
        return dt * np.cumsum(V3, axis=-1)
    # Zeroing the padding before the sum makes the positions after the end equal
    # to the last one: that is "hold", and the mask below turns it into "nan".
    P = dt * np.cumsum(np.where(inside, V3, 0), axis=-1)
    if after_end == "nan":
        P = np.where(inside, P, np.nan).astype(dtype, copy=False)
    return P
