"""Contact geometry of a fixture: locate each fixel on the part and build the arrays the
stiffness core works on (points, normals, curvature matrices, stiffness laws).

This is the preload-independent half of the pipeline; :mod:`fixstiff.analysis` and
:mod:`fixstiff.sweep` evaluate it at one or many preloads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from fixstiff.errors import ContactError, GeometryError, MaterialError
from fixstiff.geometry.shapes import Shape
from fixstiff.geometry.surface import (
    ManyPoints,
    SurfacePoint,
    curvature_matrix,
    tangent_bases,
    tangent_basis,
)
from fixstiff.mechanics import contact_models
from fixstiff.mechanics.hertz import (
    HertzGeometry,
    hertz_geometry,
    hertz_many,
    relative_curvature,
)
from fixstiff.mechanics.materials import effective_modulus, effective_shear_modulus
from fixstiff.model import Fixel, Fixture
from fixstiff.tolerances import DEFAULT, Tolerances
from fixstiff.vocabulary import TipType


@dataclass(frozen=True)
class ContactSet:
    """Preload-independent data of k contacts.

    Attributes
    ----------
    names : tuple of str
    surface : tuple of SurfacePoint
        Part geometry at each contact (after per-fixel overrides).
    p : (k, 3) float [m]
        Contact points relative to the body origin.
    N : (k, 3) float
        Inward unit normals.
    L_A : (k, 3, 3) float [1/m]
        Undeformed fingertip curvature matrices.
    L_B : (k, 3, 3) float [1/m]
        Part curvature matrices.
    tip_radii : (k, 2) float [m]
        Fingertip principal radii.
    law : contact_models.StiffnessLaw
    hertz : tuple of (HertzGeometry or None) or None
        Hertz geometry per contact (model ``hertz`` only; None for a pad).
    model : str
    planar : bool
    roles : tuple of str
        ``locator`` or ``clamp`` per contact.
    compliance : (k,) float [m/N]
        Series compliance of support and clamp spring (0: none).
    controlled : (k,) bool
        Force-controlled clamps.
    clamp_force : (k,) float [N]
        A clamp's force (0 for locators).
    pad_radius : (k,) float [m]
        Radius of a flat circular pad (NaN for other tips).
    tilt : (k, 2) float [N·m/rad]
        A pad's tilting stiffness about its two tangent axes (the rows of
        :func:`fixstiff.mechanics.overlap.tilt_rows`; 0 for other tips).
    friction : (k,) float
        Coefficient of friction mu (NaN: a frictionless contact).
    shear_modulus : (k,) float [Pa]
        Mindlin's effective shear modulus G* of a frictional Hertz contact (NaN otherwise).
    tangential_fixed : (k,) float [N/m]
        A frictional contact's force-independent tangential stiffness: the given
        ``stiffness_t`` or a pad's ``8 G* a`` (NaN: Hertz's ``8 G* sqrt(a b)``, or
        frictionless); docs/equations.md "Friction".
    line_length : (k,) float [m]
        Length L of a cylindrical rest's line contact (NaN for other tips).
    line_axis : (k, 3) float
        A line contact's unit axis in the face's tangent plane (NaN for other tips).
    pad_size : (k, 2) float [m]
        A rectangular pad's sides (w, h) (NaN for other tips).
    pad_axis : (k, 3) float
        A rectangular pad's side-w direction in the face's tangent plane (NaN for other
        tips).
    pad_lever : tuple of ((M, 2) float [1/m] or None)
        A rectangular pad's edge-lift levers (:func:`fixstiff.mechanics.punch.tilt_margin`).
    """

    names: tuple[str, ...]
    surface: tuple[SurfacePoint, ...]
    p: np.ndarray
    N: np.ndarray
    L_A: np.ndarray
    L_B: np.ndarray
    tip_radii: np.ndarray
    law: contact_models.StiffnessLaw
    hertz: tuple[HertzGeometry | None, ...] | None
    model: str
    planar: bool
    roles: tuple[str, ...]
    compliance: np.ndarray
    controlled: np.ndarray
    clamp_force: np.ndarray
    pad_radius: np.ndarray
    tilt: np.ndarray
    friction: np.ndarray
    shear_modulus: np.ndarray
    tangential_fixed: np.ndarray
    line_length: np.ndarray
    line_axis: np.ndarray
    pad_size: np.ndarray
    pad_axis: np.ndarray
    pad_lever: tuple[np.ndarray | None, ...]

    @cached_property
    def tangent(self) -> np.ndarray:
        """(..., k, 2, 3) float -- the normals' tangent bases
        (:func:`fixstiff.geometry.surface.tangent_bases`), computed once and shared by the
        Hertz geometry, the overlap Hessians' plan and the tilt and tangent rows
        (:func:`build` fills it with the bases its Hertz solve used)."""
        return tangent_bases(self.N).reshape(self.N.shape[:-1] + (2, 3))

    @property
    def frictional(self) -> np.ndarray:
        """(k,) bool -- contacts with friction."""
        return np.isfinite(self.friction)

    @property
    def pads(self) -> np.ndarray:
        """(k,) bool -- flat pads (circular or rectangular)."""
        return np.isfinite(self.pad_radius) | self.rectangles

    @property
    def rectangles(self) -> np.ndarray:
        """(k,) bool -- rectangular pads."""
        return np.isfinite(self.pad_size[:, 0])

    @property
    def lines(self) -> np.ndarray:
        """(k,) bool -- line contacts (cylindrical rests)."""
        return np.isfinite(self.line_length)

    @property
    def tilt_lever(self) -> np.ndarray:
        """(k,) float [m^2] -- ``L^2 / 12`` of a line contact (0 for other tips): its
        tilting stiffness about the in-plane axis across the line is ``L^2 / 12`` times its
        normal stiffness (docs/equations.md "Line contacts")."""
        return np.where(self.lines, np.nan_to_num(self.line_length) ** 2 / 12.0, 0.0)

    @property
    def line_kappa_B(self) -> np.ndarray:
        """(k,) float [1/m] -- the part's curvature across each line contact (signed: < 0
        a hole; 0 a flat face and for other contacts)."""
        across = np.cross(self.N, np.nan_to_num(self.line_axis))
        return np.einsum("ki,kij,kj->k", across, self.L_B, across)

    @property
    def k(self) -> int:
        return len(self.names)

    @property
    def kappa_A_inplane(self) -> np.ndarray:
        """(k,) float [1/m] -- fingertip curvature in the plane of a planar fixture."""
        return np.einsum("ki,kij,kj->k", self.tangents, self.L_A, self.tangents)

    @property
    def kappa_B_inplane(self) -> np.ndarray:
        """(k,) float [1/m] -- part curvature in the plane of a planar fixture."""
        return np.einsum("ki,kij,kj->k", self.tangents, self.L_B, self.tangents)

    @property
    def tangents(self) -> np.ndarray:
        """(k, 3) in-plane unit tangents ``ez x N`` (planar fixtures)."""
        return np.cross(np.array([0.0, 0.0, 1.0]), self.N)


# An override corrects a located normal (a designer knows a locator sits on a flat); one
# more than this far off contradicts the part's surface rather than refining it.
MAX_NORMAL_OVERRIDE_DEG = 30.0


def _orthonormal_directions(directions: np.ndarray, normal: np.ndarray, field: str) -> np.ndarray:
    d = np.asarray(directions, dtype=float)
    if d.shape != (2, 3):
        raise GeometryError(
            "principal directions must be two 3-vectors",
            field=field,
            value=d.tolist(),
            expected="[[dx, dy, dz], [dx, dy, dz]]",
        )
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    off = np.abs([d[0] @ normal, d[1] @ normal, d[0] @ d[1]])
    if off.max() > 1e-3:
        raise GeometryError(
            "principal directions must be orthogonal to each other and to the normal",
            field=field,
            value=d.tolist(),
            expected=f"|dot products| <= 1e-3 (got {off.max():.3g})",
        )
    # re-orthonormalise exactly: keep the first direction's tangent part
    t1 = d[0] - (d[0] @ normal) * normal
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(normal, t1)
    return np.vstack([t1, t2 if t2 @ d[1] >= 0 else -t2])


def explicit_surface(fixel: Fixel, planar: bool, field: str) -> SurfacePoint:
    """SurfacePoint from a fixel's own ``normal`` and ``part_radii`` (no shape or mesh)."""
    if fixel.normal is None or fixel.part_radii is None:
        missing = "normal" if fixel.normal is None else ("part_radius" if planar else "part_radii")
        raise GeometryError(
            f"{missing} is needed when the part has no shape or mesh",
            field=f"{field}.{missing}",
            expected="a normal and the part's radii at the contact, or part.shape / part.mesh",
        )
    return _with_overrides(
        SurfacePoint(np.asarray(fixel.point, float), np.zeros(3), np.zeros(2), np.zeros((2, 3))),
        fixel,
        planar,
        field,
        explicit=True,
    )


