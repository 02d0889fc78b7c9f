"""Preload distribution: Lemma 4.2, Example 2 and gravity (Section IV-D).

The contact forces of an essential equilibrium grasp are fixed up to a common scale by the
unit contact wrenches: the normalised forces gamma_i are the barycentric coordinates of
the zero wrench, i.e. the positive null vector of the unit-wrench matrix W scaled to sum
1.  The total preload f_T fixes the scale.  Gravity adds the part's weight as a further
"finger" whose force is known.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fixstiff.errors import EquilibriumError
from fixstiff.linalg import cross, length_scaling, svd
from fixstiff.tolerances import DEFAULT, Tolerances


@dataclass(frozen=True)
class Preload:
    """Contact forces of an equilibrium grasp.

    Attributes
    ----------
    forces : (k,) float [N]
        F_i, all > 0.
    gamma : (k,) float
        Normalised forces ``F_i / f_T`` (Section V-A).
    total : float [N]
        f_T, the sum of the contact forces (gravity not included).
    source : str
        ``geometry`` (Lemma 4.2), ``gravity`` (weight fixes the forces) or ``measured``.
    residual : float
        Relative residual wrench ``||W F + w_g|| / f_T`` (torques over l_c).
    nullity : int
        Dimension of the null space of the scaled unit-wrench matrix.
    """

    forces: np.ndarray
    gamma: np.ndarray
    total: float
    source: str
    residual: float
    nullity: int


def unit_wrenches(p: np.ndarray, N: np.ndarray, dof: np.ndarray) -> np.ndarray:
    """W : (n, k) float [1, m] -- generating wrenches ``(N_i, p_i x N_i)`` as columns,
    restricted to the analysed DOF (Lemma 4.2)."""
    return np.hstack([N, cross(p, N)])[:, dof].T


def _null_space(Ws: np.ndarray, tol: Tolerances) -> np.ndarray:
    u, s, vt = svd(Ws)
    smax = s[0] if s.size else 1.0
    rank = int(np.sum(s > tol.rank * smax))
    return vt[rank:].T


def _positive_equilibrium_exists(Ws: np.ndarray, rhs: np.ndarray) -> bool:
    """Is there F > 0 with ``Ws F = rhs``? (LP: maximise t with F >= t, sum F = 1.)"""
    from scipy.optimize import linprog

    n, k = Ws.shape
    # variables (F, t); minimise -t
    c = np.r_[np.zeros(k), -1.0]
    A_ub = np.hstack([-np.eye(k), np.ones((k, 1))])
    A_eq = np.hstack([Ws, np.zeros((n, 1))])
    b_eq = rhs
    if not np.any(rhs):
        A_eq = np.vstack([A_eq, np.r_[np.ones(k), 0.0]])
        b_eq = np.r_[rhs, 1.0]
    res = linprog(
        c,
        A_ub=A_ub,
        b_ub=np.zeros(k),
        A_eq=A_eq,
        b_eq=b_eq,
        bounds=[(None, None)] * (k + 1),
        method="highs",
    )
    return bool(res.status == 0 and -res.fun > 0) or res.status == 3


def _share(x: float, unit: str, tol: Tolerances) -> str:
    """A normalised force in words; round-off (``|x| <= force_positive``) is no force, not
    ``-1.1e-16``."""
    return "no force" if abs(x) <= tol.force_positive else f"{x:+.3g}{unit}"


def _escape(Ws: np.ndarray, scale: np.ndarray, names: list[str]) -> str:
    """The motion no fixel resists, in words, when no positive equilibrium exists.

    By Stiemke's alternative there is then a twist t with ``W^T t >= 0``, not all zero: the
    part moves along the pushing direction of some fixels, leaving them, and no other fixel
    is pressed.  Tried, in order of how well they read: a translation along the sum of the
    pushes, that twist, then a linear program on the scaled (unit-free) wrenches over
    translations and over all twists.  "" when none is found.
    """
    from scipy.optimize import linprog

    from fixstiff.mechanics.deflection import describe_motion

    n, k = Ws.shape
    rot = n - (1 if n == 3 else 3)  # index of the first rotational DOF
    push = Ws.sum(axis=1)
    candidates = [np.r_[push[:rot], np.zeros(n - rot)], push]
    for free in (rot, n):
        bounds = [(-1.0, 1.0)] * free + [(0.0, 0.0)] * (n - free)
        res = linprog(-push, A_ub=-Ws.T, b_ub=np.zeros(k), bounds=bounds, method="highs")
        if res.status == 0:
            candidates.append(res.x)
    for t in candidates:
        leave = Ws.T @ t
        if leave.min() >= -1e-12 * k and leave.max() > 1e-9:
            left = [names[i] for i in range(k) if leave[i] > 1e-9 * leave.max()]
            motion = describe_motion(t * scale, n == 3, np.zeros(3), 1.0 / scale[-1])
            return f"nothing opposes a {motion} of the part (it leaves {', '.join(left)})"
    return ""


def _coincident(Ws: np.ndarray, names: list[str], tol: Tolerances) -> EquilibriumError | None:
    """Two fixels with the same contact wrench (one placed on the other, or on its line of
    action, same direction): their split of the force is not fixed by anything."""
    # numpy.linalg.norm's sums without its wrapper: sqrt(add.reduce(x * x)) over the axis
    size = max(float(np.sqrt(np.add.reduce(Ws * Ws, axis=0)).max()), 1e-300)
    # all pairs at once: k^2 n numbers (a fixture has tens of fixels); scipy's k-d tree
    # would cost a quarter second of import on every analysis for this one check
    d = Ws.T[:, None, :] - Ws.T[None, :, :]
    gap = np.sqrt(np.add.reduce(d * d, axis=-1))
    j_all, i_all = np.nonzero(gap <= tol.rank * size)
    below = j_all > i_all  # the strict lower triangle (np.tril(..., k=-1)), in its order
    j_all, i_all = j_all[below], i_all[below]
    if len(j_all) == 0:
        return None
    j, i = min(zip(j_all.tolist(), i_all.tolist()))  # the first fixel that repeats one
    return EquilibriumError(
        f"no equilibrium fixes the forces: {names[j]} coincides with {names[i]} (same "
        "contact point or line of action, same normal), so the geometry cannot tell how "
        "they share the force",
        field=f"fixels[{j}]",
        value=names[j],
        expected="fixels with distinct contact wrenches",
        hint=f"remove {names[j]} or move it off {names[i]}",
    )


def _pulling(
    v: np.ndarray, names: list[str], Ws: np.ndarray, scale: np.ndarray, tol: Tolerances
) -> EquilibriumError:
    """The only force pattern that balances the part needs some fixels to pull."""
    bad = [i for i in range(v.size) if v[i] <= tol.force_positive]
    listed = ", ".join(f"{names[i]} ({_share(v[i], '', tol)})" for i in bad)
    escape = _escape(Ws, scale, names)
    return EquilibriumError(
        "no equilibrium with all contact forces positive: the only force pattern that "
        f"balances the part needs {listed} to pull or carry nothing (relative to the "
        "largest push, +1)" + (f"; {escape}" if escape else ""),
        field="fixels",
        value=v,
        expected="contact wrenches that positively span the origin",
        hint="move or add fixels so that their normals oppose each other",
    )


def _weight_exceeds_preload(
    particular: np.ndarray, v: np.ndarray, total: float, names: list[str], tol: Tolerances
) -> EquilibriumError | None:
    """With gravity, forces ``particular + s v``: when the preload pattern v pushes at every
    fixel, a larger f_T always makes the forces positive -- the weight, not the layout, is
    to blame.  Returns None when v itself needs a fixel to pull."""
    v = v / v[np.argmax(np.abs(v))]
    if v.min() <= tol.force_positive:
        return None
    s_min = float(np.max(-particular / v))  # forces particular + s v > 0 for s > s_min
    needed = float(particular.sum() + s_min * v.sum())
    forces = particular + (total - particular.sum()) / v.sum() * v
    bad = [names[i] for i in range(v.size) if forces[i] <= tol.force_positive * total]
    return EquilibriumError(
        f"the part's weight exceeds what the preload holds: with f_T = {total:.4g} N, "
        f"{', '.join(bad)} would have to pull to carry it",
        field="part.mass",
        value=total,
        expected=f"a preload f_T above {needed:.4g} N for this weight",
        hint="raise the preload, or check part.mass and gravity",
    )


def _check_positive(forces: np.ndarray, total: float, names: list[str], tol: Tolerances) -> None:
    bad = [i for i, f in enumerate(forces) if f <= tol.force_positive * total]
    if bad:
        listed = ", ".join(f"{names[i]} ({_share(forces[i] / total, ' f_T', tol)})" for i in bad)
        raise EquilibriumError(
            f"no equilibrium with all contact forces positive: {listed} would have to pull "
            "on the part",
            field="fixels",
            value=forces,
            expected="contact wrenches that positively span the origin",
            hint="move or add fixels so that their normals oppose each other",
        )


def distribute(
    W: np.ndarray,
    l_c: float,
    names: list[str],
    *,
    total: float | None = None,
    gravity: np.ndarray | None = None,
    tol: Tolerances = DEFAULT,
) -> Preload:
    """Contact forces from geometry and the total preload (Lemma 4.2, Section IV-D).

    Parameters
    ----------
    W : (n, k) float [1, m]
        Unit contact wrenches (:func:`unit_wrenches`); n = 3 for a planar fixture
        (Fx, Fy, Tz), 6 in 3-D.
    l_c : float [m]
        Characteristic length; torque rows are divided by it so the rank test is
        unit-free.
    names : list of str
        Fixel names, for messages.
    total : float [N], optional
        f_T, the sum of the contact forces.  Needed unless gravity fixes the forces.
    gravity : (n,) float [N, N·m], optional
        Wrench of the part's weight about the origin (restricted to the analysed DOF).

    Raises
    ------
    EquilibriumError
        No equilibrium with positive forces; forces not fixed by geometry (non-essential
        grasp); or no preload given where one is needed.
    """
    n, k = W.shape
    scale = length_scaling(n == 3, l_c)
    Ws = W * scale[:, None]
    null = _null_space(Ws, tol)
    nullity = null.shape[1]
    rhs = np.zeros(n) if gravity is None else -np.asarray(gravity, dtype=float) * scale
    if nullity > 0:  # every coincident pair ends in one of the errors below: name it first
        same = _coincident(Ws, names, tol)
        if same is not None:
            raise same

    if gravity is None or not np.any(gravity):
        if nullity == 0:
            escape = _escape(Ws, scale, names)
            raise EquilibriumError(
                f"no equilibrium: the {k} contact wrenches are linearly independent, so only "
                "zero forces balance" + (f"; {escape}" if escape else ""),
                field="fixels",
                value=k,
                expected="contacts whose wrenches positively span the origin",
                hint="add fixels whose normals oppose the existing ones",
            )
        if nullity > 1:
            raise _non_essential(Ws, rhs, nullity, scale, names)
        v = null[:, 0]
        v = v / v[np.argmax(np.abs(v))]  # largest component +1: signs are meaningful
        if v.min() <= tol.force_positive:
            raise _pulling(v, names, Ws, scale, tol)
        if total is None:
            raise EquilibriumError(
                "no total preload given",
                field="preload",
                expected="preload: f_T in N, or preload: {forces: [...]}",
            )
        gamma = v / v.sum()
        forces = total * gamma
        return Preload(forces, gamma, float(total), "geometry", 0.0, nullity)

    # with gravity: W F = -w_g, plus sum F = f_T where the null space leaves freedom
    particular, *_ = np.linalg.lstsq(Ws, rhs, rcond=None)
    residual = np.linalg.norm(Ws @ particular - rhs) / max(np.linalg.norm(rhs), 1e-300)
    if residual > 1e-8:
        raise EquilibriumError(
            "no equilibrium: the contacts cannot balance the part's weight (its wrench is not "
            "in the span of the contact wrenches)",
            field="part.mass",
            value=gravity,
            hint="add fixels that can push against gravity",
        )
    if nullity == 0:
        forces = particular
        source = "gravity"
    elif nullity == 1:
        if total is None:
            raise EquilibriumError(
                "no total preload given: the weight alone does not fix the contact forces",
                field="preload",
                expected="preload: f_T in N",
            )
        v = null[:, 0]
        if abs(v.sum()) < tol.rank:
            raise EquilibriumError(
                "the total preload does not fix the forces: the free force pattern sums to zero",
                field="preload",
                hint="give measured forces: preload: {forces: [...]}",
            )
        s = (total - particular.sum()) / v.sum()
        forces = particular + s * v
        source = "geometry"
        if np.any(forces <= tol.force_positive * max(float(forces.sum()), 1e-300)):
            heavy = _weight_exceeds_preload(particular, v, total, names, tol)
            if heavy is not None:
                raise heavy
    else:
        raise _non_essential(Ws, rhs, nullity, scale, names)
    f_T = float(forces.sum())
    _check_positive(forces, max(f_T, 1e-300), names, tol)
    return Preload(forces, forces / f_T, f_T, source, 0.0, nullity)


def distribute_many(
    W: np.ndarray,
    l_c: float | np.ndarray,
    total: np.ndarray,
    pivot: int,
    tol: Tolerances = DEFAULT,
) -> tuple[np.ndarray, np.ndarray]:
    """Lemma 4.2 for B variants of an essential grasp of k = n + 1 contacts without
    gravity: the positive null vector of each unit-wrench matrix, scaled to ``total``.

    The null vector is ``v = (x, 1)`` with ``x`` solving ``A x = -W[:, pivot]`` over the
    other n columns A (``pivot``: a contact with a large force in the nominal grasp, so
    that A is well conditioned near it), normalised as :func:`distribute` does (largest
    component +1, then ``gamma = v / sum v``).  A variant is refused (``ok`` False, to be
    taken through :func:`distribute` and its named errors) unless its scaled wrench matrix
    is comfortably of full rank (smallest singular value above ``sqrt(tol.rank)`` of the
    largest) and every normalised component is above ``tol.force_positive``.

    Parameters
    ----------
    W : (B, n, k) float [1, m]
        :func:`unit_wrenches` of each variant.
    l_c : float [m] or (B,) float
    total : (B,) float [N]
        f_T of each variant.
    pivot : int

    Returns
    -------
    forces : (B, k) float [N]
    ok : (B,) bool
    """
    B, n, k = W.shape
    Ws = W * length_scaling(n == 3, l_c)[..., :, None]
    others = np.delete(np.arange(k), pivot)
    s2 = np.linalg.eigvalsh(Ws @ np.swapaxes(Ws, -1, -2))  # squared singular values
    full = (k == n + 1) & (s2[:, 0] > tol.rank * s2[:, -1])
    A = Ws[:, :, others]
    A[~full] = np.eye(n)  # refused anyway; keeps the batched solve regular
    x = np.linalg.solve(A, -Ws[:, :, pivot][..., None])[..., 0]
    v = np.empty((B, k))
    v[:, others] = x
    v[:, pivot] = 1.0
    v = v / np.take_along_axis(v, np.argmax(np.abs(v), axis=1)[:, None], axis=1)
    ok = full & (v.min(axis=1) > tol.force_positive)
    gamma = v / v.sum(axis=1, keepdims=True)
    return np.asarray(total, float)[:, None] * gamma, ok


def _non_essential(
    Ws: np.ndarray, rhs: np.ndarray, nullity: int, scale: np.ndarray, names: list[str]
) -> EquilibriumError:
    if _positive_equilibrium_exists(Ws, rhs):
        return EquilibriumError(
            f"the grasp is not essential: the contact forces are not fixed by the geometry "
            f"({nullity} independent force patterns balance the part)",
            field="preload",
            value=nullity,
            expected="an essential grasp (at most 4 fixels in 2-D, 7 in 3-D, generically)",
            hint="give measured forces, preload: {forces: [F1, F2, ...]} in fixel order",
        )
    escape = _escape(Ws, scale, names) if not np.any(rhs) else ""
    return EquilibriumError(
        "no equilibrium with all contact forces positive exists for these contacts"
        + (f"; {escape}" if escape else ""),
        field="fixels",
        expected="contact wrenches that positively span the origin",
        hint="move or add fixels so that their normals oppose each other",
    )


def measured(
    W: np.ndarray,
    l_c: float,
    forces: np.ndarray,
    names: list[str],
    *,
    gravity: np.ndarray | None = None,
    tol: Tolerances = DEFAULT,
) -> tuple[Preload, list[str]]:
    """Check measured contact forces against equilibrium (eq. 1); returns warnings too."""
    n, k = W.shape
    F = np.asarray(forces, dtype=float)
    if F.shape != (k,):
        raise EquilibriumError(
            f"{F.size} forces given for {k} fixels",
            field="preload.forces",
            value=F.size,
            expected=f"{k} forces, one per fixel in order",
        )
    if np.any(F <= 0):
        i = int(np.argmin(F))
        raise EquilibriumError(
            f"measured force of {names[i]} is {F[i]:g} N",
            field=f"preload.forces[{i}]",
            value=F[i],
            expected="> 0 N",
        )
    scale = length_scaling(n == 3, l_c)
    wrench = (W @ F + (0.0 if gravity is None else gravity)) * scale
    residual = float(np.linalg.norm(wrench) / F.sum())
    warnings = []
    if residual > tol.equilibrium_residual_error:
        raise EquilibriumError(
            f"measured forces are not in equilibrium: residual wrench is {residual:.3g} of the "
            "total force",
            field="preload.forces",
            value=F,
            expected=f"a residual below {tol.equilibrium_residual_error:g}",
        )
    if residual > tol.equilibrium_residual_warn:
        warnings.append(
            f"measured forces are off equilibrium by {residual:.2g} of the total "
            "force; K assumes equilibrium (Theorem 4.1)"
        )
    null = _null_space(W * scale[:, None], tol)
    return Preload(F, F / F.sum(), float(F.sum()), "measured", residual, null.shape[1]), warnings
