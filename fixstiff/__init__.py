"""fixstiff -- stiffness, stability and deflection of fixtures and grasps.

Implements Lin, Burdick and Rimon, "Computation and Analysis of Natural Compliance in
Fixturing and Grasping Arrangements" (IEEE T-RO 2004).  The public API::

    from fixstiff import analyze, load_fixture
    result = analyze(load_fixture("part.yaml").fixture)

Submodules are imported on first use so that ``import fixstiff`` stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

#: The installed distribution's version, read on first access from the package metadata
#: (pyproject.toml is the one place it is written; importlib.metadata costs ~20 ms of
#: start-up, so only when asked for).
__version__: str

_LAZY = {
    "analyze": ("fixstiff.analysis", "analyze"),
    "Analysis": ("fixstiff.analysis", "Analysis"),
    "load_fixture": ("fixstiff.io.fixture_file", "load_fixture"),
    "parse_fixture": ("fixstiff.io.fixture_file", "parse_fixture"),
    "Fixture": ("fixstiff.model", "Fixture"),
    "Fixel": ("fixstiff.model", "Fixel"),
    "Part": ("fixstiff.model", "Part"),
    "Tip": ("fixstiff.model", "Tip"),
    "Load": ("fixstiff.model", "Load"),
    "Material": ("fixstiff.mechanics.materials", "Material"),
    "FixstiffError": ("fixstiff.errors", "FixstiffError"),
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name == "__version__":
        from importlib.metadata import version

        value: Any = version("fixstiff")
        globals()[name] = value
        return value
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'fixstiff' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value
    return value
