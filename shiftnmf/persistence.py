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
scikit-learn that saved it.
"""

import os
from pathlib import Path

import joblib

__all__ = ["TRUSTED_TYPES", "load_model", "save_model"]

#: Types :func:`load_model` accepts in ``.skops`` files without being told: the
#: shiftnmf estimators, and the containers their fitted attributes use that
#: skops does not trust by itself (a sparse array is plain data).
TRUSTED_TYPES = (
    "scipy.sparse._csr.csr_array",
    "shiftnmf._aligner.ActivityAligner",
    "shiftnmf._sampler.IntegrateFireSampler",
    "shiftnmf._shift_semi_nmf.ShiftSemiNMF",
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
    if path.suffix == ".skops":
        _skops_io().dump(model, path)
    else:
        joblib.dump(model, path)
    return path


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
    skops.io.exceptions.UntrustedTypesFoundException
        If a ``.skops`` file holds a type that is not trusted.
    """
    path = _check_path(path)
    if not path.is_file():
        raise FileNotFoundError(f"No model file at {path}.")
    if path.suffix != ".skops":
        return joblib.load(path)
    if trusted is not None and (
        isinstance(trusted, str) or not all(isinstance(t, str) for t in trusted)
    ):
        raise TypeError("trusted must be a list of type names (str).")
    return _skops_io().load(path, trusted=[*TRUSTED_TYPES, *(trusted or ())])
