"""scikit-learn compliance of the estimators in the configuration of
``make_generator("paper")`` (one pytest item per check)."""

import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from shiftnmf import ActivityAligner, IntegrateFireSampler, ShiftSemiNMF, make_generator

# scikit-learn's tiny data sets leave a primitive unused, as in test_common.py.
pytestmark = pytest.mark.filterwarnings(
    "ignore:.*primitives have no activations:UserWarning"
)

_LOWER, _ALIGNER, _SAMPLER = (step for _, step in make_generator("paper").steps)


def _expected_failures(estimator):
    if isinstance(estimator, ShiftSemiNMF):
        # fit_transform returns the codes of the fit, which a fit cut short at
        # max_iter=20 leaves far from those transform finds from zero codes.
        reason = "fit_transform_codes='fit' is not fit().transform()"
        return {
            "check_transformer_general": reason,
            "check_transformer_data_not_an_array": reason,
        }
    return {}


@parametrize_with_checks(
    [
        ShiftSemiNMF(**_LOWER.get_params()).set_params(
            n_components=2, atom_length=2, max_iter=20, random_state=0
        ),
        ActivityAligner(**_ALIGNER.get_params()),
        IntegrateFireSampler(**_SAMPLER.get_params()).set_params(random_state=0),
    ],
    expected_failed_checks=_expected_failures,
)
def test_paper_configuration_is_sklearn_compatible(estimator, check):
    check(estimator)
