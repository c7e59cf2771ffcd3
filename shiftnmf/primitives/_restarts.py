"""Fitting the primitives from several initialisations, keeping the best run.

The objective is not convex. Each initialisation draws Gaussian-noise
primitives and small positive noise codes (as in the method) and runs the
alternating solver (:func:`~shiftnmf.primitives._solver.fit`) to its end; the
run with the lowest final objective is kept.

Rows that hold tiles of long samples start their codes at zero instead: noise
at every step of an hour's recording is a dense array of its codes, many times
the data, while the first code step from zero leaves about as many codes as
from the noise and the fits end at the same objective (see :ref:`scaling`).
``initial_codes="noise"`` keeps the method's start for them.
"""

from typing import NamedTuple

import numpy as np

from .._unit_norm import unit_normalize
from . import _solver
from ._convolution import Events

# Iterations between re-seedings of primitives without activations.
_RESEED_INTERVAL = 10


class Run(NamedTuple):
    """One run of the solver, as :func:`~shiftnmf.primitives._solver.fit` ends it."""

    W: np.ndarray  # (K, D, L) unit-norm primitives
    # The Events of the rows' codes at the last iteration (find_events' order).
    codes: Events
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
    H0 = rng.standard_normal((V.shape[0], n_components, V.shape[2]))
    np.abs(H0, out=H0)
    H0 *= scale
    return H0.astype(V.dtype, copy=False)


def fit(
    rows, terms, n_components, rng, *, n_init, max_iter, tol, reseed, verbose=0,
    initial_codes=None,
):  # fmt: skip
    """The best of ``n_init`` runs of the solver on :class:`~._rows.Rows` ``rows``.

    ``rng`` (a ``RandomState``) draws every initialisation in turn;
    ``reseed`` re-seeds primitives without activations every
    ``_RESEED_INTERVAL`` iterations. ``verbose`` prints the objective every
    ``verbose`` iterations (0: silent). ``initial_codes`` is ``"noise"`` (the
    method's small noise codes at every entry), ``"zero"``, or None: noise,
    zero where the rows hold tiles. Returns the kept :class:`Run`.
    """
    if initial_codes is None:
        initial_codes = "noise" if rows.tiles is None else "zero"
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
        # Not bound to a name: the solver lets the dense codes go once it
        # holds their events.
        run = Run(
            *_solver.fit(
                V, W0,
                _initial_codes(rng, V, n_components)
                if initial_codes == "noise" else None,
                terms, max_iter=max_iter, tol=tol,
                last_start=rows.last_start, callback=callback, tiles=rows.tiles,
                reseed_interval=_RESEED_INTERVAL if reseed else 0, dense=False,
            )
        )  # fmt: skip
        if best is None or run.objective[-1] < best.objective[-1]:
            best = run
    return best
