"""scikit-learn compliance of every estimator of the three layers (one pytest item
per check)."""

from sklearn.utils.estimator_checks import parametrize_with_checks

from shiftnmf import (
    ActivityAligner,
    IntegrateFireSampler,
    ShiftSemiNMF,
    WritingModeSampler,
)


# The checks use series with as few as 1 time step; a two-step primitive is the
# longest that the others fit, and the 1-step series must (and do) raise ValueError.
# The skipped checks need SCIPY_ARRAY_API=1 (array-API input), not supported.
@parametrize_with_checks(
    [
        ShiftSemiNMF(n_components=2, atom_length=2, max_iter=20, random_state=0),
        ActivityAligner(grid_size=(3, 3), max_warp_iter=5, max_iter=3),
        IntegrateFireSampler(random_state=0),
        IntegrateFireSampler(n_neighbors=None, threshold_sharing="shared"),
        WritingModeSampler(random_state=0),
    ]
)
def test_sklearn_compatible_estimator(estimator, check):
    check(estimator)
