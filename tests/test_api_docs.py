"""Every public name is in the API reference of the documentation (doc/api.rst).

The docs build (``bash doc/build.sh``) is too slow for the test run; this check
is not, and catches the usual omission: a new public function that the API
reference does not list.
"""

import importlib
import re
from pathlib import Path

import pytest

API_PAGE = Path(__file__).resolve().parents[1] / "doc" / "api.rst"
PUBLIC_MODULES = [
    "shiftnmf",
    "shiftnmf.datasets",
    "shiftnmf.metrics",
    "shiftnmf.model_selection",
    "shiftnmf.persistence",
    "shiftnmf.plotting",
]


def _documented():
    """``module.name`` for every entry of an autosummary table in the API page."""
    names = set()
    module = None
    in_table = False
    for line in API_PAGE.read_text().splitlines():
        current = re.match(r"\.\. currentmodule:: (\S+)", line)
        if current:
            module = current.group(1)
        if line.startswith(".. autosummary::"):
            in_table = True
        elif in_table and re.match(r"   \w+$", line):
            names.add(f"{module}.{line.strip()}")
        elif in_table and line and not line.startswith(" "):
            in_table = False
    return names


@pytest.mark.parametrize("module_name", PUBLIC_MODULES)
def test_every_public_name_is_in_the_api_reference(module_name):
    module = importlib.import_module(module_name)
    missing = [
        name for name in module.__all__ if f"{module_name}.{name}" not in _documented()
    ]
    assert not missing, (
        f"{missing} from {module_name}.__all__ are not in doc/api.rst; add them to "
        "the autosummary table of their module there."
    )


def test_the_api_reference_lists_only_public_names():
    public = {
        f"{name}.{member}"
        for name in PUBLIC_MODULES
        for member in importlib.import_module(name).__all__
    }
    assert _documented() <= public
