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


class Distribution(StrEnum):
    """How a study scatters a quantity (``study:`` section): ``normal`` with the given
    standard deviation (truncated at ``fixstiff.study.sampling.TRUNCATION`` sigmas), ``uniform``
    over plus or minus the given half-width."""

    NORMAL = "normal"
    UNIFORM = "uniform"


class Scatter(StrEnum):
    """What a study scatters, per fixel (``point`` in the tangent plane; the others are
    relative: a factor ``1 + x`` on the nominal value) or per fixture (``preload``, and
    each load case's scale)."""

    POINT = "point"
    TIP_RADIUS = "tip_radius"
    MODULUS = "modulus"
    FORCE = "force"
    PRELOAD = "preload"
    LOAD = "load"


class Objective(StrEnum):
    """What ``fixstiff optimize`` improves, each named as the requirement that bounds the
    same quantity: it raises the smallest scaled eigenvalue and lowers the worst
    deflection or the worst-case locating error."""

    MIN_SCALED_EIGENVALUE = "min_scaled_eigenvalue"
    MAX_DEFLECTION = "max_deflection"
    MAX_LOCATING_ERROR = "max_locating_error"


class RegionType(StrEnum):
    """Where ``fixstiff optimize`` may move a fixel: a list of candidate points, the part's
    surface inside a box, or the face the fixel stands on."""

    POINTS = "points"
    BOX = "box"
    FACE = "face"
