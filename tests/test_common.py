"""scikit-learn compliance of every estimator of the three layers (one pytest item
per check), the samplers as every registered generator builds them (and the
block sampler with its random source), and the residual's noise model."""

import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from shiftnmf import ActivityAligner, BlockSampler, ResidualNoise, ShiftSemiNMF
from shiftnmf.generation._registry import GENERATORS

# The checks fit primitives that some of their tiny inputs do not use.
pytestmark = pytest.mark.filterwarnings(
    "ignore:.*primitives have no activations:UserWarning"
)


# The checks use series with as few as 1 time step; a two-step primitive is the
# longest that the others fit, and the 1-step series must (and do) raise ValueError.
@parametrize_with_checks(
    [
        ShiftSemiNMF(n_components=2, atom_length=2, max_iter=20, random_state=0),
        ShiftSemiNMF(
            n_components=2,
            atom_length=2,
            max_iter=20,
            transform_algorithm="active_set",
            random_state=0,
        ),  # fmt: skip
        # The exact encode's cut primitives and end point's term.
        ShiftSemiNMF(
            n_components=2,
            atom_length=2,
            max_iter=20,
            boundary="open_end",
            end_weight=0.1,
            transform_algorithm="active_set",
            random_state=0,
        ),  # fmt: skip
        ShiftSemiNMF(
            n_components=2,
            atom_length=2,
            max_iter=20,
            init="subsample",
            init_size=5,
            random_state=0,
        ),  # fmt: skip
        ActivityAligner(grid_size=(3, 3), max_warp_iter=5, max_iter=3),
        *(entry.build(0)[1] for entry in GENERATORS.values()),
        # The block sampler's source that no registered generator uses.
        BlockSampler(source="random", random_state=0),
        ResidualNoise(random_state=0),
    ]
)
def test_sklearn_compatible_estimator(estimator, check):
    if check.func.__name__ == "check_array_api_input":
        pytest.skip("array-API input is not supported")
    check(estimator)
