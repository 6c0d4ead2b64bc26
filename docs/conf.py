"""Sphinx configuration of otbench's documentation site.

Build (warnings are errors)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html
"""

import otbench

project = "otbench"
author = "otbench contributors"
release = version = otbench.__version__

extensions = [
    "myst_parser",           # the guide pages are Markdown (docs/*.md)
    "sphinx.ext.autodoc",    # API reference from the docstrings ...
    "numpydoc",              # ... written in numpydoc's sections
    "sphinxarg.ext",         # CLI reference from otbench.cli.main.build_parser
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]
# Options such as --out are shown as written, never turned into dashes or curly quotes.
smartquotes = False

# The API pages list what each page names explicitly; numpydoc does not add a member table of its own
# (it would need autosummary stubs written into the source tree).
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
autodoc_member_order = "bysource"
autodoc_typehints = "signature"

myst_heading_anchors = 3

html_theme = "alabaster"
html_title = f"otbench {release}"
html_static_path: list[str] = []
