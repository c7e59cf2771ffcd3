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

The subsample start (``init="subsample"``) fits a random subset of the samples
from the method's start, encodes the other samples exactly with the primitives
found there, and hands both to the fit of all samples: most of a fit's
iterations prune the codes' events, which the exact encode does at a fraction
of their cost, and on a subset the primitives take shape as they would on all
samples (measured in :ref:`performance`).
"""

from typing import NamedTuple

import numpy as np

from .._unit_norm import unit_normalize
from . import _encoding, _solver
from ._convolution import Events

# Iterations between re-seedings of primitives without activations.
_RESEED_INTERVAL = 10

# Fewest samples the subsample start fits on by default: fewer learn the
# primitives from too few events to start all samples' fit near its end.
_MIN_SUBSAMPLE = 100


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


def subsample_size(init_size, n_samples):
    """Samples the subsample start fits on: ``init_size``, or None: a tenth
    of ``n_samples`` and at least ``_MIN_SUBSAMPLE``."""
    if init_size is None:
        return max(-(-n_samples // 10), _MIN_SUBSAMPLE)
    # A bool is an int to the parameter check, but no number of samples.
    if isinstance(init_size, (bool, np.bool_)):
        raise TypeError(f"init_size must be an int or None; got {init_size!r}.")
    return int(init_size)


def _subsample_start(rows, terms, n_components, rng, size, options, encoding):
    """Primitives fitted on ``size`` samples drawn from ``rng``, and the codes
    of every sample: the fit's own on the subset, the others encoded with
    ``encoding`` (``max_iter``, ``tol``) by exact solves where those apply.

    Returns ``(W, H, n_reseeded)``, ``H`` dense ``(N, K, T)``.
    """
    V, last_start = rows.V, rows.last_start
    subset = np.zeros(V.shape[0], bool)
    subset[rng.choice(V.shape[0], size, replace=False)] = True
    W0 = initial_primitives(rng, n_components, V.shape[1], terms.atom_length, V.dtype)
    W, H_subset, _, _, n_reseeded = _solver.fit(
        V[subset], W0, _initial_codes(rng, V[subset], n_components), terms,
        last_start=None if last_start is None else last_start[subset], **options,
    )  # fmt: skip
    H = np.empty((V.shape[0], n_components, V.shape[2]), V.dtype)
    H[subset] = H_subset
    del H_subset
    H[~subset] = _encoding.encode_in_one_piece(
        V[~subset], W, terms, None if last_start is None else last_start[~subset],
        debias=False, algorithm="active_set", **encoding,
    )  # fmt: skip
    return W, H, n_reseeded


def fit(
    rows, terms, n_components, rng, *, n_init, max_iter, tol, reseed, verbose=0,
    initial_codes=None, init="noise", init_size=None, encoding=None,
):  # fmt: skip
    """The best of ``n_init`` runs of the solver on :class:`~._rows.Rows` ``rows``.

    ``rng`` (a ``RandomState``) draws every initialisation in turn;
    ``reseed`` re-seeds primitives without activations every
    ``_RESEED_INTERVAL`` iterations. ``verbose`` prints the objective every
    ``verbose`` iterations (0: silent). ``initial_codes`` is ``"noise"`` (the
    method's small noise codes at every entry), ``"zero"``, or None: noise,
    zero where the rows hold tiles. ``init="subsample"`` starts each run from
    :func:`_subsample_start` on :func:`subsample_size` samples, with the
    encode's ``encoding`` keywords (``max_iter``, ``tol``), where the rows are
    samples and more than that many; the other rows start as ``"noise"``.
    Returns the kept :class:`Run`; its objective and iterations are those of
    the fit of all rows.
    """
    if initial_codes is None:
        initial_codes = "noise" if rows.tiles is None else "zero"
    size = subsample_size(init_size, rows.V.shape[0])
    subsample = init == "subsample" and rows.tiles is None and size < rows.V.shape[0]
    callback = None
    if verbose:

        def callback(n_iter, objective):
            if n_iter % verbose == 0:
                print(f"Iteration {n_iter:4d}: objective {objective:.6g}")

    V = rows.V
    options = dict(
        max_iter=max_iter, tol=tol, reseed_interval=_RESEED_INTERVAL if reseed else 0
    )
    best = None
    for restart in range(n_init):
        if verbose and n_init > 1:
            print(f"Initialisation {restart + 1} of {n_init}")
        n_reseeded, start = 0, []
        if subsample:
            if verbose:
                print(f"Subsample start: {size} of {V.shape[0]} samples")
            W0, H0, n_reseeded = _subsample_start(
                rows, terms, n_components, rng, size, options, encoding
            )
            start.append(H0)
            del H0
        else:
            W0 = initial_primitives(
                rng, n_components, V.shape[1], terms.atom_length, V.dtype
            )
            noise = initial_codes == "noise"
            start.append(_initial_codes(rng, V, n_components) if noise else None)
        # The dense codes are held by the list alone, which the call empties:
        # the solver lets them go once it holds their events.
        run = Run(
            *_solver.fit(
                V, W0, start.pop(), terms, last_start=rows.last_start,
                callback=callback, tiles=rows.tiles, dense=False, **options,
            )
        )  # fmt: skip
        run = run._replace(n_reseeded=run.n_reseeded + n_reseeded)
        if best is None or run.objective[-1] < best.objective[-1]:
            best = run
    return best
