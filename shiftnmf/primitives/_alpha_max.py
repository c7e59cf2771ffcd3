"""The L1 weight at which every code vanishes, the scale of a relative ``alpha``.

For unit-norm primitives the reconstruction term's gradient at ``H = 0`` is the
correlation of a primitive with the data, at most (Cauchy-Schwarz) the norm of
the data over a window of ``L`` steps; the competition penalty is quadratic and
has no gradient at zero. Above the largest such norm, zero codes are optimal.
"""

import numpy as np


def _window_norm_max(X3, atom_length):
    # float64 sums: the scale is the same for float32 and float64 data.
    X3 = np.asarray(X3, dtype=np.float64)
    energy = np.einsum("ndt,ndt->nt", X3, X3)
    windows = np.lib.stride_tricks.sliding_window_view(energy, atom_length, axis=1)
    return float(np.sqrt(windows.sum(axis=2).max()))


def alpha_max(samples, atom_length):
    """``max_{n,t} ||V[n, :, t:t+L]||_F`` of validated samples.

    ``samples`` is a 3-D array ``(N, D, T)`` or a list of ``(D, T_i)``
    arrays (not padded: each is its own sample), every series at least
    ``atom_length`` long.
    """
    if isinstance(samples, np.ndarray):
        return _window_norm_max(samples, atom_length)
    return max(_window_norm_max(sample[None], atom_length) for sample in samples)
