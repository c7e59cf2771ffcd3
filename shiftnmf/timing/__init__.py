"""The timing layer: per-class alignment of the activations' timing."""

from ._aligner import ActivityAligner

__all__ = ["ActivityAligner"]
