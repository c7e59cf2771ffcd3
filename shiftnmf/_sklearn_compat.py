"""The private scikit-learn names that shiftnmf uses, imported here only.

scikit-learn's own estimators validate their parameters with these helpers,
and shiftnmf follows them; since they are private, a release may move them,
and this is then the one module to change.
"""

from sklearn.base import _fit_context
from sklearn.utils._indexing import _safe_indexing
from sklearn.utils._param_validation import Interval, StrOptions, validate_params

__all__ = [
    "Interval",
    "StrOptions",
    "_fit_context",
    "_safe_indexing",
    "validate_params",
]
