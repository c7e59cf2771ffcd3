"""Saving fitted models, and loading them safely.

Two formats, chosen by the file name:

* ``.skops`` (needs the ``persist`` extra, ``pip install shiftnmf[persist]``):
  :mod:`skops.io` stores the model as data and rebuilds it only from types on an
  allow-list, so loading a file from an untrusted source runs no code from it.
  :func:`load_model` trusts the shiftnmf estimators (and skops trusts
  scikit-learn's own, such as :class:`~sklearn.pipeline.Pipeline`) and refuses
  any other type unless it is named in ``trusted``.
* anything else (``.joblib``, ``.pkl``): :func:`joblib.dump`, i.e. pickle.
  **Loading a pickle runs whatever code the file says**: only load such files
  that you or someone you trust wrote. Pickles are faster and need nothing
  beyond scikit-learn's dependencies.

Fitted estimators and pipelines give identical results after either round
trip. As with scikit-learn, load a model with the versions of shiftnmf and
scikit-learn that saved it: :func:`load_model` refuses a file written with
another scikit-learn version.

Both functions are safe against damage: :func:`save_model` writes a temporary
file next to the target and renames it, so an interrupted save leaves the old
file or the new one; :func:`load_model` raises :class:`ModelFileError` for any
file that does not hold a model it can use.
"""

import importlib.util
import os
import warnings
from pathlib import Path

import joblib
from sklearn.base import BaseEstimator
from sklearn.exceptions import InconsistentVersionWarning

from ._files import atomic_write
from .generation import ResidualNoise
from .generation._registry import generator_types, type_name
from .primitives import ShiftSemiNMF
from .timing import ActivityAligner

__all__ = [
    "TRUSTED_TYPES",
    "ModelFileError",
    "check_can_save",
    "fit_or_load",
    "load_model",
    "save_model",
]


class ModelFileError(ValueError):
    """A model file that exists but does not hold a model that can be used.

    Raised by :func:`load_model` for a file that is not a model file at all
    (random bytes, an empty file, a CSV, an empty zip), a damaged one (cut
    short), one that holds something other than a scikit-learn estimator, and
    one written by an incompatible version (of scikit-learn, or of shiftnmf
    when it names a class this version does not have). The message names the
    file and the problem. It is a :class:`ValueError`, so code that catches
    bad values catches it too.
    """


#: Types :func:`load_model` accepts in ``.skops`` files without being told: the
#: shiftnmf estimators (the samplers and the types they hold from the
#: generators' registry), and the containers their fitted attributes use that
#: skops does not trust by itself (a sparse array is plain data).
TRUSTED_TYPES = tuple(
    sorted(
        {
            "scipy.sparse._csr.csr_array",
            type_name(ShiftSemiNMF),
            type_name(ActivityAligner),
            type_name(ResidualNoise),
            *generator_types(),
        }
    )
)


def _skops_io():
    try:
        import skops.io
    except ImportError:
        raise ImportError(
            "Saving and loading .skops files needs skops: pip install "
            "'shiftnmf[persist]' (or pip install skops)."
        ) from None
    return skops.io


def _check_path(path):
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or path-like; got {type(path).__name__}.")
    return Path(path)


def check_can_save(path):
    """Raise before any work when :func:`save_model` could not write ``path``.

    Checks what can be known without the model: skops is installed for a
    ``.skops`` name, and the folder exists.

    Parameters
    ----------
    path : str or path-like
        Where the model is to be saved.

    Raises
    ------
    ImportError
        For a ``.skops`` name without skops installed.
    OSError
        If the folder of ``path`` does not exist or ``path`` is a folder.

    Examples
    --------
    >>> from shiftnmf.persistence import check_can_save
    >>> check_can_save("no/such/folder/model.joblib")
    Traceback (most recent call last):
        ...
    FileNotFoundError: ...
    """
    from ._files import check_writable_folder

    path = _check_path(path)
    if path.suffix == ".skops":
        _skops_io()
    check_writable_folder(path)


