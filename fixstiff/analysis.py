"""The whole analysis of one fixture: contacts -> preload -> overlaps, gradients and
Hessians -> K = K1 + K2 (+ gravity) -> scaling, stability and deflections.

:func:`analyze` returns a frozen :class:`Analysis`.  The numbers come from the batched
kernel (:mod:`fixstiff.kernel`) evaluated with a batch of one -- the same code that
:mod:`fixstiff.sweep` runs over many levels.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import numpy as np

from fixstiff import kernel
from fixstiff import response as response_mod
from fixstiff.errors import ContactError, FixstiffError, GeometryError
from fixstiff.geometry import contacts as contacts_mod
from fixstiff.geometry.contacts import ContactSet
from fixstiff.linalg import dof_indices, length_scaling
from fixstiff.mechanics import preload as preload_mod
from fixstiff.mechanics.deflection import (
    CoarseGrid,
    Deflection,
    FrictionalDeflection,
    describe_motion,
)
from fixstiff.mechanics.hertz import contact_ellipses
from fixstiff.mechanics.locating import Locating, locate
from fixstiff.mechanics.materials import effective_modulus
from fixstiff.mechanics.overlap import tilt_rows
from fixstiff.mechanics.preload import Preload
from fixstiff.mechanics.scaling import (
    Margins,
    Scaling,
    curvature_indicator,
    margins,
    psi,
    spectral_norm,
)
from fixstiff.mechanics.stability import Stability, softest_vector, stability
from fixstiff.mechanics.stiffness import gravity_hessian, gravity_wrench
from fixstiff.model import Fixture
from fixstiff.tolerances import DEFAULT, Tolerances
from fixstiff.vocabulary import Role

log = logging.getLogger(__name__)

DOF_NAMES_3D = ("x", "y", "z", "rx", "ry", "rz")
DOF_NAMES_PLANAR = ("x", "y", "theta")
# Johnson, Contact Mechanics, sec. 6.2: first yield of a point contact at p0 = 1.60 Y
# (nu = 0.3, Tresca); used as the pressure limit of the softer body.
POINT_CONTACT_YIELD_FACTOR = 1.60
# Johnson, sec. 6.2: first yield of a line contact (two-dimensional Hertz) at p0 = 1.67 Y
# (Tresca, as above).
LINE_CONTACT_YIELD_FACTOR = 1.67


@dataclass(frozen=True)
class ContactResult:
    """One contact after preloading.

    Attributes
    ----------
    name : str
    point, normal : (3,) float [m], [1]
    part_radii : (2,) float [m]
    tip_radii : (2,) float [m]
    force : float [N]
    gamma : float
        Normalised force ``F_i / f_T``.
    overlap : float [m]
        delta_i = f_i^-1(F_i).
    stiffness : float [N/m]
        f'_i(delta_i).
    semi_axes : (2,) float [m] or None
        Hertz contact ellipse (a >= b).
    axis_directions : (2, 3) float or None
        Directions of a and b.
    max_pressure : float [Pa] or None
        Hertz peak pressure p0.
    yield_pressure : float [Pa] or None
        p0 at first yield of the softer body (1.60 Y).
    chi : float or None
        Curvature-effect indicator (planar, Definition 5.1 as Table I computes it).
    source : str
    fit : dict
    role : str
        ``locator`` or ``clamp``.
    tip_type : str
        ``sphere`` or ``pad`` (:class:`fixstiff.vocabulary.TipType`).
    tilt_stiffness : float [N·m/rad] or None
        A circular pad's tilting stiffness about each tangent axis, a line contact's
        about the axis across the line (``f' L^2 / 12`` at its force), a rectangular
        pad's smaller one (both in ``tilt_stiffnesses``).
    tilt_stiffnesses : (2,) float [N·m/rad] or None
        Pads and lines: the tilting stiffnesses about ``tilt_axes`` (a line's second is
        0: it rolls about its axis, a curvature term).
    tilt_axes : (2, 3) float or None
        The axes of ``tilt_stiffnesses`` (a rectangle's side-w direction first; a line's
        axis across the line first).
    tangential_stiffness : float [N/m] or None
        A frictional contact's no-slip tangential stiffness k_t (docs/equations.md
        "Friction"); None for frictionless contacts.
    """

    name: str
    point: np.ndarray
    normal: np.ndarray
    part_radii: np.ndarray
    tip_radii: np.ndarray
    force: float
    gamma: float
    overlap: float
    stiffness: float
    semi_axes: np.ndarray | None
    axis_directions: np.ndarray | None
    max_pressure: float | None
    yield_pressure: float | None
    chi: float | None
    source: str
    fit: dict
    role: str = "locator"
    tip_type: str = "sphere"
    tilt_stiffness: float | None = None
    tangential_stiffness: float | None = None
    tilt_stiffnesses: np.ndarray | None = None
    tilt_axes: np.ndarray | None = None

    @property
    def pressure_ratio(self) -> float | None:
        """p0 over the first-yield pressure of the softer body (None when unknown)."""
        if self.max_pressure is None or not self.yield_pressure:
            return None
        return self.max_pressure / self.yield_pressure


@dataclass(frozen=True)
class Clamping:
    """The clamped state: the part moved by its clamps and gravity onto the locators.

    Attributes
    ----------
    twist : (n,) float [m, rad]
        Clamping displacement q* of the part from its nominal pose (a locating error).
    max_point_displacement : float [m]
        Largest point displacement over the part for ``twist``.
    max_point : (3,) float [m]
        Where it occurs (body frame).
    lifted_off : tuple of str
        Locators that carry no force in the clamped state.
    iterations : int
        Newton iterations of the equilibrium solve.
    residual : float
        Out-of-balance wrench over the force scale at the solution.
    """

    twist: np.ndarray
    max_point_displacement: float
    max_point: np.ndarray
    lifted_off: tuple[str, ...]
    iterations: int
    residual: float


@dataclass(frozen=True)
class Analysis:
    """Everything :func:`analyze` found.  Matrices are in SI over :attr:`dof`.

    Attributes
    ----------
    fixture : Fixture
    dof : tuple of str
        ``(x, y, z, rx, ry, rz)`` or planar ``(x, y, theta)``.
    contacts : tuple of ContactResult
    preload : Preload
    K, K1, K2, K_gravity : (n, n) float [N/m, N, N·m/rad]
        ``K = K1 + K2 + K_gravity`` (eq. 7, Lemma 4.6).
    scaling : Scaling
    K_scaled, K1_scaled, K2_scaled : (n, n) float
        ``S^T K S`` etc. (Section V-A).
    psi : (k, n, n) float
        Psi_i of eq. (13).
    stability : Stability
    softest_mode : str
        The smallest-eigenvalue mode of K~ in words.
    loads : tuple of Deflection
    clamping : Clamping or None
        The clamped state of a fixture with clamps.
    margins : Margins
    warnings : tuple of str
    locating : Locating or None
        Locating accuracy of the locators (every fixel of a grasp without roles) at the
        nominal pose (:mod:`fixstiff.mechanics.locating`).
    K_friction : (n, n) float or None
        ``K + K_t``: K with the frictional contacts' tangential springs
        (docs/equations.md "Friction"); None without friction.  K stays eq. (7).
    friction : tuple of FrictionalDeflection
        The frictional response to each load, in load order, when ``K_friction`` is
        positive definite (empty otherwise, and without friction).
    overhanging : tuple of str
        Pads and line contacts whose footprint leaves its face (each also a warning).
    """

    fixture: Fixture
    dof: tuple[str, ...]
    contacts: tuple[ContactResult, ...]
    preload: Preload
    K: np.ndarray
    K1: np.ndarray
    K2: np.ndarray
    K_gravity: np.ndarray
    scaling: Scaling
    K_scaled: np.ndarray
    K1_scaled: np.ndarray
    K2_scaled: np.ndarray
    psi: np.ndarray
    stability: Stability
    softest_mode: str
    loads: tuple[Deflection, ...]
    margins: Margins
    warnings: tuple[str, ...] = field(default=())
    clamping: Clamping | None = None
    locating: Locating | None = None
    K_friction: np.ndarray | None = None
    friction: tuple[FrictionalDeflection, ...] = ()
    overhanging: tuple[str, ...] = ()

    @property
    def worst_load(self) -> Deflection | None:
        """The load case with the largest maximal point deflection."""
        if not self.loads:
            return None
        return max(self.loads, key=lambda d: d.max_point_deflection)


def fixture_kernel(
    fixture: Fixture,
    cs: ContactSet,
    l_c: float | np.ndarray,
    tol: Tolerances = DEFAULT,
    points: np.ndarray | None = None,
) -> kernel.Kernel:
    """The batched :class:`fixstiff.kernel.Kernel` of ``fixture`` with contacts ``cs``:
    gravity Hessian (Lemma 4.6), ``k_c``, curvature option and deflection points
    (:func:`deflection_points`, or ``points`` (M, 3) [m] when given: a study's variants
    add their own contacts)."""
    dof = dof_indices(fixture.planar)
    K_g = None
    mass, g = fixture.part.mass, fixture.gravity
    grid = None
    if points is None and (fixture.loads or fixture.clamps):
        points = deflection_points(fixture, cs)
        grid = part_deflection_grid(fixture)
    if gravity_load(fixture) is not None and mass is not None and g is not None:
        K_g = gravity_hessian(mass, g, center_of_mass_offset(fixture))
        if fixture.planar:  # 3-D fixtures keep all six DOF
            K_g = K_g[np.ix_(dof, dof)]
    return kernel.build(
        cs,
        l_c=l_c,
        K_g=K_g,
        k_c=fixture.k_c,
        exact=fixture.curvature == "exact",
        origin=np.asarray(fixture.part.origin, float),
        points=points,
        tol=tol,
        grid=grid,
    )


def default_length(fixture: Fixture, cs: ContactSet) -> float:
    """l_c default: the part's characteristic length (shape or mesh), else the largest
    distance of a contact from the origin (Section V-A leaves the choice open)."""
    if fixture.part.surface is not None:
        return float(fixture.part.surface.characteristic_length)
    l_c = float(np.max(np.linalg.norm(cs.p, axis=1)))
    if not (l_c > 0 and np.isfinite(l_c)):
        raise GeometryError(
            "no characteristic length: every contact is at the body origin",
            field="l_c",
            value=l_c,
            expected="l_c: the part's size, e.g. 50 mm",
        )
    return l_c


def solve_preload(
    fixture: Fixture, cs: ContactSet, l_c: float, tol: Tolerances = DEFAULT
) -> tuple[Preload, list[str]]:
    """Contact forces: measured, or from geometry and f_T (Lemma 4.2), with gravity."""
    dof = dof_indices(fixture.planar)
    W = preload_mod.unit_wrenches(cs.p, cs.N, dof)
    g = gravity_load(fixture)
    g = None if g is None else g[dof]
    names = list(cs.names)
    if fixture.forces is not None:
        return preload_mod.measured(W, l_c, fixture.forces, names, gravity=g, tol=tol)
    pre = preload_mod.distribute(W, l_c, names, total=fixture.preload, gravity=g, tol=tol)
    warnings = []
    if pre.source == "gravity" and fixture.preload is not None:
        warnings.append(
            f"preload {fixture.preload:g} N ignored: with these contacts the weight "
            f"alone fixes the forces (f_T = {pre.total:.4g} N)"
        )
    return pre, warnings


def gravity_load(fixture: Fixture) -> np.ndarray | None:
    """Gravity wrench (6,) about the origin, or None."""
    part = fixture.part
    if fixture.gravity is None or not part.mass:
        return None
    return gravity_wrench(part.mass, fixture.gravity, center_of_mass_offset(fixture))


def center_of_mass_offset(fixture: Fixture) -> np.ndarray:
    """p_cm : (3,) float [m] -- centre of mass relative to the body origin (Lemma 4.6)."""
    part = fixture.part
    cm = part.origin if part.center_of_mass is None else part.center_of_mass
    return np.asarray(cm, float) - np.asarray(part.origin, float)


def deflection_points(fixture: Fixture, cs: ContactSet) -> np.ndarray:
    """Points (M, 3) [m] over which the maximal deflection is taken: the part's own
    (:func:`part_deflection_points`), with the contact points unless the part gives
    ``points``."""
    part = fixture.part
    own = part_deflection_points(fixture)
    if part.points is not None:
        return own
    return np.vstack([cs.p + np.asarray(part.origin, float), own])


def part_deflection_grid(fixture: Fixture) -> CoarseGrid | None:
    """The coarse grid (:class:`~fixstiff.mechanics.deflection.PointBoxes`) of
    :func:`part_deflection_points` when the part keeps one (a mesh's, built once and
    held in the mesh cache), else None: they are the last of :func:`deflection_points`."""
    part = fixture.part
    if part.points is not None or part.surface is None:
        return None
    return getattr(part.surface, "deflection_grid", None)


def part_deflection_points(fixture: Fixture) -> np.ndarray:
    """(M, 3) [m] -- the deflection points that do not depend on the contacts: the part's
    ``points`` when given, else its surface's sample points (none without a surface)."""
    part = fixture.part
    if part.points is not None:
        return np.asarray(part.points, float)
    if part.surface is not None:
        return np.asarray(part.surface.sample_points(), float)
    return np.zeros((0, 3))


