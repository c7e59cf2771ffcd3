"""The timing layer: intensity and scaling matrices, and the integrate-and-fire run."""

import numbers

import numpy as np
from sklearn.utils.validation import check_is_fitted

from .._sklearn_compat import validate_params
from ._base import as_matrix, check_ax, component_colors, import_pyplot, new_axes
from ._primitives import plot_activations

_SIMULATION_KEYS = ("drive", "threshold", "potential", "spikes", "codes")


@validate_params(
    {"matrix": ["array-like"], "colorbar": ["boolean"], "label": [str, None]},
    prefer_skip_nested_validation=True,
)
def plot_intensity(matrix, *, ax=None, colorbar=True, label=None, **imshow_kw):
    """Show an intensity or scaling matrix as an image: primitives by time.

    Parameters
    ----------
    matrix : array-like of shape (n_components, n_timesteps)
        One class's matrix, e.g. ``aligner.aligned_intensity_[c]``,
        ``aligner.intensity_[c]``, ``aligner.aligned_scaling_[c]`` of a fitted
        :class:`~shiftnmf.ActivityAligner`, or ``sampler.intensity_[c]``.
    ax : matplotlib Axes, default=None
        Where to draw; None makes a new figure.
    colorbar : bool, default=True
        Add a colour bar beside ``ax``.
    label : str, default=None
        Label of the colour bar.
    **imshow_kw
        Passed to :meth:`matplotlib.axes.Axes.imshow` (``cmap``, ``vmax``...);
        the default colour map is ``"Greys"`` from 0 to the largest value, so
        empty bins are white.

    Returns
    -------
    ax : matplotlib Axes
        Holding one image; rows are primitives (0 on top).

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.plotting import plot_intensity
    >>> I = np.zeros((4, 30))
    >>> I[1, 10:13] = [0.2, 0.6, 0.2]
    >>> ax = plot_intensity(I, label="intensity")
    >>> ax.images[0].get_array().shape
    (4, 30)
    """
    import_pyplot()
    from matplotlib.ticker import MaxNLocator

    M = as_matrix(matrix, "matrix")
    axes = check_ax(ax)
    if axes is None:
        _, axes = new_axes(1, figsize=(7.0, 0.18 * M.shape[0] + 1.5))
    ax = axes[0]
    settings = {
        "cmap": "Greys",
        "vmin": min(0.0, M.min()),
        "vmax": M.max() if M.max() > 0 else 1.0,
        "aspect": "auto",
        "interpolation": "nearest",
    }
    settings.update(imshow_kw)
    image = ax.imshow(M, **settings)
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("time step")
    ax.set_ylabel("primitive")
    if colorbar:
        ax.figure.colorbar(image, ax=ax, label=label, pad=0.01)
    return ax


