"""Sets of samples compared in a feature space, e.g. that of the pen shapes."""

from numbers import Integral, Real

import numpy as np
from scipy.spatial.distance import cdist, pdist

from .._sklearn_compat import Interval, validate_params
from .._validation import check_labels


def _check_features(name, A):
    A = np.asarray(A, dtype=np.float64)
    if A.ndim != 2 or A.shape[0] == 0:
        raise ValueError(f"{name} must be a non-empty 2-D array; got {A.shape}.")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{name} contains NaN or infinity.")
    return A


def _inside_manifold(reference, queries, k):
    """Whether each query lies within the k-NN radius of some reference point."""
    within = cdist(reference, reference)
    # Column k of the sorted distances is the k-th neighbour (column 0 is self).
    radius = np.sort(within, axis=1)[:, min(k, len(reference) - 1)]
    return np.any(cdist(queries, reference) <= radius[None, :], axis=1)


@validate_params(
    {
        "real": ["array-like"],
        "generated": ["array-like"],
        "k": [Interval(Integral, 1, None, closed="left")],
        "y_real": ["array-like", None],
        "y_generated": ["array-like", None],
    },
    prefer_skip_nested_validation=True,
)
def precision_recall(real, generated, *, k=3, y_real=None, y_generated=None):
    """Improved precision and recall of generated samples (Kynkäänniemi et al.).

    The manifold of a set is the union of balls around its points, each with
    the radius of the distance to the point's ``k``-th nearest neighbour in the
    set. Precision is the fraction of generated points inside the real
    manifold (are they plausible?), recall the fraction of real points inside
    the generated manifold (is the variety of the real ones covered?).

    Parameters
    ----------
    real : array-like of shape (n_real, n_features)
        Features of real samples, e.g. :func:`pen_shapes` of one class.
    generated : array-like of shape (n_generated, n_features)
        Features of the generated (or reconstructed) samples.
    k : int, default=3
        Neighbour that sets each ball's radius.
    y_real, y_generated : array-like of shape (n_real,) and (n_generated,), \
            default=None
        Classes of the samples. With them, precision and recall are taken
        within each class (generated samples against the real ones of their
        class) and averaged over the classes of ``y_generated``; every class
        needs at least two samples in each set.

    Returns
    -------
    precision : float
    recall : float

    References
    ----------
    .. [1] T. Kynkäänniemi, T. Karras, S. Laine, J. Lehtinen and T. Aila,
       "Improved precision and recall metric for assessing generative models",
       NeurIPS 2019.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import precision_recall
    >>> rng = np.random.RandomState(0)
    >>> real = rng.normal(size=(200, 2))
    >>> precision_recall(real, real + 10.0)
    (0.0, 0.0)
    """
    real = _check_features("real", real)
    generated = _check_features("generated", generated)
    if real.shape[1] != generated.shape[1]:
        raise ValueError(
            f"real has {real.shape[1]} features and generated {generated.shape[1]}."
        )
    if (y_real is None) != (y_generated is None):
        raise ValueError("Give both y_real and y_generated, or neither.")
    if y_real is None:
        precision = float(np.mean(_inside_manifold(real, generated, k)))
        recall = float(np.mean(_inside_manifold(generated, real, k)))
        return precision, recall
    y_real = check_labels("y_real", y_real, len(real))
    y_generated = check_labels("y_generated", y_generated, len(generated))
    scores = []
    for c in np.unique(y_generated):
        real_c, generated_c = real[y_real == c], generated[y_generated == c]
        if len(real_c) < 2 or len(generated_c) < 2:
            raise ValueError(
                f"Class {c!r} has {len(real_c)} real and {len(generated_c)} "
                "generated samples; precision and recall per class need at least "
                "2 of each."
            )
        scores.append(precision_recall(real_c, generated_c, k=k))
    precision, recall = np.mean(scores, axis=0)
    return float(precision), float(recall)


@validate_params(
    {
        "generated": ["array-like"],
        "train": ["array-like"],
        "test": ["array-like"],
        "quantile": [Interval(Real, 0, 1, closed="neither")],
    },
    prefer_skip_nested_validation=True,
)
def copy_rate(generated, train, test, *, quantile=0.05):
    """Fraction of generated samples that are near-copies of training samples.

    A generated sample is a near-copy when it is closer to its nearest training
    sample than a fraction ``1 - quantile`` of new real samples (``test``) are
    to theirs. The ``test`` samples themselves score ``quantile`` by
    construction; a further new real sample scores a little more, since the
    threshold is estimated from ``n = len(test)`` distances: about
    ``(quantile * (n - 1) + 1) / (n + 1)``, 0.063 for 71 test samples and
    ``quantile=0.05``. A model that replays its training samples scores
    near 1.

    Parameters
    ----------
    generated, train, test : array-like of shape (n, n_features)
        Features (e.g. :func:`pen_shapes`) of one class's generated, training
        and held-out real samples.
    quantile : float, default=0.05
        Quantile of the test samples' distances that sets the threshold.

    Returns
    -------
    rate : float

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import copy_rate
    >>> rng = np.random.RandomState(0)
    >>> train, test = rng.normal(size=(100, 3)), rng.normal(size=(100, 3))
    >>> copy_rate(train[:20], train, test)
    1.0
    """
    generated = _check_features("generated", generated)
    train = _check_features("train", train)
    test = _check_features("test", test)
    threshold = np.quantile(cdist(test, train).min(axis=1), quantile)
    return float(np.mean(cdist(generated, train).min(axis=1) < threshold))


@validate_params(
    {"generated": ["array-like"], "real": ["array-like"]},
    prefer_skip_nested_validation=True,
)
def spread_ratio(generated, real):
    """Mean pairwise distance within ``generated`` over that within ``real``.

    1 means as varied as the real samples, 0 identical samples; well above 1
    usually means malformed ones.

    Parameters
    ----------
    generated, real : array-like of shape (n, n_features), n >= 2
        Features of one class's generated and real samples.

    Returns
    -------
    ratio : float

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import spread_ratio
    >>> real = np.random.RandomState(0).normal(size=(50, 2))
    >>> round(spread_ratio(0.5 * real, real), 6)
    0.5
    """
    generated = _check_features("generated", generated)
    real = _check_features("real", real)
    if len(generated) < 2 or len(real) < 2:
        raise ValueError("spread_ratio needs at least 2 samples in each set.")
    return float(pdist(generated).mean() / pdist(real).mean())
