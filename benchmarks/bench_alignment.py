"""Alignment on synthetic codes with planted class timing and per-sample jitter.

Prints how much sharper the aligned intensity matrices are than the unaligned
ones (peak intensity up, temporal spread per primitive down, as in Fig. 5 of
the method's paper), how well the fitted offsets and stretches track the
planted start-time and speed jitter, and the generated spike counts.

Run from the repository root: ``python benchmarks/bench_alignment.py``.
"""

import time

import numpy as np

from shiftnmf import ActivityAligner, IntegrateFireSampler
from shiftnmf.datasets import make_activation_timing
from shiftnmf.metrics import intensity_peak, intensity_spread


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


def main():
    print(
        "noise seed  n_iter  fit_s   peak (raw -> aligned)  spread (raw -> aligned)"
        "  r(stretch,1/dur)  r(offset,-centroid)  r(offset,-delay)  spikes/prim"
    )
    for event_noise in (0.0, 0.5, 1.0):
        for seed in range(3):
            data = make_activation_timing(
                n_per_class=30, event_noise=event_noise, random_state=seed
            )
            start = time.perf_counter()
            aligner = ActivityAligner().fit(data.data, data.target)
            elapsed = time.perf_counter() - start
            index = data.class_index
            centroid = (
                8.0 + data.delay + data.duration * data.event_times[index].mean(1)
            )
            correlations = (
                within_class_correlation(aligner.stretches_, 1 / data.duration, index),
                within_class_correlation(aligner.offsets_, -centroid, index),
                within_class_correlation(aligner.offsets_, -data.delay, index),
            )
            sampler = IntegrateFireSampler(random_state=seed).fit(
                aligner.transform(data.data, data.target), data.target
            )
            codes, _ = sampler.sample(300)
            print(
                f"{event_noise:5.1f} {seed:4d} {aligner.n_iter_:7d} {elapsed:6.2f}"
                f"   {intensity_peak(aligner.intensity_):.3f} -> "
                f"{intensity_peak(aligner.aligned_intensity_):.3f}"
                f"         {intensity_spread(aligner.intensity_):.2f} -> "
                f"{intensity_spread(aligner.aligned_intensity_):.2f}"
                f"            {correlations[0]:.3f}"
                f"             {correlations[1]:.3f}"
                f"               {correlations[2]:.3f}"
                f"          {np.count_nonzero(codes, axis=-1).mean():.2f}"
            )


if __name__ == "__main__":
    main()
