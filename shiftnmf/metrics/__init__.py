"""Judge movements as a user sees them: by the pen path, not the velocity error.

A letter written with a pen is its path, the time integral of the velocities. The
functions here compare velocity trajectories in that space:

* :func:`pen_shapes` turns each trajectory into a fixed-size shape vector: the
  pen path over its moving part, resampled at evenly spaced times, centred and
  scaled to unit size. It ignores a still pen (the zero padding after a letter)
  but not movement after a letter's end;
* :func:`pen_shape_classifier` is a classifier of such shapes, to be trained on
  real movements only and asked to recognise reconstructed or generated ones;
* :func:`precision_recall` are the improved precision and recall of generated
  samples (Kynkäänniemi et al., 2019): how many generated shapes fall inside the
  manifold of the real ones, and how many real ones inside that of the
  generated;
* :func:`copy_rate` counts generated shapes that are closer to a training shape
  than nearly all new real shapes are, i.e. replays;
* :func:`spread_ratio` compares the within-class variety of two sets;
* :func:`event_crowding` tells whether activations are isolated spikes;
* :func:`speed_after_end` measures how much a reconstruction still moves after
  the end of the letter it reconstructs.

The sharpness of intensity matrices, which alignment should raise, is
:func:`intensity_peak` and :func:`intensity_spread`. Learned primitives are
compared with :func:`primitive_similarity` (the best
normalised cross-correlation over shifts) and paired one to one with
:func:`match_primitives`.
"""

from ._intensity import intensity_peak, intensity_spread
from ._pen_space import (
    copy_rate,
    event_crowding,
    pen_shape_classifier,
    pen_shapes,
    precision_recall,
    speed_after_end,
    spread_ratio,
)
from ._primitives import match_primitives, primitive_similarity

__all__ = [
    "copy_rate",
    "event_crowding",
    "intensity_peak",
    "intensity_spread",
    "match_primitives",
    "pen_shape_classifier",
    "pen_shapes",
    "precision_recall",
    "primitive_similarity",
    "speed_after_end",
    "spread_ratio",
]