def _contact_results(fixture, cs, pre, delta, df, scaling, k_t) -> tuple[ContactResult, ...]:
    chi = None
    if cs.planar:
        with np.errstate(divide="ignore"):
            r_A = 1.0 / cs.kappa_A_inplane
            r_B = 1.0 / cs.kappa_B_inplane
        chi = curvature_indicator(r_A, r_B, scaling)
    out = []
    k_tilt = _tilt_springs(cs, df)
    # the contact set's per-contact masks once, not per contact (each is a few numpy calls)
    pads, lines, frictional = cs.pads.tolist(), cs.lines.tolist(), cs.frictional.tolist()
    tilts = not cs.planar and (any(pads) or any(lines))
    rows = tilt_rows(cs.N, cs.line_axis, cs.pad_axis)[:, :, 3:] if tilts else None
    # the Hertz contacts' ellipses and pressures in one pass, not one call per contact
    hertz = [i for i, hz in enumerate(cs.hertz or ()) if hz is not None]
    ellipse: dict[int, tuple[np.ndarray, float]] = {}
    if hertz:
        assert cs.hertz is not None
        ab, p_max = contact_ellipses(tuple(cs.hertz[i] for i in hertz), delta[hertz])
        ellipse = {i: (ab[j], float(p_max[j])) for j, i in enumerate(hertz)}
    yields: dict[int, float | None] = {}  # first-yield pressure by fixel material
    forces, gamma, overlap, stiff = (
        v.tolist() for v in (pre.forces, pre.gamma, np.asarray(delta, float), np.asarray(df))
    )
    for i, sp in enumerate(cs.surface):
        axes = dirs = p0 = py = None
        tilting = not cs.planar and (pads[i] or lines[i])
        hz = None if cs.hertz is None else cs.hertz[i]
        if hz is not None:
            axes, p0 = ellipse[i]
            dirs = hz.directions
            material = fixture.fixels[i].material
            if id(material) not in yields:
                yields[id(material)] = first_yield_pressure(material, fixture.part.material)
            py = yields[id(material)]
        elif lines[i]:
            p0, py = line_pressure(fixture, cs, i, float(pre.forces[i]))
        out.append(
            ContactResult(
                name=cs.names[i],
                point=sp.point,
                normal=sp.normal,
                part_radii=sp.radii,
                tip_radii=cs.tip_radii[i],
                force=forces[i],
                gamma=gamma[i],
                overlap=overlap[i],
                stiffness=stiff[i],
                semi_axes=axes,
                axis_directions=dirs,
                max_pressure=p0,
                yield_pressure=py,
                chi=None if chi is None or np.isnan(chi[i]) else float(chi[i]),
                source=sp.source,
                fit=dict(sp.fit),
                role=cs.roles[i],
                tip_type=str(fixture.fixels[i].tip.kind),
                tilt_stiffness=float(_tilt_reported(cs, k_tilt, i)) if tilting else None,
                tangential_stiffness=float(k_t[i]) if frictional[i] else None,
                tilt_stiffnesses=k_tilt[i].copy() if tilting else None,
                tilt_axes=rows[i].copy() if tilting and rows is not None else None,
            )
        )
    return tuple(out)


