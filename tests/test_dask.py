"""transform and inverse_transform of dask arrays, chunk by chunk, on a cluster."""

import subprocess
import sys

import numpy as np
import pytest

from shiftnmf import ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives

da = pytest.importorskip("dask.array")
dask = pytest.importorskip("dask")
distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def data():
    return make_motion_primitives(n_samples=40, noise=0.01, random_state=0).data


@pytest.fixture(scope="module")
def model(data):
    return ShiftSemiNMF(n_components=4, atom_length=16, random_state=0).fit(data)


@pytest.fixture(scope="module")
def client():
    # Thread workers talking TCP on the loopback interface only.
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=False, protocol="tcp",
            host="127.0.0.1", dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster, timeout="30s") as client,
    ):  # fmt: skip
        yield client


# The samples of each block encoded; module-level, so that the copies of the
# model that the (thread) workers unpickle record here too.
ENCODED_BLOCKS = []


class RecordingSemiNMF(ShiftSemiNMF):
    def transform(self, X):
        if isinstance(X, np.ndarray):  # a block, not the whole dask array
            ENCODED_BLOCKS.append(X.shape[0])
        return super().transform(X)


def load(data, start, rows):
    return data[start : start + rows]


def chunks_from_delayed(data, rows):
    """A dask array of ``data`` whose chunks are each loaded by one task."""
    parts = [
        da.from_delayed(
            dask.delayed(load)(data, start, rows),
            shape=(min(rows, len(data) - start), *data.shape[1:]),
            dtype=data.dtype,
        )
        for start in range(0, len(data), rows)
    ]
    return da.concatenate(parts, axis=0)


def test_transform_is_lazy_and_runs_chunk_by_chunk_on_the_cluster(data, client):
    model = RecordingSemiNMF(n_components=4, atom_length=16, random_state=0)
    model.fit(data)
    X = chunks_from_delayed(data, 10)
    ENCODED_BLOCKS.clear()
    with distributed.get_task_stream(client) as before:
        H = model.transform(X)
    assert isinstance(H, da.Array)
    assert before.data == [] and ENCODED_BLOCKS == []  # nothing computed yet
    assert H.chunks == ((10, 10, 10, 10), (4,), (data.shape[2],))
    assert H.dtype == np.float64
    with distributed.get_task_stream(client) as tasks:
        codes = H.compute()
    assert ENCODED_BLOCKS == [10, 10, 10, 10]  # one chunk at a time
    workers = set(client.scheduler_info()["workers"])
    assert tasks.data and {task["worker"] for task in tasks.data} <= workers
    expected = ShiftSemiNMF(**model.get_params()).fit(data).transform(data)
    np.testing.assert_allclose(codes, expected, rtol=1e-12, atol=1e-14)


def test_inverse_transform_of_dask_codes_equals_in_memory(data, model, client):
    codes = model.transform(data)
    H = da.from_array(codes, chunks=(15, 4, data.shape[2]))
    X = model.inverse_transform(H)
    assert isinstance(X, da.Array)
    assert X.chunks[0] == (15, 15, 10)
    np.testing.assert_allclose(
        X.compute(), model.inverse_transform(codes), rtol=1e-12, atol=1e-14
    )


def test_chunks_along_time_and_float32(data, model):
    X = da.from_array(data.astype(np.float32), chunks=(7, 1, 30))
    H = model.transform(X)
    assert H.dtype == np.float32 and H.chunks[0] == X.chunks[0]
    with dask.config.set(scheduler="synchronous"):
        np.testing.assert_allclose(
            H.compute(), model.transform(data.astype(np.float32)), rtol=1e-5
        )


def test_two_dimensional_model(data):
    X2 = data[:, 0]
    model = ShiftSemiNMF(n_components=2, atom_length=16, random_state=0).fit(X2)
    H = model.transform(da.from_array(X2, chunks=(16, X2.shape[1])))
    assert H.shape == (40, 2, X2.shape[1])
    with dask.config.set(scheduler="synchronous"):
        np.testing.assert_allclose(H.compute(), model.transform(X2), rtol=1e-12)
        R = model.inverse_transform(H).compute()
    np.testing.assert_allclose(R, model.inverse_transform(model.transform(X2)))
    assert R.shape == X2.shape


def test_shape_errors_are_raised_before_computing(data, model):
    with pytest.raises(ValueError, match="has 1 on axis 1, but ShiftSemiNMF expects 2"):
        model.transform(da.from_array(data[:, :1]))
    with pytest.raises(ValueError, match="got a 2-D dask array"):
        model.transform(da.from_array(data[:, 0]))
    with pytest.raises(ValueError, match="n_components=4"):
        model.inverse_transform(da.zeros((3, 5, 50)))


def test_invalid_values_raise_when_computed(data, model):
    X = data.copy()
    X[3, 0, 5] = np.nan
    H = model.transform(da.from_array(X, chunks=(10, 2, X.shape[2])))
    with (
        dask.config.set(scheduler="synchronous"),
        pytest.raises(ValueError, match="NaN"),
    ):
        H.compute()


def test_package_import_does_not_import_dask():
    code = "import sys, shiftnmf; print('dask' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize("n_components", [4, 12])  # 12: some are re-seeded
def test_partial_fit_on_the_cluster_equals_in_memory(data, client, n_components):
    def stream(as_dask):
        model = ShiftSemiNMF(n_components=n_components, atom_length=16, random_state=0)
        for start in range(0, 40, 20):
            batch = data[start : start + 20]
            model.partial_fit(da.from_array(batch, chunks=7) if as_dask else batch)
        return model

    with distributed.get_task_stream(client) as tasks:
        spread = stream(as_dask=True)
    assert tasks.data, "nothing ran on the cluster"
    local = stream(as_dask=False)
    assert spread.n_steps_ == local.n_steps_ == 2
    assert spread.n_reseeded_ == local.n_reseeded_
    assert (local.n_reseeded_ > 0) == (n_components == 12)
    assert spread.n_features_in_ == 2
    np.testing.assert_allclose(
        spread.components_, local.components_, rtol=1e-9, atol=1e-10
    )


def test_partial_fit_checks_a_dask_batch_before_computing(data):
    model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0)
    with pytest.raises(ValueError, match="ndim=4"):
        model.partial_fit(da.zeros((2, 2, 2, 40)))
    with pytest.raises(ValueError, match="atom_length = 16"):
        model.partial_fit(da.from_array(data[:, :, :10]))
    model.partial_fit(da.from_array(data[:10]))
    with pytest.raises(ValueError, match="expects 2"):
        model.partial_fit(da.from_array(data[:10, :1]))


def test_invalid_values_in_a_dask_batch_raise_as_in_memory(data):
    X = data[:20].copy()
    X[13, 1, 7] = np.inf
    model = ShiftSemiNMF(n_components=4, atom_length=16, random_state=0)
    with pytest.raises(ValueError) as in_memory:
        model.partial_fit(X)
    with (
        dask.config.set(scheduler="synchronous"),
        pytest.raises(ValueError) as chunked,
    ):
        ShiftSemiNMF(n_components=4, atom_length=16).partial_fit(
            da.from_array(X, chunks=7)
        )
    assert "infinity" in str(in_memory.value)
    assert str(chunked.value) == str(in_memory.value)