def _with_overrides(
    sp: SurfacePoint, fixel: Fixel, planar: bool, field: str, explicit: bool = False
) -> SurfacePoint:
    """Apply a fixel's ``normal`` / ``part_radii`` over the located geometry (a designer
    knows that a locator sits on a flat)."""
    normal, radii = sp.normal, sp.radii
    dirs: np.ndarray | None = sp.directions
    source = sp.source
    if fixel.normal is not None:
        normal = np.asarray(fixel.normal, float)
        normal = normal / np.linalg.norm(normal)
        if not explicit and normal @ sp.normal < np.cos(np.radians(MAX_NORMAL_OVERRIDE_DEG)):
            angle = np.degrees(np.arccos(np.clip(normal @ sp.normal, -1, 1)))
            raise GeometryError(
                f"the given normal is {angle:.1f} deg from the surface's inward normal "
                f"{np.round(sp.normal, 4).tolist()}",
                field=f"{field}.normal",
                value=fixel.normal,
                expected=f"an inward normal within {MAX_NORMAL_OVERRIDE_DEG:g} deg of the "
                "located one (normals point into the part)",
            )
        if not explicit:
            source += "+normal"
            dirs = None if fixel.part_directions is None else dirs
    if fixel.part_radii is not None:
        radii = np.asarray(fixel.part_radii, float)
        dirs = None
        if not explicit:
            source += "+radii"
    if planar:
        tangent = np.cross([0.0, 0.0, 1.0], normal)
        dirs = np.vstack([tangent / np.linalg.norm(tangent), [0.0, 0.0, 1.0]])
        radii = np.array([radii[0], np.inf])
    elif fixel.part_directions is not None:
        dirs = _orthonormal_directions(fixel.part_directions, normal, f"{field}.part_directions")
    elif dirs is None or explicit:
        if radii[0] != radii[1] and not (np.isinf(radii[0]) and np.isinf(radii[1])):
            raise GeometryError(
                "part_directions are needed when the two part radii differ",
                field=f"{field}.part_directions",
                expected="two principal directions orthogonal to the normal",
            )
        dirs = tangent_basis(normal)
    return SurfacePoint(
        sp.point, normal, np.asarray(radii, float), dirs, sp.distance, source, sp.fit
    )


