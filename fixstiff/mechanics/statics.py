"""Nonlinear statics of a held part: the small displacement q of the part under clamp
forces, gravity and loads, with unilateral elastic contacts (docs/equations.md, "Clamped
state and loads").

Each contact i is described by its overlap as a function of the part's displacement,
to second order (eqs. 8-10 at the reference pose):

    delta_i(q) = delta0_i + g_i . q + 1/2 q^T H_i q

An elastic contact (a locator, or a clamp with a spring) carries ``F_i = f_i(delta_i)``
through its contact law in series with a support compliance ``s_i`` [m/N]:
``delta_i = (F_i / c_i)^(1/p_i) + s_i F_i``, and nothing when ``delta_i <= 0`` (it has
lifted off).  A force-controlled clamp carries its force ``F_j`` whatever ``delta_j``: its
potential is ``F_j delta_j(q)``.  With the external wrench w (gravity, loads) and the
gravity Hessian D^2 U (Lemma 4.6) the potential of the part is

    V(q) = sum_elastic E_i(delta_i(q)) + sum_clamps F_j delta_j(q) + 1/2 q^T D^2U q - w . q

and the equilibrium is its minimum: ``grad V = sum F_i (g_i + H_i q) + D^2U q - w = 0``.
Its Hessian is the stiffness matrix of eq. (7) at q.  Everything is batched over a
leading axis B (loads, clamp-force levels, variants).  Pure numpy; nothing prints.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from fixstiff.errors import EquilibriumError
from fixstiff.mechanics.stiffness import K1, K2

#: Newton iterations before the solve is declared failed.
MAX_ITERATIONS = 200
#: Backtracking halvings of the line search per iteration.
MAX_HALVINGS = 60
#: Series-law inversion: Newton iterations (monotone from an upper bound; converges in
#: well under this for any stiffness ratio of real fixtures).
SERIES_ITERATIONS = 100


@dataclass(frozen=True)
class ContactModel:
    """k contacts of a part with n DOF, as functions of its displacement q.

    Attributes
    ----------
    g : (k, n) or (B, k, n) float [1, m]
        Overlap gradients at the reference pose (eq. 8): one set, or one per batch entry
        (variants of a fixture).
    H : (k, n, n) or (B, k, n, n) float [1/m, 1, m]
        Overlap Hessians at the reference pose (eqs. 9-11), shared or per entry as ``g``.
    delta0 : (k,) or (B, k) float [m]
        Approach at the reference pose (contact overlap plus series deflection): 0 for a
        locator touching at zero force, the preset of a spring clamp, the preload overlap
        of a paper grasp.
    c, p : (k,) or (B, k) float [N/m^p], [1]
        Contact laws ``F = c delta^p`` (eq. 2).
    compliance : (k,) float [m/N]
        Series compliance (locator support, clamp spring); 0 for none.
    controlled : (k,) bool
        Force-controlled clamps: force ``clamp_force`` whatever the overlap.
    clamp_force : (k,) or (B, k) float [N]
        Force of each controlled clamp (ignored elsewhere).
    D2U : (n, n) float [N·m/rad]
        Gravity Hessian (Lemma 4.6).
    scale : (n,) or (B, n) float [1, 1/m]
        diag(I, I/l_c) (Section V-A): torques over l_c in residual norms (per entry for
        variants whose l_c follows their contacts).
    tilt : (k, 2) float [N·m/rad]
        Tilting stiffness of a flat pad about its two tangent axes (the rows of
        ``tilt_rows``; 0 for other contacts); it acts while the pad carries force.
    tilt_rows : (k, 2, n) float
        The two tilts of each contact's face as rows over the DOF.
    tilt_lever : (k,) float [m^2]
        ``L^2 / 12`` of a line contact (0 for others): its tilting stiffness is this
        times its contact stiffness at the current approach (docs/equations.md "Line
        contacts").
    """

    g: np.ndarray
    H: np.ndarray
    delta0: np.ndarray
    c: np.ndarray
    p: np.ndarray
    compliance: np.ndarray
    controlled: np.ndarray
    clamp_force: np.ndarray
    D2U: np.ndarray
    scale: np.ndarray
    tilt: np.ndarray
    tilt_rows: np.ndarray
    tilt_lever: np.ndarray

    @property
    def k(self) -> int:
        return len(self.c)

    @property
    def n(self) -> int:
        return self.g.shape[-1]

    @property
    def per_entry(self) -> bool:
        """The geometry (``g``, ``H``, the laws) is given per batch entry."""
        return self.g.ndim == 3

    def rows(self, index: np.ndarray) -> ContactModel:
        """The model of some batch entries (``delta0`` and ``clamp_force`` may be given per
        entry, (B, k), in a sweep over clamp forces; the geometry in a study of variants)."""
        from dataclasses import replace

        def per_entry(a: np.ndarray) -> bool:
            # one row per entry; a single row is shared by every entry (broadcast)
            return np.ndim(a) == 2 and len(a) > 1

        def take(a: np.ndarray) -> np.ndarray:
            return a[index] if per_entry(a) else a

        if not (self.per_entry or per_entry(self.delta0) or per_entry(self.clamp_force)):
            return self  # nothing per entry: the same model
        out = replace(self, delta0=take(self.delta0), clamp_force=take(self.clamp_force))
        if not self.per_entry:
            return out
        scale = self.scale[index] if self.scale.ndim == 2 else self.scale
        return replace(
            out, g=self.g[index], H=self.H[index], c=take(self.c), p=take(self.p), scale=scale
        )

    @cached_property
    def tilting(self) -> bool:
        """Any tilting spring (a pad's, a line's): else the tilt terms of V, its gradient
        and Hessian are exact zeros and are skipped (a sphere-tipped grasp's loads go
        through ~50 solves, ~20 % of whose time the zeros took)."""
        return bool(np.any(self.tilt != 0.0) or np.any(self.tilt_lever > 0.0))

    @property
    def displacement_scale(self) -> np.ndarray:
        """(n,) [1/m, 1/rad] -- translations over l_c, rotations as they are."""
        return self.scale[..., -1:] / self.scale


@dataclass(frozen=True)
class ContactState:
    """Contacts at displacements q (B batch entries).

    Attributes
    ----------
    q : (B, n) float [m, rad]
    approach : (B, k) float [m]
        ``delta_i(q)``; at or below 0 an elastic contact has lifted off.
    overlap : (B, k) float [m]
        The contact's own (Hertz) overlap, without the series deflection.
    forces : (B, k) float [N]
    stiffness : (B, k) float [N/m]
        ``dF/d delta`` of the series law; 0 for controlled clamps and lifted contacts.
    grad : (B, k, n) float
        Overlap gradients at q: ``g_i + H_i q``.
    """

    q: np.ndarray
    approach: np.ndarray
    overlap: np.ndarray
    forces: np.ndarray
    stiffness: np.ndarray
    grad: np.ndarray


def series_law(
    c: np.ndarray, p: np.ndarray, s: np.ndarray, approach: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contact law ``F = c u^p`` in series with a compliance s, inverted.

    Parameters
    ----------
    c, p, s : (k,) float [N/m^p], [1], [m/N]
    approach : (..., k) float [m]
        Total approach ``u + s F``.

    Returns
    -------
    u : (..., k) float [m]
        Contact overlap (0 where the approach is not positive: lifted off).
    F : (..., k) float [N]
    dF : (..., k) float [N/m]
        ``1 / (1 / f'(u) + s)``.
    """
    u, F, pos = _series_force(c, p, s, approach)
    return u, F, _series_stiffness(c, p, s, u, pos)


def _series_stiffness(
    c: np.ndarray, p: np.ndarray, s: np.ndarray, u: np.ndarray, pos: np.ndarray
) -> np.ndarray:
    """``dF`` of :func:`series_law` from the overlap u and ``approach > 0``."""
    with np.errstate(divide="ignore"):  # f'(0) = 0 for p > 1: a zero stiffness, exactly
        inv = np.where(pos, 1.0 / (p * c * u ** (p - 1.0)), np.inf)
    return np.where(pos, 1.0 / (inv + s), 0.0)


def _series_force(
    c: np.ndarray, p: np.ndarray, s: np.ndarray, approach: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(u, F, approach > 0) of :func:`series_law` (the energy needs no stiffness)."""
    a = np.asarray(approach, float)
    pos = a > 0.0
    ap = np.where(pos, a, 0.0)
    u = ap.copy()
    # without any series spring (most fixtures) the overlap is the approach
    spring = np.broadcast_to(s > 0, a.shape) & pos if np.any(s > 0) else None
    if spring is not None and np.any(spring):
        cs = np.broadcast_to(c * s, a.shape)
        pp = np.broadcast_to(p, a.shape)
        # phi(u) = u + s c u^p - a is convex and increasing; Newton from an upper bound
        # (min(a, (a / sc)^(1/p))) decreases monotonically to the root.
        ua = np.minimum(ap[spring], (ap[spring] / cs[spring]) ** (1.0 / pp[spring]))
        cc, ps, target = cs[spring], pp[spring], ap[spring]
        for _ in range(SERIES_ITERATIONS):
            phi = ua + cc * ua**ps - target
            step = phi / (1.0 + ps * cc * ua ** (ps - 1.0))
            ua = np.maximum(ua - step, 0.0)
            if np.all(np.abs(step) <= 1e-15 * target):
                break
        u[spring] = ua
    return u, np.where(pos, c * u**p, 0.0), pos


def series_energy(c: np.ndarray, p: np.ndarray, s: np.ndarray, approach: np.ndarray) -> np.ndarray:
    """Elastic energy [J] of the series law at ``approach`` (..., k) [m] (eq. 5):
    ``c u^(p+1) / (p+1) + s F^2 / 2``."""
    u, F, _ = _series_force(c, p, s, approach)
    return _energy(c, p, s, u, F)


def _energy(c: np.ndarray, p: np.ndarray, s: np.ndarray, u: np.ndarray, F: np.ndarray):
    """:func:`series_energy` from the overlap and the force."""
    return c * u ** (p + 1.0) / (p + 1.0) + 0.5 * s * F**2


def approach(m: ContactModel, q: np.ndarray) -> np.ndarray:
    """``delta_i(q)`` : (B, k) float [m] for displacements q (B, n)."""
    q = np.atleast_2d(q)
    if m.per_entry:
        return (
            m.delta0
            + np.einsum("bi,bki->bk", q, m.g)
            + 0.5 * np.einsum("bi,bkij,bj->bk", q, m.H, q)
        )
    return m.delta0 + q @ m.g.T + 0.5 * np.einsum("bi,kij,bj->bk", q, m.H, q)


#: What :func:`potential` computes of the contacts at q on the way, and :func:`state`
#: needs again at the same q: the approach and :func:`_series_force`'s (u, F, approach > 0).
_Known = tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]


def state(m: ContactModel, q: np.ndarray, known: _Known | None = None) -> ContactState:
    """Forces and stiffnesses of every contact at displacements q (B, n) (``known``: the
    approach and series law at this very q, from :func:`_potential_parts`)."""
    q = np.atleast_2d(np.asarray(q, float))
    if known is None:
        a = approach(m, q)
        u, F, pos = _series_force(m.c, m.p, m.compliance, a)
    else:
        a, (u, F, pos) = known
    dF = _series_stiffness(m.c, m.p, m.compliance, u, pos)
    F = np.where(m.controlled, m.clamp_force, F)
    dF = np.where(m.controlled, 0.0, dF)
    grad = m.g + np.einsum("bkij,bj->bki" if m.per_entry else "kij,bj->bki", m.H, q)
    return ContactState(q, a, u, F, dF, grad)


def potential(m: ContactModel, q: np.ndarray, w: np.ndarray) -> np.ndarray:
    """V(q) : (B,) float [J] under external wrenches w (B, n) [N, N·m]."""
    return _potential_parts(m, q, w)[0]


def _potential_parts(m: ContactModel, q: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, _Known]:
    """:func:`potential`, and the contacts' approach and series law at q (for
    :func:`state` at the same q: the line search's accepted point is the next iterate)."""
    q = np.atleast_2d(q)
    a = approach(m, q)
    law = _series_force(m.c, m.p, m.compliance, a)
    elastic = np.where(m.controlled, 0.0, _energy(m.c, m.p, m.compliance, law[0], law[1]))
    clamps = np.where(m.controlled, m.clamp_force * a, 0.0)
    gravity = 0.5 * np.einsum("bi,ij,bj->b", q, m.D2U, q)
    tilts: np.ndarray | float = 0.0
    if m.tilting:
        stiffness = np.zeros_like(a)
        if np.any(m.tilt_lever > 0):  # only a line's tilt spring follows its stiffness
            stiffness = np.where(
                m.controlled, 0.0, _series_stiffness(m.c, m.p, m.compliance, law[0], law[2])
            )
        tilts = 0.5 * np.einsum("bi,bij,bj->b", q, _tilt_matrix(m, a, stiffness), q)
    V = elastic.sum(axis=1) + clamps.sum(axis=1) + gravity + tilts - np.sum(w * q, axis=1)
    return V, (a, law)


def _tilt_matrix(m: ContactModel, approach_: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
    """(B, n, n) [N·m/rad] -- the tilting springs of the pads and line contacts in contact,
    a line's ``L^2 / 12`` times its contact ``stiffness`` (B, k) [N/m].  The line's spring
    is that of its distributed load at zero tilt (docs/equations.md "Line contacts"); its
    change with the approach is not differentiated here (second order in the tilt)."""
    k_t = m.tilt[None] + np.stack([m.tilt_lever * stiffness, np.zeros_like(stiffness)], -1)
    active = np.where((approach_ > 0)[..., None], k_t, 0.0)  # a line: its one row (across)
    return np.einsum("bkj,kjn,kjm->bnm", active, m.tilt_rows, m.tilt_rows)


def residual(m: ContactModel, st: ContactState, w: np.ndarray) -> np.ndarray:
    """grad V : (B, n) float [N, N·m] -- the out-of-balance wrench."""
    out = np.einsum("bk,bki->bi", st.forces, st.grad) + st.q @ m.D2U.T
    if m.tilting:
        out = out + np.einsum("bij,bj->bi", _tilt_matrix(m, st.approach, st.stiffness), st.q)
    return out - w


def jacobian(m: ContactModel, st: ContactState, stiffness: np.ndarray | None = None) -> np.ndarray:
    """D^2 V : (B, n, n) float [N/m, N, N·m/rad] -- eq. (7) at the state with the overlap
    Hessians of the reference pose; ``stiffness`` (B, k) replaces the contacts' own."""
    dF = st.stiffness if stiffness is None else stiffness
    H = m.H if m.per_entry else np.broadcast_to(m.H, st.grad.shape[:1] + m.H.shape)
    J = K1(dF, st.grad) + K2(st.forces, H) + m.D2U
    return J + _tilt_matrix(m, st.approach, st.stiffness) if m.tilting else J


@dataclass(frozen=True)
class Equilibrium:
    """Solved equilibria (B batch entries).

    Attributes
    ----------
    state : ContactState
    residual : (B,) float
        Out-of-balance wrench (torques over l_c) over the force scale.
    iterations : int
    ok : (B,) bool
        Entries with an equilibrium (all, unless solved with ``strict=False``).
    """

    state: ContactState
    residual: np.ndarray
    iterations: int
    ok: np.ndarray


def _force_scale(m: ContactModel, st: ContactState, w: np.ndarray) -> np.ndarray:
    """(B,) [N] -- the forces the balance is judged against."""
    return np.abs(st.forces).sum(axis=1) + np.linalg.norm(w * m.scale, axis=1) + 1e-300


def balance_error(m: ContactModel, st: ContactState, r: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(B,) -- the out-of-balance wrench ``r`` (torques over l_c) over the force scale: the
    solve's convergence measure (converged at or below its ``rtol``)."""
    return np.linalg.norm(r * m.scale, axis=1) / _force_scale(m, st, w)


def jacobian_solve(m: ContactModel, J: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    """``J^-1 rhs`` for one entry's Jacobian J (n, n) and right-hand sides ``rhs`` (c, n)
    as rows, scaled as the Newton step (torques over l_c) for the conditioning; None where
    J is singular."""
    S = np.atleast_2d(m.scale)[0]
    try:
        return np.linalg.solve(J * S[:, None] * S[None, :], (rhs * S).T).T * S
    except np.linalg.LinAlgError:
        return None


def polish(
    m: ContactModel, w: np.ndarray, q0: np.ndarray, *, rtol: float, max_iterations: int
) -> tuple[ContactState, np.ndarray, np.ndarray] | None:
    """The equilibrium of one entry under ``w`` (1, n) by plain Newton steps from a start
    ``q0`` (n,) close to it (a point on the tangent of a nearby equilibrium), to
    :func:`solve`'s criterion ``rtol``; with the Jacobian (n, n) and residual (n,) there.
    None unless the residual falls at every step and the Jacobian is positive definite at
    the end (a minimum of V, as :func:`solve` finds): near the equilibrium a Newton step
    needs no line search, and costs a third of the globalised solve's."""
    S = np.atleast_2d(m.scale)[0]
    q = np.atleast_2d(q0)
    previous = np.inf
    for _ in range(max_iterations):
        st = state(m, q)
        r = residual(m, st, w)
        err = float(balance_error(m, st, r, w)[0])
        if not err < previous:
            return None
        J = jacobian(m, st)[0]
        if err <= rtol:
            try:
                np.linalg.cholesky(J * S[:, None] * S[None, :])
            except np.linalg.LinAlgError:
                return None
            return st, J, r[0]
        previous = err
        step = jacobian_solve(m, J, r)
        if step is None:
            return None
        q = q - step
    return None


def _newton_step(m: ContactModel, J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Newton direction with the Hessian's eigenvalues made positive (|lambda|, floored):
    a descent direction of V even where the Hessian is singular or indefinite."""
    S = m.scale
    Js = J * S[..., :, None] * S[..., None, :]
    lam, V = np.linalg.eigh(Js)
    top = np.max(np.abs(lam), axis=1, keepdims=True)
    free = np.abs(lam) <= 1e-12 * np.where(top > 0, top, 1.0)
    lam = np.maximum(np.abs(lam), 1e-12 * np.where(top > 0, top, 1.0))
    rs = r * S
    along = np.einsum("bji,bj->bi", V, rs)
    # a free motion (no contact opposes it, e.g. a frictionless slide) with no force along
    # it is left alone: stepping along round-off would push the part away for nothing
    norm = np.linalg.norm(rs, axis=1, keepdims=True)
    along = np.where(free & (np.abs(along) <= 1e-9 * norm), 0.0, along)
    ys = -np.einsum("bij,bj->bi", V, along / lam)
    return ys * S


def solve(
    m: ContactModel,
    w: np.ndarray,
    q0: np.ndarray | None = None,
    *,
    rtol: float = 1e-12,
    max_displacement: float = 0.1,
    surrogate: np.ndarray | None = None,
    strict: bool = True,
) -> Equilibrium:
    """Equilibria ``grad V(q) = 0`` for external wrenches w (B, n) [N, N·m].

    Newton's method on V with the analytic Hessian (eq. 7 at q) made positive definite
    where needed, and a backtracking line search on V (sufficient decrease), so every
    step lowers the potential: it converges from any start where V has a minimum.

    Parameters
    ----------
    q0 : (B, n) float, optional
        Starting displacements (default 0).
    rtol : float
        Converged when the out-of-balance wrench (torques over l_c) is below ``rtol`` of
        the force scale (sum of contact forces plus the external force).
    max_displacement : float
        Largest admissible displacement, translations over l_c and rotations [rad]: a
        part moving farther has no equilibrium (the contacts cannot hold it).
    surrogate : (k,) or (B, k) float [N/m], optional
        Contact stiffnesses for the first step where the true ones vanish (Hertz
        contacts at zero force, the clamped state's start).
    strict : bool
        Raise when an entry has no equilibrium; else mark it in ``Equilibrium.ok`` (NaN
        state) and solve the others.

    Raises
    ------
    EquilibriumError
        No equilibrium within ``max_displacement``, or no convergence.
    """
    w = np.atleast_2d(np.asarray(w, float))
    B = w.shape[0]
    q = np.zeros((B, m.n)) if q0 is None else np.array(np.atleast_2d(q0), float)
    # a start beyond the admissible range (a linear guess for a soft direction) is pulled
    # back inside it, so that the range test below judges the solve, not the guess
    size = np.max(np.abs(q * m.displacement_scale), axis=1)
    q *= np.minimum(1.0, 0.5 * max_displacement / np.where(size > 0, size, 1.0))[:, None]
    ok = np.ones(B, bool)
    V = None  # V(q), when the line search has just computed it
    known = None  # the contacts at q, likewise
    for it in range(MAX_ITERATIONS):
        st = state(m, q, known)
        r = residual(m, st, w)
        err = balance_error(m, st, r, w)
        done = (err <= rtol) | ~ok
        if np.all(done):
            return Equilibrium(masked(st, ok), np.where(ok, err, np.nan), it, ok)
        dF = st.stiffness
        if it == 0 and surrogate is not None:
            dF = np.where(m.controlled, 0.0, np.where(dF > 0, dF, surrogate))
        step = _newton_step(m, jacobian(m, st, dF), r)
        step[done] = 0.0
        search = _line_search_one if len(q) == 1 else _line_search
        q, V, known = search(m, q, step, r, w, V)
        size = np.max(np.abs(q * m.displacement_scale), axis=1)
        gone = size > max_displacement
        if not strict:
            ok &= ~gone
            q[gone] = 0.0
            V = known = None
        elif np.any(gone):
            b = int(np.argmax(size))
            raise EquilibriumError(
                "no equilibrium: the part moves away from the locators (more than "
                f"{max_displacement:g} of its size) -- the contacts cannot hold the "
                "applied forces",
                field="fixels",
                value=q[b].tolist(),
                expected="locators that oppose every clamp force and load",
                hint="check the locator layout and the clamp and load directions",
            )
    if not strict:
        ok &= err <= rtol
        return Equilibrium(masked(st, ok), np.where(ok, err, np.nan), MAX_ITERATIONS, ok)
    raise EquilibriumError(
        f"the equilibrium solve did not converge in {MAX_ITERATIONS} iterations",
        field="fixels",
        value=float(np.max(err)),
        expected=f"an out-of-balance wrench below {rtol:g} of the forces",
    )


def masked(st: ContactState, ok: np.ndarray) -> ContactState:
    """NaN for the entries without an equilibrium."""
    if np.all(ok):
        return st
    from dataclasses import fields, replace

    def nan(a: np.ndarray) -> np.ndarray:
        a = a.astype(float).copy()
        a[~ok] = np.nan
        return a

    return replace(st, **{f.name: nan(getattr(st, f.name)) for f in fields(st)})


def _line_search(
    m: ContactModel,
    q: np.ndarray,
    step: np.ndarray,
    r: np.ndarray,
    w: np.ndarray,
    V0: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None, _Known | None]:
    """Backtracking (Armijo) on V along ``step`` for each batch entry: the new q, V there
    for the next call (``V0``: V(q) if known), or None, and the contacts' approach and
    series law there for :func:`state` when a step was taken, or None.

    V and the contacts are handed on only for a single entry: they are then the very
    evaluations the next call and the next iteration's state would make (same function,
    same (1, n) input); a batch's rows are evaluated in other groupings, which need not
    round alike.  The solve takes :func:`_line_search_one` for a single entry.
    """
    if V0 is None:
        V0 = potential(m, q, w)
    slope = np.sum(r * step, axis=1)  # < 0 for a descent direction
    t = np.ones(len(q))
    todo = np.any(step != 0.0, axis=1)
    out = q.copy()
    single = len(q) == 1
    V_out = V0.copy() if single else None
    known = None
    for _ in range(MAX_HALVINGS):
        if not np.any(todo):
            break
        trial = q[todo] + t[todo, None] * step[todo]
        V_trial, at_trial = _potential_parts(m.rows(todo), trial, w[todo])
        ok = V_trial <= V0[todo] + 1e-4 * t[todo] * slope[todo]
        # round-off floor: at the minimum V changes below its own precision
        flat = np.abs(t[todo] * slope[todo]) <= 1e-15 * np.maximum(np.abs(V0[todo]), 1e-300)
        accept = ok | flat
        idx = np.flatnonzero(todo)
        out[idx[accept]] = trial[accept]
        if V_out is not None:
            V_out[idx[accept]] = V_trial[accept]
            if accept[0]:
                known = at_trial
        todo[idx[accept]] = False
        t[todo] *= 0.5
    return out, V_out, known


def _line_search_one(
    m: ContactModel,
    q: np.ndarray,
    step: np.ndarray,
    r: np.ndarray,
    w: np.ndarray,
    V0: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray, _Known | None]:
    """:func:`_line_search` of a single entry: the same operations on the same (1, n)
    arrays, without the batch's bookkeeping (masks, compaction), which costs more than
    the arithmetic at this size; so the same bits."""
    if V0 is None:
        V0 = potential(m, q, w)
    slope = np.sum(r * step, axis=1)
    if not np.any(step != 0.0):
        return q.copy(), V0.copy(), None
    t = 1.0
    floor = 1e-15 * np.maximum(np.abs(V0), 1e-300)
    for _ in range(MAX_HALVINGS):
        trial = q + t * step
        V_trial, known = _potential_parts(m, trial, w)
        if V_trial[0] <= (V0 + 1e-4 * t * slope)[0] or np.abs(t * slope)[0] <= floor[0]:
            return trial, V_trial, known
        t *= 0.5
    return q.copy(), V0.copy(), None


__all__ = [
    "ContactModel",
    "ContactState",
    "Equilibrium",
    "approach",
    "balance_error",
    "jacobian",
    "jacobian_solve",
    "masked",
    "polish",
    "potential",
    "residual",
    "series_energy",
    "series_law",
    "solve",
    "state",
]
