"""The words of the fixture format and of the results, one enum each.

Every list of names -- contact models, stability classes, curvature options, shape
types, fixel roles, tip types -- is defined here once.  The parser, the in-memory model,
the kernel, the reports and the JSON Schema (:mod:`fixstiff.io.schema`) all read them
from here, so a new word is added in one place.  The members are strings (``str``
subclasses): ``Model.HERTZ == "hertz"`` and they serialise to JSON as their value.
"""

from __future__ import annotations

from enum import Enum


class StrEnum(str, Enum):
    """A string-valued enum (``enum.StrEnum`` is Python 3.11+; fixstiff supports 3.10)."""

    def __str__(self) -> str:
        return str(self.value)

    @classmethod
    def values(cls) -> tuple[str, ...]:
        """The members' values, in definition order."""
        return tuple(str(m.value) for m in cls)

    @classmethod
    def choices(cls) -> str:
        """``"a | b | c"`` for messages."""
        return " | ".join(cls.values())


class Model(StrEnum):
    """Contact stiffness model F = f(delta) (Section III; docs/equations.md)."""

    HERTZ = "hertz"
    LINEAR = "linear"
    POWER = "power"


class StabilityClass(StrEnum):
    """Stability classes of Sections IV-V, in the order of the kernel's class indices."""

    FIRST_ORDER_STABLE = "first-order-stable"
    SECOND_ORDER_STABLE = "second-order-stable"
    UNSTABLE = "unstable"
    NEUTRAL = "neutral"

    @property
    def stable(self) -> bool:
        """First- or second-order stable."""
        return self in (StabilityClass.FIRST_ORDER_STABLE, StabilityClass.SECOND_ORDER_STABLE)


#: A required class in ``requirements.stability``: any class, or ``stable`` for either
#: stable class.
STABILITY_REQUIREMENTS = ("stable", *StabilityClass.values())


class Role(StrEnum):
    """What a fixel does: a fixed support (the finger body does not move, as in the paper)
    or a clamp that presses the part onto the locators (docs/equations.md, "Clamped
    state and loads")."""

    LOCATOR = "locator"
    CLAMP = "clamp"


class TipType(StrEnum):
    """What touches the part: a curved tip (sphere or general radii: a Hertz point contact),
    a flat circular pad (a rigid flat punch: normal and tilting stiffness) or a
    cylindrical rest lying on a flat face (a line contact)."""

    SPHERE = "sphere"
    PAD = "pad"
    CYLINDER = "cylinder"


class Curvature(StrEnum):
    """Fingertip curvature used in K2: the compressed finger's ``L_Abar`` (Section IV-C) or
    the undeformed ``L_A`` (Howard and Kumar's approximation)."""

    EXACT = "exact"
    UNDEFORMED = "undeformed"


class LinearFrom(StrEnum):
    """How a sweep derives linear springs from Hertz at a nominal preload."""

    SECANT = "secant"
    TANGENT = "tangent"


class SweepFormat(StrEnum):
    """Machine-readable outputs of ``fixstiff sweep`` (``--format``), written while the
    levels are evaluated (:mod:`fixstiff.io.sweep_stream`)."""

    JSON = "json"
    NDJSON = "ndjson"
    CSV = "csv"


class ShapeType(StrEnum):
    """Analytic part shapes (3-D and planar)."""

    SPHERE = "sphere"
    ELLIPSOID = "ellipsoid"
    BOX = "box"
    CYLINDER = "cylinder"
    DISK = "disk"
    ELLIPSE = "ellipse"
    ARC_POLYGON = "arc_polygon"


#: Other spellings accepted for shape types in fixture files.
SHAPE_ALIASES: dict[str, ShapeType] = {
    "arcpolygon": ShapeType.ARC_POLYGON,
    "polygon": ShapeType.ARC_POLYGON,
    "disc": ShapeType.DISK,
    "cuboid": ShapeType.BOX,
}
