"""Fitted models survive pickle, joblib and skops with identical outputs."""

import pickle

import joblib
import numpy as np
import pytest
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from shiftnmf import ShiftSemiNMF, make_generator
from shiftnmf.datasets import make_motion_primitives
from shiftnmf.generation._registry import GENERATORS
from shiftnmf.persistence import (
    TRUSTED_TYPES,
    ModelFileError,
    check_can_save,
    fit_or_load,
    load_model,
    save_model,
)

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


@pytest.fixture(scope="module", params=list(GENERATORS))
def pipeline(data, request):
    """The pipeline of every registered generator."""
    return make_generator(
        request.param,
        primitives=ShiftSemiNMF(
            n_components=3, atom_length=16, max_iter=20, random_state=0
        ),
        random_state=0,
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


# ------------------------------------------------------------ damaged files


# Protocol-0 pickle of an instance of shiftnmf._gone.Old, a class that is not
# (or no longer) there.
OLD_PICKLE = b"cshiftnmf._gone\nOld\n(tR."
# The same of a package that is not installed.
MISSING_PACKAGE = b"cnot_a_package_here\nOld\n(tR."


def _zip_with_nothing(path):
    import zipfile

    zipfile.ZipFile(path, "w").close()


def _truncated(path, model):
    save_model(model, path)
    content = path.read_bytes()
    path.write_bytes(content[: len(content) // 2])


@pytest.mark.parametrize(
    "name, make, message",
    [
        ("random.joblib", lambda p, m: p.write_bytes(bytes(range(256)) * 4), "not a"),
        ("empty.joblib", lambda p, m: p.write_bytes(b""), "is empty"),
        ("table.csv", lambda p, m: p.write_text("a,b\n1,2\n"), "not a"),
        ("empty.zip", lambda p, m: _zip_with_nothing(p), "not a"),
        ("cut.joblib", _truncated, "damaged"),
        ("cut.skops", _truncated, "damaged"),
        ("random.skops", lambda p, m: p.write_bytes(bytes(range(256))), "not a"),
        ("dict.joblib", lambda p, m: joblib.dump({"W": 1}, p), "holds a dict"),
        ("old.pkl", lambda p, m: p.write_bytes(OLD_PICKLE), "another version"),
        ("attr.pkl", lambda p, m: p.write_bytes(b"cshiftnmf\nOld\n(tR."), "version"),
        ("pkg.pkl", lambda p, m: p.write_bytes(MISSING_PACKAGE), "not installed"),
        # Text that the unpickler reads as a protocol-0 pickle.
        ("text.pkl", lambda p, m: p.write_text("import os\n"), "not a"),
        ("zip.joblib", lambda p, m: _zip_with_nothing(p), "not a"),
    ],
)
def test_bad_model_files_raise_model_file_error(tmp_path, model, name, make, message):
    if name.endswith(".skops"):
        pytest.importorskip("skops.io")
    path = tmp_path / name
    make(path, model)
    with pytest.raises(ModelFileError, match=message) as info:
        load_model(path)
    assert str(path) in str(info.value)
    assert isinstance(info.value, ValueError)
    assert "\n" not in str(info.value)
    # In the user's terms: no exception of the unpickler or unzipper.
    assert "Error" not in str(info.value) and "pop from" not in str(info.value)


def test_model_of_another_scikit_learn_version(tmp_path, pipeline, monkeypatch):
    import sklearn.base

    # scikit-learn's own estimators (the Pipeline) record the version that
    # pickles them; loading compares it.
    monkeypatch.setattr(sklearn.base, "__version__", "0.1")
    path = save_model(pipeline, tmp_path / "old.joblib")
    monkeypatch.undo()
    with pytest.raises(ModelFileError, match="scikit-learn 0.1"):
        load_model(path)


# ----------------------------------------------------------- atomic saving


def test_interrupted_save_keeps_the_old_file(tmp_path, model, monkeypatch):
    path = save_model(model, tmp_path / "model.joblib")
    before = path.read_bytes()

    def dump_half_then_fail(value, filename, **kwargs):
        with open(filename, "wb") as f:
            f.write(b"half a model")
        raise KeyboardInterrupt

    monkeypatch.setattr(joblib, "dump", dump_half_then_fail)
    with pytest.raises(KeyboardInterrupt):
        save_model(model, path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["model.joblib"]


def test_full_disk_is_an_oserror_naming_the_file(tmp_path, model, monkeypatch):
    import errno

    def no_space(value, filename, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(joblib, "dump", no_space)
    path = tmp_path / "model.joblib"
    with pytest.raises(OSError, match=f"Cannot write {path}: No space left"):
        save_model(model, path)
    assert list(tmp_path.iterdir()) == []


def test_save_into_a_folder_that_cannot_be_written(tmp_path, model):
    # Tests may run as root, for whom read-only modes do not stop writes; a
    # "folder" that is a regular file stops everyone.
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(NotADirectoryError, match="is not a folder"):
        save_model(model, blocker / "model.joblib")
    with pytest.raises(FileNotFoundError, match="no folder"):
        save_model(model, tmp_path / "missing" / "model.joblib")


def test_save_keeps_compression_chosen_by_the_suffix(tmp_path, model, data):
    path = save_model(model, tmp_path / "model.joblib.gz")
    assert path.read_bytes()[:2] == b"\x1f\x8b"  # gzip
    _assert_same_model(load_model(path), model, data.data)


def test_skops_without_skops_is_refused_before_writing(tmp_path, model, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "skops", None)
    monkeypatch.setitem(sys.modules, "skops.io", None)
    with pytest.raises(ImportError, match="pip install"):
        check_can_save(tmp_path / "m.skops")
    with pytest.raises(ImportError, match="pip install"):
        save_model(model, tmp_path / "m.skops")
    assert list(tmp_path.iterdir()) == []


def test_folder_without_write_permission(tmp_path, model, monkeypatch):
    import errno
    import tempfile

    # Root ignores permission bits, so the refusal is simulated where it
    # happens: creating the temporary file in the folder.
    def refuse(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    path = tmp_path / "model.joblib"
    with pytest.raises(PermissionError, match=f"Cannot write {path}: Permission"):
        save_model(model, path)
    assert list(tmp_path.iterdir()) == []


def _small_model(**params):
    return ShiftSemiNMF(
        n_components=3, atom_length=8, max_iter=5, tol=0, random_state=0, **params
    )


def test_fit_or_load_fits_once_per_parameters_and_data(tmp_path, data, monkeypatch):
    first = fit_or_load(_small_model(), data.data, cache=tmp_path)
    assert len(list(tmp_path.iterdir())) == 1

    def no_fit(self, *args, **kwargs):
        raise AssertionError("fitted again although the cache holds the model")

    monkeypatch.setattr(ShiftSemiNMF, "fit", no_fit)
    again = fit_or_load(_small_model(), data.data, cache=tmp_path)
    np.testing.assert_array_equal(again.components_, first.components_)
    monkeypatch.undo()

    # Other parameters or other data are other fits.
    fit_or_load(_small_model(alpha=0.3), data.data, cache=tmp_path)
    fit_or_load(_small_model(), data.data[:8], cache=tmp_path)
    assert len(list(tmp_path.iterdir())) == 3


def test_fit_or_load_without_a_cache_fits_and_checks_its_folder(tmp_path, data):
    model = _small_model()
    assert fit_or_load(model, data.data) is model
    assert hasattr(model, "components_")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        fit_or_load(_small_model(), data.data, cache=tmp_path / "missing")
