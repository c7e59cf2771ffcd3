"""Trajectories over time and in pen space, alone or as a grid of letters per class."""

import numbers

import numpy as np

from .._sklearn_compat import Number, validate_params
from ._base import (
    POSITIVE_INT_OR_NONE,
    SPACE,
    as_trajectories,
    channel_labels,
    check_ax,
    import_pyplot,
    new_axes,
    pen_path,
)


@validate_params(
    {"X": ["array-like", list], "lengths": ["array-like", None], "space": SPACE},
    prefer_skip_nested_validation=True,
)
def plot_trajectories(
    X, lengths=None, *, space="pen", channel_names=None, ax=None, **line_kw
):
    """Plot trajectories as velocity over time or as pen paths.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps) or \
            (n_samples, n_timesteps), or list of (n_channels, T_i) arrays
        Velocity trajectories. For one letter pass ``X[i:i + 1]``.
    lengths : array-like of int of shape (n_samples,), default=None
        True length of each padded sample; the padding is not drawn.
    space : {"pen", "velocity"}, default="pen"
        ``"velocity"`` draws every channel against the time step, one colour per
        channel. ``"pen"`` integrates the x and y velocities (the first two
        channels) into the path of the pen tip, one colour per sample, with a
        dot where the pen starts.
    channel_names : sequence of str, default=None
        Legend entries for the channels in velocity space; by default the
        Character Trajectories names ("x velocity", "y velocity", "pen force").
    ax : matplotlib Axes, default=None
        Where to draw; None makes a new figure.
    **line_kw
        Passed to :meth:`matplotlib.axes.Axes.plot` (e.g. ``alpha``, ``lw``).

    Returns
    -------
    ax : matplotlib Axes
        The Axes drawn on: one line per sample and channel (velocity) or per
        sample (pen), plus one collection of start dots in pen space.

    See Also
    --------
    plot_letter_grid : Letters of several classes side by side.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.plotting import plot_trajectories
    >>> t = np.linspace(0, 2 * np.pi, 50)
    >>> circle = np.stack([-np.sin(t), np.cos(t)])[None] * 0.1
    >>> ax = plot_trajectories(circle, space="pen")
    >>> len(ax.lines)
    1
    >>> ax = plot_trajectories(circle, space="velocity")
    >>> len(ax.lines)
    2
    """
    import_pyplot()
    trajectories = as_trajectories(X, lengths)
    axes = check_ax(ax)
    if axes is None:
        _, axes = new_axes(1, figsize=(6.0, 3.5) if space == "velocity" else (4, 4))
    ax = axes[0]

    if space == "velocity":
        n_channels = trajectories[0].shape[0]
        names = channel_labels(n_channels, channel_names)
        for i, x in enumerate(trajectories):
            for c in range(n_channels):
                ax.plot(
                    x[c],
                    color=f"C{c}",
                    label=names[c] if i == 0 else None,
                    **line_kw,
                )
        ax.set_xlabel("time step")
        ax.set_ylabel("velocity")
        ax.legend(loc="best", fontsize="small")
        return ax

    starts = []
    for x in trajectories:
        path = pen_path(x)
        (line,) = ax.plot(path[0], path[1], **line_kw)
        starts.append((path[0, 0], path[1, 0], line.get_color()))
    ax.scatter(
        [s[0] for s in starts], [s[1] for s in starts], c=[s[2] for s in starts], s=12
    )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x position")
    ax.set_ylabel("y position")
    return ax


