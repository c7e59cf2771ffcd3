r"""Choosing the number of primitives and the penalty weights.

Reconstruction error keeps falling as ``n_components`` grows, so the best score
alone always picks the largest candidate. This module gives principled choices:

* :func:`reconstruction_scorer`: the held-out reconstruction score of a
  :class:`~shiftnmf.ShiftSemiNMF`, alone or inside a pipeline, usable as
  ``scoring=`` in :class:`~sklearn.model_selection.GridSearchCV`;
* :func:`elbow_rule`: grow ``K`` until the next candidate lowers the error
  by less than a given fraction of the first error, as a scree plot is read,
  usable as ``refit=``;
* :func:`relative_decrease_rule`: the stopping rule that Vollmer, Eggert and
  Gross suggest in Sec. 4 of the method's paper (stop once adding a primitive
  lowers the error by only a small fraction of the current error), usable as
  ``refit=``;
* :func:`select_n_components`: cross-validated error and the *stability* of the
  learned primitives across data splits and restarts, a held-out criterion that
  drops once ``K`` exceeds the number of primitives the data supports;
* :func:`select_penalties`: ``alpha`` (relative to :func:`alpha_max`, the
  weight at which all codes vanish), ``competition``, ``K`` and ``L`` chosen
  by held-out relative error at a target sparsity, with a
  :class:`PenaltyChoiceWarning` when the result is poor or dense;
* the stability rests on :func:`shiftnmf.metrics.primitive_similarity` and
  :func:`shiftnmf.metrics.match_primitives` (importable from here too).

Every rule warns with :class:`GridEdgeWarning` when it picks the smallest or
largest candidate, where the grid, not the data, may have made the choice.
"""

# primitive_similarity and match_primitives are re-exported: they were public
# here before shiftnmf.metrics.
from ..metrics import match_primitives, primitive_similarity  # noqa: F401
from ._n_components import select_n_components
from ._penalties import PenaltyChoiceWarning, alpha_max, select_penalties
from ._rules import GridEdgeWarning, elbow_rule, relative_decrease_rule
from ._scoring import reconstruction_scorer

__all__ = [
    "GridEdgeWarning",
    "PenaltyChoiceWarning",
    "alpha_max",
    "elbow_rule",
    "reconstruction_scorer",
    "relative_decrease_rule",
    "select_n_components",
    "select_penalties",
]
