"""Fitted models survive pickle, joblib and skops with identical outputs."""

import pickle

import joblib
import numpy as np
import pytest
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from shiftnmf import ActivityAligner, IntegrateFireSampler, ShiftSemiNMF
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.persistence import TRUSTED_TYPES, load_model, save_model

pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")


@pytest.fixture(scope="module")
def data():
    return make_motion_primitives(
        n_samples=16, n_components=3, n_timesteps=60, n_events=3, n_classes=2,
        random_state=0,
    )  # fmt: skip


@pytest.fixture(scope="module")
def model(data):
    return ShiftSemiNMF(
        n_components=3, atom_length=16, max_iter=20, random_state=0
    ).fit(data.data)


@pytest.fixture(scope="module")
def pipeline(data):
    return make_pipeline(
        ShiftSemiNMF(n_components=3, atom_length=16, max_iter=20, random_state=0),
        ActivityAligner(),
        IntegrateFireSampler(random_state=0),
    ).fit(data.data, data.target)


def _assert_same_model(loaded, model, X):
    assert type(loaded) is type(model)
    assert loaded.get_params() == model.get_params()
    np.testing.assert_array_equal(loaded.components_, model.components_)
    codes = model.transform(X)
    np.testing.assert_array_equal(loaded.transform(X), codes)
    np.testing.assert_array_equal(
        loaded.inverse_transform(codes), model.inverse_transform(codes)
    )
    assert loaded.score(X) == model.score(X)


def _assert_same_pipeline(loaded, pipeline, X, y):
    _assert_same_model(loaded[0], pipeline[0], X)
    codes = pipeline[0].transform(X)
    np.testing.assert_array_equal(
        loaded[1].transform(codes, y), pipeline[1].transform(codes, y)
    )
    for left, right in zip(
        loaded[-1].sample(4, y=y[0]), pipeline[-1].sample(4, y=y[0]), strict=True
    ):
        np.testing.assert_array_equal(left, right)


def test_pickle_round_trip(model, pipeline, data):
    _assert_same_model(pickle.loads(pickle.dumps(model)), model, data.data)
    loaded = pickle.loads(pickle.dumps(pipeline))
    _assert_same_pipeline(loaded, pipeline, data.data, data.target)


def test_joblib_round_trip_through_save_model(tmp_path, model, pipeline, data):
    path = save_model(model, tmp_path / "model.joblib")
    assert path.is_file()
    _assert_same_model(joblib.load(path), model, data.data)
    _assert_same_model(load_model(path), model, data.data)
    save_model(pipeline, str(tmp_path / "pipeline.pkl"))
    loaded = load_model(str(tmp_path / "pipeline.pkl"))
    _assert_same_pipeline(loaded, pipeline, data.data, data.target)


def test_skops_round_trip_trusts_only_shiftnmf_types(tmp_path, model, pipeline, data):
    skops_io = pytest.importorskip("skops.io")
    path = save_model(pipeline, tmp_path / "pipeline.skops")
    # Everything in the file that skops does not trust itself is in our list.
    assert set(skops_io.get_untrusted_types(file=path)) <= set(TRUSTED_TYPES)
    loaded = load_model(path)
    _assert_same_pipeline(loaded, pipeline, data.data, data.target)
    _assert_same_model(
        load_model(save_model(model, tmp_path / "model.skops")), model, data.data
    )


def test_skops_refuses_other_types_unless_trusted(tmp_path, model):
    skops_io = pytest.importorskip("skops.io")
    from skops.io.exceptions import UntrustedTypesFoundException

    # A function from outside scikit-learn, as a crafted file could name.
    pipe = make_pipeline(FunctionTransformer(np.linalg.norm), model)
    path = save_model(pipe, tmp_path / "other.skops")
    with pytest.raises(UntrustedTypesFoundException, match="norm"):
        load_model(path)
    extra = [t for t in skops_io.get_untrusted_types(file=path) if "norm" in t]
    loaded = load_model(path, trusted=extra)
    assert loaded[-1].n_components == model.n_components


def test_load_model_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="No model file"):
        load_model(tmp_path / "missing.joblib")
    path = tmp_path / "x.skops"
    path.write_bytes(b"")
    with pytest.raises(TypeError, match="list of type names"):
        load_model(path, trusted="shiftnmf.ShiftSemiNMF")
    with pytest.raises(TypeError, match="path"):
        save_model(None, 3)
