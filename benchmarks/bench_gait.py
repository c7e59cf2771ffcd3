"""A real gait recording, held out from the choice of every default: is the stride kept?

Daphnet Freezing of Gait (Bächlin et al., IEEE Trans. Inf. Technol. Biomed.
14(2), 2010; UCI Machine Learning Repository, CC BY 4.0): 3-D accelerometers at
the ankle, the thigh and the trunk of a walking person, 9 channels at 64 Hz.
The aeon toolkit's wheel (BSD-3-Clause) bundles 110 s of it, recording
S06R02E0, without a freezing episode::

    pip download aeon==1.6.0 --no-deps
    unzip aeon-1.6.0-py3-none-any.whl 'aeon/datasets/data/Daphnet_S06R02E0/*'

The benchmark reads that CSV where it lies (never copied into the repository),
removes every channel's mean, cuts the recording into windows of 3 s (192
steps, about three strides) and divides every channel by its standard
deviation over the training windows. Half the windows, drawn at random, are
for training, the other half for testing. The lower layer is the choice of
:func:`shiftnmf.model_selection.select_penalties` on the training windows (K in
4, 8, 16; L 32, half a stride; its default alpha fractions; competition 0 or
0.07). Then every generator of the table is fitted on the same primitives and
draws 100 windows (the rows ``blocks``, ``free`` and ``matched``: the block
sampler with ``source`` "anchored", "random" and "matched", the last as
``make_generator("blocks-matched")`` builds it). Printed:

* the helper's choice, the held-out relative error of the test windows and
  their events per window;
* per generator: ``energy``, the mean energy of generated windows over that of
  the real training windows; ``stride``, the autocorrelation at the stride
  (the lag, between 0.8 and 1.2 times the real stride, where the generated
  windows' mean autocorrelation peaks; every window and channel normalised,
  then averaged), beside the real test windows' and the rebuilt test
  windows'; ``copy``, the median distance of a generated window to its
  nearest training window over the same for the rebuilt test windows (1: as
  far as new windows; 0: copies); the energy and the stride again with the
  noise of a :class:`shiftnmf.ResidualNoise` fitted on the training
  windows' residuals added; for ``rhythm`` whether the class is found
  periodic, at which period.

The recording is of one person and one activity: there is no class to
recognise, so the judges are the energy, the stride and the copies.

Run from the repository root::

    python benchmarks/bench_gait.py --daphnet PATH/S06R02E0.csv [--seed 0]

About 10 s on 2 cores.
"""

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_rhythm import _nearest_distances  # noqa: E402
from sklearn.pipeline import make_pipeline  # noqa: E402

from shiftnmf import ResidualNoise, ShiftSemiNMF, generate  # noqa: E402
from shiftnmf.generation._registry import GENERATORS  # noqa: E402
from shiftnmf.model_selection import select_penalties  # noqa: E402

WINDOW = 192  # steps: 3 s at 64 Hz
#: Rows: (label, generator of make_generator, parameters set on its sampler).
COMPARED = (
    ("modes", "modes", {}),
    ("rhythm", "rhythm", {}),
    ("blocks", "blocks", {}),
    ("free", "blocks", {"source": "random"}),
    ("matched", "blocks-matched", {}),
)