def first_yield_pressure(a, b, factor: float = POINT_CONTACT_YIELD_FACTOR) -> float | None:
    """First-yield peak pressure of the two bodies: ``factor`` (a point contact's 1.60) x
    the smallest known yield strength of a deformable body (rigid bodies never yield;
    None when none is known)."""
    ys = [m.yield_strength for m in (a, b) if not np.isinf(m.E) and m.yield_strength]
    return factor * min(ys) if ys else None


def _line_hertz(fixture: Fixture, cs: ContactSet, i: int, force: float) -> tuple[float, float]:
    """(p0 [Pa], b [m]) of line contact i under ``force`` [N]: the two-dimensional Hertz
    peak pressure ``sqrt(F E* / (pi L R))`` and half-width ``sqrt(4 F R / (pi L E*))``
    (Johnson, *Contact Mechanics*, eqs. 4.43 and 4.45, load per length F / L) with the
    relative radius ``1 / R = 1 / R_tip + 1 / R_part`` (signed: a hole's < 0)."""
    fx = fixture.fixels[i]
    E = effective_modulus(fx.material, fixture.part.material)
    R = 1.0 / (1.0 / cs.tip_radii[i, 0] + cs.line_kappa_B[i])
    per_length = max(force, 0.0) / cs.line_length[i]
    return float(np.sqrt(per_length * E / (np.pi * R))), float(
        np.sqrt(4.0 * per_length * R / (np.pi * E))
    )


