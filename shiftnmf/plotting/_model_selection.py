"""Plot of the criteria for choosing the number of primitives."""

import numpy as np
import pandas as pd

from ._base import import_pyplot


def _as_frame(results):
    """The columns to plot, from select_n_components' table or a cv_results_."""
    if isinstance(results, pd.DataFrame):
        missing = {"n_components", "mean_error"} - set(results.columns)
        if missing:
            raise ValueError(
                f"results lacks the columns {sorted(missing)}; pass the table of "
                "select_n_components or a search's cv_results_."
            )
        return results.sort_values("n_components")
    if isinstance(results, dict):
        keys = [
            k for k in results if k.startswith("param_") and k.endswith("n_components")
        ]
        if len(keys) != 1 or "mean_test_score" not in results:
            raise ValueError(
                "A cv_results_ dict needs one searched parameter ending in "
                "'n_components' and a single metric (mean_test_score)."
            )
        frame = pd.DataFrame(
            {
                "n_components": np.asarray(results[keys[0]], dtype=int),
                "mean_error": -np.asarray(results["mean_test_score"], dtype=float),
                "std_error": np.asarray(results["std_test_score"], dtype=float),
            }
        )
        # Restarts or other parameters: each K shown with its best candidate.
        best = frame.groupby("n_components")["mean_error"].idxmin()
        return frame.loc[best].sort_values("n_components")
    raise TypeError(
        "results must be the DataFrame of select_n_components or a search's "
        f"cv_results_ dict; got {type(results).__name__}."
    )


def plot_model_selection(results, *, chosen=None, ax=None):
    """Held-out error (and primitive stability) against the number of primitives.

    Parameters
    ----------
    results : pandas.DataFrame or dict
        The table of :func:`shiftnmf.model_selection.select_n_components`, or
        the ``cv_results_`` of a search over ``n_components`` scored with
        :func:`~shiftnmf.model_selection.reconstruction_scorer` (each ``K``
        drawn with its best candidate).
    chosen : int, default=None
        ``K`` to mark with a vertical line. By default the table's chosen row,
        if any.
    ax : matplotlib Axes, default=None
        Where to draw the error; a new figure by default. The stability, when
        present, goes on a twin axis sharing the ``K`` axis.

    Returns
    -------
    ax : matplotlib Axes
        The error axis.
    stability_ax : matplotlib Axes or None
        The twin axis of the stability, None without a ``stability`` column.

    Raises
    ------
    ImportError
        If matplotlib is not installed (the ``plot`` extra).

    Examples
    --------
    >>> import pandas as pd
    >>> from shiftnmf.plotting import plot_model_selection
    >>> table = pd.DataFrame({"n_components": [1, 2, 3],
    ...                       "mean_error": [9.0, 2.0, 1.9],
    ...                       "stability": [0.9, 0.99, 0.8]})
    >>> ax, stability_ax = plot_model_selection(table, chosen=2)
    >>> ax.get_xlabel()
    'number of primitives K'
    """
    plt = import_pyplot()
    frame = _as_frame(results)
    if chosen is None and "chosen" in frame.columns and frame["chosen"].any():
        chosen = int(frame.loc[frame["chosen"], "n_components"].iloc[0])
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 3.2))
    k = frame["n_components"].to_numpy()
    error = frame["mean_error"].to_numpy()
    spread = frame["std_error"].to_numpy() if "std_error" in frame else None
    ax.errorbar(k, error, yerr=spread, marker="o", color="C0", capsize=3)
    ax.set_xlabel("number of primitives K")
    ax.set_ylabel("held-out error per sample", color="C0")
    stability_ax = None
    if "stability" in frame.columns:
        stability_ax = ax.twinx()
        stability_ax.plot(k, frame["stability"].to_numpy(), marker="s", color="C1")
        stability_ax.set_ylabel("primitive stability", color="C1")
    if chosen is not None:
        ax.axvline(chosen, color="0.5", linestyle="--", label=f"chosen K = {chosen}")
        ax.legend(loc="upper center", fontsize=8)
    return ax, stability_ax