def locate(fixture: Fixture, tol: Tolerances = DEFAULT) -> list[SurfacePoint]:
    """The part's geometry at every fixel: located on the part's surface (points farther
    than ``tol.on_surface`` part sizes are refused), or explicit."""
    locator = fixture.part.surface
    many = _locate_many(fixture)
    limit = None if locator is None else tol.on_surface * locator.characteristic_length
    accepted: list[SurfacePoint | None] = [None] * len(fixture.fixels)
    if many is not None and limit is not None and not fixture.planar:
        assert isinstance(locator, Shape)
        # the distance and edge checks of every fixel at once; a fixel that fails one, or
        # whose geometry is overridden, takes the per-fixel path (which raises or answers)
        accepted = locator.accepted_many(many, limit)
    out = []
    for i, fixel in enumerate(fixture.fixels):
        field = f"fixels[{i}]"
        if locator is None:
            out.append(explicit_surface(fixel, fixture.planar, field))
            continue
        sp_i = accepted[i]
        if sp_i is not None and _plain(fixel):
            out.append(sp_i)  # what _with_overrides returns for a fixel without overrides
            continue
        point = np.asarray(fixel.point, float)
        assert limit is not None
        if many is not None:
            assert isinstance(locator, Shape)
            sp = locator.locate_entry(many, i, point, field=f"{field}.point", max_distance=limit)
        else:
            sp = locator.locate(point, field=f"{field}.point", max_distance=limit)
        out.append(_with_overrides(sp, fixel, fixture.planar, field))
    return out


def _plain(fixel: Fixel) -> bool:
    """A fixel that overrides none of the located geometry (normal, radii, directions)."""
    return fixel.normal is None and fixel.part_radii is None and fixel.part_directions is None


def _locate_many(fixture: Fixture) -> ManyPoints | None:
    """Every fixel's point located at once on an analytic part that does it with arrays
    (:meth:`Shape.locate_many`: the scalar ``locate`` to the bit); None for other parts.
    A point that is not three numbers gets a NaN row: its entry is not ``ok`` and the
    scalar ``locate`` names what is wrong with it."""
    locator = fixture.part.surface
    if not (isinstance(locator, Shape) and locator.bulk):
        return None
    P = np.full((len(fixture.fixels), 3), np.nan)
    for i, fixel in enumerate(fixture.fixels):
        try:
            point = np.asarray(fixel.point, float)
        except (TypeError, ValueError):
            continue
        if point.shape == (3,):
            P[i] = point
    return locator.locate_many(P)


