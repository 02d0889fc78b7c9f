"""One error hierarchy for fixstiff.

Every error carries the offending ``value``, what was ``expected`` and, where known, the
``field`` path in the fixture description (``fixels[2].tip.radius``).  The fixture-file
parser adds ``file``, ``line`` and ``column``; the CLI turns any :class:`FixstiffError`
into one located message and exit code 2.  Each subclass also derives from the builtin it
resembles (as pint does), so ``except ValueError`` keeps working for library users.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass
class Location:
    """Where in a fixture file something stands (1-based line and column)."""

    file: str | None = None
    line: int | None = None
    column: int | None = None

    def __str__(self) -> str:
        parts = [self.file or "<input>"]
        if self.line is not None:
            parts.append(str(self.line))
            if self.column is not None:
                parts.append(str(self.column))
        return ":".join(parts)


class FixstiffError(Exception):
    """Base of every error fixstiff raises on purpose.

    Parameters
    ----------
    message : str
        What is wrong, in words.
    field : str, optional
        Path of the offending field in the fixture description, e.g. ``fixels[2].normal``.
    value : Any, optional
        The offending value.
    expected : str, optional
        What would have been accepted.
    hint : str, optional
        What the user can do about it.
    """

    def __init__(
        self,
        message: str,
        *,
        field: str | None = None,
        value: Any = None,
        expected: str | None = None,
        hint: str | None = None,
        location: Location | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.field = field
        self.value = value
        self.expected = expected
        self.hint = hint
        self.location = location

    def located(self, location: Location) -> FixstiffError:
        """Attach a file location (returns self, for ``raise err.located(loc)``)."""
        self.location = location
        return self

    def format(self) -> str:
        """The one-line message the CLI prints: ``file:line:col: field: message``."""
        head = f"{self.location}: " if self.location is not None else ""
        field = f"{self.field}: " if self.field else ""
        text = f"{head}{field}{self.message}"
        if self.expected and "expected" not in self.message:
            text += f" (expected {self.expected})"
        if self.hint:
            text += f"; {self.hint}"
        return text

    def __str__(self) -> str:
        return self.format()


class FixtureError(FixstiffError, ValueError):
    """A fixture description is inconsistent: an unknown model or option, a clamp without a
    force (in memory or from a file)."""


class FixtureFileError(FixtureError):
    """The fixture file is malformed: YAML syntax, unknown key, wrong type, missing field."""


class UnitError(FixstiffError, ValueError):
    """A quantity string could not be read, or has the wrong dimension."""


class MaterialError(FixstiffError, LookupError):
    """An unknown material name or an impossible material (E <= 0, nu outside (-1, 0.5])."""


class GeometryError(FixstiffError, ValueError):
    """A contact cannot be placed: point off the surface, on an edge or corner, bad normal."""


class MeshError(FixstiffError, ValueError):
    """A mesh file cannot be used: missing, empty, not a mesh, degenerate, not fixable."""


class ContactError(FixstiffError, ValueError):
    """A contact is physically meaningless for the chosen model.

    Examples: relative curvature not positive definite (a concave finger tighter than the
    part, or flat on flat), a Hertz line contact, a zero or negative force.
    """


class EquilibriumError(FixstiffError, ArithmeticError):
    """No preload distribution exists, or it is not fixed by the geometry.

    Raised when no equilibrium with all contact forces positive exists, when the grasp is
    not essential (forces are not determined by geometry and must be measured), or when
    measured forces are far from equilibrium.
    """


class OutputPathError(FixstiffError, ValueError):
    """An output path that must not be written: a directory, or one of the run's inputs."""


class CadError(FixstiffError, ValueError):
    """A CAD part file (STEP, IGES) cannot be used: missing, unreadable, without faces."""


class MissingDependencyError(FixstiffError, ImportError):
    """An optional dependency is not installed; ``expected`` names the pip extra."""
