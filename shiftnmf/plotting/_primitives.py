"""The primitive layer: primitives, their codes, and letters rebuilt from parts."""

import numbers

import numpy as np
from sklearn.utils.validation import check_is_fitted

from .._sklearn_compat import Number, validate_params
from ._base import (
    POSITIVE_INT_OR_NONE,
    SPACE,
    as_codes,
    channel_labels,
    check_ax,
    component_colors,
    import_pyplot,
    new_axes,
    pen_path,
)

_LINESTYLES = ("-", "--", ":", "-.")


def _components(model):
    """``components_`` of a fitted model, or the array itself."""
    if hasattr(model, "get_params"):
        check_is_fitted(model, "components_")
        model = model.components_
    W = np.asarray(model, dtype=float)
    if W.ndim != 3 or 0 in W.shape:
        raise ValueError(
            "components must be a fitted ShiftSemiNMF or an array of shape "
            f"(n_components, n_channels, atom_length); got shape {W.shape}."
        )
    return W


@validate_params(
    {"space": SPACE, "n_cols": POSITIVE_INT_OR_NONE},
    prefer_skip_nested_validation=True,
)
def plot_primitives(
    components, *, space="pen", n_cols=None, channel_names=None, ax=None
):
    """Draw every primitive in its own panel, in velocity or pen space.

    Parameters
    ----------
    components : ShiftSemiNMF or array-like of shape (n_components, \
            n_channels, atom_length)
        A fitted model, or its ``components_``.
    space : {"pen", "velocity"}, default="pen"
        ``"pen"`` integrates each primitive's x and y velocities into the
        stroke it adds to a letter (a dot marks its start); ``"velocity"`` draws
        its channels against the lag (solid, dashed, dotted, ... per channel).
    n_cols : int, default=None
        Panels per row of a new figure; by default up to 10.
    channel_names : sequence of str, default=None
        Legend entries for the channels in velocity space.
    ax : sequence of n_components matplotlib Axes, default=None
        One Axes per primitive; None makes a new figure.

    Returns
    -------
    axes : ndarray of matplotlib Axes of shape (n_components,)
        Primitive ``k`` is in ``axes[k]``, in the colour other plots of this
        module give it.

    See Also
    --------
    plot_reconstruction : A letter rebuilt from these primitives.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.plotting import plot_primitives
    >>> W = np.random.RandomState(0).standard_normal((3, 2, 16))
    >>> axes = plot_primitives(W, space="velocity")
    >>> len(axes), len(axes[0].lines)
    (3, 2)
    """
    import_pyplot()
    W = _components(components)
    n_components, n_channels, _ = W.shape
    axes = check_ax(ax, n_axes=n_components)
    if axes is None:
        n_cols = min(n_components, 10) if n_cols is None else n_cols
        n_rows = -(-n_components // n_cols)
        _, axes = new_axes(
            n_components, n_cols=n_cols, figsize=(1.4 * n_cols, 1.5 * n_rows + 0.3)
        )
    colors = component_colors(n_components)
    names = channel_labels(n_channels, channel_names)
    for k, (a, w) in enumerate(zip(axes, W, strict=True)):
        if space == "pen":
            path = pen_path(w)
            a.plot(path[0], path[1], color=colors[k], lw=2)
            a.plot(path[0, :1], path[1, :1], "o", color=colors[k], ms=3)
            a.set_aspect("equal", adjustable="datalim")
        else:
            for c in range(n_channels):
                a.plot(
                    w[c],
                    color=colors[k],
                    ls=_LINESTYLES[c % len(_LINESTYLES)],
                    label=names[c],
                )
        a.set_title(str(k), fontsize="small")
        a.set_xticks([])
        a.set_yticks([])
    if space == "velocity":
        axes[0].legend(fontsize="x-small", loc="best")
    return axes


def _parts(model, x, codes):
    """Each primitive's contribution to one reconstructed trajectory.

    Returns ``(codes, active, parts, support)``: the validated codes, the
    primitives with at least one activation, their contributions ``(n_active,
    n_channels, T)`` and where each is non-zero (within ``atom_length`` steps
    after one of its activations).
    """
    n_components = model.components_.shape[0]
    if codes is None:
        codes = model.transform(x[None])[0]
    codes = as_codes(codes)
    if codes.shape != (n_components, x.shape[1]):
        raise ValueError(
            f"codes must have shape (n_components={n_components}, n_timesteps="
            f"{x.shape[1]}); got {codes.shape}."
        )
    active = np.flatnonzero(codes.max(axis=1) > 0)
    if active.size == 0:
        empty = np.zeros((0, *x.shape))
        return codes, active, empty, empty[:, 0].astype(bool)
    single = np.zeros((active.size, n_components, x.shape[1]))
    single[np.arange(active.size), active] = codes[active]
    parts = np.asarray(model.inverse_transform(single), dtype=float)
    atom_length = model.components_.shape[2]
    support = np.array(
        [
            np.convolve(codes[k] > 0, np.ones(atom_length))[: x.shape[1]] > 0
            for k in active
        ]
    )
    return codes, active, parts, support


@validate_params(
    {"x": ["array-like"], "codes": ["array-like", None], "space": SPACE},
    prefer_skip_nested_validation=True,
)
def plot_reconstruction(
    model, x, *, codes=None, space="velocity", channel_names=None, ax=None
):
    """Show one trajectory rebuilt from coloured primitive parts.

    In velocity space, each channel gets a band: the data (black), its
    reconstruction (grey, dashed) and every active primitive's contribution in
    the primitive's colour; the activations are vertical lines at their onsets,
    as tall as their amplitude relative to the largest. In pen space the
    reconstructed letter is coloured, step by step, by the primitive that
    contributes the most velocity there, over the real letter (dashed), with a
    dot where each activation starts a primitive (Fig. 3 of the method's
    paper).

    Parameters
    ----------
    model : ShiftSemiNMF
        A model fitted on 3-D trajectories ``(n_samples, n_channels,
        n_timesteps)``.
    x : array-like of shape (n_channels, n_timesteps)
        One trajectory, without its padding.
    codes : array-like of shape (n_components, n_timesteps), default=None
        Its activations; by default ``model.transform(x[None])[0]``.
    space : {"velocity", "pen"}, default="velocity"
        Which view to draw.
    channel_names : sequence of str, default=None
        Labels of the channel bands in velocity space.
    ax : matplotlib Axes, default=None
        Where to draw; None makes a new figure.

    Returns
    -------
    ax : matplotlib Axes
        Velocity space: per channel a data line, a reconstruction line and one
        line per active primitive, and one collection of activation lines. Pen
        space: the real letter, a coloured collection for the reconstruction
        and a collection of onset dots.

    See Also
    --------
    plot_activations : The codes alone, as a raster.

    Examples
    --------
    >>> from shiftnmf import ShiftSemiNMF
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.plotting import plot_reconstruction
    >>> data = make_motion_primitives(n_samples=10, random_state=0)
    >>> model = ShiftSemiNMF(n_components=3, atom_length=16, max_iter=20, tol=0,
    ...                      random_state=0).fit(data.data)
    >>> ax = plot_reconstruction(model, data.data[0], space="pen")
    >>> len(ax.lines), len(ax.collections)
    (1, 2)
    """
    import_pyplot()
    from matplotlib.collections import LineCollection

    check_is_fitted(model, "components_")
    W = model.components_
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[0] != W.shape[1]:
        raise ValueError(
            f"x must be one trajectory of shape (n_channels={W.shape[1]}, "
            f"n_timesteps); got shape {x.shape}."
        )
    codes, active, parts, support = _parts(model, x, codes)
    colors = component_colors(W.shape[0])
    axes = check_ax(ax)
    if axes is None:
        _, axes = new_axes(1, figsize=(7.0, 4.0) if space == "velocity" else (4, 4))
    ax = axes[0]
    reconstruction = parts.sum(axis=0)

    if space == "velocity":
        n_channels, n_timesteps = x.shape
        spacing = 1.2 * max(np.ptp(x, axis=1).max(), np.ptp(reconstruction), 1e-12)
        names = channel_labels(n_channels, channel_names)
        for c in range(n_channels):
            shift = -c * spacing
            ax.plot(x[c] + shift, color="black", lw=1.2)
            ax.plot(reconstruction[c] + shift, color="0.5", lw=1.2, ls="--")
            for part, where, k in zip(parts, support, active, strict=True):
                ax.plot(np.where(where, part[c], np.nan) + shift, color=colors[k])
        onsets = np.nonzero(codes > 0)
        height = codes[onsets] / codes.max() if onsets[0].size else np.zeros(0)
        bottom = -(n_channels - 0.5) * spacing
        ax.vlines(
            onsets[1],
            bottom,
            bottom + height * 0.5 * spacing,
            colors=[colors[k] for k in onsets[0]],
            lw=2,
        )
        ax.set_yticks(-np.arange(n_channels) * spacing, names)
        ax.set_xlim(0, n_timesteps - 1)
        ax.set_xlabel("time step")
        return ax

    path = pen_path(x)
    ax.plot(path[0], path[1], color="black", lw=1, ls="--")
    rebuilt = pen_path(reconstruction)
    segments = np.stack([rebuilt[:, :-1].T, rebuilt[:, 1:].T], axis=1)
    if active.size:
        speed = np.linalg.norm(np.where(support[:, None], parts, 0.0)[:, :2], axis=1)
        owner = active[np.argmax(speed, axis=0)]
        segment_colors = [colors[k] for k in owner]
    else:
        segment_colors = ["0.5"]
    ax.add_collection(LineCollection(segments, colors=segment_colors, lw=2.5))
    onset_k, onset_t = np.nonzero(codes > 0)
    ax.scatter(
        rebuilt[0, onset_t],
        rebuilt[1, onset_t],
        c=[colors[k] for k in onset_k],
        s=18,
        edgecolors="black",
        linewidths=0.5,
        zorder=3,
    )
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x position")
    ax.set_ylabel("y position")
    return ax


@validate_params(
    {
        "codes": ["array-like"],
        "threshold": [Number(numbers.Real, 0, np.inf, closed="left")],
    },
    prefer_skip_nested_validation=True,
)
def plot_activations(codes, *, threshold=0.0, ax=None):
    """Draw one sample's activations as a raster: a row per primitive.

    Every activation above ``threshold`` is a vertical stem on its primitive's
    row, at its onset and as tall as its amplitude relative to the largest
    (0.8 of a row for the largest). Spike-like codes show as isolated stems;
    codes without competition as smeared runs of stems.

    Parameters
    ----------
    codes : array-like of shape (n_components, n_timesteps)
        Non-negative activations of one sample, e.g. ``model.transform(X)[i]``.
    threshold : float, default=0.0
        Only activations strictly greater than it are drawn.
    ax : matplotlib Axes, default=None
        Where to draw; None makes a new figure.

    Returns
    -------
    ax : matplotlib Axes
        With one collection holding a stem per activation drawn.

    See Also
    --------
    shiftnmf.activations_to_events : The same activations as a table.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.plotting import plot_activations
    >>> H = np.zeros((3, 20))
    >>> H[0, 2], H[2, 10], H[2, 15] = 1.0, 0.5, 2.0
    >>> ax = plot_activations(H)
    >>> len(ax.collections[0].get_segments())
    3
    """
    import_pyplot()
    H = as_codes(codes)
    n_components, n_timesteps = H.shape
    axes = check_ax(ax)
    if axes is None:
        _, axes = new_axes(1, figsize=(7.0, 0.2 * n_components + 1.2))
    ax = axes[0]
    colors = component_colors(n_components)
    k, t = np.nonzero(H > threshold)
    height = 0.8 * H[k, t] / H.max() if k.size else np.zeros(0)
    # Row k spans k - 0.5 (top) to k + 0.5 on the inverted axis: stems grow up
    # from a baseline near the bottom of the row.
    ax.vlines(t, k + 0.4 - height, k + 0.4, colors=[colors[i] for i in k], lw=2)
    ax.set_xlim(-0.5, n_timesteps - 0.5)
    ax.set_ylim(n_components - 0.5, -0.5)
    ax.set_yticks(range(n_components))
    ax.tick_params(axis="y", labelsize="x-small")
    ax.set_xlabel("time step")
    ax.set_ylabel("primitive")
    return ax


def plot_primitive_match(true_components, components):
    """Draw known primitives beside the learned ones that match them.

    Each true primitive is paired with a learned one by
    :func:`~shiftnmf.metrics.match_primitives`; the learned one is drawn at the
    lag where it matches best (the model is shift-invariant, so a learned
    primitive may be its partner shifted in time). One column per pair, one
    row per channel.

    Parameters
    ----------
    true_components : array-like of shape (n_true, n_channels, atom_length)
        The primitives that generated the data, e.g. ``components`` of
        :func:`~shiftnmf.datasets.make_motion_primitives`.
    components : ShiftSemiNMF or array-like of shape (n_components, \
n_channels, atom_length)
        A fitted model, or its ``components_``.

    Returns
    -------
    fig : matplotlib Figure
        Each panel holds the true primitive (grey) and its learned partner
        (blue); the column titles give the partner's index and similarity.

    See Also
    --------
    plot_primitives : The learned primitives alone.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.plotting import plot_primitive_match
    >>> W = np.random.RandomState(0).standard_normal((2, 2, 10))
    >>> fig = plot_primitive_match(W, W[::-1])
    >>> [ax.get_title() for ax in fig.axes[:2]]
    ['primitive 1 (similarity 1.00)', 'primitive 0 (similarity 1.00)']
    """
    from ..metrics import match_primitives, primitive_similarity

    plt = import_pyplot()
    W_true = _components(true_components)
    W = _components(components)
    index_true, index_learned, similarity = match_primitives(W_true, W)
    _, lag = primitive_similarity(W_true, W, return_lags=True)
    n_channels, length = W_true.shape[1:]
    fig, axes = plt.subplots(
        n_channels,
        len(index_true),
        figsize=(2.2 * len(index_true), 1.8 * n_channels),
        squeeze=False,
        sharey=True,
    )
    for column, (i, j, s) in enumerate(
        zip(index_true, index_learned, similarity, strict=True)
    ):
        shifted = np.arange(W.shape[2]) + lag[i, j]
        for d in range(n_channels):
            ax = axes[d, column]
            ax.plot(np.arange(length), W_true[i, d], color="0.6", label="true")
            ax.plot(shifted, W[j, d], color="C0", label="learned")
            if d == 0:
                ax.set_title(f"primitive {j} (similarity {s:.2f})", fontsize=9)
    axes[0, 0].legend(fontsize=8)
    for d in range(n_channels):
        axes[d, 0].set_ylabel(f"channel {d}")
    for ax in axes[-1]:
        ax.set_xlabel("time step")
    fig.tight_layout()
    return fig