def save_model(model, path):
    """Save a fitted estimator or pipeline; the format follows the suffix.

    Parameters
    ----------
    model : estimator
        Typically a fitted :class:`~shiftnmf.ShiftSemiNMF` or a pipeline.
    path : str or path-like
        ``*.skops`` for the safe-to-load skops format, any other name for a
        joblib pickle.

    Returns
    -------
    path : pathlib.Path
        Where the model was written.

    Raises
    ------
    ImportError
        For a ``.skops`` name without skops installed (checked before writing).
    OSError
        If the folder does not exist or cannot be written, or the write fails.
        The model is written to a temporary file in the same folder and then
        renamed, so a failed or interrupted save leaves any previous file at
        ``path`` untouched.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from shiftnmf import ShiftSemiNMF
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.persistence import load_model, save_model
    >>> X = make_motion_primitives(n_samples=10, random_state=0).data
    >>> model = ShiftSemiNMF(n_components=4, atom_length=16, max_iter=5,
    ...                      tol=0, random_state=0).fit(X)
    >>> folder = tempfile.mkdtemp()
    >>> path = save_model(model, pathlib.Path(folder) / "model.joblib")
    >>> (load_model(path).components_ == model.components_).all()
    np.True_
    """
    path = _check_path(path)
    skops_io = _skops_io() if path.suffix == ".skops" else None
    with atomic_write(path) as temporary:
        if skops_io is not None:
            skops_io.dump(model, temporary)
        else:
            joblib.dump(model, temporary)
    return path


def fit_or_load(estimator, X, y=None, *, cache=None):
    """Fit ``estimator``, or load the copy fitted before on the same inputs.

    With a ``cache`` folder, the fitted estimator is saved there (a joblib
    pickle named by a hash of the estimator's class, its parameters and the
    data), and a later call with equal parameters and data loads it instead of
    fitting again: what a script that plots several figures of one long fit
    needs. The key does not see the code: a cache must not outlive the version
    of shiftnmf (and scikit-learn) that filled it.

    Parameters
    ----------
    estimator : estimator
        An unfitted estimator or pipeline; fitted in place on a cache miss.
    X : array-like or list of arrays
        The training data, as ``estimator.fit`` takes it.
    y : array-like or None, default=None
        Labels, passed on to ``fit``.
    cache : str, path-like or None, default=None
        An existing folder for the fitted models; None fits every time.

    Returns
    -------
    fitted : estimator
        ``estimator`` itself after a fit, or the loaded copy.

    Raises
    ------
    FileNotFoundError
        If ``cache`` is not an existing folder (checked before the fit).

    Examples
    --------
    >>> import tempfile
    >>> from shiftnmf import ShiftSemiNMF
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.persistence import fit_or_load
    >>> X = make_motion_primitives(n_samples=10, random_state=0).data
    >>> folder = tempfile.mkdtemp()
    >>> def model():
    ...     return ShiftSemiNMF(n_components=4, atom_length=16, max_iter=5,
    ...                         tol=0, random_state=0)
    >>> first = fit_or_load(model(), X, cache=folder)
    >>> again = fit_or_load(model(), X, cache=folder)  # loaded, not fitted
    >>> (again.components_ == first.components_).all()
    np.True_
    """
    if cache is None:
        return estimator.fit(X, y)
    folder = _check_path(cache)
    if not folder.is_dir():
        raise FileNotFoundError(f"The cache folder {folder} does not exist.")
    key = joblib.hash((type_name(type(estimator)), estimator.get_params(), X, y))
    path = folder / f"{key}.joblib"
    if path.exists():
        return load_model(path)
    save_model(estimator.fit(X, y), path)
    return estimator