@validate_params(
    {"n_per_class": POSITIVE_INT_OR_NONE}, prefer_skip_nested_validation=True
)
def plot_letter_grid(
    X,
    y,
    *,
    reference=None,
    classes=None,
    n_per_class=None,
    color="C0",
    reference_color="black",
    ax=None,
    **line_kw,
):
    """Draw letters in pen space on a grid: one column per class.

    Generated letters fill the rows of their class's column; real letters given
    as ``reference`` go in a top row of their own, in another colour, so every
    class's samples sit below a real example (the layout of Fig. 8 of the
    method's paper). All letters share one scale, so sizes can be compared;
    each is centred in its cell.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps), or list of \
            (n_channels, T_i) arrays
        Velocity trajectories (e.g. from :func:`shiftnmf.generate`); trailing
        zero padding leaves the pen still and needs no lengths.
    y : array-like of shape (n_samples,)
        Class of each letter.
    reference : tuple (X_ref, y_ref), default=None
        Real letters; the first one of each class is drawn in the top row.
    classes : sequence, default=None
        Classes to show, in this order; by default the sorted classes of ``y``.
        A class without letters leaves its column empty.
    n_per_class : int, default=None
        Most letters drawn per class (the first ones); by default all.
    color, reference_color : matplotlib colour, default="C0", "black"
        Colours of the letters of ``X`` and of the reference letters.
    ax : matplotlib Axes, default=None
        Where to draw; None makes a new figure sized to the grid.
    **line_kw
        Passed to :meth:`matplotlib.axes.Axes.plot`.

    Returns
    -------
    ax : matplotlib Axes
        One line per letter drawn, the class names as column labels.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.plotting import plot_letter_grid
    >>> rng = np.random.RandomState(0)
    >>> X = rng.standard_normal((6, 2, 40))
    >>> y = np.array(["a", "a", "b", "b", "b", "c"])
    >>> ax = plot_letter_grid(X, y, reference=(X[:3], ["a", "b", "c"]))
    >>> len(ax.lines)
    9
    """
    import_pyplot()
    letters = as_trajectories(X)
    y = np.asarray(y)
    if y.shape != (len(letters),):
        raise ValueError(
            f"y must have shape ({len(letters)},), one label per letter; got shape "
            f"{y.shape}."
        )
    if reference is not None:
        if not isinstance(reference, (tuple, list)) or len(reference) != 2:
            raise ValueError("reference must be a pair (X_ref, y_ref).")
        reference_letters = as_trajectories(reference[0], name="X_ref")
        reference_y = np.asarray(reference[1])
        if reference_y.shape != (len(reference_letters),):
            raise ValueError(
                f"y_ref must have shape ({len(reference_letters)},), one label per "
                f"reference letter; got shape {reference_y.shape}."
            )
    classes = np.unique(y) if classes is None else np.asarray(classes)
    if classes.ndim != 1 or classes.size == 0:
        raise ValueError(f"classes must be a non-empty sequence; got {classes!r}.")

    # cells[(row, column)] = path; row 0 is the reference row when there is one.
    cells = {}
    top = 0 if reference is None else 1
    for column, label in enumerate(classes):
        if reference is not None:
            matches = np.flatnonzero(reference_y == label)
            if matches.size:
                cells[0, column] = (pen_path(reference_letters[matches[0]]), True)
        members = np.flatnonzero(y == label)[:n_per_class]
        for row, i in enumerate(members, start=top):
            cells[row, column] = (pen_path(letters[i]), False)
    n_rows = 1 + max((row for row, _ in cells), default=0)

    axes = check_ax(ax)
    if axes is None:
        width = min(0.75 * len(classes) + 0.5, 16.0)
        _, axes = new_axes(1, figsize=(width, 0.75 * n_rows + 0.6))
    ax = axes[0]
    extent = max(
        (np.ptp(path, axis=1).max() for path, _ in cells.values()), default=1.0
    )
    # A cell is 1 unit wide; the largest letter fills 85% of it.
    scale = 0.85 / extent if extent > 0 else 1.0
    for (row, column), (path, is_reference) in cells.items():
        centre = (path.max(axis=1) + path.min(axis=1)) / 2
        xy = (path - centre[:, None]) * scale
        ax.plot(
            column + xy[0],
            -row + xy[1],
            color=reference_color if is_reference else color,
            **line_kw,
        )
    ax.set_xlim(-0.5, len(classes) - 0.5)
    ax.set_ylim(-n_rows + 0.5, 0.5)
    ax.set_aspect("equal")
    ax.set_xticks(range(len(classes)), [str(c) for c in classes])
    ax.xaxis.tick_top()
    ax.set_yticks([])
    for side in ax.spines.values():
        side.set_visible(False)
    return ax


