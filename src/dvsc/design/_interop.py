"""python-control interop for the design functions (issue 15.1).

The decorator lives in :mod:`dvsc._validate` (one implementation for every
layer); this module keeps the name the design modules import.
"""

from __future__ import annotations

from .._validate import system_args

__all__ = ["system_args"]
