"""Input checks and shared drawing helpers of the plotting modules.

matplotlib is imported inside the functions that need it, so that this package
imports without it.
"""

import numbers

import numpy as np

from .._position import velocity_to_position
from .._sklearn_compat import Number, StrOptions
from .._validation import _is_trajectory_list, check_lengths
from ..datasets import character_trajectories_channels

_SPACES = ("pen", "velocity")


# Names of the Character Trajectories channels, in the loader's order; used for
# legends when a caller gives no names.
def import_pyplot():
    """Return :mod:`matplotlib.pyplot`, or raise an ImportError that says how."""
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError(
            "Plotting needs matplotlib: pip install 'shiftnmf[plot]' (or pip "
            "install matplotlib)."
        ) from None
    return plt


# Constraints of the parameters the plotting functions share.
SPACE = [StrOptions(set(_SPACES))]
POSITIVE_INT_OR_NONE = [Number(numbers.Integral, 1, None, closed="left"), None]


def check_ax(ax, n_axes=1):
    """None, or the given Axes as a flat object array of ``n_axes`` Axes.

    A single Axes is accepted when ``n_axes == 1``.
    """
    from matplotlib.axes import Axes

    if ax is None:
        return None
    if isinstance(ax, Axes):
        axes = np.array([ax], dtype=object)
    else:
        try:
            axes = np.asarray(ax, dtype=object).ravel()
        except TypeError:
            axes = np.array([ax], dtype=object)
    if axes.size == 0 or not all(isinstance(a, Axes) for a in axes):
        raise TypeError(
            f"ax must be a matplotlib Axes or a sequence of them; got {ax!r}."
        )
    if axes.size != n_axes:
        raise ValueError(f"ax must hold {n_axes} Axes; got {axes.size}.")
    return axes


def new_axes(n_axes, *, n_cols=1, figsize=None, sharex=False):
    """A new figure with ``n_axes`` Axes on a grid of ``n_cols`` columns.

    Returns the figure and a flat object array of the ``n_axes`` Axes; grid
    cells beyond them are removed. The layout engine keeps labels, titles and
    colour bars from overlapping.
    """
    plt = import_pyplot()
    n_rows = -(-n_axes // n_cols)
    fig, grid = plt.subplots(
        n_rows,
        n_cols,
        figsize=figsize,
        sharex=sharex,
        squeeze=False,
        layout="constrained",
    )
    grid = grid.ravel()
    for extra in grid[n_axes:]:
        extra.remove()
    return fig, np.asarray(grid[:n_axes], dtype=object)


def component_colors(n_components):
    """One colour per primitive, the same in every plot of this package."""
    plt = import_pyplot()
    if n_components <= 10:
        cmap, positions = plt.get_cmap("tab10"), np.arange(n_components) / 10 + 0.05
    elif n_components <= 20:
        cmap, positions = plt.get_cmap("tab20"), np.arange(n_components) / 20 + 0.025
    else:
        cmap, positions = plt.get_cmap("turbo"), np.linspace(0, 1, n_components)
    return [tuple(cmap(p)) for p in positions]


def channel_labels(n_channels, channel_names=None):
    """Names of the channels: given, Character Trajectories', or numbered."""
    if channel_names is None:
        known = character_trajectories_channels()
        if n_channels <= len(known):
            return known[:n_channels]
        return [f"channel {c}" for c in range(n_channels)]
    names = [str(name) for name in channel_names]
    if len(names) != n_channels:
        raise ValueError(
            f"channel_names must have {n_channels} entries, one per channel; got "
            f"{len(names)}."
        )
    return names


def pen_path(velocity):
    """Pen positions ``(2, T + 1)`` of one trajectory ``(n_channels, T)``.

    The origin, where the pen is before the first step, then
    :func:`~shiftnmf.velocity_to_position` of the x and y velocities (the first
    two channels). Trailing zero padding leaves the pen where it stopped.
    """
    velocity = np.asarray(velocity, dtype=float)
    if velocity.ndim != 2 or velocity.shape[0] < 2:
        raise ValueError(
            "Pen space needs at least 2 channels (x and y velocity); got shape "
            f"{velocity.shape}."
        )
    positions = velocity_to_position(velocity[None, :2])[0]
    return np.concatenate([np.zeros((2, 1)), positions], axis=1)


def as_matrix(matrix, name):
    """A non-empty, finite 2-D float array ``(n_components, n_timesteps)``."""
    M = np.asarray(matrix, dtype=float)
    if M.ndim != 2 or 0 in M.shape:
        raise ValueError(
            f"{name} must be a non-empty 2-D array (n_components, n_timesteps) for "
            f"one sample or class; got shape {M.shape}."
        )
    if not np.all(np.isfinite(M)):
        raise ValueError(f"{name} must be finite.")
    return M


def as_codes(codes, name="codes"):
    """One sample's activations as a finite non-negative 2-D float array."""
    H = as_matrix(codes, name)
    if H.min() < 0:
        raise ValueError(
            f"{name} must be non-negative; the smallest value is {H.min():.3g}."
        )
    return H


def as_trajectories(X, lengths=None, name="X"):
    """Trajectories as a list of ``(n_channels, T_i)`` float arrays, padding cut.

    ``X`` follows the package's conventions: ``(n_samples, n_channels,
    n_timesteps)``, ``(n_samples, n_timesteps)`` for one channel, or a list of
    ``(n_channels, T_i)`` arrays; ``lengths`` cuts the padding of array input.
    """
    if _is_trajectory_list(X):
        if lengths is not None:
            raise ValueError(
                f"lengths cannot be combined with a list {name}: its arrays already "
                "have their own lengths."
            )
        trajectories = [np.asarray(x, dtype=float) for x in X]
        if len({x.shape[0] for x in trajectories}) > 1:
            raise ValueError(
                f"All trajectories in {name} must have the same number of channels."
            )
        return trajectories
    X = np.asarray(X, dtype=float)
    if X.ndim == 2:
        X = X[:, None, :]
    if X.ndim != 3 or X.shape[0] == 0:
        raise ValueError(
            f"{name} must have shape (n_samples, n_channels, n_timesteps) or "
            "(n_samples, n_timesteps), or be a list of (n_channels, T_i) arrays, "
            f"with at least one sample; got shape {X.shape}."
        )
    if lengths is None:
        return list(X)
    lengths = check_lengths(lengths, X.shape[0], X.shape[2], minimum=1)
    return [x[:, :n] for x, n in zip(X, lengths, strict=True)]
