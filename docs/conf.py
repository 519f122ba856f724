"""Sphinx configuration of the documentation site: Sphinx, the furo theme and MyST markdown, as Gymnasium's.

    python -m sphinx -W --keep-going -b html docs out/site      # warnings are errors; open out/site/index.html
    python -m sphinx -W -b linkcheck docs out/linkcheck         # (internet) external links too
"""

from __future__ import annotations

project = "wmr-gym"
author = "the wmr-gym developers"
copyright = "2026, the wmr-gym developers (MIT licence)"
extensions = ["myst_parser"]
source_suffix = {".md": "markdown"}
root_doc = "index"
html_theme = "furo"
html_title = "wmr-gym"
myst_heading_anchors = 3  # links to "page.md#a-heading" resolve, and are checked
exclude_patterns = [
    "_build",
    "conf.py",
    "comparison/table.md",  # included into results pages, not pages of their own
    "comparison-single-seed",
    "deployment/table.md",
]
nitpicky = False
