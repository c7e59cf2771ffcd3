"""Fitting the primitives from several initialisations, keeping the best run.

The objective is not convex. Each initialisation draws Gaussian-noise
primitives and small positive noise codes (as in the method) and runs the
alternating solver (:func:`~shiftnmf.primitives._solver.fit`) to its end; the
run with the lowest final objective is kept.
"""

from typing import NamedTuple

import numpy as np

from .._unit_norm import unit_normalize
from . import _solver

# Iterations between re-seedings of primitives without activations.
_RESEED_INTERVAL = 10


class Run(NamedTuple):
    """One run of the solver, as :func:`~shiftnmf.primitives._solver.fit` ends it."""

    W: np.ndarray  # (K, D, L) unit-norm primitives
    H: np.ndarray  # (n_rows, K, T) the codes of the rows at the last iteration
    objective: list  # F before the first and after every iteration
    n_iter: int
    n_reseeded: int


def initial_primitives(rng, n_components, n_channels, atom_length, dtype):
    """Gaussian-noise primitives ``(K, D, L)`` of unit norm, drawn from ``rng``."""
    shape = (n_components, n_channels, atom_length)
    return unit_normalize(rng.standard_normal(shape).astype(dtype))


def _initial_codes(rng, V, n_components):
    # Small codes: the first code step then behaves as if it started from
    # zero, while the noise breaks the symmetry between primitives.
    scale = 1e-3 * float(np.sqrt(np.mean(V * V))) or 1e-3
    H0 = np.abs(rng.standard_normal((V.shape[0], n_components, V.shape[2])))
    return (H0 * scale).astype(V.dtype, copy=False)


def fit(rows, terms, n_components, rng, *, n_init, max_iter, tol, reseed, verbose=0):
    """The best of ``n_init`` runs of the solver on :class:`~._rows.Rows` ``rows``.

    ``rng`` (a ``RandomState``) draws every initialisation in turn;
    ``reseed`` re-seeds primitives without activations every
    ``_RESEED_INTERVAL`` iterations. ``verbose`` prints the objective every
    ``verbose`` iterations (0: silent). Returns the kept :class:`Run`.
    """
    callback = None
    if verbose:

        def callback(n_iter, objective):
            if n_iter % verbose == 0:
                print(f"Iteration {n_iter:4d}: objective {objective:.6g}")

    V = rows.V
    best = None
    for restart in range(n_init):
        if verbose and n_init > 1:
            print(f"Initialisation {restart + 1} of {n_init}")
        W0 = initial_primitives(
            rng, n_components, V.shape[1], terms.atom_length, V.dtype
        )
        run = Run(
            *_solver.fit(
                V, W0, _initial_codes(rng, V, n_components), terms,
                max_iter=max_iter, tol=tol, last_start=rows.last_start,
                callback=callback, tiles=rows.tiles,
                reseed_interval=_RESEED_INTERVAL if reseed else 0,
            )
        )  # fmt: skip
        if best is None or run.objective[-1] < best.objective[-1]:
            best = run
    return best
