"""Searches run in parallel without oversubscription, and unchanged on Dask."""

import os

import joblib
import numpy as np
import pandas as pd
import pytest
from sklearn.model_selection import GridSearchCV
from threadpoolctl import threadpool_info

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.model_selection import reconstruction_scorer, select_n_components

pytestmark = pytest.mark.filterwarnings(
    "ignore::sklearn.exceptions.ConvergenceWarning",
    "ignore:.*primitives have no activations:UserWarning",
)


@pytest.fixture(scope="module")
def X():
    return make_motion_primitives(
        n_samples=12, n_timesteps=60, n_events=3, random_state=0
    ).data


def _search(X, n_jobs=None):
    return GridSearchCV(
        ShiftSemiNMF(atom_length=16, max_iter=10, random_state=0),
        {"n_components": [1, 2]},
        scoring=reconstruction_scorer,
        cv=2,
        n_jobs=n_jobs,
        error_score="raise",
    ).fit(X)


def _pools():
    return [pool["num_threads"] for pool in threadpool_info()]


def test_process_workers_do_not_oversubscribe():
    # joblib caps native thread pools in its workers at cpu_count // n_jobs;
    # ShiftSemiNMF(n_jobs=None) asks scipy.fft for one thread on its own.
    pools = joblib.Parallel(n_jobs=2)(joblib.delayed(_pools)() for _ in range(2))
    limit = max(1, os.cpu_count() // 2)
    assert all(n <= limit for worker in pools for n in worker)
    assert ShiftSemiNMF()._terms(np.zeros((1, 1, 40))).n_jobs == 1


def test_search_on_a_local_dask_cluster(X):
    distributed = pytest.importorskip("distributed")
    expected = _search(X).cv_results_["mean_test_score"]
    expected_table = select_n_components(
        X, [1, 2], estimator=ShiftSemiNMF(atom_length=16, max_iter=10), cv=2,
        random_state=0,
    )  # fmt: skip
    # Thread workers talking TCP on the loopback interface: a real scheduler and
    # real network transfers, with no process start-up to wait for.
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=False,
            protocol="tcp",
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
        distributed.get_task_stream(client) as tasks,
        joblib.parallel_backend("dask"),
    ):
        scores = _search(X, n_jobs=-1).cv_results_["mean_test_score"]
        table = select_n_components(
            X, [1, 2], estimator=ShiftSemiNMF(atom_length=16, max_iter=10), cv=2,
            random_state=0, n_jobs=-1,
        )  # fmt: skip
    assert len(tasks.data) > 0, "nothing ran on the cluster"
    np.testing.assert_allclose(scores, expected)
    pd.testing.assert_frame_equal(table, expected_table)
