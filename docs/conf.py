"""Sphinx configuration of the documentation site (built with -W in .ci/run)."""
import shoulderfire

project = "shoulderfire"
author = "the shoulderfire developers"
release = shoulderfire.__version__
version = release

extensions = ["myst_parser", "sphinx.ext.autodoc", "numpydoc", "sphinxarg.ext"]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "example_recoil.csv"]
myst_heading_anchors = 3

# The API reference: numpydoc sections; a public object without a docstring fails the build.
numpydoc_show_class_members = False
numpydoc_validation_checks = {"GL08"}
autodoc_member_order = "bysource"
# Every cross-reference must resolve (-W turns a dangling one into a failure). Only the
# names of other projects are let through: the site has no intersphinx (it builds offline).
nitpicky = True
nitpick_ignore_regex = [(r"py:.*", r"(numpy|np|typing|collections\.abc|concurrent\.futures|pathlib|os|threading)\..*"),
                        (r"py:class", r"(ndarray|optional|default|callable|array-like|sequence|mapping)")]

html_theme = "pydata_sphinx_theme"
html_title = f"shoulderfire {release}"
html_theme_options = {"navigation_depth": 2, "show_toc_level": 2}
# The site is flat (one level of pages, in the top bar): a left sidebar would stay empty
# and take a quarter of the width. Each page's own sections are in the right-hand bar.
html_sidebars = {"**": []}
html_static_path = ["_static"]
html_css_files = ["shoulderfire.css"]
myst_enable_extensions = ["colon_fence"]


def _link_docs(app, what, name, obj, options, lines):
    """Docstrings name the spec as docs/model.md (readable in a terminal); on the site
    that becomes a link to the page."""
    import re

    for i, line in enumerate(lines):
        lines[i] = re.sub(r"(?<![`<])docs/([a-z][a-z_-]*)\.md", r":doc:`docs/\1.md </\1>`", line)


def setup(app):
    app.connect("autodoc-process-docstring", _link_docs)
