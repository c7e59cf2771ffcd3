"""Long samples encoded in overlapping windows.

The solver treats every sample as one piece of work, with one step size and
one convergence test, so a long recording waits for its slowest part and its
scratch memory grows with its length (see :ref:`scaling`). With the primitives
fixed, the codes at a step depend on the data only within a few primitive
lengths and competition widths around it, so a long sample is cut into
windows: each *core* (the windows' cores tile the sample) is encoded with
``margin`` steps of the sample on either side, as one ordinary sample, and only
the core's codes are kept. The margins are wide (four times ``L + w``), so what
the window cuts off barely reaches the core: encodings on two different grids
of windows, and the encoding of the whole sample in one piece, differ by about
as much as the solver's own path-dependence (measured in the tests and in
``benchmarks/bench_long_recording.py``).
"""

import numpy as np

from ._competition import kernel_reach


def window_sizes(atom_length, width):
    """``(core, margin)`` in steps, for primitives and competition of these widths."""
    margin = 4 * (atom_length + kernel_reach(width) + 1)
    return 4 * margin, margin


def spans(length, core, margin):
    """The windows of a sample of ``length`` steps, ``(n, 4)``.

    Row ``(c0, c1, a, b)``: the core ``c0:c1`` (the cores tile ``0:length``)
    and the window ``a:b`` around it, at most ``margin`` steps wider on either
    side.
    """
    c0 = np.arange(0, length, core)
    c1 = np.minimum(c0 + core, length)
    return np.stack(
        [c0, c1, np.maximum(c0 - margin, 0), np.minimum(c1 + margin, length)], axis=1
    )


def encode_long(V_n, out, core, margin, encode, *, last_start, group):
    """Write the codes of one long sample ``V_n`` ``(D, T)`` into ``out`` ``(K, T)``.

    ``encode(windows, last_start)`` maps windows ``(m, D, width)``
    (zero-padded at the end to ``width = core + 2 * margin``) and their last
    starts ``(m,)`` (or None) to their codes ``(m, K, width)``; ``last_start``
    is the sample's (None: no limit), shifted into each window. ``encode`` is
    called on ``group`` windows at a time, which bounds the working memory.
    """
    D, T = V_n.shape
    rows = spans(T, core, margin)
    width = core + 2 * margin
    for first in range(0, len(rows), group):
        part = rows[first : first + group]
        windows = np.zeros((len(part), D, width), dtype=V_n.dtype)
        for i, (_, _, a, b) in enumerate(part):
            windows[i, :, : b - a] = V_n[:, a:b]
        starts = None if last_start is None else last_start - part[:, 2]
        codes = encode(windows, starts)
        for i, (c0, c1, a, _) in enumerate(part):
            out[:, c0:c1] = codes[i, :, c0 - a : c1 - a]
