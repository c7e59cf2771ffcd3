"""Whether activations stay isolated spikes."""

from numbers import Integral

import numpy as np

from .._sklearn_compat import Interval, validate_params


@validate_params(
    {"H": ["array-like"], "radius": [Interval(Integral, 0, None, closed="left")]},
    prefer_skip_nested_validation=True,
)
def event_crowding(H, *, radius=4):
    """Share of events with another event (any primitive) at most ``radius`` away.

    Parameters
    ----------
    H : array-like of shape (n_samples, n_components, n_timesteps)
        Non-negative activations; an event is a non-zero entry.
    radius : int, default=4
        Largest distance, in steps, at which two events count as crowded.

    Returns
    -------
    share : float
        0 for isolated spikes, near 1 for smeared traces (0 with no events).

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import event_crowding
    >>> H = np.zeros((1, 2, 30))
    >>> H[0, 0, [3, 20]] = 1.0
    >>> H[0, 1, 5] = 1.0  # two steps from the first event
    >>> round(event_crowding(H), 3)
    0.667
    """
    H = np.asarray(H)
    if H.ndim != 3:
        raise ValueError(
            f"H must be 3-D (n_samples, n_components, n_timesteps); got ndim={H.ndim}."
        )
    if not np.all(np.isfinite(H)):
        raise ValueError("H must be finite (no NaN or infinity).")
    if H.size and H.min() < 0:
        raise ValueError(
            f"H must be non-negative; its smallest value is {H.min():.3g}."
        )
    active = H != 0
    n, _, t = np.nonzero(active)
    if n.size == 0:
        return 0.0
    per_step = np.pad(active.sum(axis=1), ((0, 0), (radius, radius)))
    window = np.lib.stride_tricks.sliding_window_view(per_step, 2 * radius + 1, axis=1)
    neighbours = window.sum(axis=2)[n, t] - 1
    return float(np.mean(neighbours > 0))