@validate_params(
    {
        "X": ["array-like"],
        "examples": ["array-like", None],
        "n_cols": [Number(numbers.Integral, 1, None, closed="left")],
        "space": SPACE,
        "channel_names": ["array-like", None],
    },
    prefer_skip_nested_validation=True,
)
def plot_generated_letters(
    X, label, *, examples=None, n_cols=5, space="pen", channel_names=None
):
    """Draw generated movements of one class, below real ones of the class.

    One movement per panel: the real ``examples`` (black in pen space) in the
    top row, then the generated ones row after row. In pen space (letters) a
    panel is the pen path, with a red dot where the pen starts; in velocity
    space (any other recording) it is every channel over time, one colour
    per channel. Every panel has the same scale, so sizes can be compared.

    Parameters
    ----------
    X : array-like of shape (n_samples, n_channels, n_timesteps)
        Generated trajectories (e.g. from :func:`shiftnmf.generate`).
    label : object
        Their class, for the title.
    examples : array-like of shape (n_examples, n_channels, n_timesteps), \
default=None
        Real movements of the class; the first ``n_cols`` are drawn. None or
        an empty array leaves out the top row.
    n_cols : int, default=5
        Panels per row.
    space : {"pen", "velocity"}, default="pen"
        ``"pen"`` integrates the first two channels (x and y velocity) into
        the pen's path; ``"velocity"`` draws the channels as they are, for
        recordings that are not pen velocities (accelerometers, joint angles,
        positions) or have one channel.
    channel_names : sequence of str, default=None
        Legend entries of the channels in velocity space; by default the
        Character Trajectories names for up to three channels, else numbered.

    Returns
    -------
    fig : matplotlib Figure
        One Axes per panel; the first Axes of each part is labelled "real" or
        "generated".

    See Also
    --------
    plot_letter_grid : Letters of several classes, one column each.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.plotting import plot_generated_letters
    >>> X = np.random.RandomState(0).standard_normal((3, 2, 40))
    >>> fig = plot_generated_letters(X, "a", examples=X[:2])
    >>> sum(len(ax.lines) for ax in fig.axes)  # a path and a start dot each
    10
    >>> fig = plot_generated_letters(X, "a", examples=X[:2], space="velocity")
    >>> sum(len(ax.lines) for ax in fig.axes)  # a line per channel
    10
    """
    plt = import_pyplot()
    letters = as_trajectories(X)
    real = []
    if examples is not None and len(examples):
        real = as_trajectories(examples, name="examples")[:n_cols]
    n_cols = min(n_cols, max(len(letters), len(real)))
    n_rows = int(np.ceil(len(letters) / n_cols)) + bool(real)
    pen = space == "pen"
    width, height = (1.6, 1.6) if pen else (2.4, 1.4)
    fig, axes = plt.subplots(
        n_rows,
        n_cols,
        figsize=(width * n_cols + 0.6, height * n_rows + 0.5),
        squeeze=False,
    )
    first = n_cols if real else 0
    cells = [(ax, None, False) for ax in axes.ravel()]
    cells[: len(real)] = [(axes[0, i], x, True) for i, x in enumerate(real)]
    for i, x in enumerate(letters):
        cells[first + i] = (axes.ravel()[first + i], x, False)
    drawn = [x for _, x, _ in cells if x is not None]
    if pen:
        paths = [pen_path(x) for x in drawn]
        half = max(np.ptp(path, axis=1).max() for path in paths) / 2 * 1.1 or 1.0
    else:
        names = channel_labels(drawn[0].shape[0], channel_names)
        top = max(np.abs(x).max() for x in drawn) * 1.05 or 1.0
    for ax, x, is_real in cells:
        ax.set_xticks([])
        ax.set_yticks([])
        if x is None:
            ax.axis("off")
            continue
        if pen:
            _draw_pen(ax, pen_path(x), half, "black" if is_real else "C0")
        else:
            for c, (channel, name) in enumerate(zip(x, names, strict=True)):
                ax.plot(channel, color=f"C{c}", lw=0.8, label=name)
            ax.set_ylim(-top, top)
    if real:
        axes[0, 0].set_ylabel("real", fontsize=10)
    axes[first // n_cols, 0].set_ylabel("generated", fontsize=10)
    if not pen:
        axes[0, 0].legend(fontsize=6, loc="upper right")
    what = "pen paths" if pen else "channels over time"
    fig.suptitle(
        f"Class {label}: {what}"
        + (" of real movements (top row) and" if real else " of")
        + f" {len(letters)} generated ones"
        + ("; the red dot is where the pen starts" if pen else ""),
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def _draw_pen(ax, path, half, color):
    centre = (path.max(axis=1) + path.min(axis=1)) / 2
    ax.set_aspect("equal")
    ax.plot(*path, color=color, lw=1.2)
    ax.plot(*path[:, :1], "o", color="C3", ms=3)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