def line_pressure(
    fixture: Fixture, cs: ContactSet, i: int, force: float
) -> tuple[float, float | None]:
    """Peak pressure [Pa] of line contact i under ``force`` [N] (:func:`_line_hertz`;
    docs/equations.md "Line contacts") and its first-yield pressure, 1.67 Y of the softer
    body."""
    fx = fixture.fixels[i]
    p0, _ = _line_hertz(fixture, cs, i, force)
    return p0, first_yield_pressure(fx.material, fixture.part.material, LINE_CONTACT_YIELD_FACTOR)


def _conformal_lines(fixture: Fixture, cs: ContactSet, forces, tol: Tolerances) -> list[str]:
    """Line contacts whose Hertz half-width b exceeds ``tol.line_size_ratio`` of the
    smaller radius of the two bodies (a pin in a hole of nearly its size: too conformal
    for half-space theory; docs/equations.md "Line contacts")."""
    out = []
    for i in np.flatnonzero(cs.lines):
        radii = np.abs(
            [cs.tip_radii[i, 0], 1.0 / cs.line_kappa_B[i] if cs.line_kappa_B[i] else np.inf]
        )
        _, b = _line_hertz(fixture, cs, int(i), float(forces[i]))
        R = float(np.min(radii))
        if b > tol.line_size_ratio * R:
            out.append(
                f"{cs.names[i]}: the line contact is too conformal for half-space theory: "
                f"its half-width {b * 1e3:.3g} mm is {b / R:.2g} x the smaller radius "
                f"{R * 1e3:.4g} mm (> {tol.line_size_ratio:g}): neither Palmgren's approach "
                "nor the Hertz pressure holds (the real contact is wider, its pressure lower)"
            )
    return out


def hertz_size_ratio(contact: ContactResult, l_c: float) -> float | None:
    """Hertz validity measure: the major semi-axis ``a`` over the smallest principal radius
    of both bodies and ``l_c``; valid while at most ``Tolerances.hertz_size_ratio``.

    Returns None when the contact has no Hertz ellipse (linear and power models).
    """
    if contact.semi_axes is None:
        return None
    # floats, not a 4-element array (~4 us of numpy per contact): the same min, NaN-first
    radii = [abs(r) for r in contact.part_radii.tolist() + contact.tip_radii.tolist()]
    smallest = math.nan if any(r != r for r in radii) else min(radii)
    return float(contact.semi_axes[0] / min(smallest, l_c))


def _tilt_springs(cs: ContactSet, df: np.ndarray) -> np.ndarray:
    """(k, 2) [N·m/rad] -- each contact's tilting springs about its two tilt rows: a pad's
    ``cs.tilt``, a line's ``L^2 / 12 f'`` (its series stiffness ``df``) about the axis
    across it (docs/equations.md "Line contacts")."""
    k_t = np.array(cs.tilt, float, copy=True)
    df = np.asarray(df, float)
    # without line contacts the lever is 0 and the sum adds exact zeros (unless df is
    # NaN, which the sum keeps)
    if cs.lines.any() or not np.isfinite(df).all():
        k_t[:, 0] += cs.tilt_lever * df
    return k_t


def _tilt_reported(cs: ContactSet, k_tilt: np.ndarray, i: int) -> float:
    """The one tilting stiffness of ``ContactResult.tilt_stiffness``: a line's across it,
    a rectangle's smaller, a circle's (both equal)."""
    if cs.lines[i]:
        return float(k_tilt[i, 0])
    return float(np.min(k_tilt[i]))


