"""The old flat module paths of 0.1, each an alias of the module that now holds its code (see the README's layout)."""

from __future__ import annotations

import importlib
import sys
import warnings


def alias(old: str, new: str, deprecated: bool = True) -> None:
    """Make the module ``old`` (being imported) the module ``new`` itself, so that every name, private ones and
    monkeypatching included, is shared; warn with a DeprecationWarning unless the path is one to keep."""
    if deprecated:
        warnings.warn(f"{old} moved to {new}: import it from there", DeprecationWarning, stacklevel=3)
    sys.modules[old] = importlib.import_module(new)
