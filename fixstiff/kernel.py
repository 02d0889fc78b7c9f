"""The one batched kernel: contact forces -> K1, K2, K, scaled K~, classes, twists and
maximal deflections, over a leading batch axis (preload levels, clamp scales, variants).

:func:`fixstiff.analysis.analyze` evaluates it with a batch of one, :mod:`fixstiff.sweep`
and :mod:`fixstiff.check` with many.  Everything that depends on the geometry only --
points, normals, curvature matrices, overlap gradients (eq. 8), the gravity Hessian
(Lemma 4.6), the deflection points -- is computed once in :func:`build`; only the forces
change between batch entries.  Equations are those of ``docs/equations.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fixstiff.errors import ContactError
from fixstiff.geometry.contacts import ContactSet
from fixstiff.linalg import (
    cross,
    dof_indices,
    length_scaling,
    outer_packed,
    pack,
    packed_indices,
)
from fixstiff.mechanics import statics
from fixstiff.mechanics.deflection import (
    CoarseGrid,
    PointBoxes,
    full_twist,
    max_displacement,
    point_features,
)
from fixstiff.mechanics.overlap import (
    TangentHessian,
    finger_curvature_under_load,
    grad_delta,
    hess_delta,
    hess_delta_line,
    hess_delta_pad,
    hess_delta_planar,
    hessian_coefficients,
    max_tip_curvature,
    packed_hessians,
    tangent_hessian,
    tilt_rows,
)
from fixstiff.mechanics.stability import classify_stacked
from fixstiff.mechanics.stiffness import K1 as assemble_K1
from fixstiff.tolerances import DEFAULT, Tolerances
from fixstiff.vocabulary import Role


@dataclass(frozen=True)
class Kernel:
    """Preload-independent data of one fixture under one contact law.

    Attributes
    ----------
    cs : ContactSet
    planar : bool
    grad : (k, n) float [1, m]
        Overlap gradients (eq. 8) over the analysed DOF.
    K_g : (n, n) float [N·m/rad]
        Gravity Hessian D^2 U (Lemma 4.6) over the analysed DOF (zeros without gravity).
    l_c : float [m] or (B,) float
        Characteristic length (Section V-A); one per variant of a fixture whose l_c
        follows its contacts.
    k_c : float [N/m] or None
        Fixed characteristic stiffness; None: the mean f'_i of each batch entry.
    exact : bool
        ``L_Abar`` (True) or Howard-Kumar's ``L_A`` (False) in the Hessians.
    origin : (3,) float [m]
    points : (M, 3) float [m] or None
        Points over which the maximal deflection is taken.
    features : PointBoxes or None
        ``points`` for the maximal deflection
        (:func:`fixstiff.mechanics.deflection.point_features`).
    tol : Tolerances
    tilt_rows : (k, 2, n) float
        The tilts of each contact's face (rotations about its tangent axes) over the DOF;
        a pad's tilting springs act on them (zeros in planar fixtures).
    tangent_rows : (k, 2, n) float [1, m]
        The tangential unit wrenches ``[t_j, p x t_j]`` of each contact over the DOF: the
        part's tangential displacement at the contact is ``tangent_rows @ q``; the
        friction springs act on them (planar: one tangent ``ez x N``, the second row 0).
    """

    cs: ContactSet
    planar: bool
    grad: np.ndarray
    K_g: np.ndarray
    l_c: float | np.ndarray
    k_c: float | None
    exact: bool
    origin: np.ndarray
    points: np.ndarray | None
    features: PointBoxes | None
    tol: Tolerances
    tilt_rows: np.ndarray
    tangent_rows: np.ndarray
    plan: HessianPlan
    length: np.ndarray
    """diag(I, I/l_c) over the analysed DOF, (n,) or (B, n) float [1, 1/m]."""
    grad_outer: np.ndarray
    """(..., k, P) float -- ``grad grad^T`` of each contact, packed (K1's summands)."""
    K_g_packed: np.ndarray
    """(P,) float -- ``K_g`` packed."""
    full_index: np.ndarray
    """(n, n) int -- unpacks a packed matrix (:func:`fixstiff.linalg.packed_indices`)."""


@dataclass(frozen=True)
class HessianPlan:
    """What the overlap Hessians (eqs. 9-11) and the contact stiffnesses need that does
    not depend on the forces, so that :func:`evaluate` does only the force-dependent part.

    Attributes
    ----------
    kappa_max : (k,) float [1/m]
        :func:`fixstiff.mechanics.overlap.max_tip_curvature` of the fingertips.
    point : (m,) int
        The point contacts (neither pads nor lines) in 3-D; all contacts in the plane.
    tangent : TangentHessian or None
        Their eqs. (9)-(10) in a tangent basis; None: :func:`hess_delta` as written (a
        curvature that is not a tangent-plane operator), or planar.
    flat : (k, n, n) float or None
        The pads' and lines' Hessians, which do not depend on the overlap (None: none).
    kappa_A, kappa_B : (k,) float [1/m] or None
        In-plane curvatures (planar fixtures).
    springs, controlled, tilting : bool
        Any contact with a series spring, any force-controlled clamp, any tilting spring
        (a pad's or a line's): without them their terms are skipped (they would add 0).
    coefficients : (..., k, 3, P + 1) float or None
        Every contact's packed Hessian as a ratio of quadratics in its overlap
        (:func:`fixstiff.mechanics.overlap.hessian_coefficients`; a pad's or a line's
        constant Hessian over 1), so that one product gives all k; None: planar, or no
        tangent form.
    """

    kappa_max: np.ndarray
    point: np.ndarray
    tangent: TangentHessian | None
    flat: np.ndarray | None
    kappa_A: np.ndarray | None
    kappa_B: np.ndarray | None
    springs: bool
    controlled: bool
    tilting: bool
    coefficients: np.ndarray | None = None


def hessian_plan(cs: ContactSet, tol: Tolerances = DEFAULT) -> HessianPlan:
    """The :class:`HessianPlan` of a contact set (its normals' tangent bases from
    :attr:`~fixstiff.geometry.contacts.ContactSet.tangent`, computed once per set)."""
    kappa_max = max_tip_curvature(cs.L_A)
    # array methods: np.any's Python dispatch costs as much again as the test (~2 us)
    springs = bool((cs.compliance > 0).any())
    controlled = bool(cs.controlled.any())
    lines = cs.lines
    tilting = bool((cs.tilt != 0).any() or lines.any())
    if cs.planar:
        return HessianPlan(
            kappa_max,
            np.arange(cs.k),
            None,
            None,
            cs.kappa_A_inplane,
            cs.kappa_B_inplane,
            springs,
            controlled,
            tilting,
        )
    pads = cs.pads
    flats = pads | lines
    point = np.flatnonzero(~flats)
    flat = None
    if flats.any():
        flat = np.zeros((cs.k, 6, 6))
        if pads.any():
            flat[pads] = hess_delta_pad(cs.p[pads], cs.N[pads])
        if lines.any():
            rows = np.flatnonzero(lines)
            flat[rows] = hess_delta_line(
                cs.p[rows],
                cs.N[rows],
                cs.line_axis[rows],
                cs.tip_radii[rows, 0],
                cs.line_kappa_B[rows],
                cs.line_length[rows],
            )
    if flat is None:  # every contact a point contact: the arrays themselves, no gathers
        tangent = tangent_hessian(cs.p, cs.N, cs.L_A, cs.L_B, tol.tangent_operator, cs.tangent)
    else:
        tangent = tangent_hessian(
            cs.p[..., point, :],
            cs.N[..., point, :],
            cs.L_A[..., point, :, :],
            cs.L_B[..., point, :, :],
            tol.tangent_operator,
            cs.tangent[..., point, :, :],
        )
    coefficients = None
    if tangent is not None:
        coef_pt = hessian_coefficients(tangent)
        if flat is None:
            coefficients = coef_pt
        else:  # pads and lines: their constant Hessian over a denominator of 1
            coefficients = np.zeros(coef_pt.shape[:-3] + (cs.k,) + coef_pt.shape[-2:])
            coefficients[..., 0, :-1] = pack(flat)
            coefficients[..., 0, -1] = 1.0
            coefficients[..., point, :, :] = coef_pt
    return HessianPlan(
        kappa_max, point, tangent, flat, None, None, springs, controlled, tilting, coefficients
    )


def build(
    cs: ContactSet,
    *,
    l_c: float | np.ndarray,
    K_g: np.ndarray | None = None,
    k_c: float | None = None,
    exact: bool = True,
    origin: np.ndarray | None = None,
    points: np.ndarray | None = None,
    tol: Tolerances = DEFAULT,
    grid: CoarseGrid | None = None,
) -> Kernel:
    """A :class:`Kernel` of the contact set ``cs``.

    Parameters
    ----------
    cs : ContactSet
    l_c : float [m]
    K_g : (n, n) float or None
        Gravity Hessian over the analysed DOF.
    k_c : float [N/m] or None
    exact : bool
    origin : (3,) float [m] or None
    points : (M, 3) float [m] or None
        Deflection points (needed by :func:`deflections`).
    grid : CoarseGrid or None
        The coarse grid of the last ``len(grid)`` of ``points``, built beforehand
        (:class:`fixstiff.mechanics.deflection.PointBoxes`).
    """
    dof = dof_indices(cs.planar)
    n = len(dof)
    origin = np.zeros(3) if origin is None else np.asarray(origin, float)
    pts = None if points is None else np.asarray(points, float)
    grad = grad_delta(cs.p, cs.N)[..., dof]
    K_g = np.zeros((n, n)) if K_g is None else np.asarray(K_g, float)
    return Kernel(
        cs=cs,
        planar=cs.planar,
        grad=grad,
        K_g=K_g,
        l_c=np.asarray(l_c, float) if np.ndim(l_c) else float(l_c),
        k_c=k_c,
        exact=exact,
        origin=origin,
        points=pts,
        features=None if pts is None else point_features(pts, origin, grid),
        tol=tol,
        tilt_rows=np.zeros((cs.k, 2, n))
        if cs.planar
        else tilt_rows(cs.N, cs.line_axis, cs.pad_axis, cs.tangent)[..., dof],
        tangent_rows=tangent_rows(cs)[..., dof],
        plan=hessian_plan(cs, tol),
        length=length_scaling(cs.planar, l_c if np.ndim(l_c) else float(l_c)),
        grad_outer=outer_packed(grad),
        K_g_packed=pack(K_g),
        full_index=packed_indices(n)[2],
    )


def tangent_rows(cs: ContactSet) -> np.ndarray:
    """(..., k, 2, 6) float [1, m] -- rows ``[t_j, p x t_j]``: the part's tangential
    displacement ``t_j . (d + theta x p)`` at each contact (docs/equations.md
    "Friction"); planar fixtures have the one in-plane tangent ``ez x N`` and a zero row;
    3-D ones the normals' tangent bases (:attr:`ContactSet.tangent`)."""
    if cs.planar:
        T = np.stack([cs.tangents, np.zeros_like(cs.N)], axis=1)
    else:
        T = cs.tangent
    return np.concatenate([T, cross(cs.p[..., None, :], T)], axis=-1)


@dataclass(frozen=True)
class State:
    """The kernel at B batch entries (contact forces given).

    Attributes
    ----------
    forces : (B, k) float [N]
        Contact forces F_i.
    delta : (B, k) float [m]
        Overlaps ``delta_i = f_i^-1(F_i)`` (Section IV-A).
    df : (B, k) float [N/m]
        Contact stiffnesses ``f'_i(delta_i)``.
    hess : (B, k, n, n) float
        Overlap Hessians D^2 delta_i (eqs. 9-11).
    K1, K2, K : (B, n, n) float [N/m, N, N·m/rad]
        eq. (7): ``K = K1 + K2 + D^2 U``.
    k_c : (B,) float [N/m]
        Characteristic stiffness used for the scaling.
    s : (B, n) float
        Diagonal of S = diag(I, I/l_c) / sqrt(k_c) (Section V-A).
    K_scaled, K1_scaled, K2_scaled : (B, n, n) float
        ``S^T K S`` etc.
    eigenvalues, eigenvalues_K1 : (B, n) float
        Ascending eigenvalues of K~ and K~1.
    eigenvectors, eigenvectors_K1 : (B, n, n) float or None
        Unit eigenvectors of K~ and K~1 (columns), when asked for.
    zero : (B,) float
        Threshold below which a scaled eigenvalue counts as zero.
    grad : (k, n) or (B, k, n) float
        The overlap gradients used: the reference pose's, or a displaced part's.
    cls : (B,) int
        Class index into :class:`fixstiff.vocabulary.StabilityClass` order.
    """

    forces: np.ndarray
    delta: np.ndarray
    df: np.ndarray
    hess: np.ndarray
    K1: np.ndarray
    K2: np.ndarray
    K: np.ndarray
    k_c: np.ndarray
    s: np.ndarray
    K_scaled: np.ndarray
    K1_scaled: np.ndarray
    K2_scaled: np.ndarray
    eigenvalues: np.ndarray
    eigenvalues_K1: np.ndarray
    eigenvectors: np.ndarray | None
    eigenvectors_K1: np.ndarray | None
    zero: np.ndarray
    cls: np.ndarray
    grad: np.ndarray

    @property
    def stable(self) -> np.ndarray:
        """(B,) bool -- first- or second-order stable."""
        return self.cls <= 1


def hessians(
    cs: ContactSet, delta: np.ndarray, *, exact: bool = True, plan: HessianPlan | None = None
) -> np.ndarray:
    """Overlap Hessians over the analysed DOF, (..., k, n, n) float.

    eq. (11) for planar fixtures, eqs. (9)-(10) in 3-D, with the compressed finger's
    curvature ``L_Abar = L_A (I - delta L_A)^-1`` (Section IV-C) when ``exact``.

    Parameters
    ----------
    delta : (..., k) float [m]
    plan : HessianPlan or None
        The contact set's :func:`hessian_plan` (built here when None).

    Raises
    ------
    ContactError
        An overlap reaches a fingertip's radius (no overlap contact is possible).
    """
    plan = hessian_plan(cs) if plan is None else plan
    H = _packed_hessians(cs, np.asarray(delta, dtype=float), exact, plan)
    return H[..., packed_indices(3 if cs.planar else 6)[2]]


def _packed_hessians(cs: ContactSet, d: np.ndarray, exact: bool, plan: HessianPlan) -> np.ndarray:
    """:func:`hessians` as packed upper triangles, (..., k, P)."""
    kappa_max = plan.kappa_max
    if np.maximum.reduce(d * kappa_max, axis=None, initial=0.0) >= 1.0:
        reach = d * kappa_max
        i = int(np.argmax(np.max(reach.reshape(-1, cs.k), axis=0)))
        r = 1.0 / kappa_max[i]
        raise ContactError(
            f"{cs.names[i]}: the overlap ({np.max(d.reshape(-1, cs.k)[:, i]):.3g} m) reaches the "
            f"fingertip's radius ({r:.3g} m): no Hertz/overlap contact is possible at this "
            "preload",
            field=f"fixels[{i}].tip",
            value=r,
            expected="an overlap much smaller than the tip radius",
            hint="lower the preload or use a larger, stiffer tip",
        )
    if plan.coefficients is not None:  # every contact in one product
        return packed_hessians(plan.coefficients, d if exact else np.zeros_like(d))
    if cs.planar:
        kA, kB = plan.kappa_A, plan.kappa_B
        assert kA is not None and kB is not None  # a planar plan has them
        kAbar = kA / (1.0 - d * kA) if exact else np.broadcast_to(kA, d.shape)
        return pack(hess_delta_planar(cs.p[:, :2], cs.N[:, :2], kAbar, kB))
    # a curvature with a normal part: eq. (9) as written
    pt = plan.point
    d_pt = d if plan.flat is None else d[..., pt]
    N = cs.N[pt]
    L_Abar = finger_curvature_under_load(cs.L_A[pt], N, d_pt, exact=exact)
    H_pt = hess_delta(cs.p[pt], N, L_Abar, cs.L_B[pt])
    if plan.flat is None:
        return pack(H_pt)
    H = np.array(np.broadcast_to(plan.flat, d.shape + plan.flat.shape[-2:]))
    H[..., pt, :, :] = H_pt
    return pack(H)


def contact_stiffness(
    cs: ContactSet, delta: np.ndarray, plan: HessianPlan | None = None
) -> np.ndarray:
    """dF/d(approach) : (..., k) float [N/m] at contact overlaps ``delta`` [m]: the contact
    law's f'_i in series with the support and clamp springs (``1 / (1/f' + s)``); zero for
    force-controlled clamps, whose force does not change (docs/equations.md, "Clamped
    state and loads").  ``plan`` (:func:`hessian_plan`) skips the terms the contact set
    does not have."""
    df = cs.law.df(delta)
    if plan is not None and not (plan.springs or plan.controlled):
        return df
    with np.errstate(divide="ignore"):  # f' = 0 (a Hertz contact at zero force): 0
        series = np.where(cs.compliance > 0, 1.0 / (1.0 / df + cs.compliance), df)
    return np.where(cs.controlled, 0.0, series)


def evaluate(
    kern: Kernel, forces: np.ndarray, *, vectors: bool = False, grad: np.ndarray | None = None
) -> State:
    """The kernel at contact forces ``forces`` (B, k) [N], every F_i >= 0.

    Scaling (Section V-A) uses ``kern.k_c`` or, when None, the mean stiffness of the
    elastic contacts that carry force; classes follow
    :mod:`fixstiff.mechanics.stability`.  ``vectors`` also returns the eigenvectors of K~
    and K~1 (for describing modes).  ``grad`` (B, k, n) replaces the reference pose's
    overlap gradients (a displaced part: the clamped state, a loaded state).
    """
    F = np.asarray(forces, dtype=float)
    F = F[None] if F.ndim == 1 else F
    cs, plan = kern.cs, kern.plan
    delta = cs.law.finv(F)
    df = contact_stiffness(cs, delta, plan)
    hess = _packed_hessians(cs, delta, kern.exact, plan)  # (B, k, P)
    if grad is None:
        G, GG = kern.grad, kern.grad_outer
    else:
        G = np.asarray(grad, dtype=float)
        GG = outer_packed(G)
    # eq. (7) with every matrix packed, K, K1 and K2 side by side: K1 and K2 one product
    # each over the contacts
    B = F.shape[0]
    packed = np.empty((B, 3, hess.shape[-1]))
    _contact_sum(df, GG, out=packed[:, 1:2])
    if plan.tilting:
        packed[:, 1] += pack(tilt_stiffness(kern, F, df))
    _contact_sum(F, hess, out=packed[:, 2:3])
    np.add(packed[:, 1], packed[:, 2], out=packed[:, 0])
    packed[:, 0] += kern.K_g_packed
    if kern.k_c:
        k_c = np.full(B, float(kern.k_c))
    else:
        k_c = _mean_stiffness(cs, F, df, plan.controlled)
    full = kern.full_index
    mats = packed[..., full]  # (B, 3, n, n): K, K1, K2
    s = kern.length / np.sqrt(k_c)[:, None]
    # k_c or l_c far out of range overflows here, a K out of range is not finite, LAPACK
    # returns NaN for either: _classify names them
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        ss = s[:, :, None] * s[:, None, :]
        scaled = mats * ss[:, None]
        lam, vec, lam1, vec1, zero, cls = _classify(packed[:, 0], scaled, kern.tol, vectors)
    return State(
        F,
        delta,
        df,
        hess[..., full],
        mats[:, 1],
        mats[:, 2],
        mats[:, 0],
        k_c,
        s,
        scaled[:, 0],
        scaled[:, 1],
        scaled[:, 2],
        lam,
        lam1,
        vec,
        vec1,
        zero,
        cls,
        G,
    )


def _classify(
    K: np.ndarray, scaled: np.ndarray, tol: Tolerances, vectors: bool
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """:func:`classify_stacked` of K~ and K~1 (``scaled[:, :2]``); a K (packed) that is
    not finite is named first, as the cause of what LAPACK then makes of it."""
    try:
        return classify_stacked(scaled[:, :2], tol, vectors=vectors)
    except ContactError:
        if not np.isfinite(K).all():
            raise ContactError(
                "the stiffness matrix is not finite: a mass, modulus, radius or "
                "preload is far out of range",
                field="",
                value=float(np.max(np.abs(np.nan_to_num(K, nan=np.inf)))),
            ) from None
        raise


def _contact_sum(
    weights: np.ndarray, packed: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """(B, 1, P) -- ``sum_i weights_i packed_i`` over the contacts: weights (B, k), packed
    matrices (k, P) or (B, k, P); the summands of eq. (7).  ``out`` (B, 1, P): where to
    write it."""
    return np.matmul(weights[:, None, :], packed, out=out)


def K2_undeformed(kern: Kernel, state: State) -> np.ndarray:
    """K2 with the undeformed fingertip curvature ``L_A`` in place of ``L_Abar``
    (delta_i = 0 in the curvature), (B, n, n) float -- the K~2^0 of Proposition 7.2."""
    if not kern.exact:
        return state.K2
    hess = _packed_hessians(kern.cs, state.delta, False, kern.plan)
    return _contact_sum(state.forces, hess)[:, 0][..., kern.full_index]


def displacement(kern: Kernel, twists: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest point displacement over the kernel's points for twists (B, n) [m, rad]:
    ``(d (B,) [m], index (B,) int)`` (:func:`fixstiff.mechanics.deflection.max_displacement`)."""
    if kern.features is None:
        raise ValueError("the kernel was built without deflection points")
    return max_displacement(full_twist(np.atleast_2d(twists), kern.planar), kern.features)


def tilt_stiffness(kern: Kernel, forces: np.ndarray, df: np.ndarray | None = None) -> np.ndarray:
    """(B, n, n) [N·m/rad] -- the tilting springs ``sum k_t t t^T`` of the pads (about
    their tangent axes, docs/equations.md "Flat pads", a rectangle's two different,
    "Rectangular pads") and line contacts (about the axis
    across the line, ``k_t = L^2 / 12 f'``, "Line contacts") that carry force; zero
    without them.  ``df`` (B, k): the contact stiffnesses at ``forces`` when known."""
    cs = kern.cs
    F = np.atleast_2d(forces)
    k_t = np.broadcast_to(cs.tilt, F.shape + (2,))
    if np.any(cs.lines):  # a line's spring follows its contact stiffness (its first row)
        if df is None:
            df = contact_stiffness(cs, cs.law.finv(F), kern.plan)
        line = cs.tilt_lever * df
        k_t = k_t + np.stack([line, np.zeros_like(line)], axis=-1)
    active = np.where((F > 0)[..., None], k_t, 0.0)  # (B, k, 2)
    B, k = F.shape
    rows = kern.tilt_rows.reshape(2 * k, -1)
    return assemble_K1(active.reshape(B, 2 * k), rows)


def tangential_stiffness(kern: Kernel, forces: np.ndarray) -> np.ndarray:
    """(B, k) [N/m] -- no-slip tangential stiffness of each frictional contact that
    carries force (Mindlin; Johnson, *Contact Mechanics*, sec. 7.2; docs/equations.md
    "Friction"): ``8 G* sqrt(a b)`` of a Hertz contact's ellipse at its force, a pad's
    ``8 G* a_p`` or the given ``stiffness_t``; 0 for frictionless contacts and contacts
    without force (a contact that is not pressed carries no friction)."""
    cs = kern.cs
    F = np.atleast_2d(np.asarray(forces, float))
    k_t = np.broadcast_to(np.nan_to_num(cs.tangential_fixed), F.shape).copy()
    hertz = np.flatnonzero(cs.frictional & np.isnan(cs.tangential_fixed))
    delta = np.maximum(cs.law.finv(F), 0.0) if len(hertz) else F
    for i in hertz:
        hz = None if cs.hertz is None else cs.hertz[i]
        assert hz is not None  # friction_laws: Hertz point contacts only
        ab = hz.semi_axes(delta[:, i])
        k_t[:, i] = 8.0 * cs.shear_modulus[i] * np.sqrt(ab[:, 0] * ab[:, 1])
    return np.where((F > 0) & cs.frictional, k_t, 0.0)


def friction_stiffness(kern: Kernel, forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The frictional stiffness ``K_t = sum_i k_t,i W_t,i W_t,i^T`` (B, n, n) [N/m, N,
    N·m/rad] over the tangential unit wrenches ``kern.tangent_rows``, and the k_t,i (B, k)
    [N/m] of :func:`tangential_stiffness` (docs/equations.md "Friction": symmetric, no
    curvature terms, zero without friction)."""
    k_t = tangential_stiffness(kern, forces)
    B, k = k_t.shape
    rows = kern.tangent_rows.reshape(2 * k, -1)
    return assemble_K1(np.repeat(k_t, 2, axis=1), rows), k_t


def friction_holds(state: State, K_t: np.ndarray) -> np.ndarray:
    """(B,) bool -- ``K + K_t`` positive definite: the smallest eigenvalue of its scaled
    form (Section V-A, the state's S) above the state's zero threshold."""
    s = state.s
    K_f = (state.K + K_t) * s[:, :, None] * s[:, None, :]
    return np.linalg.eigvalsh(K_f)[:, 0] > state.zero


@dataclass(frozen=True)
class FrictionResponse:
    """Linear frictional response of B states to L wrenches (docs/equations.md "Friction").

    Attributes
    ----------
    twist : (B, L, n) float [m, rad]
        ``(K + K_t)^-1 w``.
    max_point_deflection : (B, L) float [m]
    max_point : (B, L) int
        Index into ``Kernel.points``.
    tangential_forces : (B, L, k, 2) float [N]
        ``f_t = k_t W_t^T dq``: the tangential force the part puts on each contact along
        its tangents (zero for frictionless contacts).
    normal_forces : (B, L, k) float [N]
        ``F_n + f'_n g . dq``.
    slip_margin : (B, L, k) float
        ``1 - |f_t| / (mu f_n)`` of the frictional contacts that carry force (< 0: the
        contact slips; -inf: it loses its normal force); NaN for the others.
    slip_factor : (B, L) float
        Smallest load multiple s > 0 at which a contact slips,
        ``|s f_t| = mu (F_n + s dF_n)``; inf when none does.
    first_slip : (B, L) int
        The contact that slips first (-1: none).
    """

    twist: np.ndarray
    max_point_deflection: np.ndarray
    max_point: np.ndarray
    tangential_forces: np.ndarray
    normal_forces: np.ndarray
    slip_margin: np.ndarray
    slip_factor: np.ndarray
    first_slip: np.ndarray


def respond_friction(
    kern: Kernel,
    state: State,
    K_t: np.ndarray,
    k_t: np.ndarray,
    wrenches: np.ndarray,
    select: np.ndarray | None = None,
) -> FrictionResponse:
    """Linear frictional response of ``state`` (frictional stiffness ``K_t``, (B, n, n),
    and ``k_t``, (B, k), from :func:`friction_stiffness`) to ``wrenches`` (L, n) [N, N·m],
    from the base state and without slip.

    ``select`` : (B,) bool picks the batch entries to solve (default: all); for each
    ``K + K_t`` must be positive definite (:func:`friction_holds`).  The result has one
    row per selected entry.
    """
    if kern.features is None:
        raise ValueError("the kernel was built without deflection points")
    cs = kern.cs
    W = np.atleast_2d(np.asarray(wrenches, float))
    K, F, df, G = state.K + K_t, state.forces, state.df, state.grad
    if select is not None:
        K, F, df, k_t = K[select], F[select], df[select], k_t[select]
        G = G[select] if G.ndim == 3 else G
    B, L = K.shape[0], W.shape[0]
    twist = np.swapaxes(np.linalg.solve(K, np.broadcast_to(W.T, (B,) + W.T.shape)), -1, -2)
    flat = full_twist(np.swapaxes(twist, 0, 1).reshape(L * B, -1), kern.planar)
    dmax, imax = max_displacement(flat, kern.features)
    path = "bkn,bln->blk" if G.ndim == 3 else "kn,bln->blk"
    dF = df[:, None, :] * np.einsum(path, G, twist)  # (B, L, k)
    F_n = F[:, None, :]
    f_t = k_t[:, None, :, None] * np.einsum("kjn,bln->blkj", kern.tangent_rows, twist)
    ft = np.linalg.norm(f_t, axis=-1)
    mu = cs.friction
    active = np.broadcast_to(k_t[:, None, :] > 0, ft.shape)
    f_n = F_n + dF
    with np.errstate(divide="ignore", invalid="ignore"):
        margin = np.where(f_n > 0, 1.0 - ft / (mu * f_n), -np.inf)
        # |s f_t| = mu (F_n + s dF_n) for s > 0: s = mu F_n / (|f_t| - mu dF_n)
        denom = ft - mu * dF
        s = np.where(denom > 0, mu * F_n / denom, np.inf)
    margin = np.where(active, margin, np.nan)
    s = np.where(active, s, np.inf)
    factor = np.min(s, axis=-1) if cs.k else np.full((B, L), np.inf)
    first = np.where(np.isfinite(factor), np.argmin(s, axis=-1), -1)
    return FrictionResponse(
        twist, dmax.reshape(L, B).T, imax.reshape(L, B).T, f_t, f_n, margin, factor, first
    )


@dataclass(frozen=True)
class SlipPath:
    """The part under a growing load once contacts start to slip (docs/equations.md
    "Friction", sliding).

    Attributes
    ----------
    holds : bool
        An equilibrium exists up to the full load: the sticking contacts and the sliding
        ones (carrying ``mu f_n`` along their slip direction) still hold the part.
    reached : float
        The load factor the path reached (1 when it holds; where the part starts to slide
        away otherwise).
    slipped : tuple of int
        Contacts that slip, in the order they do.
    twist : (n,) float [m, rad]
        Displacement at ``reached`` from the base state.
    max_point_deflection : float [m]
    asymmetry : float
        ``||A - A^T|| / ||A + A^T||`` of the last stretch's stiffness (scaled, Section V-A):
        how far sliding takes it from symmetric (0 while every contact sticks); its
        symmetric part decides whether the fixture holds.
    """

    holds: bool
    reached: float
    slipped: tuple[int, ...]
    twist: np.ndarray
    max_point_deflection: float
    asymmetry: float = 0.0


def slip_path(
    kern: Kernel, state: State, K_t: np.ndarray, k_t: np.ndarray, wrench: np.ndarray
) -> SlipPath:
    """Follow the load ``s w`` (s from 0 to 1) of entry 0 of ``state`` past slip.

    Piecewise linear (first order, monotonic loading): on each stretch the sticking
    contacts keep their tangential springs and a sliding contact i carries
    ``mu_i f_n,i(q) e_i`` along its slip direction e_i, so ``A q = s w - b`` with
    ``A = K + sum_stick k_t R^T R + sum_slide mu f'_n R^T e g^T`` (non-symmetric) and
    ``b = sum_slide mu F_n R^T e``; the next contact slips where
    ``|f_t(s)| = mu f_n(s)`` (a quadratic in s).  The part slides away where the
    symmetric part of A stops being positive definite or a normal force reaches zero.
    """
    cs = kern.cs
    mu = cs.friction
    K = state.K[0]
    G = state.grad[0] if state.grad.ndim == 3 else state.grad
    F, df, kt = state.forces[0], state.df[0], k_t[0]
    R = kern.tangent_rows  # (k, 2, n)
    w = np.asarray(wrench, float)
    stick = kt > 0
    slide = np.zeros(cs.k, bool)
    e = np.zeros((cs.k, 2))
    s0, order = 0.0, list[int]()
    scale = state.s[0]
    q = np.zeros(len(w))
    while True:
        A = K + np.einsum("k,kjn,kjm->nm", np.where(stick, kt, 0.0), R, R)
        b = np.zeros(len(w))
        for i in np.flatnonzero(slide):
            Re = e[i] @ R[i]  # (n,) the slip direction's row
            A = A + mu[i] * df[i] * np.outer(Re, G[i])
            b = b + mu[i] * F[i] * Re
        As = A * scale[:, None] * scale[None, :]
        asym = float(np.linalg.norm(As - As.T) / np.linalg.norm(As + As.T))
        if np.linalg.eigvalsh(0.5 * (As + As.T))[0] <= state.zero[0]:
            return _slip_end(kern, False, s0, order, q, asym)
        q0 = np.linalg.solve(A, -b)  # q(s) = q0 + s q1 on this stretch
        q1 = np.linalg.solve(A, w)
        fn0, fn1 = F + df * (G @ q0), df * (G @ q1)
        nxt, who = 1.0, []
        with np.errstate(divide="ignore", invalid="ignore"):
            lift = np.where(fn1 < 0, -fn0 / fn1, np.inf)
        if np.any(lift[stick | slide] <= 1.0):
            s_lift = float(np.min(lift[stick | slide]))
            if s_lift > s0:
                nxt = min(nxt, s_lift)
        for i in np.flatnonzero(stick):
            a0, a1 = kt[i] * (R[i] @ q0), kt[i] * (R[i] @ q1)  # f_t = a0 + s a1
            # |a0 + s a1|^2 = mu^2 (fn0 + s fn1)^2: a quadratic c2 s^2 + c1 s + c0 = 0
            c2 = a1 @ a1 - (mu[i] * fn1[i]) ** 2
            c1 = 2 * (a0 @ a1) - 2 * mu[i] ** 2 * fn0[i] * fn1[i]
            c0 = a0 @ a0 - (mu[i] * fn0[i]) ** 2
            real = _real_roots(c2, c1, c0)
            ahead = [r for r in real if r > s0 * (1 + 1e-12) + 1e-15]
            if ahead and min(ahead) < nxt * (1 - 1e-9):
                nxt, who = min(ahead), [i]
            elif ahead and abs(min(ahead) - nxt) <= 1e-9 * nxt:
                who.append(i)  # slips together with the one found (a symmetric layout)
        q = q0 + nxt * q1
        if not who:
            if nxt < 1.0:  # a normal force reaches zero: the part leaves that contact
                return _slip_end(kern, False, nxt, order, q, asym)
            return _slip_end(kern, True, 1.0, order, q, asym)
        for i in who:
            f = kt[i] * (R[i] @ q)
            e[i] = f / max(float(np.linalg.norm(f)), 1e-300)
            stick[i], slide[i] = False, True
            order.append(int(i))
        s0 = nxt


def _real_roots(c2: float, c1: float, c0: float) -> list[float]:
    """Real roots of ``c2 s^2 + c1 s + c0``."""
    if c2 == 0.0:
        return [] if c1 == 0.0 else [-c0 / c1]
    disc = c1 * c1 - 4.0 * c2 * c0
    if disc < 0.0:
        return []
    r = np.sqrt(disc)
    return [(-c1 - r) / (2.0 * c2), (-c1 + r) / (2.0 * c2)]


def _slip_end(
    kern: Kernel, holds: bool, s: float, order: list[int], q: np.ndarray, asym: float
) -> SlipPath:
    d, _ = displacement(kern, q[None])
    return SlipPath(holds, float(s), tuple(order), q, float(d[0]), asym)


def _mean_stiffness(
    cs: ContactSet, F: np.ndarray, df: np.ndarray, controlled: bool = True
) -> np.ndarray:
    """(B,) [N/m] -- the default k_c: mean stiffness of the elastic contacts carrying force
    (every contact of a paper grasp; a clamp's constant force has no stiffness).
    ``controlled``: whether any contact is force-controlled (False skips the mask)."""
    carry = ((F > 0) & ~cs.controlled) if controlled else (F > 0)
    n = np.maximum(np.add.reduce(carry, axis=-1), 1)
    return np.add.reduce(np.where(carry, df, 0.0), axis=-1) / n


def static_model(
    kern: Kernel, reference_forces: np.ndarray, hess: np.ndarray | None = None
) -> statics.ContactModel:
    """The contacts as functions of the part's displacement (:mod:`fixstiff.mechanics.statics`)
    about the reference pose where they carry ``reference_forces`` (k,) [N].

    A locator has the approach of its reference force (0 for one touching at zero force,
    the preload overlap of a paper grasp); a spring clamp the preset that gives its force
    at the nominal pose; a force-controlled clamp keeps its force.  The overlap Hessians
    are those of eqs. (9)-(11) at the reference overlaps: ``hess`` when the caller has
    them already (:attr:`State.hess` of a state at the same forces), else computed here.
    """
    cs = kern.cs
    clamp = np.array([r == Role.CLAMP for r in cs.roles], bool)
    F0 = np.where(clamp, cs.clamp_force, np.asarray(reference_forces, float))
    delta = cs.law.finv(F0)
    return statics.ContactModel(
        g=kern.grad,
        H=hessians(cs, delta, exact=kern.exact, plan=kern.plan) if hess is None else hess,
        delta0=np.where(cs.controlled, delta, delta + cs.compliance * F0),
        c=cs.law.c,
        p=cs.law.p,
        compliance=cs.compliance,
        controlled=cs.controlled,
        clamp_force=cs.clamp_force,
        D2U=kern.K_g,
        scale=kern.length,
        tilt=cs.tilt,
        tilt_rows=kern.tilt_rows,
        tilt_lever=cs.tilt_lever,
    )


@dataclass(frozen=True)
class Response:
    """Linear response of B stiffness matrices to L wrenches (Section VI).

    Attributes
    ----------
    twist : (B, L, n) float [m, rad]
        ``K^-1 w``.
    max_point_deflection : (B, L) float [m]
        Largest ``|v + omega x (x - origin)|`` over the kernel's points.
    max_point : (B, L) int
        Index of that point in ``Kernel.points``.
    contact_forces : (B, L, k) float [N]
        First-order contact forces under the load, ``F_i + f'_i grad delta_i . twist``.
    """

    twist: np.ndarray
    max_point_deflection: np.ndarray
    max_point: np.ndarray
    contact_forces: np.ndarray


def respond(
    kern: Kernel, state: State, wrenches: np.ndarray, select: np.ndarray | None = None
) -> Response:
    """Twists, maximal point deflections and contact forces of ``state`` under
    ``wrenches`` (L, n) [N, N·m], or (B, L, n): each selected entry's own.

    ``select`` : (B,) bool picks the batch entries to solve (default: all); each must be
    stable (K positive definite).  The result has one row per selected entry.
    """
    if kern.features is None:
        raise ValueError("the kernel was built without deflection points")
    K, F, df, G = state.K, state.forces, state.df, state.grad
    if select is not None:
        K, F, df = K[select], F[select], df[select]
        G = G[select] if G.ndim == 3 else G
    W = np.atleast_2d(np.asarray(wrenches, float))
    B, L = K.shape[0], W.shape[-2]
    rhs = np.swapaxes(W, -1, -2) if W.ndim == 3 else np.broadcast_to(W.T, (B,) + W.T.shape)
    twist = np.swapaxes(np.linalg.solve(K, rhs), -1, -2)  # (B, L, n)
    # load-major order: neighbouring twists are then close, which the pruned maximum needs
    flat = full_twist(np.swapaxes(twist, 0, 1).reshape(L * B, -1), kern.planar)
    dmax, imax = max_displacement(flat, kern.features)
    dmax, imax = dmax.reshape(L, B).T, imax.reshape(L, B).T
    path = "bkn,bln->blk" if G.ndim == 3 else "kn,bln->blk"
    loaded = F[:, None, :] + df[:, None, :] * np.einsum(path, G, twist)
    return Response(twist, dmax, imax, loaded)


__all__ = [
    "K2_undeformed",
    "SlipPath",
    "slip_path",
    "contact_stiffness",
    "displacement",
    "friction_holds",
    "friction_stiffness",
    "respond_friction",
    "tangent_rows",
    "tangential_stiffness",
    "FrictionResponse",
    "static_model",
    "Kernel",
    "Response",
    "State",
    "build",
    "evaluate",
    "hessians",
    "hessian_plan",
    "HessianPlan",
    "respond",
]
