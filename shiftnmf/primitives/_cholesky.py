"""Small dense positive-definite solves, in place, for the compiled active sets.

The active-set methods of :mod:`shiftnmf.primitives._active_set` and
:mod:`shiftnmf.primitives._amplitudes` solve with a few dozen codes at a
time; a hand-written Cholesky factorisation compiled into their loops beats a
call out to LAPACK at that size, and is extended row by row when codes join
at the end of the support.
"""

import numba
import numpy as np

# A pivot below this fraction of its diagonal entry counts as zero: the
# matrix is singular to rounding (columns that repeat one another), and the
# solve would return large values of either sign.
PIVOT = 1e-12


@numba.njit(nogil=True, cache=True)
def factor_and_solve(matrix, n, rhs, out, start):
    """Solve ``A out = rhs`` for the ``n x n`` symmetric ``A`` in ``matrix``.

    Rows ``start .. n - 1`` of ``matrix`` hold ``A``'s lower triangle on
    entry; rows ``0 .. start - 1`` already hold its Cholesky factor (of the
    leading block). The factor replaces the triangle. Returns False, with
    ``out`` undefined, if ``A`` is not positive definite (see ``PIVOT``).
    """
    for i in range(start, n):
        for j in range(i + 1):
            entry = matrix[i, j]
            s = entry
            for p in range(j):
                s -= matrix[i, p] * matrix[j, p]
            if j < i:
                matrix[i, j] = s / matrix[j, j]
            elif s > PIVOT * entry:
                matrix[i, i] = np.sqrt(s)
            else:
                return False
    for i in range(n):
        s = rhs[i]
        for p in range(i):
            s -= matrix[i, p] * out[p]
        out[i] = s / matrix[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for p in range(i + 1, n):
            s -= matrix[p, i] * out[p]
        out[i] = s / matrix[i, i]
    return True
