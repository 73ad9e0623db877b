# The documentation site: Sphinx with MyST (Debian: python3-sphinx, python3-myst-parser).
# Built by the test Docs.SiteBuildsWithoutWarnings with warnings as errors:
#   sphinx-build -W --keep-going -b html docs build/docs/html
project = "xmrsim"
author = "the xmrsim developers"
extensions = ["myst_parser"]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]
myst_heading_anchors = 3  # links to a page's sections: page.md#a-section-title
html_theme = "alabaster"
html_theme_options = {"page_width": "1100px", "body_max_width": "900px"}
# Every link is checked at build time: a link to a page or a section that does not exist is a
# warning, hence an error. Links to files beside the documentation (scenarios, tools) are
# checked by tests/docs/check_links.py, which also checks README.md.
suppress_warnings = []
