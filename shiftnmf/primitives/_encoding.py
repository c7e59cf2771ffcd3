"""The codes of samples for fixed primitives (``transform``, ``partial_fit``).

Every sample is encoded on its own from zero codes, by projected-gradient
steps (:func:`~shiftnmf.primitives._solver.encode`) or by exact solves on
its events (:func:`~shiftnmf.primitives._active_set.encode`), then
optionally debiased. A sample longer than two windows is encoded window by
window (:mod:`shiftnmf.primitives._long_samples`), in time and memory linear
in its length; the others in one piece, all together.
"""

from dataclasses import replace

import numpy as np

from .._validation import data_lengths
from . import _active_set, _solver
from ._long_samples import encode_long, window_sizes
from ._rows import last_starts
from ._slow_strokes import speeds

# Windows of a long sample encoded per solver call (see _long_samples): enough
# to amortise the per-call overhead, few enough to bound the working memory.
_WINDOWS_PER_CALL = 16


def encode_in_one_piece(
    X3, W, terms, last_start, *, max_iter, tol, debias, algorithm="gradient"
):
    """The codes ``(N, K, T)`` of ``X3`` ``(N, D, T)``, every sample in one piece.

    ``terms`` are the solver's (their length is taken from ``X3``),
    ``last_start`` as :func:`~shiftnmf.primitives._rows.last_starts` gives it;
    ``max_iter`` and ``tol`` stop each sample's encoding and its debiasing.
    ``algorithm`` ``"active_set"`` encodes by exact solves where
    :func:`~shiftnmf.primitives._active_set.applies`, and the samples they
    leave out by the projected-gradient steps of ``"gradient"``.
    """
    terms = replace(terms, n_timesteps=X3.shape[2])
    options = dict(max_iter=max_iter, tol=tol)
    if algorithm == "active_set" and _active_set.applies(terms):
        H, left = _active_set.encode(X3, W, terms, last_start, **options)
        if left.any():
            H[left] = _solver.encode(
                X3[left], W, terms, last_start=last_start[left], **options
            )[0]
    else:
        H, _ = _solver.encode(X3, W, terms, last_start=last_start, **options)
    if debias:
        H = _solver.debias(X3, W, H, terms, **options)
    return H


def encode(X3, W, terms, *, width, inside, max_iter, tol, debias, algorithm="gradient"):
    """The codes ``(N, K, T)`` of ``X3`` ``(N, D, T)``; long samples in windows.

    ``width`` is the competition kernel's, which with the primitives' length
    sets the windows; ``inside`` is the ``boundary="inside"`` rule; the other
    arguments are :func:`encode_in_one_piece`'s.
    """
    atom_length = W.shape[2]
    last_start = last_starts(X3, atom_length, inside=inside)
    core, margin = window_sizes(atom_length, width)
    lengths = data_lengths(X3)
    options = dict(max_iter=max_iter, tol=tol, debias=debias, algorithm=algorithm)
    # Up to two windows' length, windows would cost more than they save.
    long = lengths > 2 * (core + 2 * margin)
    if not long.any():
        return encode_in_one_piece(X3, W, terms, last_start, **options)
    if terms.pen_space:
        raise NotImplementedError(
            f"Samples longer than {2 * (core + 2 * margin)} steps are encoded "
            "in windows, which the pen-space data term (path_weight, "
            "end_weight) does not support: it couples the whole sample. Set "
            "both to 0 for long recordings."
        )
    H = np.zeros((X3.shape[0], W.shape[0], X3.shape[2]), X3.dtype)
    short = np.flatnonzero(~long)
    if short.size:
        H[short] = encode_in_one_piece(
            X3[short], W, terms, None if last_start is None else last_start[short],
            **options,
        )  # fmt: skip

    # A window's sums are not the sample's end point or path: its refit
    # leaves them out. And it may end in a still stretch of its sample, which
    # is data: windows are cut at the end of their array.
    in_windows = replace(
        terms, debias_end_weight=0.0, debias_path_weight=0.0, cut_at_end=False
    )

    for n in np.flatnonzero(long):
        sample_terms = in_windows
        if terms.slow_speed:
            # The slow parts of a window are those of its sample: measured
            # against the sample's peak speed, which the window may not hold.
            peak = float(speeds(X3[n : n + 1]).max())
            sample_terms = replace(in_windows, slow_peak=peak)
        encode_long(
            X3[n, :, : lengths[n]], H[n, :, : lengths[n]], core, margin,
            _windows_encoder(W, sample_terms, options),
            last_start=None if last_start is None else last_start[n],
            group=_WINDOWS_PER_CALL,
        )  # fmt: skip
    return H


def _windows_encoder(W, terms, options):
    """:func:`~._long_samples.encode_long`'s ``encode``: windows in one piece."""

    def encode(windows, last_start):
        return encode_in_one_piece(windows, W, terms, last_start, **options)

    return encode
