"""scikit-learn compliance of the timing and generation layers."""

from sklearn.utils.estimator_checks import parametrize_with_checks

from shiftnmf import ActivityAligner, IntegrateFireSampler, WritingModeSampler


@parametrize_with_checks(
    [
        ActivityAligner(grid_size=(3, 3), max_warp_iter=5, max_iter=3),
        IntegrateFireSampler(random_state=0),
        IntegrateFireSampler(n_neighbors=None, threshold_sharing="shared"),
        WritingModeSampler(random_state=0),
    ]
)
def test_sklearn_compatible_estimator(estimator, check):
    check(estimator)
