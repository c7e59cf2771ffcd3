"""Per-class statistics of activation codes, shared by the timing and generation layers.

Codes ``H`` are ``(n_samples, n_components, n_timesteps)``; their non-zero
entries are the events. The aligner computes the intensity and scaling
matrices (eq. 9 of the method) before and after aligning; the samplers learn
from them and translate requested labels with :func:`encode_labels`.
"""

import numpy as np


def class_event_statistics(H, class_index, n_classes):
    """Intensity and scaling matrices of every class (eq. 9).

    Parameters
    ----------
    H : ndarray of shape (n_samples, n_components, n_timesteps)
    class_index : ndarray of int of shape (n_samples,)
        Class of each sample in ``range(n_classes)``; every class non-empty.
    n_classes : int

    Returns
    -------
    intensity : ndarray of shape (n_classes, n_components, n_timesteps)
        Fraction of the class's samples with an event of primitive ``k`` at
        time ``t``.
    scaling : ndarray of shape (n_classes, n_components, n_timesteps)
        Mean amplitude of those events; 0 where there are none.
    counts : ndarray of shape (n_classes, n_components, n_timesteps)
        Number of events (float).
    """
    shape = (n_classes,) + H.shape[1:]
    counts = np.zeros(shape)
    sums = np.zeros(shape)
    for c in range(n_classes):
        members = H[class_index == c]
        counts[c] = np.count_nonzero(members, axis=0)
        sums[c] = members.sum(axis=0, dtype=np.float64)
    class_sizes = np.bincount(class_index, minlength=n_classes)
    intensity = counts / class_sizes[:, None, None]
    scaling = np.zeros(shape)
    np.divide(sums, counts, out=scaling, where=counts > 0)
    return intensity, scaling, counts


def encode_labels(classes, y):
    """Indices of the labels ``y`` in the sorted array ``classes``.

    Raises
    ------
    ValueError
        If a label is not one of ``classes``.
    """
    y = np.asarray(y)
    try:
        index = np.clip(np.searchsorted(classes, y), 0, len(classes) - 1)
        known = classes[index] == y
    except TypeError:
        known = np.zeros(y.shape, dtype=bool)
    if not np.all(known):
        unknown = np.unique(y[~known]).tolist()
        raise ValueError(
            f"Unknown class label(s) {unknown[:10]}; the estimator was fitted on "
            f"classes {classes.tolist()}."
        )
    return index
