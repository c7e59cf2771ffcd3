"""The searches give each warning of their many fits once, with its count."""

import warnings

import pytest
from sklearn.exceptions import ConvergenceWarning

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_rhythmic_motion
from shiftnmf.model_selection import select_n_components, select_penalties

# Two fits of two candidates each stop at max_iter.
SEARCHES = {
    "select_n_components": lambda X, n_jobs: select_n_components(
        X, [2, 4], estimator=ShiftSemiNMF(atom_length=16, max_iter=2), cv=2,
        random_state=0, n_jobs=n_jobs,
    ),
    "select_penalties": lambda X, n_jobs: select_penalties(
        X, estimator=ShiftSemiNMF(atom_length=16, max_iter=2),
        n_components_list=[2, 4], alpha_fractions=[0.1], competition_list=[0.07],
        cv=2, random_state=0, n_jobs=n_jobs,
    ),
}  # fmt: skip


@pytest.mark.parametrize("n_jobs", [None, 2])
@pytest.mark.parametrize("search", SEARCHES)
def test_the_fits_warnings_are_given_once_each_with_their_count(search, n_jobs):
    X = make_rhythmic_motion(n_per_class=4, random_state=1).data
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        SEARCHES[search](X, n_jobs)
    unconverged = [w for w in caught if issubclass(w.category, ConvergenceWarning)]
    assert len(unconverged) == 1
    message = str(unconverged[0].message)
    assert message.startswith("ShiftSemiNMF did not converge in max_iter=2")
    assert message.endswith(f"(in 4 of the 4 fits of {search})")
    # From the caller's line: here the lambda's.
    assert unconverged[0].filename == __file__
