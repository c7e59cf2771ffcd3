"""The warnings of a search's many fits, given once each with their count."""

import warnings


def recorded(function, *args):
    """``function(*args)`` and the warnings it gave, as ``(category, message)``.

    Every fit of a search runs through it, in a worker process or not, so
    that the search gives each distinct warning once with the number of fits
    that gave it, rather than once per fit (a grid of a few dozen candidates
    over six folds printed more than a hundred lines of them).
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        output = function(*args)
    return output, [(w.category, str(w.message)) for w in caught]


def count_into(counts, records):
    """Count one fit's recorded warnings, each once per fit, into ``counts``."""
    for record in dict.fromkeys(records):
        counts[record] = counts.get(record, 0) + 1


def warn_once_each(counts, n_fits, search, stacklevel):
    """Give every counted warning once, saying in how many of the fits."""
    for (category, message), count in counts.items():
        warnings.warn(
            f"{message} (in {count} of the {n_fits} fits of {search})",
            category,
            stacklevel=stacklevel + 1,
        )
