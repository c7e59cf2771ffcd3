"""Primitives scaled to unit norm, the model's convention (eq. 1).

A primitive ``W[k]`` ``(n_channels, atom_length)`` enters the model as
``W[k] / ||W[k]||``, the norm taken jointly over channels and lags. The solver,
the synthetic data sets and the comparison of primitives all scale by this one
function, so that they agree to the last bit.
"""

import numpy as np


def unit_normalize(W):
    """Primitives ``W`` ``(K, D, L)`` scaled to unit norm over channels and lags.

    A primitive of zero norm stays zero (it has no direction to keep).
    """
    norms = np.sqrt(np.einsum("kdl,kdl->k", W, W))
    return W / np.where(norms > 0, norms, 1.0)[:, None, None]
