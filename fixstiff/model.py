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
from fixstiff.vocabulary import Curvature, Model

if TYPE_CHECKING:  # annotations only: the model must not import the geometry stack
    from fixstiff.geometry.mesh import PartMesh
    from fixstiff.geometry.shapes import Shape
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
    """

    radii: tuple[float, float] = (np.inf, np.inf)
    directions: np.ndarray | None = None

    @classmethod
    def sphere(cls, radius: float) -> Tip:
        return cls((float(radius), float(radius)))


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
    """

    name: str
    point: np.ndarray
    tip: Tip
    material: Material
    normal: np.ndarray | None = None
    part_radii: np.ndarray | None = None
    part_directions: np.ndarray | None = None
    stiffness: float | tuple[float, float] | None = None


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


@dataclass(frozen=True)
class Part:
    """The fixtured part (body B).

    Attributes
    ----------
    material : materials.Material
    shape : shapes.Shape or None
        Analytic shape; contacts are located on it.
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
    shape: Shape | None = None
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

    def replace(self, **changes: Any) -> Fixture:
        """A copy with some fields changed (``dataclasses.replace``)."""
        from dataclasses import replace

        return replace(self, **changes)
