"""The candidate grid of :func:`select_penalties`: its ends, and how it widens.

A candidate is ``(K, L, alpha fraction, competition)``; the grid is the
product of one list per parameter. A choice at an end of a list that could go
on may have been made by the grid rather than the data. The helper then
widens that list one step the way the end points (K doubled or halved, the
alpha fraction halved or doubled below 1, the competition weight doubled)
and measures the new candidates. L is not widened: longer primitives may not
fit the series, and a length is a physical choice the user makes.
"""

# (column, name in messages, whether the low end and the high end can go on)
_LISTS = (
    ("n_components", "K", True, True),
    ("atom_length", "L", True, True),
    ("alpha_fraction", "the alpha fraction", True, True),
    ("competition", "the competition weight", False, True),
)


def grid_product(ks, ls, alphas, comps):
    """The candidates ``(K, L, alpha fraction, competition)`` of four lists,
    in their order."""
    return [
        (int(k), int(L), float(a), float(c))
        for k in ks
        for L in ls
        for a in alphas
        for c in comps
    ]


def grid_lists(candidates):
    """Each parameter's sorted values over ``candidates``, by column."""
    return {
        column: sorted({candidate[i] for candidate in candidates})
        for i, (column, *_) in enumerate(_LISTS)
    }


def grid_edges(row, candidates):
    """``(column, name, "largest" | "smallest")`` of every list of two or more
    values at whose end the chosen ``row`` sits (0 is no end: nothing is
    smaller)."""
    lists = grid_lists(candidates)
    edges = []
    for column, name, low_open, high_open in _LISTS:
        values = lists[column]
        if len(values) < 2:
            continue
        chosen = row[column]
        if high_open and chosen == values[-1]:
            edges.append((column, name, "largest"))
        elif low_open and chosen == values[0] and chosen > 0:
            edges.append((column, name, "smallest"))
    return edges


def _beyond(column, values, end):
    """The next value past ``end`` of a list, or None where it cannot go on."""
    if column == "atom_length":
        return None
    if end == "largest":
        top = values[-1]
        if column == "alpha_fraction":
            return top * 2 if top * 2 < 1 else (top + 1) / 2
        return 2 * top
    low = values[0]
    if column == "n_components":
        return low // 2 if low >= 2 else None
    return low / 2


def widen(row, candidates):
    """The candidates that widen the grid past every end ``row`` sits at.

    Returns the new candidates (the product of the widened lists less those
    measured) and the ``(column, value)`` pairs added.
    """
    lists = grid_lists(candidates)
    added = []
    for column, _, end in grid_edges(row, candidates):
        value = _beyond(column, lists[column], end)
        if value is not None:
            lists[column] = sorted(lists[column] + [value])
            added.append((column, value))
    if not added:
        return [], []
    known = set(candidates)
    widened = grid_product(*(lists[column] for column, *_ in _LISTS))
    return [c for c in widened if c not in known], added
