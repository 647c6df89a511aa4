"""Sphinx configuration of the smtrack_blocks documentation.

Build: ``python -m sphinx -W -b html docs docs/_build/html`` (the CI does,
warnings as errors).
"""

import datetime
import os
import sys
from pathlib import Path

import smtrack_blocks

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "smtrack_blocks"
author = "The smtrack_blocks developers"
copyright = f"{datetime.date.today().year}, {author}"
release = version = smtrack_blocks.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.doctest",
    "numpydoc",
    "myst_nb",
    "benchmark_list",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb",
                 ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "**.ipynb_checkpoints", "studies/*.json",
                    "metrics.json"]

templates_path = ["_templates"]
autosummary_generate = True

numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
# The notebooks run as pages when the docs are built, on the default
# engine; SMTRACK_DOCS_NOTEBOOKS=off skips them for a quick build.
nb_execution_mode = os.environ.get("SMTRACK_DOCS_NOTEBOOKS", "force")
nb_execution_timeout = 900
nb_execution_raise_on_error = True

html_theme = "pydata_sphinx_theme"
html_title = "smtrack_blocks"
html_theme_options = {"navigation_with_keys": False}

# the docstrings' examples run as doctests (python -m sphinx -b doctest),
# with the names their module docs assume
doctest_global_setup = """
import control as ct
import numpy as np
import smtrack_blocks as sb
"""