def plot_integrate_fire(simulation, *, sample=0, ax=None):
    """Show the integrate-and-fire layer generating one sample (Fig. 6).

    Three panels, one row per primitive in each: the drive (the class's aligned
    intensity), the membrane potential of every neuron with the threshold drawn
    for it at each step (grey) and a dot where it fired, and the resulting
    spikes scaled by their amplitudes.

    Parameters
    ----------
    simulation : Bunch
        The result of :meth:`shiftnmf.IntegrateFireSampler.simulate`.
    sample : int, default=0
        Which of the simulated samples to show.
    ax : sequence of 3 matplotlib Axes, default=None
        Where to draw the three panels; None makes a new figure.

    Returns
    -------
    axes : ndarray of 3 matplotlib Axes
        The drive (one image), the potentials (a threshold line and a potential
        line per primitive, one collection of firing dots) and the spikes (one
        collection of stems).

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf import IntegrateFireSampler
    >>> from shiftnmf.plotting import plot_integrate_fire
    >>> H = np.zeros((4, 2, 30))
    >>> H[:, 0, 5] = 1.0
    >>> H[:, 1, 20] = 2.0
    >>> sampler = IntegrateFireSampler(random_state=0).fit(H, ["a"] * 4)
    >>> axes = plot_integrate_fire(sampler.simulate(y="a"))
    >>> len(axes), len(axes[1].lines)
    (3, 4)
    """
    import_pyplot()
    missing = [key for key in _SIMULATION_KEYS if key not in simulation]
    if missing:
        raise ValueError(
            f"simulation lacks {missing}; pass the result of "
            "IntegrateFireSampler.simulate."
        )
    n_samples = np.shape(simulation["drive"])[0]
    if (
        not isinstance(sample, numbers.Integral)
        or isinstance(sample, bool)
        or not -n_samples <= sample < n_samples
    ):
        raise ValueError(
            f"sample must be an integer index into the {n_samples} simulated "
            f"samples; got {sample!r}."
        )
    drive = as_matrix(simulation["drive"][sample], "drive")
    threshold = as_matrix(simulation["threshold"][sample], "threshold")
    potential = as_matrix(simulation["potential"][sample], "potential")
    codes = np.asarray(simulation["codes"][sample], dtype=float)
    n_components, n_timesteps = drive.shape

    axes = check_ax(ax, n_axes=3)
    if axes is None:
        _, axes = new_axes(3, figsize=(7.0, 0.45 * n_components + 2.5), sharex=True)
    plot_intensity(drive, ax=axes[0], colorbar=False)
    axes[0].set_title("drive: aligned intensity", fontsize="medium")
    axes[0].set_xlabel("")

    # Potentials and thresholds share one scale so crossings can be read off.
    scale = 0.8 / max(potential.max(), threshold.max(), 1e-12)
    time = np.arange(n_timesteps)
    colors = component_colors(n_components)
    for k in range(n_components):
        axes[1].plot(time, k + 0.4 - scale * threshold[k], color="0.8", lw=0.5)
        axes[1].plot(time, k + 0.4 - scale * potential[k], color=colors[k], lw=1.2)
    fired_k, fired_t = np.nonzero(codes > 0)
    axes[1].scatter(
        fired_t, fired_k + 0.4 - scale * potential[fired_k, fired_t], c="black", s=8
    )
    axes[1].set_ylim(n_components - 0.5, -0.5)
    axes[1].set_yticks(range(n_components))
    axes[1].tick_params(axis="y", labelsize="x-small")
    axes[1].set_ylabel("primitive")
    axes[1].set_title("membrane potential and threshold", fontsize="medium")

    plot_activations(codes, ax=axes[2])
    axes[2].set_title("spikes scaled by their amplitudes", fontsize="medium")
    return axes


def plot_alignment(aligner):
    """Show each class's event intensity before and after aligning its samples.

    One column per class: on top the intensity of the samples as they came
    (``aligner.intensity_``), below it after the aligner shifted their timing
    (``aligner.aligned_intensity_``), all on one colour scale.

    Parameters
    ----------
    aligner : ActivityAligner
        A fitted :class:`~shiftnmf.ActivityAligner`.

    Returns
    -------
    fig : matplotlib Figure
        With ``2 * n_classes`` image Axes and one shared colour bar.

    See Also
    --------
    plot_intensity : One matrix alone.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf import ActivityAligner
    >>> from shiftnmf.plotting import plot_alignment
    >>> H = np.zeros((4, 2, 30))
    >>> H[np.arange(4), 0, [5, 6, 7, 8]] = 1.0
    >>> aligner = ActivityAligner().fit(H, [0, 0, 1, 1])
    >>> fig = plot_alignment(aligner)
    >>> sum(len(ax.images) for ax in fig.axes)
    4
    """
    check_is_fitted(aligner, ["intensity_", "aligned_intensity_"])
    plt = import_pyplot()
    classes = aligner.classes_
    fig, axes = plt.subplots(
        2,
        len(classes),
        figsize=(3.0 * len(classes) + 0.8, 4.6),
        squeeze=False,
        sharex=True,
        sharey=True,
        layout="constrained",
    )
    vmax = max(aligner.intensity_.max(), aligner.aligned_intensity_.max())
    for column, label in enumerate(classes):
        for row, (matrix, name) in enumerate(
            [(aligner.intensity_, "unaligned"), (aligner.aligned_intensity_, "aligned")]
        ):
            ax = plot_intensity(
                matrix[column], ax=axes[row, column], colorbar=False, vmax=vmax
            )
            ax.set_title(f"class {label}, {name}", fontsize=9)
            if column:
                ax.set_ylabel("")
            if row == 0:
                ax.set_xlabel("")
                ax.tick_params(labelbottom=False)
    fig.suptitle(
        "Share of a class's samples with an event of each primitive at each time "
        "step,\nbefore and after aligning their timing",
        fontsize=9,
    )
    fig.colorbar(axes[0, 0].images[0], ax=axes, label="event intensity")
    return fig
