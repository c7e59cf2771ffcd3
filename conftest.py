"""Figures drawn by the tests and doctests are off-screen and closed after each.

pytest collects the doctests of ``shiftnmf/`` as well (see ``testpaths``); this
file sits at the repository root, outside the package, so that it covers them
without shipping in the wheel.
"""

import sys

import pytest

try:
    import matplotlib
except ImportError:
    # Without matplotlib the plotting doctests fail with its ImportError advice.
    pass
else:
    matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    # Only where something drew: importing pyplot here would slow every test.
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close("all")