def _tip_curvatures(fixture: Fixture, surfaces) -> np.ndarray:
    """(k, 3, 3) [1/m] -- every fingertip's curvature matrix ``sum d_k d_k^T / r_k``
    (Section III-B) in one :func:`curvature_matrix` call: the tip's own directions, else
    the part's at the contact (the same products as one call per tip, so the same bits)."""
    radii = np.array([fx.tip.radii for fx in fixture.fixels], float)
    bad = np.any((radii == 0) | np.isnan(radii), axis=1)
    dirs = np.empty((len(radii), 2, 3))
    for i, (fx, sp) in enumerate(zip(fixture.fixels, surfaces)):
        if bad[i]:  # in fixel order with the directions' errors, as checked one by one
            raise ContactError(
                "tip radius must be non-zero",
                field=f"fixels[{i}].tip.radius",
                value=radii[i].tolist(),
                expected="a radius > 0, or .inf for a flat pad",
            )
        if fx.tip.directions is None:
            dirs[i] = sp.directions
        else:
            field = f"fixels[{i}].tip.directions"
            dirs[i] = _orthonormal_directions(fx.tip.directions, sp.normal, field)
    return curvature_matrix(radii, dirs)


def _E_star(fixture: Fixture, i: int) -> float:
    try:
        return effective_modulus(fixture.fixels[i].material, fixture.part.material)
    except MaterialError as err:
        err.field = err.field or f"fixels[{i}].material"
        raise


@dataclass(frozen=True)
class PadLaws:
    """The flat pads of a fixture, per fixel (NaN or 0 for other tips).

    Attributes
    ----------
    radius : (k,) float [m]
        A circular pad's radius.
    size : (k, 2) float [m]
        A rectangular pad's sides (w, h).
    axis : (k, 3) float
        A rectangular pad's side-w direction in the face's tangent plane.
    normal : (k,) float [N/m]
        Normal stiffness.
    tilt : (k, 2) float [N·m/rad]
        Tilting stiffness about the pad's two tangent axes (a circle's are equal).
    lever : tuple of ((M, 2) float [1/m] or None)
        A rectangular pad's edge-lift levers (:func:`fixstiff.mechanics.punch.tilt_margin`).
    """

    radius: np.ndarray
    size: np.ndarray
    axis: np.ndarray
    normal: np.ndarray
    tilt: np.ndarray
    lever: tuple[np.ndarray | None, ...]


def pad_laws(fixture: Fixture, surfaces, tol: Tolerances = DEFAULT) -> PadLaws:
    """Flat pads (a rigid flat punch on an elastic half-space): a circle of radius a
    (Johnson sec. 3.8; docs/equations.md "Flat pads") has the normal stiffness ``2 a E*``
    and the tilting stiffness ``4/3 E* a^3`` about each tangent axis; a w x h rectangle
    those of :func:`fixstiff.mechanics.punch.rectangular_pad` ("Rectangular pads").

    Raises
    ------
    GeometryError
        A rectangle's axis off the face's tangent plane (``|a . N| > tol.unit_normal``).
    ContactError
        A pad on a rigid part.
    """
    k = len(fixture.fixels)
    a, size, axis = np.full(k, np.nan), np.full((k, 2), np.nan), np.full((k, 3), np.nan)
    k_n, k_t = np.zeros(k), np.zeros((k, 2))
    lever: list[np.ndarray | None] = [None] * k
    for i, (fx, sp) in enumerate(zip(fixture.fixels, surfaces)):
        tip = fx.tip
        if tip.pad_radius is None and tip.pad_size is None:
            continue
        E = _E_star(fixture, i)
        if not np.isfinite(E):
            raise ContactError(
                f"{fx.name}: a pad on a rigid part has no contact compliance",
                field=f"fixels[{i}].material",
                expected="a deformable pad or part material",
            )
        if tip.pad_radius is not None:
            a[i] = tip.pad_radius
            k_n[i] = 2.0 * a[i] * E
            k_t[i] = 4.0 / 3.0 * E * a[i] ** 3
            continue
        from fixstiff.mechanics.punch import rectangular_pad

        axis[i] = _in_tangent_plane(fx, sp, np.asarray(tip.pad_axis), f"fixels[{i}].tip", tol)
        size[i] = tip.pad_size
        k_n[i], k_t[i], lever[i] = rectangular_pad(size[i, 0], size[i, 1], E)
    return PadLaws(a, size, axis, k_n, k_t, tuple(lever))


