"""Judge movements as a user sees them: by the pen path, not the velocity error.

A letter written with a pen is its path, the time integral of the velocities.
Everything here is measured over a trajectory's *moving part*, from its first
to its last step faster than 0.1 % of its peak speed (``still_speed``): the
still pen around a letter, zero padding included, is left out, every slow
stroke and stop in between is kept.

Shapes and per-sample measures:

* :func:`pen_shapes` turns each trajectory into a fixed-size shape vector: the
  pen path resampled at evenly spaced times (``resample="time"``: the shape
  and how it was drawn) or arc lengths (``resample="arc"``: the drawn shape
  alone), centred and scaled to unit size; :func:`speed_profiles` is the
  speed along it, in letter sizes per step;
* :func:`end_point_error` is how far a reconstruction's pen ends from its
  original's, in units of the letter's rms radius; :func:`duration_ratio` and
  :func:`path_length_ratio` compare the moving duration and the path length
  with the original's, or with the median real letter of the class;
* :func:`speed_after_end` measures how much a reconstruction still moves after
  the end of the letter it reconstructs.

Judges, trained on real movements only:

* :func:`series_classifier` classifies any movement by its series resampled
  to a fixed length (an RBF-SVM on the standardised channels), for data that
  are not letters, and :func:`spectrum_classifier` by the power of each
  channel in frequency bands, blind to the phase (ongoing and rhythmic
  movements);
* :func:`pen_shape_classifier` classifies shapes (nearest neighbours, an RBF
  support-vector classifier or any classifier, on time or arc-length paths);
  :func:`pen_shape_judges` are the four judges of the benchmarks, and
  :func:`recognition` scores fitted judges overall and per class.

Real against generated:

* :func:`discriminative_score` is TimeGAN's post-hoc discriminator: how well a
  cross-validated classifier tells generated samples from real ones, and
  :func:`discriminative_score_by_part` the same for each stretch of the
  movement (its start, middle and end): where they give themselves away;
* :func:`train_synthetic_test_real` is the accuracy on real letters of a
  classifier trained on generated ones only, beside the same trained on as
  many real ones;
* :func:`precision_recall` are the improved precision and recall of generated
  samples (Kynkäänniemi et al., 2019): how many generated shapes fall inside the
  manifold of the real ones, and how many real ones inside that of the
  generated;
* :func:`copy_rate` counts generated shapes that are closer to a training shape
  than nearly all new real shapes are, i.e. replays;
* :func:`spread_ratio` compares the within-class variety of two sets.

Codes and primitives: :func:`event_crowding` tells whether activations are
isolated spikes. The sharpness of intensity matrices, which alignment should
raise, is :func:`intensity_peak` and :func:`intensity_spread`. Learned
primitives are compared with :func:`primitive_similarity` (the best
normalised cross-correlation over shifts) and paired one to one with
:func:`match_primitives`.
"""

from ._events import event_crowding
from ._intensity import intensity_peak, intensity_spread
from ._judges import pen_shape_classifier, pen_shape_judges, recognition
from ._pen_space import (
    duration_ratio,
    end_point_error,
    path_length_ratio,
    pen_shapes,
    speed_after_end,
    speed_profiles,
)
from ._primitives import match_primitives, primitive_similarity
from ._real_or_generated import (
    discriminative_score,
    discriminative_score_by_part,
    train_synthetic_test_real,
)
from ._sample_sets import copy_rate, precision_recall, spread_ratio
from ._series import series_classifier, spectrum_classifier

__all__ = [
    "copy_rate",
    "discriminative_score",
    "discriminative_score_by_part",
    "duration_ratio",
    "end_point_error",
    "event_crowding",
    "intensity_peak",
    "intensity_spread",
    "match_primitives",
    "path_length_ratio",
    "pen_shape_classifier",
    "pen_shape_judges",
    "pen_shapes",
    "precision_recall",
    "primitive_similarity",
    "recognition",
    "series_classifier",
    "speed_after_end",
    "speed_profiles",
    "spectrum_classifier",
    "spread_ratio",
    "train_synthetic_test_real",
]
