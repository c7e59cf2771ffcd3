"""The primitive layer: shift-invariant semi-NMF with local competition."""

from ._shift_semi_nmf import ShiftSemiNMF

__all__ = ["ShiftSemiNMF"]