def _in_tangent_plane(
    fx: Fixel, sp: SurfacePoint, a: np.ndarray, field: str, tol: Tolerances
) -> np.ndarray:
    """A tip's unit axis checked to lie in the face's tangent plane, projected onto it."""
    off = float(a @ sp.normal)
    if abs(off) > tol.unit_normal:
        raise GeometryError(
            f"{fx.name}: the {fx.tip.kind}'s axis is not in the face's tangent plane "
            f"(axis . normal = {off:.3g})",
            field=f"{field}.axis",
            value=a.tolist(),
            expected=f"an axis perpendicular to the face's normal {sp.normal.tolist()} "
            f"(|axis . normal| <= {tol.unit_normal:g})",
        )
    a = a - off * sp.normal
    return a / np.linalg.norm(a)


#: Palmgren's line-contact law for steel, ``delta = A P^0.9 / L^0.8`` with delta in mm,
#: P in N and L in mm (Palmgren, *Ball and Roller Bearing Engineering*, 3rd ed., SKF
#: Industries, 1959; docs/equations.md "Line contacts").
PALMGREN_A = 3.84e-5
#: Its exponent as a power law ``F = c delta^p``: p = 1 / 0.9.
PALMGREN_P = 1.0 / 0.9
#: The law is an empirical fit for bearing steel on bearing steel (E about 207 GPa,
#: nu about 0.3): each body's modulus must be within this relative range of 207 GPa and
#: its Poisson's ratio within PALMGREN_NU, else it is refused.
PALMGREN_STEEL_E = (207e9, 0.10)
PALMGREN_NU = (0.25, 0.35)


def palmgren_coefficient(length: float) -> float:
    """c [N/m^p] of Palmgren's law as ``F = c delta^p`` (SI): from
    ``1e3 delta = A F^0.9 / (1e3 L)^0.8`` (delta and L in m),
    ``c = ((1e3 L)^0.8 / (1e-3 A))^(1/0.9)``."""
    return float(((1e3 * length) ** 0.8 / (1e-3 * PALMGREN_A)) ** PALMGREN_P)


def _check_steel(fixture: Fixture, i: int) -> None:
    E0, rel = PALMGREN_STEEL_E
    for where, m in (
        (f"fixels[{i}].material", fixture.fixels[i].material),
        ("part.material", fixture.part.material),
    ):
        if not (abs(m.E / E0 - 1.0) <= rel and PALMGREN_NU[0] <= m.nu <= PALMGREN_NU[1]):
            raise ContactError(
                f"{fixture.fixels[i].name}: Palmgren's line-contact law is for steel on "
                f"steel; {m.name} has E = {m.E / 1e9:.4g} GPa, nu = {m.nu:.3g}",
                field=where,
                value=m.name,
                expected=f"a steel (E within {rel:.0%} of {E0 / 1e9:.0f} GPa, nu in "
                f"[{PALMGREN_NU[0]}, {PALMGREN_NU[1]}]), or give the cylinder its own "
                "stiffness under the linear or power model",
            )