def load_model(path, trusted=None):
    """Load a model written by :func:`save_model` (or skops / joblib).

    Parameters
    ----------
    path : str or path-like
        A ``.skops`` file is loaded safely: only the types in
        :data:`TRUSTED_TYPES`, those skops trusts by default and those in
        ``trusted`` may be built. Any other file is unpickled with
        :func:`joblib.load`, which can run arbitrary code: use it only for
        files you trust.
    trusted : list of str, default=None
        Further type names to allow in a ``.skops`` file, as
        :func:`skops.io.get_untrusted_types` lists them. Check each before
        adding it. Ignored for pickles, which cannot be restricted.

    Returns
    -------
    model : estimator

    Raises
    ------
    FileNotFoundError
        If there is no file at ``path``.
    ModelFileError
        If the file is not a model file, is damaged, holds something other
        than a scikit-learn estimator, or was written by an incompatible
        version.
    skops.io.exceptions.UntrustedTypesFoundException
        If a ``.skops`` file holds a type that is not trusted.
    """
    path = _check_path(path)
    if not path.is_file():
        raise FileNotFoundError(f"No model file at {path}.")
    if path.suffix == ".skops":
        if trusted is not None and (
            isinstance(trusted, str) or not all(isinstance(t, str) for t in trusted)
        ):
            raise TypeError("trusted must be a list of type names (str).")
        skops_io = _skops_io()
        from skops.io.exceptions import UntrustedTypesFoundException

        def read():
            return skops_io.load(path, trusted=[*TRUSTED_TYPES, *(trusted or ())])

        passes = (UntrustedTypesFoundException,)
        what = "a skops model file"
    else:

        def read():
            return joblib.load(path)

        passes = ()
        what = "a joblib/pickle model file"
    if path.stat().st_size == 0:
        raise ModelFileError(f"{path} is empty, not {what}.")
    try:
        with warnings.catch_warnings():
            # scikit-learn only warns when an estimator was pickled by another
            # version, and its results may then be wrong.
            warnings.simplefilter("error", InconsistentVersionWarning)
            model = read()
    except InconsistentVersionWarning as exc:
        raise ModelFileError(
            f"{path} was written with scikit-learn {exc.original_sklearn_version}"
            f", this is {exc.current_sklearn_version}; refit the model or load "
            "it with the version that wrote it."
        ) from None
    except (*passes, OSError):
        raise
    except (ImportError, AttributeError) as exc:
        raise ModelFileError(_missing_class_message(path, exc, what)) from exc
    except Exception as exc:
        # A damaged or foreign file fails inside the unpickler or unzipper with
        # any exception type (KeyError, EOFError, IndexError, UnpicklingError,
        # BadZipFile, ...); what the caller needs is whether it ever was one.
        raise ModelFileError(_unreadable_message(path, what)) from exc
    if not isinstance(model, BaseEstimator):
        raise ModelFileError(
            f"{path} holds a {type(model).__name__}, not a fitted estimator or "
            "pipeline."
        )
    return model


# How the files of each format begin: a zip (skops), a pickle of protocol 2 or
# later, or one of the compressed files joblib writes (zlib, gzip, bz2, xz, lz4).
_MAGIC = {
    "a skops model file": (b"PK",),
    "a joblib/pickle model file": (
        b"\x80",
        b"x",
        b"\x1f\x8b",
        b"BZh",
        b"\xfd7zXZ",
        b"\x04\x22\x4d\x18",
    ),
}


def _unreadable_message(path, what):
    with open(path, "rb") as file:
        head = file.read(8)
    if head.startswith(_MAGIC[what]):
        return (
            f"{path} is damaged: it begins as {what} but cannot be read (cut "
            "short or overwritten?); save the model again."
        )
    return f"{path} is not {what}; was it written by save_model?"


def _missing_class_message(path, exc, what):
    """Unpickling names classes by module and name; one of them is not here."""
    module = getattr(exc, "name", None) or ""
    package = module.split(".")[0]
    if isinstance(exc, ModuleNotFoundError) and not package.isidentifier():
        # Text read as a protocol-0 pickle names "modules" such as 'mport os'.
        return _unreadable_message(path, what)
    if (
        isinstance(exc, ModuleNotFoundError)
        and importlib.util.find_spec(package) is None
    ):
        return (
            f"{path} holds objects of the package {package!r}, which is not "
            "installed here; install it, or load the file where it was written."
        )
    return (
        f"{path} was written by another version: it names "
        f"{module or 'a class'!s}, which this version does not have; refit the "
        "model or load it with the versions that wrote it."
    )
