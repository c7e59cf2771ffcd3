"""The private scikit-learn names that shiftnmf uses, imported here only.

scikit-learn's own estimators validate their parameters with these helpers,
and shiftnmf follows them; since they are private, a release may move them,
and this is then the one module to change.
"""

from sklearn.base import _fit_context
from sklearn.utils._indexing import _safe_indexing
from sklearn.utils._param_validation import (
    HasMethods,
    Hidden,
    Interval,
    StrOptions,
    validate_params,
)

__all__ = [
    "HasMethods",
    "Hidden",
    "Interval",
    "Number",
    "StrOptions",
    "_fit_context",
    "_safe_indexing",
    "validate_params",
]


class Number(Interval):
    """An :class:`Interval` that refuses booleans.

    scikit-learn's intervals take ``True`` for 1; for a threshold, a time step
    or a size that is a mistake, not a number.
    """

    def is_satisfied_by(self, val):
        return not isinstance(val, bool) and super().is_satisfied_by(val)
