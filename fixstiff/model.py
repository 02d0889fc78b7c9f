"""In-memory description of a fixture: what :func:`fixstiff.analyze` takes.

The YAML parser (:mod:`fixstiff.fixture_file`) builds these; library users may build them
directly.  Everything is SI: m, N, Pa, kg, rad.  Points are 3-D; a planar fixture uses
z = 0 and DOF (x, y, theta).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from fixstiff.errors import FixtureError
from fixstiff.vocabulary import Curvature, Model, Role, TipType

if TYPE_CHECKING:  # annotations only: the model must not import the geometry stack
    from fixstiff.geometry.mesh import PartMesh
    from fixstiff.geometry.shapes import Shape
    from fixstiff.geometry.step import StepPart
    from fixstiff.geometry.surface import Surface
    from fixstiff.mechanics.materials import Material


@dataclass(frozen=True)
class Tip:
    """Fingertip (fixel) geometry.

    Attributes
    ----------
    radii : (2,) float [m]
        Signed principal radii of the tip: a sphere of radius r is ``(r, r)``, a flat pad
        ``(inf, inf)``, a concave cup negative.
    directions : (2, 3) float or None
        Principal directions of ``radii`` for a non-spherical tip; None aligns them with
        the part's principal directions at the contact.
    radius : float [m] or None
        A sphere's radius: ``Tip(radius=0.005)`` is ``Tip((0.005, 0.005))``.
    pad_radius : float [m] or None
        A flat circular pad of this radius (a rigid flat punch on the part's face,
        docs/equations.md "Flat pads"); its radii are then flat (``inf``).
    pad_size : (2,) float [m] or None
        A flat rectangular pad of these sides ``(w, h)`` (docs/equations.md "Rectangular
        pads"); its radii are then flat.
    pad_axis : (3,) float or None
        A rectangular pad's side ``w`` direction in the body frame (unit); it must lie in
        the face's tangent plane (checked where the face is known).
    cylinder_radius : float [m] or None
        A cylindrical rest or pin of this radius lying on the part's face: a line contact
        (docs/equations.md "Line contacts"); its radii are then ``(R, inf)`` (across and
        along the line).  ``inf``: a flat face touching a cylindrical part along a line
        (a V-block's face).
    cylinder_length : float [m] or None
        The cylinder's length in contact, L.
    cylinder_axis : (3,) float or None
        The cylinder's axis in the body frame (unit); it must lie in the face's tangent
        plane (checked where the face is known, :func:`fixstiff.geometry.contacts.build`).
    """

    radii: tuple[float, float] = (np.inf, np.inf)
    directions: np.ndarray | None = None
    radius: float | None = None
    pad_radius: float | None = None
    pad_size: tuple[float, float] | None = None
    pad_axis: np.ndarray | None = None
    cylinder_radius: float | None = None
    cylinder_length: float | None = None
    cylinder_axis: np.ndarray | None = None

    def __post_init__(self) -> None:
        # Tip(radius=r) is a sphere, the common case, beside the general radii
        if self.radius is not None:
            object.__setattr__(self, "radii", (float(self.radius), float(self.radius)))
        if self.pad_radius is not None:
            if not (np.isfinite(self.pad_radius) and self.pad_radius > 0):
                raise FixtureError(
                    "a pad radius must be finite and > 0",
                    field="tip.radius",
                    value=self.pad_radius,
                    expected="the pad's radius, e.g. 10 mm",
                )
            object.__setattr__(self, "radii", (np.inf, np.inf))
        if self.pad_size is not None or self.pad_axis is not None:
            self._check_rectangle()
        if self.cylinder_radius is not None:
            if self.pad_radius is not None or self.pad_size is not None:
                raise FixtureError(
                    "a tip is a pad or a cylinder, not both",
                    field="tip.type",
                    expected="pad_radius or cylinder_radius",
                )
            self._check_cylinder(self.cylinder_radius)

    def _check_rectangle(self) -> None:
        if self.pad_radius is not None:
            raise FixtureError(
                "a pad is circular (radius) or rectangular (size), not both",
                field="tip.size",
                expected="radius: a, or size: [w, h] with axis",
            )
        size = np.asarray(np.nan if self.pad_size is None else self.pad_size, float)
        if size.shape != (2,) or not np.all(np.isfinite(size) & (size > 0)):
            raise FixtureError(
                "a rectangular pad's size must be two finite lengths > 0",
                field="tip.size",
                value=None if self.pad_size is None else size.tolist(),
                expected="[w, h]: the pad's sides, e.g. [20 mm, 10 mm]",
            )
        object.__setattr__(self, "pad_size", (float(size[0]), float(size[1])))
        object.__setattr__(self, "pad_axis", _unit_axis(self.pad_axis, "the side w"))
        object.__setattr__(self, "radii", (np.inf, np.inf))

    def _check_cylinder(self, radius: float) -> None:
        for name, value, flat in (
            ("radius", self.cylinder_radius, True),
            ("length", self.cylinder_length, False),
        ):
            # a radius of inf is a flat face touching a curved part along a line (a V-block)
            if value is None or not (value > 0 and (np.isfinite(value) or flat)):
                raise FixtureError(
                    f"a cylinder's {name} must be {'> 0' if flat else 'finite and > 0'}",
                    field=f"tip.{name}",
                    value=value,
                    expected=f"the cylinder's {name}, e.g. 10 mm"
                    + (" (.inf: a flat face along a line, as a V-block's)" if flat else ""),
                )
        object.__setattr__(self, "cylinder_axis", _unit_axis(self.cylinder_axis, "its axis"))
        object.__setattr__(self, "radii", (float(radius), np.inf))

    @property
    def kind(self) -> str:
        """``pad``, ``cylinder`` or ``sphere`` (:class:`fixstiff.vocabulary.TipType`)."""
        if self.pad_radius is not None or self.pad_size is not None:
            return TipType.PAD
        return TipType.CYLINDER if self.cylinder_radius is not None else TipType.SPHERE

    @classmethod
    def pad(cls, radius: float) -> Tip:
        """A flat circular pad of ``radius`` [m]."""
        return cls(pad_radius=float(radius))

    @classmethod
    def rectangular_pad(cls, size, axis) -> Tip:
        """A flat rectangular pad of sides ``size = (w, h)`` [m], side w along ``axis``
        (3,) in the body frame (in the face's tangent plane)."""
        w, h = (float(x) for x in size)
        return cls(pad_size=(w, h), pad_axis=np.asarray(axis, float))

    @classmethod
    def cylinder(cls, radius: float, length: float, axis) -> Tip:
        """A cylindrical rest of ``radius`` and ``length`` [m] with ``axis`` (3,) in the
        body frame, lying on the part's face (a line contact)."""
        return cls(
            cylinder_radius=float(radius),
            cylinder_length=float(length),
            cylinder_axis=np.asarray(axis, float),
        )

    @classmethod
    def sphere(cls, radius: float) -> Tip:
        return cls((float(radius), float(radius)))


def _unit_axis(value, what: str) -> np.ndarray:
    """A tip's axis normalised; a nonzero 3-vector or FixtureError on ``tip.axis``."""
    axis = np.asarray(np.nan if value is None else value, float)
    norm = float(np.linalg.norm(axis)) if axis.shape == (3,) else 0.0
    if not (np.isfinite(norm) and norm > 0):
        raise FixtureError(
            f"the tip needs {what} as a nonzero 3-vector",
            field="tip.axis",
            value=None if value is None else axis.tolist(),
            expected="[ax, ay, az] in the body frame, in the face's tangent plane",
        )
    return axis / norm


@dataclass(frozen=True)
class Fixel:
    """One contact: a locator, clamp or fingertip.

    Attributes
    ----------
    name : str
    point : (3,) float [m]
        Contact point on the part (body frame).
    tip : Tip
    material : materials.Material
    normal : (3,) float or None
        Inward normal of the part; overrides the shape's or mesh's.
    part_radii : (2,) float [m] or None
        Signed principal radii of the part; overrides the shape's or mesh's.
    part_directions : (2, 3) float or None
        Principal directions of ``part_radii``.
    stiffness : float or (float, float) or None
        Linear model: kappa [N/m]; power model: (c [N/m^p], p).
    role : Role
        ``locator`` (a fixed support) or ``clamp``.
    force : float [N] or None
        A clamp's force (required for clamps, refused for locators).
    support_stiffness : float [N/m] or None
        Structural stiffness of the locator or clamp body, in series with the contact.
    clamp_stiffness : float [N/m] or None
        A screw or toggle clamp's spring (in series with its contact), preloaded to
        ``force`` at the nominal pose; None: a force-controlled clamp (hydraulic,
        pneumatic) whose force stays ``force``.
    tolerance : float [m] or None
        A locator's position tolerance along its normal, ``|d_i| <= t_i`` (locating
        accuracy, :mod:`fixstiff.mechanics.locating`); refused for clamps.
    friction : float or None
        Coefficient of friction mu >= 0 of the contact; None: frictionless (the paper's
        model).  A frictional contact adds a tangential stiffness (docs/equations.md,
        "Friction").
    stiffness_t : float [N/m] or None
        Tangential stiffness of a frictional contact under the linear or power model
        (Hertz contacts and pads get Mindlin's ``8 G* a``).
    """

    name: str
    point: np.ndarray
    tip: Tip
    material: Material
    normal: np.ndarray | None = None
    part_radii: np.ndarray | None = None
    part_directions: np.ndarray | None = None
    stiffness: float | tuple[float, float] | None = None
    role: str = Role.LOCATOR
    force: float | None = None
    support_stiffness: float | None = None
    clamp_stiffness: float | None = None
    tolerance: float | None = None
    friction: float | None = None
    stiffness_t: float | None = None

    @property
    def is_clamp(self) -> bool:
        return self.role == Role.CLAMP

    @property
    def force_controlled(self) -> bool:
        """A clamp whose force does not change as the part moves."""
        return self.is_clamp and self.clamp_stiffness is None

    @property
    def compliance(self) -> float:
        """Series compliance [m/N] of the support and the clamp spring (0: none)."""
        return sum(1.0 / s for s in (self.support_stiffness, self.clamp_stiffness) if s)


@dataclass(frozen=True)
class Load:
    """A load case: a wrench on the part about its origin.

    Attributes
    ----------
    name : str
    wrench : (6,) float [N, N·m] -- (Fx, Fy, Fz, Tx, Ty, Tz); planar (3,) (Fx, Fy, Tz).
    """

    name: str
    wrench: np.ndarray

    @classmethod
    def at_point(
        cls,
        name: str,
        force: np.ndarray,
        at: np.ndarray,
        torque: np.ndarray | None = None,
        origin: np.ndarray | None = None,
    ) -> Load:
        """A force applied at a point (a cutting force at the tool tip), plus a torque:
        the wrench about the body origin is ``(F, (at - origin) x F + torque)`` (3-D,
        all (3,) [N, m, N·m])."""
        F = np.asarray(force, float)
        r = np.asarray(at, float) - (np.zeros(3) if origin is None else np.asarray(origin))
        tau = np.cross(r, F) + (np.zeros(3) if torque is None else np.asarray(torque, float))
        return cls(name, np.r_[F, tau])


@dataclass(frozen=True)
class Part:
    """The fixtured part (body B).

    Attributes
    ----------
    material : materials.Material
    shape : shapes.Shape or step.StepPart or None
        Analytic shape or CAD (STEP) part; contacts are located on it.
    mesh : mesh.PartMesh or None
        Triangle mesh; contacts are located on it.
    origin : (3,) float [m]
        Body frame origin: torques and rotations refer to it.
    mass : float [kg] or None
    center_of_mass : (3,) float [m] or None
        Defaults to the origin.
    points : (M, 3) float [m] or None
        Points over which the maximal deflection is taken; default: the shape's or
        mesh's sample points plus the contact points.
    """

    material: Material
    shape: Shape | StepPart | None = None
    mesh: PartMesh | None = None
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    mass: float | None = None
    center_of_mass: np.ndarray | None = None
    points: np.ndarray | None = None

    @property
    def surface(self) -> Surface | None:
        """Where contacts are located: the mesh if given, else the shape (None when every
        fixel carries its own normal and radii)."""
        return self.mesh if self.mesh is not None else self.shape


@dataclass(frozen=True)
class Fixture:
    """A complete fixture description.

    Attributes
    ----------
    part : Part
    fixels : tuple of Fixel
    model : str
        ``hertz`` (default), ``linear`` or ``power``.
    planar : bool
        Planar slab analysis with DOF (x, y, theta).
    preload : float [N] or None
        Total preload f_T (sum of contact forces).
    forces : (k,) float [N] or None
        Measured contact forces, in fixel order (instead of ``preload``).
    gravity : (3,) float [m/s^2] or None
        Gravity vector; needs ``part.mass``.
    loads : tuple of Load
    name : str
    k_c : float [N/m] or None
        Characteristic contact stiffness (default: mean f'_i).
    l_c : float [m] or None
        Characteristic length (default: see :mod:`fixstiff.scaling`).
    curvature : str
        ``exact`` uses ``L_Abar`` (the paper's formula); ``undeformed`` uses ``L_A``
        (Howard and Kumar's approximation), to see the difference.
    """

    part: Part
    fixels: tuple[Fixel, ...]
    model: str = "hertz"
    planar: bool = False
    preload: float | None = None
    forces: np.ndarray | None = None
    gravity: np.ndarray | None = None
    loads: tuple[Load, ...] = ()
    name: str = ""
    k_c: float | None = None
    l_c: float | None = None
    curvature: str = "exact"

    def __post_init__(self) -> None:
        if self.model not in Model.values():
            raise FixtureError(
                f"unknown contact model {self.model!r}",
                field="model",
                value=self.model,
                expected=Model.choices(),
            )
        if self.curvature not in Curvature.values():
            raise FixtureError(
                f"unknown curvature option {self.curvature!r}",
                field="curvature",
                expected="exact | undeformed",
            )
        for i, fx in enumerate(self.fixels):
            _check_fixel(fx, f"fixels[{i}]")
        if self.clamps and (self.preload is not None or self.forces is not None):
            raise FixtureError(
                "a fixture with clamps is loaded by its clamp forces; a preload as well "
                "over-determines the contact forces",
                field="preload",
                value=self.preload,
                expected="either clamps with force: (locators and clamps) or a preload "
                "(the paper's essential grasps), not both",
            )

    @property
    def clamps(self) -> tuple[int, ...]:
        """Indices of the clamps."""
        return tuple(i for i, fx in enumerate(self.fixels) if fx.is_clamp)

    def replace(self, **changes: Any) -> Fixture:
        """A copy with some fields changed (``dataclasses.replace``)."""
        from dataclasses import replace

        return replace(self, **changes)


def _check_fixel(fx: Fixel, field: str) -> None:
    """Role, clamp force and series stiffnesses of one fixel."""
    if fx.role not in Role.values():
        raise FixtureError(
            f"unknown role {fx.role!r}",
            field=f"{field}.role",
            value=fx.role,
            expected=Role.choices(),
        )
    if fx.is_clamp and fx.force is None:
        raise FixtureError(
            f"clamp {fx.name} has no force",
            field=f"{field}.force",
            expected="the clamp force, e.g. force: 800 N",
        )
    if not fx.is_clamp and fx.force is not None:
        raise FixtureError(
            f"locator {fx.name} has a force: a locator's force follows from the clamps, "
            "gravity and loads",
            field=f"{field}.force",
            value=fx.force,
            expected="role: clamp for a fixel with a given force, or no force",
        )
    if fx.is_clamp and not (fx.force is not None and np.isfinite(fx.force) and fx.force > 0):
        raise FixtureError(
            "a clamp force must be finite and > 0",
            field=f"{field}.force",
            value=fx.force,
            expected="a force > 0 N",
        )
    if not fx.is_clamp and fx.clamp_stiffness is not None:
        raise FixtureError(
            "only a clamp has a clamp spring",
            field=f"{field}.clamp_stiffness",
            value=fx.clamp_stiffness,
            expected="support_stiffness for a locator's body",
        )
    if fx.tolerance is not None and (
        fx.is_clamp or not (np.isfinite(fx.tolerance) and fx.tolerance >= 0)
    ):
        raise FixtureError(
            "a locating tolerance must be finite and >= 0, and only a locator has one",
            field=f"{field}.tolerance",
            value=fx.tolerance,
            expected="a locator's tolerance along its normal, e.g. 5 um",
        )
    if fx.friction is not None and not (np.isfinite(fx.friction) and fx.friction >= 0):
        raise FixtureError(
            "a coefficient of friction must be finite and >= 0",
            field=f"{field}.friction",
            value=fx.friction,
            expected="a coefficient of friction, e.g. 0.2 (steel on steel, dry)",
        )
    for key in ("support_stiffness", "clamp_stiffness", "stiffness_t"):
        s = getattr(fx, key)
        if s is not None and not (np.isfinite(s) and s > 0):
            raise FixtureError(
                "a stiffness must be finite and > 0",
                field=f"{field}.{key}",
                value=s,
                expected="a stiffness in N/m, e.g. 5e8 (real locators 1e7-1e9 N/m)",
            )
