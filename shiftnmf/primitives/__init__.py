"""The primitive layer: shift-invariant semi-NMF with local competition.

Besides the estimator, the layer gives the package's other modules the
model's reconstruction (eq. 2, :func:`reconstruct`) and the L1 weight at which
every code vanishes (:func:`alpha_max`), so that none of them imports the
layer's private modules.
"""

from ._alpha_max import alpha_max as alpha_max
from ._convolution import reconstruct as reconstruct
from ._shift_semi_nmf import ShiftSemiNMF

__all__ = ["ShiftSemiNMF"]
