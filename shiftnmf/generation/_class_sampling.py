"""What every per-class sampler of activation codes shares.

Both samplers learn from codes and class labels and draw codes of requested
classes; :class:`ClassSamplerMixin` holds the validation of both ends and the
drawing of training samples of a class, so that a new sampler only adds its
model of the events.
"""

from numbers import Integral

import numpy as np
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted

from .._class_statistics import encode_labels
from .._validation import validate_activations


class ClassSamplerMixin:
    """Class bookkeeping of a sampler fitted with ``fit(H, y)``.

    Sets ``classes_``, ``class_prior_`` and the training samples grouped by
    class in :meth:`_validate_classes` (the labels alone in
    :meth:`_set_classes`), and draws training samples of the requested
    classes in :meth:`_draw_members`.
    """

    def _require_y(self, y):
        if y is None:
            raise ValueError(
                f"{type(self).__name__} requires y to be passed, but the target y "
                "is None."
            )

    def _set_classes(self, y):
        """Set ``classes_`` and ``class_prior_``; each sample's class index and
        the size of every class."""
        self.classes_, class_index = np.unique(y, return_inverse=True)
        sizes = np.bincount(class_index, minlength=len(self.classes_))
        self.class_prior_ = sizes / len(y)
        return class_index, sizes

    def _validate_classes(self, H, y):
        """Validated codes ``(N, K, T)`` and each sample's class index."""
        self._require_y(y)
        H3, y = validate_activations(self, H, reset=True, y=y)
        class_index, sizes = self._set_classes(y)
        check_every_class_has_events(self.classes_, H3, class_index)
        # Training samples grouped by class, to draw members of a class at once.
        self._by_class = np.argsort(class_index, kind="stable")
        self._class_sizes = sizes
        # Generated codes keep the dtype of the training codes; kept by name,
        # since a dtype object is not among the types skops trusts.
        self._dtype = H3.dtype.name
        return H3, class_index

    def _sampling_rng(self, random_state):
        return check_random_state(
            self.random_state if random_state is None else random_state
        )

    def _sampling_request(self, n_samples, y, random_state):
        """The generator of a ``sample`` call and the class index of every
        sample it is to draw (see :func:`requested_classes`)."""
        check_is_fitted(self)
        rng = self._sampling_rng(random_state)
        return rng, requested_classes(self, n_samples, y, rng)

    def _members_of(self, c):
        """Every training sample of class index ``c``, in order."""
        stop = int(np.cumsum(self._class_sizes)[c])
        return self._by_class[stop - self._class_sizes[c] : stop]

    def _draw_members(self, class_index, rng):
        """One training sample, drawn uniformly, of each requested class."""
        sizes = self._class_sizes[class_index]
        starts = (np.cumsum(self._class_sizes) - self._class_sizes)[class_index]
        pick = np.minimum(
            (rng.random_sample(len(class_index)) * sizes).astype(int), sizes - 1
        )
        return self._by_class[starts + pick]

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.required = True
        tags.input_tags.positive_only = True
        tags.input_tags.three_d_array = True
        return tags


def requested_classes(sampler, n_samples, y, rng):
    """Class index of every sample to draw, after checking the request.

    ``y`` is one label for all samples, one label per sample, or None to draw
    the classes from ``sampler.class_prior_``.
    """
    if (
        not isinstance(n_samples, Integral)
        or isinstance(n_samples, bool)
        or n_samples < 1
    ):
        raise ValueError(
            f"n_samples must be a positive integer; got {n_samples!r}. The "
            "sampling requires at least one sample."
        )
    if y is None:
        return rng.choice(len(sampler.classes_), size=n_samples, p=sampler.class_prior_)
    if np.ndim(y) == 0:
        return np.full(n_samples, encode_labels(sampler.classes_, [y])[0])
    if np.ndim(y) != 1 or len(y) != n_samples:
        raise ValueError(
            f"y must be one label or one label per sample ({n_samples}); "
            f"got an array of shape {np.shape(y)}."
        )
    return encode_labels(sampler.classes_, y)


def check_every_class_has_events(classes, H, class_index):
    """Raise if some class has no event at all: nothing to learn its timing from."""
    events = np.bincount(
        class_index, weights=np.count_nonzero(H, axis=(1, 2)), minlength=len(classes)
    )
    if np.any(events == 0):
        empty = classes[events == 0].tolist()
        raise ValueError(
            f"Class(es) {empty[:10]} have no events (all their codes are 0), so "
            "there is nothing to generate them from."
        )
