"""How sharp intensity matrices are: what alignment should improve."""

import numpy as np

from .._sklearn_compat import validate_params


def _check_intensity(intensity):
    intensity = np.asarray(intensity, dtype=np.float64)
    if intensity.ndim < 2:
        raise ValueError(
            "intensity must be (n_components, n_timesteps) or (n_classes, "
            f"n_components, n_timesteps); got ndim={intensity.ndim}."
        )
    if not np.all(np.isfinite(intensity)) or intensity.min() < 0:
        raise ValueError("intensity must be finite and non-negative.")
    return intensity


@validate_params({"intensity": ["array-like"]}, prefer_skip_nested_validation=True)
def intensity_peak(intensity):
    """Mean over rows (class, primitive) of the highest intensity over time.

    Aligning the codes of a class concentrates each event's intensity on fewer
    time steps, so the peaks rise; rows without events are left out.

    Parameters
    ----------
    intensity : array-like of shape (..., n_timesteps)
        Intensity matrices, e.g. ``ActivityAligner.intensity_``.

    Returns
    -------
    peak : float

    Examples
    --------
    >>> from shiftnmf.metrics import intensity_peak
    >>> intensity_peak([[0.0, 0.5, 0.5], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    0.75
    """
    intensity = _check_intensity(intensity)
    peaks = intensity.max(axis=-1)
    return float(peaks[intensity.sum(axis=-1) > 0].mean())


@validate_params({"intensity": ["array-like"]}, prefer_skip_nested_validation=True)
def intensity_spread(intensity):
    """Mean over rows (class, primitive) of the intensity-weighted std of time.

    The spread of an event's times within its class, in steps; aligning the
    codes lowers it. Rows without events are left out.

    Parameters
    ----------
    intensity : array-like of shape (..., n_timesteps)
        Intensity matrices, e.g. ``ActivityAligner.intensity_``.

    Returns
    -------
    spread : float

    Examples
    --------
    >>> from shiftnmf.metrics import intensity_spread
    >>> intensity_spread([[0.0, 0.5, 0.0, 0.5], [0.0, 1.0, 0.0, 0.0]])
    0.5
    """
    intensity = _check_intensity(intensity)
    mass = intensity.sum(axis=-1)
    used = mass > 0
    t = np.arange(intensity.shape[-1])
    mean = (intensity * t).sum(axis=-1)[used] / mass[used]
    second = (intensity * t**2).sum(axis=-1)[used] / mass[used]
    return float(np.sqrt(np.maximum(second - mean**2, 0.0)).mean())
