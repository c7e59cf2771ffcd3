"""Sphinx configuration of the shiftnmf documentation.

Build it from the repository root (see ``doc/build.sh``)::

    python -m sphinx -W --keep-going -b html doc doc/_build/html

``-D plot_gallery=0`` skips running the gallery's examples (their text and code
are still rendered). The build needs no network: intersphinx links to other
projects' documentation are off unless ``SHIFTNMF_DOC_INTERSPHINX=1``.
"""

import os
from pathlib import Path

import shiftnmf

project = "shiftnmf"
author = "shiftnmf developers"
copyright = "shiftnmf developers, BSD-3-Clause"
version = release = shiftnmf.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

# The gallery reads the real data through the loader, which looks in
# SHIFTNMF_DATA. A checkout next to the shared data folder (as on the
# developers' machines and in CI) finds it without any setting.
_SHARED_DATA = (
    Path(__file__).resolve().parents[2] / "shared" / "data" / "character_trajectories"
)
if "SHIFTNMF_DATA" not in os.environ and _SHARED_DATA.is_dir():
    os.environ["SHIFTNMF_DATA"] = str(_SHARED_DATA)

if os.environ.get("SHIFTNMF_DOC_INTERSPHINX") == "1":
    extensions.append("sphinx.ext.intersphinx")
    intersphinx_mapping = {
        "python": ("https://docs.python.org/3", None),
        "numpy": ("https://numpy.org/doc/stable/", None),
        "sklearn": ("https://scikit-learn.org/stable/", None),
        "matplotlib": ("https://matplotlib.org/stable/", None),
        "pandas": ("https://pandas.pydata.org/docs/", None),
    }

templates_path = ["_templates"]
exclude_patterns = ["_build"]
root_doc = "index"

autosummary_generate = True
autodoc_default_options = {"members": True, "inherited-members": False}
# numpydoc lists the methods itself from the class template; documenting the
# members a second time through autodoc would duplicate every entry.
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": "/plot_",
    "doc_module": ("shiftnmf",),
    "backreferences_dir": "gen_modules/backreferences",
    "reference_url": {"shiftnmf": None},
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "min_reported_time": 1,
    # An example that raises fails the build instead of being shown broken.
    "abort_on_example_error": True,
}

html_theme = "pydata_sphinx_theme"
html_title = f"shiftnmf {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
html_static_path = []


def _skip_metadata_requests(app, what, name, obj, skip, options):
    # scikit-learn adds set_{method}_request methods for metadata routing; their
    # docstrings point into scikit-learn's own documentation.
    if name.startswith("set_") and name.endswith("_request"):
        return True
    return None


def setup(app):
    app.connect("autodoc-skip-member", _skip_metadata_requests)
