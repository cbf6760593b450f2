"""Sphinx configuration of the skautomata documentation.

Build (warnings are errors): ``python -m sphinx -W -b html docs docs/_build/html``.
Nothing is fetched over the network while building: no intersphinx, every asset local.
"""

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
os.environ["MPLBACKEND"] = "Agg"
# The gallery examples read this to run at their quick sizes.
os.environ["SKAUTOMATA_DOCS_QUICK"] = "1"

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import skautomata  # noqa: E402
from public_api import api_pages  # noqa: E402

project = "skautomata"
author = "The skautomata developers"
copyright = "The skautomata developers"
release = skautomata.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    # MathJax's files copied into the site (no CDN: the equations render offline); before
    # site_check, which then finds the script the pages load
    "sphinx-mathjax-offline",
    "sphinx_copybutton",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
    "api_docstrings",
    "api_links",
    "benchmark_results",
    "site_check",
    "trusted_types",
]

# Markdown is read only where an .rst file includes it (the changelog).
source_suffix = {".rst": "restructuredtext"}
root_doc = "index"
templates_path = ["_templates"]
exclude_patterns = ["_build", "_ext", "Thumbs.db", ".DS_Store",
                    "package_description.md"]  # the package index's page, not the site's
add_module_names = False
toc_object_entries_show_parents = "hide"  # "fit", not "StochasticAutomatonClassifier.fit"
default_role = "obj"

# -- API reference -----------------------------------------------------------------------
autosummary_generate = True
autodoc_typehints = "none"  # the numpydoc sections give the types
autodoc_member_order = "groupwise"
numpydoc_show_class_members = False  # the class template lists the members
numpydoc_attributes_as_param_list = True

# The names under which each API page's object is also public (for the examples using it).
_aliases = {}
for (_module, _name), _page in api_pages().items():
    if f"{_module}.{_name}" != _page:
        _aliases.setdefault(_page, []).append(f"{_module}.{_name}")
autosummary_context = {"aliases": _aliases}

# -- Copy buttons ----------------------------------------------------------------------------
# A copied doctest leaves out its prompts and its output: what is copied runs.
copybutton_prompt_text = r">>> |\.\.\. "
copybutton_prompt_is_regexp = True

# -- Gallery -----------------------------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",  # every plot_*.py is executed
    "abort_on_example_error": True,
    "image_scrapers": ("matplotlib",),
    "doc_module": ("skautomata",),
    "backreferences_dir": "api/generated/backreferences",
    "reference_url": {"skautomata": None},
    "within_subsection_order": "FileNameSortKey",
    "remove_config_comments": True,
    # no page of the build's own run times (its table would load scripts from a CDN)
    "write_computation_times": False,
}

# -- Results page --------------------------------------------------------------------------
# SKAUTOMATA_DOCS_REPORT: a report (results.json or report folder) to build the page from;
# otherwise the report kept in docs/benchmark (each data set's results.json and accuracy.png
# from a default `skautomata benchmark` run); without that, the quick benchmark runs once at
# build time into _build/benchmark-report (reused while the package version is the same).
benchmark_report = os.environ.get("SKAUTOMATA_DOCS_REPORT") or None
benchmark_kept_report = "benchmark"
benchmark_quick_dir = str(HERE / "_build" / "benchmark-report")

# -- HTML ----------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"skautomata {release}"
html_static_path = ["_static"]
html_css_files = ["benchmark.css"]
html_show_sourcelink = False
# pages without sub-pages: no empty section navigation, the width to the tables
html_sidebars = {"index": [], "results": [], "changelog": [], "getting_started": [],
                 "install": [], "which_model": []}
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 7,
    "navbar_end": ["theme-switcher"],
}