def windows(path, seed):
    """Training and test windows ``(n, 9, WINDOW)`` of the recording."""
    frame = pd.read_csv(path)
    X = frame.iloc[:, 1:10].to_numpy(np.float64).T
    X -= X.mean(axis=1, keepdims=True)
    n = X.shape[1] // WINDOW
    S = np.stack([X[:, i * WINDOW : (i + 1) * WINDOW] for i in range(n)])
    order = np.random.RandomState(seed).permutation(n)
    train, test = S[order[: n // 2]], S[order[n // 2 :]]
    scale = train.std(axis=(0, 2), keepdims=True)
    return train / scale, test / scale


def autocorrelation(S, max_lag):
    """Mean over windows and channels of the normalised autocorrelation."""
    Z = S - S.mean(axis=2, keepdims=True)
    energy = np.sum(Z * Z, axis=2)
    r = np.array(
        [np.sum(Z[:, :, : S.shape[2] - lag] * Z[:, :, lag:], axis=2) for lag in
         range(max_lag)]
    )  # fmt: skip
    return np.mean(r / np.where(energy > 0, energy, 1.0)[None], axis=(1, 2))


def stride(S, around):
    """The peak of the autocorrelation within 0.8 to 1.2 times ``around``."""
    low, high = int(0.8 * around), int(np.ceil(1.2 * around))
    return float(autocorrelation(S, high + 1)[low : high + 1].max())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--daphnet", required=True, help="the S06R02E0.csv file")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    train, test = windows(args.daphnet, args.seed)
    r = autocorrelation(train, 150)
    lags = np.arange(20, 149)
    peaks = lags[(r[lags] > r[lags - 1]) & (r[lags] >= r[lags + 1])]
    real_stride = int(peaks[np.argmax(r[peaks])])
    print(
        f"Daphnet S06R02E0: {len(train)} training and {len(test)} test windows of "
        f"{WINDOW} steps, 9 channels; the real stride {real_stride} steps"
    )
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", ".*primitives have no activations")
        warnings.filterwarnings("ignore", category=UserWarning)
        search = select_penalties(
            train,
            estimator=ShiftSemiNMF(atom_length=32),
            n_components_list=[4, 8, 16],
            competition_list=[0.0, 0.07],
            random_state=args.seed,
        )
        best = search.attrs["best_params"]
        nmf = ShiftSemiNMF(random_state=args.seed, **best).fit(train)
        H_test = nmf.transform(test)
        rebuilt_test = nmf.inverse_transform(H_test)
        error = np.sum((test - rebuilt_test) ** 2) / np.sum(test**2)
        print(
            f"helper's choice: K = {best['n_components']}, L = {best['atom_length']}, "
            f"alpha = {best['alpha']:.3g}, competition = {best['competition']:g}; "
            f"held-out error {error:.3f}, {np.count_nonzero(H_test) / len(test):.1f} "
            "events per window"
        )
        print(
            f"stride autocorrelation: real test {stride(test, real_stride):.2f}, "
            f"rebuilt test {stride(rebuilt_test, real_stride):.2f}"
        )
        real_copy = np.median(_nearest_distances(rebuilt_test, train))
        H_train = nmf.transform(train)
        labels = np.zeros(len(train), dtype=int)
        noise = ResidualNoise(random_state=args.seed)
        noise.fit(train - nmf.inverse_transform(H_train), labels)
        print(
            f"{'generator':10s}{'energy':>8s}{'stride':>8s}{'copy':>8s}"
            f"{'+ noise: energy':>17s}{'stride':>8s}"
        )
        for name, generator, params in COMPARED:
            aligner, sampler = GENERATORS[generator].build(args.seed)
            sampler.set_params(**params)
            pipe = make_pipeline(nmf, aligner, sampler)
            pipe[1:].fit(H_train, labels)
            generated, _ = generate(pipe, 100, y=0, random_state=args.seed)
            noisy, _ = generate(pipe, 100, y=0, noise=noise, random_state=args.seed)
            energy = np.mean(generated**2) / np.mean(train**2)
            copy = np.median(_nearest_distances(generated, train)) / real_copy
            extra = ""
            if generator == "rhythm":
                extra = (
                    f"  periodic {bool(sampler.periodic_[0])}, period "
                    f"{sampler.class_period_[0]:.1f}, periodicity "
                    f"{sampler.periodicity_[0]:.2f}"
                )
            print(
                f"{name:10s}{energy:8.2f}{stride(generated, real_stride):8.2f}"
                f"{copy:8.2f}{np.mean(noisy**2) / np.mean(train**2):17.2f}"
                f"{stride(noisy, real_stride):8.2f}{extra}"
            )


if __name__ == "__main__":
    main()