def line_laws(
    fixture: Fixture, surfaces, tol: Tolerances
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cylindrical rests and pins lying on flat faces or in cylindrical faces with
    parallel axes, and flat tips (radius inf: a V-block's faces) on cylindrical parts
    (line contacts, docs/equations.md "Line contacts"): per fixel the line length L [m]
    and unit axis (k, 3) in the face's tangent plane (NaN for other tips), and
    Palmgren's coefficient c [N/m^p] (NaN for other tips and for cylinders that the
    linear or power model gives their own stiffness).

    Raises
    ------
    GeometryError
        An axis off the face's tangent plane (``|a . N| > tol.unit_normal``), a face not
        straight along the axis (doubly curved, or a cylinder's with a crossed axis), a
        planar fixture.
    ContactError
        A cylinder as a clamp, frictional without ``stiffness_t``, or not steel on steel
        under Palmgren's law.
    """
    k = len(fixture.fixels)
    L, axis, c = np.full(k, np.nan), np.full((k, 3), np.nan), np.full(k, np.nan)
    R_B = np.full(k, np.inf)
    for i, (fx, sp) in enumerate(zip(fixture.fixels, surfaces)):
        tip = fx.tip
        if tip.cylinder_radius is None:
            continue
        field = f"fixels[{i}].tip"
        if fixture.planar:
            raise GeometryError(
                "cylindrical rests are 3-D contacts (they carry a tilting moment)",
                field=f"{field}.type",
                expected="a sphere tip in a planar fixture, or a 3-D fixture",
            )
        a = _in_tangent_plane(fx, sp, np.asarray(tip.cylinder_axis, float), field, tol)
        R_B[i] = _straight_along(fx, sp, a, f"{field}.type", tol)
        R_A = float(tip.cylinder_radius)
        if not (np.isfinite(R_A) or np.isfinite(R_B[i])):
            raise ContactError(
                f"{fx.name}: a flat face on a flat face is an area contact, not a line",
                field=f"{field}.radius",
                value=R_A,
                expected="a finite cylinder radius, or a flat pad (type: pad)",
            )
        if not 1.0 / R_A + 1.0 / R_B[i] > 0:
            raise ContactError(
                f"{fx.name}: the hole (radius {abs(R_B[i]) * 1e3:.4g} mm) is not larger than "
                f"the pin (radius {R_A * 1e3:.4g} mm): they do not touch along one line",
                field=f"{field}.radius",
                value=R_A,
                expected="a pin smaller than its hole (1/R_pin + 1/R_face > 0)",
            )
        if fx.is_clamp:
            raise ContactError(
                f"{fx.name}: cylindrical tips are rests (locators)",
                field=f"fixels[{i}].role",
                value=str(fx.role),
                expected="role: locator, or a sphere or pad tip on a clamp",
            )
        if fx.friction and fx.stiffness_t is None:
            raise ContactError(
                f"{fx.name}: a frictional line contact needs its tangential stiffness",
                field=f"fixels[{i}].stiffness_t",
                expected="stiffness_t: the contact's tangential stiffness in N/m",
            )
        axis[i] = a
        L[i] = tip.cylinder_length
        if fixture.model == "hertz" or fx.stiffness is None:
            _check_steel(fixture, i)
            c[i] = palmgren_coefficient(L[i])
    return L, axis, c


def _straight_along(
    fx: Fixel, sp: SurfacePoint, a: np.ndarray, field: str, tol: Tolerances
) -> float:
    """The face's signed radius across a line contact along ``a``: inf for a flat face, a
    cylindrical face's radius when its straight direction is parallel to a (within
    ``tol.unit_normal`` of 1 in ``|cos|``); any other face is refused."""
    radii = np.asarray(sp.radii, float)
    straight = ~np.isfinite(radii)
    if np.all(straight):
        return float(np.inf)
    if np.sum(straight) == 1:
        along = np.asarray(sp.directions, float)[int(np.flatnonzero(straight)[0])]
        if abs(float(along @ a)) >= 1.0 - tol.unit_normal:
            return float(radii[~straight][0])
    raise GeometryError(
        f"{fx.name}: a line contact needs a face straight along the cylinder's axis (flat, "
        f"or cylindrical with parallel axes); this one has radii {radii.tolist()} m along "
        f"{np.round(np.asarray(sp.directions, float), 4).tolist()}",
        field=field,
        expected="a cylinder on a flat face or on a cylindrical face with a parallel axis",
    )


def friction_laws(fixture: Fixture) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per fixel the coefficient of friction (NaN: frictionless, also for mu = 0),
    Mindlin's G* for a frictional Hertz contact and the fixed tangential stiffness of the
    others (the given
    ``stiffness_t``, or a pad's no-slip ``8 G* a``; docs/equations.md "Friction"), NaN
    where they do not apply.

    Raises
    ------
    ContactError
        A frictional point contact of the linear or power model without ``stiffness_t``.
    """
    k = len(fixture.fixels)
    mu, G, fixed = np.full(k, np.nan), np.full(k, np.nan), np.full(k, np.nan)
    for i, fx in enumerate(fixture.fixels):
        if not fx.friction:  # mu = 0 is frictionless: no tangential spring either
            continue
        mu[i] = fx.friction
        if fx.stiffness_t is not None:
            fixed[i] = fx.stiffness_t
            continue
        a_pad = fx.tip.pad_radius
        pad = a_pad is not None
        if fx.tip.pad_size is not None:
            raise ContactError(
                f"{fx.name}: a frictional rectangular pad needs its tangential stiffness "
                "(Mindlin's 8 G* a is a circle's)",
                field=f"fixels[{i}].stiffness_t",
                expected="stiffness_t: the contact's tangential stiffness in N/m",
            )
        if not pad and fixture.model != "hertz":
            raise ContactError(
                f"{fx.name}: a frictional contact of the {fixture.model} model needs its "
                "tangential stiffness",
                field=f"fixels[{i}].stiffness_t",
                expected="stiffness_t: the contact's tangential stiffness in N/m",
            )
        try:
            g_star = effective_shear_modulus(fx.material, fixture.part.material)
        except MaterialError as err:
            err.field = err.field or f"fixels[{i}].material"
            raise
        if a_pad is not None:
            fixed[i] = 8.0 * g_star * a_pad
        else:
            G[i] = g_star
    return mu, G, fixed


def _law(
    fixture: Fixture,
    surfaces,
    L_A,
    L_B,
    tol: Tolerances,
    pad_k: np.ndarray,
    line_c: np.ndarray,
    bases: np.ndarray,
):
    """Stiffness laws F = c delta^p per contact: a pad's flat punch or a cylinder's
    Palmgren law (unless the linear or power model gives it a stiffness), Hertz, or the
    fixel's own."""
    k = len(fixture.fixels)
    c, p = np.empty(k), np.empty(k)
    geoms: list[HertzGeometry | None] = []
    pads = [fx.tip.kind == TipType.PAD for fx in fixture.fixels]
    lined = np.isfinite(line_c).tolist()  # once, not a numpy call per fixel
    point = [
        fixture.model == "hertz"
        and not (pad and (fixture.model == "hertz" or fx.stiffness is None))
        and not lined[i]
        for i, (fx, pad) in enumerate(zip(fixture.fixels, pads))
    ]
    many = _hertz_many(fixture, surfaces, L_A, L_B, tol, np.flatnonzero(point), bases)
    for i, (fx, sp) in enumerate(zip(fixture.fixels, surfaces)):
        if pads[i] and (fixture.model == "hertz" or fx.stiffness is None):
            c[i], p[i] = pad_k[i], 1.0
            geoms.append(None)
            continue
        if lined[i]:
            c[i], p[i] = line_c[i], PALMGREN_P
            geoms.append(None)
            continue
        if fixture.model == "hertz":
            g = many.get(i)
            if g is None:
                g = hertz_geometry(
                    L_A[i],
                    L_B[i],
                    sp.normal,
                    _E_star(fixture, i),
                    field=f"fixels[{i}]",
                    xtol=tol.eccentricity_xtol,
                )
            if not (math.isfinite(g.c) and g.c > 0):
                raise ContactError(
                    f"{fx.name}: the Hertz coefficient 4/3 beta E* sqrt(r_e) = "
                    f"{g.c:.3g} is not a usable stiffness (radii or moduli out "
                    "of range)",
                    field=f"fixels[{i}]",
                    value=g.c,
                    expected="radii and moduli of real bodies",
                )
            c[i], p[i] = g.c, 1.5
            geoms.append(g)
            continue
        c[i], p[i] = _own_law(fixture, fx.stiffness, f"fixels[{i}].stiffness")
    hertz = tuple(geoms) if fixture.model == "hertz" else None
    return contact_models.StiffnessLaw(c, p), hertz


def _hertz_many(
    fixture: Fixture, surfaces, L_A, L_B, tol: Tolerances, index: np.ndarray, bases: np.ndarray
) -> dict[int, HertzGeometry]:
    """The Hertz geometry of the point contacts ``index`` at once (:func:`hertz_many`, the
    scalar :func:`hertz_geometry` to the bit), by fixel; the contacts off its branch are
    left out (the caller's scalar solve answers or names what is wrong), and so are all of
    them when a fixel's material has no effective modulus (the caller raises that
    fixel's MaterialError in fixel order); ``bases``: the normals' tangent bases (k, 2, 3)."""
    if len(index) < 2:  # one contact: the scalar solve is as fast
        return {}
    try:
        E = np.array([_E_star(fixture, int(i)) for i in index])
    except MaterialError:
        return {}
    N = np.array([surfaces[i].normal for i in index])
    if len(index) == len(L_A):  # every contact, in order: no fancy-indexed copies
        hz = hertz_many(L_A, L_B, N, E, xtol=tol.eccentricity_xtol, bases=bases)
    else:
        hz = hertz_many(
            L_A[index], L_B[index], N, E, xtol=tol.eccentricity_xtol, bases=bases[index]
        )
    ok = np.flatnonzero(hz.ok)
    return dict(zip(index[ok].tolist(), hz.geometries(ok)))


def _own_law(fixture: Fixture, s, field: str) -> tuple[float, float]:
    """A fixel's own stiffness for the linear (kappa) or power ({c, p}) model."""
    if s is None:
        want = "kappa in N/m" if fixture.model == "linear" else "{c: ..., p: ...}"
        raise ContactError(
            f"model {fixture.model} needs a stiffness for every fixel",
            field=field,
            expected=want,
        )
    if fixture.model == "linear":
        if not isinstance(s, (int, float, np.number)):
            raise ContactError(
                "model linear takes one spring stiffness",
                field=field,
                value=s,
                expected="kappa in N/m, e.g. 2e6 or '2 N/um'",
            )
        c, p = float(s), 1.0
    else:
        if isinstance(s, (int, float, np.number)):
            raise ContactError(
                "model power takes {c, p}",
                field=field,
                value=s,
                expected="{c: coefficient in N/m^p, p: exponent >= 1}",
            )
        c, p = float(s[0]), float(s[1])
    if not (c > 0 and np.isfinite(c)):
        raise ContactError("stiffness must be finite and > 0", field=field, value=c)
    if not p >= 1:
        raise ContactError("power-law exponent must be >= 1", field=field, value=p)
    return c, p


def _check_point_contacts(fixture: Fixture, surfaces, L_A, L_B) -> None:
    """The 3-D overlap Hessian (eq. 9) needs L_rel positive definite on the tangent plane,
    whatever the stiffness law; Hertz checks it in :func:`hertz.relative_curvature`."""
    for i, sp in enumerate(surfaces):
        tip = fixture.fixels[i].tip
        if tip.kind != TipType.SPHERE:
            continue  # a pad or a line on a face: no point contact (docs/equations.md)
        try:
            relative_curvature(L_A[i], L_B[i], sp.normal, field=f"fixels[{i}]")
        except ContactError as err:
            err.message = f"{fixture.fixels[i].name}: {err.message}"
            err.hint = (
                "eq. (9) needs the two bodies to touch at an isolated point: crown the "
                "pad (a finite tip radius) or make the concave side wider than the "
                "convex one"
            )
            raise


def build(
    fixture: Fixture, surfaces: list[SurfacePoint] | None = None, *, tol: Tolerances = DEFAULT
) -> ContactSet:
    """Contact set of a fixture (geometry located, curvature matrices and laws built)."""
    if len(fixture.fixels) == 0:
        raise GeometryError("a fixture needs fixels", field="fixels", expected="a list of fixels")
    surfaces = locate(fixture, tol) if surfaces is None else surfaces
    origin = np.asarray(fixture.part.origin, float)
    p = np.array([sp.point for sp in surfaces]) - origin
    N = np.array([sp.normal for sp in surfaces])
    if fixture.planar and (
        np.any(np.abs(N[:, 2]) > tol.unit_normal) or np.any(np.abs(p[:, 2]) > 0)
    ):
        raise GeometryError("planar fixtures need in-plane points and normals", field="fixels")
    L_B = curvature_matrix(  # batched: the same products as each SurfacePoint's own
        np.array([sp.radii for sp in surfaces], float),
        np.array([sp.directions for sp in surfaces], float),
    )
    L_A = _tip_curvatures(fixture, surfaces)
    pads = pad_laws(fixture, surfaces, tol)
    is_pad = np.isfinite(pads.radius) | np.isfinite(pads.size[:, 0])
    if fixture.planar and np.any(is_pad):
        i = int(np.flatnonzero(is_pad)[0])
        raise GeometryError(
            "flat pads are 3-D contacts (they carry tilting moments)",
            field=f"fixels[{i}].tip",
            expected="a sphere tip in a planar fixture, or a 3-D fixture",
        )
    line_L, line_axis, line_c = line_laws(fixture, surfaces, tol)
    for i, fx in enumerate(fixture.fixels):
        if fx.tip.cylinder_radius is not None:
            # across the line the tip is a circle of radius R, along it straight
            across = np.cross(N[i], line_axis[i])
            L_A[i] = np.outer(across, across) / fx.tip.cylinder_radius
    if not fixture.planar and fixture.model != "hertz":
        _check_point_contacts(fixture, surfaces, L_A, L_B)
    bases = tangent_bases(N)  # once: Hertz, the kernel's plan, tilt and tangent rows
    law, hz = _law(fixture, surfaces, L_A, L_B, tol, pads.normal, line_c, bases)
    mu, g_star, k_t = friction_laws(fixture)
    cs = ContactSet(
        names=tuple(fx.name for fx in fixture.fixels),
        surface=tuple(surfaces),
        p=p,
        N=N,
        L_A=L_A,
        L_B=L_B,
        tip_radii=np.array([fx.tip.radii for fx in fixture.fixels], float),
        law=law,
        hertz=hz,
        model=fixture.model,
        planar=fixture.planar,
        roles=tuple(str(fx.role) for fx in fixture.fixels),
        compliance=np.array([fx.compliance for fx in fixture.fixels], float),
        controlled=np.array([fx.force_controlled for fx in fixture.fixels], bool),
        clamp_force=np.array([fx.force or 0.0 for fx in fixture.fixels], float),
        pad_radius=pads.radius,
        tilt=pads.tilt,
        friction=mu,
        shear_modulus=g_star,
        tangential_fixed=k_t,
        line_length=line_L,
        line_axis=line_axis,
        pad_size=pads.size,
        pad_axis=pads.axis,
        pad_lever=pads.lever,
    )
    cs.__dict__["tangent"] = bases  # the cached_property's slot: tangent_bases(N) itself
    return cs
