"""Sphinx configuration of the shapeverify docs (built by tests/test_docs.py with -W)."""

from __future__ import annotations

project = "shapeverify"
author = "the shapeverify developers"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.viewcode"]
napoleon_numpy_docstring = True
napoleon_google_docstring = False
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "undoc-members": False}
exclude_patterns = ["_build"]
html_theme = "alabaster"
# no suppress_warnings: a module or member that fails to import fails the -W build
nitpicky = False
napoleon_use_ivar = True
