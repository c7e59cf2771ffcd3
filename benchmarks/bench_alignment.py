"""Alignment on synthetic codes with planted class timing and per-sample jitter.

Prints how much sharper the aligned intensity matrices are than the unaligned
ones (peak intensity up, temporal spread per primitive down, as in Fig. 5 of
the method's paper), how well the fitted offsets and stretches track the
planted start-time and speed jitter, and the generated spike counts.

Run from the repository root: ``python benchmarks/bench_alignment.py``.
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from shiftnmf import ActivityAligner, IntegrateFireSampler  # noqa: E402
from tests._timing_data import (  # noqa: E402
    make_timing_data,
    peak_intensity,
    temporal_spread,
    within_class_correlation,
)


def main():
    print(
        "noise seed  n_iter  fit_s   peak (raw -> aligned)  spread (raw -> aligned)"
        "  r(stretch,1/dur)  r(offset,-centroid)  r(offset,-delay)  spikes/prim"
    )
    for event_noise in (0.0, 0.5, 1.0):
        for seed in range(3):
            data = make_timing_data(
                n_per_class=30, event_noise=event_noise, random_state=seed
            )
            start = time.perf_counter()
            aligner = ActivityAligner().fit(data.H, data.y)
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
                aligner.transform(data.H, data.y), data.y
            )
            codes, _ = sampler.sample(300)
            print(
                f"{event_noise:5.1f} {seed:4d} {aligner.n_iter_:7d} {elapsed:6.2f}"
                f"   {peak_intensity(aligner.intensity_):.3f} -> "
                f"{peak_intensity(aligner.aligned_intensity_):.3f}"
                f"         {temporal_spread(aligner.intensity_):.2f} -> "
                f"{temporal_spread(aligner.aligned_intensity_):.2f}"
                f"            {correlations[0]:.3f}"
                f"             {correlations[1]:.3f}"
                f"               {correlations[2]:.3f}"
                f"          {np.count_nonzero(codes, axis=-1).mean():.2f}"
            )


if __name__ == "__main__":
    main()
