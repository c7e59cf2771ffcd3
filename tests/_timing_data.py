"""Synthetic activation codes with planted class timing and per-sample jitter.

Shared by the aligner and sampler tests and ``benchmarks/bench_alignment.py``.
"""

import numpy as np
from sklearn.utils import Bunch


def make_timing_data(
    n_per_class=30,
    n_classes=3,
    n_components=4,
    n_timesteps=80,
    start_jitter=5.0,
    speed_jitter=0.15,
    event_noise=0.0,
    random_state=0,
):
    """Codes whose primitives fire once each, at class-specific template times.

    Sample ``n`` of class ``c`` has an event of primitive ``k`` at
    ``round(8 + delay_n + duration_n * tau[c, k] + noise)``, with template times
    ``tau`` in [0, 40], ``delay_n`` uniform in ``±start_jitter`` steps and
    ``duration_n`` uniform in ``1 ± speed_jitter`` (a slower execution is
    longer). Amplitudes are class- and primitive-specific, ±10 % per event.

    Returns
    -------
    data : Bunch
        ``H`` (n_samples, n_components, n_timesteps), ``y`` (str labels 'a',
        'b', ...), ``event_times`` ``tau`` (n_classes, n_components),
        ``amplitudes`` (n_classes, n_components), ``class_index``, ``delay`` and
        ``duration`` (n_samples,).
    """
    rng = np.random.default_rng(random_state)
    n_samples = n_per_class * n_classes
    event_times = rng.uniform(0.0, 40.0, size=(n_classes, n_components))
    amplitudes = rng.uniform(0.5, 2.0, size=(n_classes, n_components))
    class_index = np.repeat(np.arange(n_classes), n_per_class)
    delay = rng.uniform(-start_jitter, start_jitter, n_samples)
    duration = rng.uniform(1.0 - speed_jitter, 1.0 + speed_jitter, n_samples)
    times = (
        8.0
        + delay[:, None]
        + duration[:, None] * event_times[class_index]
        + rng.normal(0.0, 1.0, (n_samples, n_components)) * event_noise
    )
    times = np.clip(np.floor(times + 0.5).astype(int), 0, n_timesteps - 1)
    H = np.zeros((n_samples, n_components, n_timesteps))
    rows = np.arange(n_samples)[:, None]
    H[rows, np.arange(n_components), times] = amplitudes[class_index] * rng.uniform(
        0.9, 1.1, (n_samples, n_components)
    )
    labels = np.array([chr(ord("a") + c) for c in range(n_classes)])
    return Bunch(
        H=H,
        y=labels[class_index],
        event_times=event_times,
        amplitudes=amplitudes,
        class_index=class_index,
        delay=delay,
        duration=duration,
    )


def peak_intensity(intensity):
    """Mean over (class, primitive) of the highest intensity over time."""
    peaks = intensity.max(axis=-1)
    return float(peaks[intensity.sum(axis=-1) > 0].mean())


def temporal_spread(intensity):
    """Mean over (class, primitive) of the intensity-weighted std of time."""
    mass = intensity.sum(axis=-1)
    used = mass > 0
    t = np.arange(intensity.shape[-1])
    mean = (intensity * t).sum(axis=-1)[used] / mass[used]
    second = (intensity * t**2).sum(axis=-1)[used] / mass[used]
    return float(np.sqrt(np.maximum(second - mean**2, 0.0)).mean())


def within_class_correlation(values, planted, class_index):
    """Mean over classes of the Pearson correlation of ``values`` and ``planted``."""
    return float(
        np.mean(
            [
                np.corrcoef(values[class_index == c], planted[class_index == c])[0, 1]
                for c in np.unique(class_index)
            ]
        )
    )
