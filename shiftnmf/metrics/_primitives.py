"""Shift-invariant comparison of two sets of primitives."""

import numpy as np
from scipy import fft as sp_fft
from scipy.optimize import linear_sum_assignment

from .._unit_norm import unit_normalize


def _unit(W):
    W = np.asarray(W, dtype=np.float64)
    if W.ndim == 2:
        W = W[None]
    if W.ndim != 3:
        raise ValueError(
            "Primitives must have shape (n_components, n_channels, atom_length); "
            f"got shape {W.shape}."
        )
    # A zero primitive stays zero and matches nothing: its similarities are 0.
    return unit_normalize(W)


def _similarity_and_lag(components_a, components_b):
    A, B = _unit(components_a), _unit(components_b)
    if A.shape[1] != B.shape[1]:
        raise ValueError(
            f"The primitives have {A.shape[1]} and {B.shape[1]} channels; they "
            "must have the same channels."
        )
    n_fft = sp_fft.next_fast_len(A.shape[2] + B.shape[2] - 1, real=True)
    # Circular cross-correlation; n_fft is long enough that no wrap-around mixes
    # positive and negative lags.
    cross = sp_fft.irfft(
        np.einsum(
            "adf,bdf->abf",
            sp_fft.rfft(A, n_fft),
            np.conj(sp_fft.rfft(B, n_fft)),
        ),
        n_fft,
    )
    best = cross.argmax(axis=-1)
    lag = np.where(best < n_fft - B.shape[2] + 1, best, best - n_fft)
    return np.take_along_axis(cross, best[..., None], axis=-1)[..., 0], lag


def primitive_similarity(components_a, components_b, *, return_lags=False):
    """Shift-invariant similarity of every pair of primitives.

    The similarity of primitives ``a`` and ``b`` is the largest normalised
    cross-correlation over all relative shifts (zero outside each primitive),
    summed over channels: ``max_s sum_{d,l} a[d, l] b[d, l + s] / (|a| |b|)``.
    It is 1 for the same shape at any shift, and keeps the sign, because
    non-negative activations cannot turn a primitive into its negative.

    Parameters
    ----------
    components_a : array-like of shape (n_a, n_channels, length_a)
        First set of primitives (e.g. ``model.components_``).
    components_b : array-like of shape (n_b, n_channels, length_b)
        Second set, with the same channels; lengths may differ.
    return_lags : bool, default=False
        Also return the shift that gives each similarity.

    Returns
    -------
    similarity : ndarray of shape (n_a, n_b)
        Values in [-1, 1].
    lags : ndarray of int of shape (n_a, n_b)
        Only with ``return_lags=True``: ``lags[i, j] = s`` means that ``b_j``
        drawn ``s`` steps later lines up best with ``a_i``.

    Examples
    --------
    >>> import numpy as np
    >>> from shiftnmf.metrics import primitive_similarity
    >>> a = np.zeros((1, 1, 8)); a[0, 0, 2:4] = 1
    >>> b = np.roll(a, 3, axis=-1)
    >>> primitive_similarity(a, np.concatenate([b, -b])).round(6)
    array([[1., 0.]])

    The shifted copy matches exactly; the negated one at best does not overlap.
    """
    similarity, lags = _similarity_and_lag(components_a, components_b)
    return (similarity, lags) if return_lags else similarity


def match_primitives(components_a, components_b):
    """Pair up two sets of primitives one to one, most similar pairs first.

    The pairing maximises the total :func:`primitive_similarity` (Hungarian
    algorithm, :func:`scipy.optimize.linear_sum_assignment`); with sets of
    different sizes, ``min(n_a, n_b)`` pairs are formed.

    Parameters
    ----------
    components_a : array-like of shape (n_a, n_channels, length_a)
        First set of primitives, e.g. the true ones.
    components_b : array-like of shape (n_b, n_channels, length_b)
        Second set, e.g. learned ones.

    Returns
    -------
    index_a : ndarray of shape (n_pairs,)
        Primitives of the first set, in increasing order.
    index_b : ndarray of shape (n_pairs,)
        Their partners in the second set.
    similarity : ndarray of shape (n_pairs,)
        Similarity of each pair.

    Examples
    --------
    >>> from shiftnmf.datasets import make_motion_primitives
    >>> from shiftnmf.metrics import match_primitives
    >>> W = make_motion_primitives(n_samples=1, random_state=0).components
    >>> index_a, index_b, similarity = match_primitives(W, W[::-1])
    >>> index_b.tolist(), similarity.round(6).tolist()
    ([3, 2, 1, 0], [1.0, 1.0, 1.0, 1.0])
    """
    similarity = primitive_similarity(components_a, components_b)
    index_a, index_b = linear_sum_assignment(similarity, maximize=True)
    return index_a, index_b, similarity[index_a, index_b]