def pad_tilt_margin(kern: kernel.Kernel, q: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """(k,) float -- per flat pad and line contact the edge-lift margin at displacement q,
    with M the tilting moment of its springs (docs/equations.md "Flat pads",
    "Rectangular pads", "Line contacts"):

    - a circular pad ``1 - 3 |M| / (F a)``: a rigid flat punch keeps its whole face in
      contact while |M| <= F a / 3 (the pressure ``P / (2 pi a sqrt(a^2 - r^2))`` plus
      the moment's ``3 M x / (2 pi a^3 sqrt(a^2 - r^2))`` stays >= 0 at the edge);
    - a rectangular pad ``1 - max (|M_1| lever_1 + |M_2| lever_2) / F`` over its edge
      cells (:func:`fixstiff.mechanics.punch.tilt_margin`);
    - a line ``1 - 6 |M| / (F L)``: its uniform-plus-linear load ``F/L + 12 M s / L^3``
      stays >= 0 at the ends while ``|M| <= F L / 6``;

    -inf for one without force, NaN for other contacts."""
    cs = kern.cs
    F = np.asarray(forces, float)
    tilt = np.einsum("kjn,n->kj", kern.tilt_rows, np.asarray(q, float))
    df = kernel.contact_stiffness(cs, cs.law.finv(np.maximum(F, 0.0)))
    M = _tilt_springs(cs, df) * np.abs(tilt)  # (k, 2) [N·m]
    with np.errstate(divide="ignore", invalid="ignore"):  # NaN radius or length: not one
        margin = np.where(
            cs.lines,
            1.0 - 6.0 * M[:, 0] / (F * cs.line_length),
            1.0 - 3.0 * np.linalg.norm(M, axis=1) / (F * cs.pad_radius),
        )
    for i in np.flatnonzero(cs.rectangles):
        from fixstiff.mechanics.punch import tilt_margin  # the BEM module: rectangles only

        lever = cs.pad_lever[i]
        assert lever is not None  # every rectangle has its levers (contacts.pad_laws)
        margin[i] = tilt_margin(lever, float(F[i]), M[i])
    return np.where(cs.pads | cs.lines, np.where(F > 0, margin, -np.inf), np.nan)


def _pad_warnings(d: Deflection, names: tuple[str, ...], lines: np.ndarray) -> list[str]:
    if d.pad_tilt_margin is None:
        return []
    return [
        f"load {d.name!r}: {what} {names[i]} tilts so far that its edge lifts (tilting "
        f"moment above {limit}): the {law} no longer holds there"
        for i in np.flatnonzero(np.nan_to_num(d.pad_tilt_margin, nan=1.0) < 0)
        for what, limit, law in [_LIFT_TEXT[bool(lines[i])]]
    ]


#: How a pad's and a line's edge lift is said (docs/equations.md).
_LIFT_TEXT = {
    False: ("pad", "F a / 3", "flat-punch stiffness"),
    True: ("line contact", "F L / 6", "line's tilt spring"),
}


#: A flat pad's law is the flat punch's while its radius is below this fraction of the
#: face's smallest radius of curvature (the gap at its edge a^2 / 2R below 2.5 % of a).
PAD_FLAT_FACE = 0.05


def _curved_pads(cs: ContactSet) -> list[str]:
    out = []
    for i in np.flatnonzero(cs.pads):
        R = float(np.min(np.abs(cs.surface[i].radii)))
        if cs.rectangles[i]:  # its half-diagonal: the farthest point from its centre
            a, what = 0.5 * float(np.hypot(*cs.pad_size[i])), "half-diagonal"
        else:
            a, what = float(cs.pad_radius[i]), "radius"
        if np.isfinite(R) and a / R > PAD_FLAT_FACE:
            out.append(
                f"{cs.names[i]}: a flat pad of {what} {a * 1e3:.3g} mm on a "
                f"face of radius {R * 1e3:.3g} mm: the flat-punch law assumes a flat face "
                f"(a / R = {a / R:.2g} > {PAD_FLAT_FACE:g})"
            )
    return out


#: A pad's or line's footprint is on its face while the face's normal at every footprint
#: point is within this angle of the contact's, and the point lies within
#: ``FOOTPRINT_GAP`` of the pad's size off the tangent plane (a flat face).
FOOTPRINT_ANGLE_DEG = 5.0
FOOTPRINT_GAP = 0.05


def footprint_points(cs: ContactSet, i: int) -> np.ndarray:
    """(m, 3) [m] -- points of contact ``i``'s footprint edge in its tangent plane (body
    frame, relative to the origin): a circular pad's rim (8 points), a rectangular pad's
    corners and side midpoints, a line's two ends; empty for point contacts."""
    N = cs.N[i]
    if cs.lines[i]:
        a = cs.line_axis[i]
        return cs.p[i] + 0.5 * cs.line_length[i] * np.array([a, -a])
    if cs.rectangles[i]:
        u = cs.pad_axis[i]
        v = np.cross(N, u)
        w, h = 0.5 * cs.pad_size[i]
        grid = [(x, y) for x in (-1, 0, 1) for y in (-1, 0, 1) if (x, y) != (0, 0)]
        return cs.p[i] + np.array([x * w * u + y * h * v for x, y in grid])
    if np.isfinite(cs.pad_radius[i]):
        from fixstiff.geometry.surface import tangent_basis

        t = tangent_basis(N)
        phi = np.arange(8) * np.pi / 4
        rim = np.cos(phi)[:, None] * t[0] + np.sin(phi)[:, None] * t[1]
        return cs.p[i] + cs.pad_radius[i] * rim
    return np.zeros((0, 3))


def _overhanging(fixture: Fixture, cs: ContactSet) -> list[tuple[str, str]]:
    """Pads and line contacts whose footprint leaves their face: the part's surface at a
    footprint point (its closest point) turns away from the contact's normal or falls off
    the tangent plane (an edge, a chamfer, a hole under the pad).  The flat-punch and line
    laws assume the whole footprint on the face; only a part with a surface can tell.
    Returns (name, message) per such contact."""
    surface = fixture.part.surface
    if surface is None:
        return []
    origin = np.asarray(fixture.part.origin, float)
    out = []
    for i in np.flatnonzero(cs.pads | cs.lines):
        pts = footprint_points(cs, int(i))
        size = float(np.max(np.linalg.norm(pts - cs.p[i], axis=1)))
        for q in pts:
            at = ", ".join(f"{x * 1e3:.4g}" for x in q + origin)
            try:
                sp = surface.locate(q + origin, max_distance=np.inf)
            except FixstiffError:  # at an edge or corner: certainly not on the flat face
                why = "is over an edge or corner of the part"
            else:
                off = abs(float(np.dot(sp.point - origin - cs.p[i], cs.N[i])))
                turn = float(np.degrees(np.arccos(np.clip(sp.normal @ cs.N[i], -1.0, 1.0))))
                if turn > FOOTPRINT_ANGLE_DEG:
                    why = f"is over a part of the surface turned {turn:.3g} deg from the face"
                elif off > FOOTPRINT_GAP * size:
                    why = f"has the part's surface {off * 1e3:.3g} mm off the face's plane"
                else:
                    continue
            what = "line contact" if cs.lines[i] else "pad"
            out.append(
                (
                    cs.names[i],
                    f"{cs.names[i]}: the {what}'s footprint leaves its face: its edge point "
                    f"({at}) mm {why}, so the {what} is not all on the face and its "
                    "stiffness is overestimated; move it inward or make it smaller",
                )
            )
            break
    return out


def _friction(
    fixture: Fixture, kern: kernel.Kernel, st: kernel.State, forces: np.ndarray
) -> tuple[np.ndarray | None, np.ndarray, tuple[FrictionalDeflection, ...]]:
    """``K + K_t``, the k_t per contact and the frictional response to every load when
    ``K + K_t`` is positive definite (docs/equations.md "Friction")."""
    cs = kern.cs
    if not np.any(cs.frictional):  # k_t is 0 without friction (kernel.tangential_stiffness)
        return None, np.zeros(cs.k), ()
    K_t, k_t = kernel.friction_stiffness(kern, forces[None])
    K_f = st.K[0] + K_t[0]
    if not fixture.loads or not kernel.friction_holds(st, K_t)[0]:
        return K_f, k_t[0], ()
    assert kern.points is not None
    wrenches = np.array([np.asarray(ld.wrench, float) for ld in fixture.loads])
    r = kernel.respond_friction(kern, st, K_t, k_t, wrenches)
    out = []
    for j, ld in enumerate(fixture.loads):
        factor = float(r.slip_factor[0, j])
        first = int(r.first_slip[0, j])
        after = None
        if np.isfinite(factor) and factor <= 1.0:
            after = kernel.slip_path(kern, st, K_t, k_t, wrenches[j])
        out.append(
            FrictionalDeflection(
                ld.name,
                r.twist[0, j],
                float(r.max_point_deflection[0, j]),
                kern.points[r.max_point[0, j]],
                r.tangential_forces[0, j],
                r.normal_forces[0, j],
                r.slip_margin[0, j],
                factor if np.isfinite(factor) else None,
                cs.names[first] if first >= 0 else None,
                after,
                () if after is None else tuple(cs.names[i] for i in after.slipped),
            )
        )
    return K_f, k_t[0], tuple(out)


def _slip_warnings(f: FrictionalDeflection) -> list[str]:
    if not f.slips:
        return []
    head = (
        f"load {f.name!r} makes {f.first_slip} slip at {f.slip_factor:.3g} x the load "
        "(tangential force above mu times the normal force)"
    )
    p = f.after_slip
    if p is None:
        return [head + ": the no-slip frictional deflection is not valid"]
    names = ", ".join(f.slipped)
    if p.holds:
        return [
            f"{head}; with {names} sliding the fixture still holds the part, deflecting "
            f"{p.max_point_deflection * 1e6:.3g} um at most"
        ]
    return [
        f"{head}; with {names} sliding the part slides away at {p.reached:.3g} x the "
        "load: friction does not hold it"
    ]


def _load_warnings(d: Deflection) -> list[str]:
    """Lift-off, escape and a linear answer that is off, for one load case."""
    first = ""
    if d.first_lift_off is not None and d.lift_off_factor is not None:
        first = f"{d.first_lift_off} lifts off at {d.lift_off_factor:.3g} x the load"
    if d.escaped:
        return [
            f"load {d.name!r} exceeds what the fixture holds: {first + ', and ' if first else ''}"
            "there is no equilibrium under the full load (the part leaves the locators), so "
            "no deflection is valid"
        ]
    out = []
    if d.lifted_off:
        lifted = f"{', '.join(d.lifted_off)} would lift off under the full load"
        out.append(
            f"load {d.name!r} exceeds what the preload and clamps hold: "
            f"{first + ' (' + lifted + ')' if first else lifted}, so the fixture does not "
            "hold the part under this load; raise the preload or clamp force"
        )
    nl = d.nonlinear_max_point_deflection
    if nl is not None and np.isfinite(nl) and d.max_point_deflection > 0:
        rel = abs(d.max_point_deflection - nl) / max(nl, d.max_point_deflection)
        if rel > response_mod.LINEAR_AGREEMENT:
            out.append(
                f"load {d.name!r}: the linear deflection K^-1 w differs from the nonlinear "
                f"one by {100 * rel:.0f} %: the load is not small for these contacts"
            )
    return out


def _warnings(results, stability, scaling, tol: Tolerances) -> list[str]:
    out = []
    size = tol.hertz_size_ratio
    for c in results:
        ratio_a = hertz_size_ratio(c, scaling.l_c)
        if ratio_a is not None and ratio_a > size:
            limit = size * c.semi_axes[0] / ratio_a
            out.append(
                f"{c.name}: Hertz assumptions violated: contact semi-axis "
                f"{c.semi_axes[0] * 1e3:.3g} mm exceeds {size:g} x the smallest "
                f"radius or l_c ({limit * 1e3:.3g} mm)"
            )
        ratio = c.pressure_ratio
        if ratio is not None and ratio > 1.0:
            out.append(
                f"{c.name}: peak pressure {c.max_pressure / 1e6:.4g} MPa exceeds the "
                f"first-yield pressure {c.yield_pressure / 1e6:.4g} MPa (1.6 Y of the "
                f"body that yields first) ({ratio:.2f} x): the contact yields"
            )
    if stability.near_marginal:
        out.append(
            f"near-marginal grasp: smallest scaled eigenvalue "
            f"{stability.eigenvalues[0]:.3g} < {tol.marginal:g}"
        )
    return out


def analyze(
    fixture: Fixture, *, tol: Tolerances = DEFAULT, lift_off_search: bool = True
) -> Analysis:
    """Analyse a fixture: stiffness matrix (Theorem 4.1), stability and deflections.

    Parameters
    ----------
    fixture : Fixture
        In-memory description (see :mod:`fixstiff.model`, or
        :func:`fixstiff.fixture_file.load_fixture` for YAML files).
    tol : Tolerances
    lift_off_search : bool
        Search each load's lift-off factor (a root search of nonlinear solves, most of
        the time of a fixture with loads); False leaves ``Deflection.lift_off_factor``
        NaN (not searched) -- whether the load is held is still solved.

    Returns
    -------
    Analysis

    Raises
    ------
    FixstiffError
        Geometry, contact, equilibrium or numerical trouble, named.
    """
    try:
        return _analyze(fixture, tol, lift_off_search)
    except np.linalg.LinAlgError as err:
        raise ContactError(
            f"the stiffness computation failed numerically ({err}): some "
            "quantity is far out of range",
            field="",
            expected="masses, moduli, radii and loads of real fixtures",
        ) from None


def _check_vectors(fixture: Fixture) -> list[str]:
    """Gravity and load wrenches must match the DOF (library users build these by hand)."""
    n = 3 if fixture.planar else 6
    order = "(Fx, Fy, Tz)" if fixture.planar else "(Fx, Fy, Fz, Tx, Ty, Tz)"
    for i, ld in enumerate(fixture.loads):
        if np.shape(ld.wrench) != (n,):
            raise GeometryError(
                f"load {ld.name!r} has {np.size(ld.wrench)} components",
                field=f"loads[{i}].wrench",
                value=np.size(ld.wrench),
                expected=f"{n} components {order}",
            )
    if fixture.gravity is None:
        return []
    if np.shape(fixture.gravity) != (3,):
        raise GeometryError(
            "gravity must be a 3-vector in the model (planar files give 2-D)",
            field="gravity",
            value=np.shape(fixture.gravity),
            expected="(gx, gy, gz) [m/s^2]",
        )
    if fixture.planar and fixture.gravity[2] != 0:
        return [
            "gravity's component across the slab is carried by the supporting plane and "
            "ignored (planar analysis)"
        ]
    return []


def _clamp(fixture: Fixture, kern: kernel.Kernel) -> tuple[response_mod.BaseState, Clamping]:
    """The clamped state (docs/equations.md, "Clamped state and loads")."""
    g = gravity_load(fixture)
    base = response_mod.clamped_state(kern, None if g is None else g[dof_indices(kern.planar)])
    assert kern.points is not None
    d, i = kernel.displacement(kern, base.q[None])
    locators = np.array([r == "locator" for r in kern.cs.roles], bool)
    lifted = tuple(kern.cs.names[j] for j in np.flatnonzero(locators & (base.forces <= 0)))
    return base, Clamping(
        base.q, float(d[0]), kern.points[i[0]], lifted, base.iterations, base.residual
    )


def _clamped_preload(
    fixture: Fixture, cs: ContactSet, base: response_mod.BaseState, l_c: float, tol: Tolerances
) -> Preload:
    """The clamped state's contact forces as a :class:`Preload` (source ``clamped``)."""
    F = base.forces
    W = preload_mod.unit_wrenches(cs.p, cs.N, dof_indices(fixture.planar))
    s = np.linalg.svd(W * length_scaling(fixture.planar, l_c)[:, None], compute_uv=False)
    rank = int(np.sum(s > tol.rank * s[0]))
    return Preload(F, F / F.sum(), float(F.sum()), "clamped", base.residual, cs.k - rank)


def locating_accuracy(fixture: Fixture, kern: kernel.Kernel, tol: Tolerances = DEFAULT) -> Locating:
    """Locating accuracy (docs/equations.md, "Locating accuracy") from the kernel's overlap
    gradients of the locators at the nominal pose, over its deflection points (the
    fixture's own when the kernel was built without them)."""
    cs = kern.cs
    mask = np.array([r != Role.CLAMP for r in cs.roles], bool)
    t = np.array([np.nan if fx.tolerance is None else fx.tolerance for fx in fixture.fixels])
    points = kern.points
    if points is None:
        # the point errors need every locator's tolerance: without one no point is used
        # (the part's 4,000-odd sample points are not gathered for nothing)
        untoleranced = bool(np.isnan(t[mask]).any())
        points = np.zeros((0, 3)) if untoleranced else deflection_points(fixture, cs)
    return locate(
        kern.grad[mask],
        [n for n, m in zip(cs.names, mask) if m],
        t[mask],
        points,
        kern.origin,
        planar=kern.planar,
        l_c=float(kern.l_c),
        tol=tol,
    )


def _analyze(fixture: Fixture, tol: Tolerances, lift_off_search: bool) -> Analysis:
    notes = _check_vectors(fixture)
    cs = contacts_mod.build(fixture, tol=tol)
    planar = fixture.planar
    l_c = fixture.l_c or default_length(fixture, cs)
    kern = fixture_kernel(fixture, cs, l_c, tol)
    located = locating_accuracy(fixture, kern, tol)
    base: response_mod.BaseState | None = None
    clamping = None
    grad = None
    if fixture.clamps:
        base, clamping = _clamp(fixture, kern)
        pre, warnings = _clamped_preload(fixture, cs, base, l_c, tol), list[str]()
        grad = base.state.grad
    else:
        pre, warnings = solve_preload(fixture, cs, l_c, tol)
    warnings = notes + warnings
    if clamping is not None and clamping.lifted_off:
        warnings.append(
            f"no force on {', '.join(clamping.lifted_off)} in the clamped state: the "
            "clamps and the weight do not press the part onto every locator"
        )
    st = kernel.evaluate(kern, pre.forces[None], vectors=True, grad=grad)
    delta, df, hess = st.delta[0], st.df[0], st.hess[0]
    K1, K2, K = st.K1[0], st.K2[0], st.K[0]
    scaling = Scaling(k_c=float(st.k_c[0]), l_c=l_c, delta_c=pre.total / float(st.k_c[0]))
    origin = kern.origin

    def words(vec):  # a scaled eigenvector, back to a twist (q = S y up to a factor)
        return describe_motion(vec * kern.length, planar, origin, l_c)

    assert st.eigenvectors is not None
    # the softest mode in words, once: stability's reason names the same mode
    softest = words(softest_vector(st.eigenvalues[0], st.eigenvectors[0], tol))
    stab = stability(
        st.eigenvalues[0],
        st.eigenvectors[0],
        st.eigenvalues_K1[0],
        float(st.zero[0]),
        int(st.cls[0]),
        tol,
        describe=lambda _vec: softest,
    )

    # Proposition 7.2 uses K~2 with delta_i = 0 (L_A for L_Abar)
    K2_0 = kernel.K2_undeformed(kern, st)[0]
    psi_i = psi(hess, scaling, planar)
    margins_ = margins(
        st.grad[0] if st.grad.ndim == 3 else st.grad,
        df,
        spectral_norm(cs.L_A),
        spectral_norm(cs.L_B),
        scaling.scale(K2_0, planar),
        scaling,
        planar,
        tol.rank,
    )

    K_friction, k_t, frictional = _friction(fixture, kern, st, pre.forces)
    results = _contact_results(fixture, cs, pre, delta, df, scaling, k_t)
    loads: list[Deflection] = []
    if fixture.loads:
        if stab.stable:
            wrenches = np.array([np.asarray(ld.wrench, float) for ld in fixture.loads])
            resp = kernel.respond(kern, st, wrenches)
            assert kern.points is not None
            if base is None:
                base = response_mod.preloaded_state(kern, pre.forces, hess)
            for j, ld in enumerate(fixture.loads):
                nl = response_mod.respond(
                    kern, base, wrenches[j], resp.twist[0, j], search=lift_off_search
                )
                d = Deflection(
                    ld.name,
                    wrenches[j],
                    resp.twist[0, j],
                    float(resp.max_point_deflection[0, j]),
                    kern.points[resp.max_point[0, j]],
                    contact_forces=nl.contact_forces,
                    contact_forces_linear=resp.contact_forces[0, j],
                    lifted_off=tuple(cs.names[i] for i in nl.lifted_off),
                    lift_off_factor=nl.lift_off_factor,
                    nonlinear_twist=nl.twist,
                    nonlinear_max_point_deflection=nl.max_point_deflection,
                    nonlinear_max_point=None if nl.escaped else kern.points[nl.max_point],
                    first_lift_off=None
                    if nl.first_lift_off is None
                    else cs.names[nl.first_lift_off],
                    escaped=nl.escaped,
                    pad_tilt_margin=None
                    if nl.escaped
                    else pad_tilt_margin(kern, base.q + nl.twist, nl.contact_forces),
                )
                loads.append(d)
                warnings += _load_warnings(d) + _pad_warnings(d, cs.names, cs.lines)
        elif frictional:
            warnings.append(
                f"frictionless deflections not computed: the grasp is {stab.cls} without "
                "friction; friction holds it (K + K_t is positive definite), so only the "
                "frictional response to the loads is given"
            )
        else:
            warnings.append(
                f"deflections not computed: the grasp is {stab.cls}, so K has "
                "no positive-definite inverse"
            )
        for f in frictional:
            warnings += _slip_warnings(f)
    warnings += _warnings(results, stab, scaling, tol) + _curved_pads(cs)
    overhanging = _overhanging(fixture, cs)
    warnings += [msg for _, msg in overhanging]
    warnings += _conformal_lines(fixture, cs, pre.forces, tol)
    if pre.source == "measured" and pre.nullity > 1:
        warnings.append(
            f"non-essential grasp ({pre.nullity} independent force patterns): "
            "the measured forces are used as given"
        )
    for msg in warnings:
        log.info("%s", msg)
    return Analysis(
        fixture=fixture,
        dof=DOF_NAMES_PLANAR if planar else DOF_NAMES_3D,
        contacts=results,
        preload=pre,
        K=K,
        K1=K1,
        K2=K2,
        K_gravity=kern.K_g,
        scaling=scaling,
        K_scaled=st.K_scaled[0],
        K1_scaled=st.K1_scaled[0],
        K2_scaled=st.K2_scaled[0],
        psi=psi_i,
        stability=stab,
        softest_mode=softest,
        loads=tuple(loads),
        margins=margins_,
        warnings=tuple(warnings),
        clamping=clamping,
        locating=located,
        K_friction=K_friction,
        friction=frictional,
        overhanging=tuple(name for name, _ in overhanging),
    )


__all__ = [
    "Analysis",
    "ContactResult",
    "analyze",
    "first_yield_pressure",
    "fixture_kernel",
    "hertz_size_ratio",
    "locating_accuracy",
]
