"""Square roots of non-negative symmetric (Hermitian) matrices."""

import numpy as np


def psd_factor(matrices):
    """``F`` with ``F F^H`` = each non-negative Hermitian matrix (or a stack).

    eigh rather than Cholesky: the matrices the samplers learn are often only
    positive semi-definite (channels that move together or not at all, one
    sample, constant deviations).
    """
    eigenvalues, eigenvectors = np.linalg.eigh(matrices)
    return eigenvectors * np.sqrt(np.maximum(eigenvalues, 0.0))[..., None, :]
