"""The nonlinear response of a held part: the clamped state, the part under each load,
and the load factor at which a contact lifts off (docs/equations.md, "Clamped state and
loads").

A fixture with clamps starts with the part touching every locator at zero force; the
clamps' forces and gravity move it by a small q* (the clamping displacement) to the
equilibrium where the locators' reactions balance them.  A paper grasp (preload from
Lemma 4.2 or measured) starts at q = 0 with its preload overlaps.  From either base
state a load is applied by the same Newton solve (:mod:`fixstiff.mechanics.statics`),
and the contacts' forces, lift-off and the part's displacement follow.  The stiffness
matrix at a state comes from the one kernel (:mod:`fixstiff.kernel`).
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import replace as dc_replace

import numpy as np

from fixstiff import kernel
from fixstiff.errors import EquilibriumError
from fixstiff.mechanics import statics
from fixstiff.vocabulary import Role

#: Largest load factor searched for lift-off; beyond it the fixture is reported as
#: holding (lift_off_factor None).
MAX_LOAD_FACTOR = 1e3
#: Relative accuracy of a lift-off factor (the Newton iteration's error estimate).
LIFT_OFF_RTOL = 1e-13
#: Nonlinear solves the lift-off search may make (it takes 2-6; the safeguard's
#: bisection to LIFT_OFF_RTOL from [0, 1] takes 44).
MAX_SEARCH_SOLVES = 100
#: Plain Newton steps of a trial of the lift-off search before it falls back on the
#: globalised solve, and the balance they reach (the solve's default ``rtol``).
CORRECTOR_ITERATIONS = 8
SOLVE_RTOL = 1e-12
#: Relative accuracy of a load factor at which the equilibrium is lost (a limit point, a
#: snap-through) rather than a contact lifting off: bisection, as before.
ESCAPE_RTOL = 1e-10
#: A Newton step of the lift-off search larger than this fraction of the one before is
#: converging linearly: the next step is a secant instead.
SECANT_RATIO = 0.05
#: The linear answer K^-1 w is "close" to the nonlinear one within this relative
#: difference of the maximal point deflection.
LINEAR_AGREEMENT = 0.10


@dataclass(frozen=True)
class BaseState:
    """The state loads start from.

    Attributes
    ----------
    model : statics.ContactModel
    q : (n,) float [m, rad]
        Displacement of the part from its nominal pose (0 for a paper grasp, q* clamped).
    state : statics.ContactState
        Contacts at q (batch of one).
    wrench : (n,) float [N, N·m]
        The external wrench the base state balances (gravity; a paper grasp's preload
        balance).
    in_contact : (k,) bool
        Elastic contacts that carry force at the base state.
    iterations : int
        Newton iterations of the clamped-state solve (0 for a paper grasp).
    residual : float
        Relative out-of-balance wrench of the base state.
    """

    model: statics.ContactModel
    q: np.ndarray
    state: statics.ContactState
    wrench: np.ndarray
    in_contact: np.ndarray
    iterations: int
    residual: float

    @property
    def forces(self) -> np.ndarray:
        """(k,) float [N] -- contact forces at the base state."""
        return self.state.forces[0]


def seat(
    kern: kernel.Kernel, clamp_force: np.ndarray, gravity: np.ndarray, *, strict: bool = True
) -> tuple[statics.ContactModel, statics.Equilibrium]:
    """The part seated by its clamps: B clamped states at once.

    Every clamp holds its force while the part settles onto the locators (a screw clamp
    is tightened to its force on the seated part); a spring clamp is then preset so that
    it carries exactly that force at the seated pose q* and follows its spring from there.

    Parameters
    ----------
    clamp_force : (B, k) float [N]
        Each clamp's force (0 for locators).
    gravity : (n,) float [N, N·m]
        Weight over the analysed DOF.

    Returns
    -------
    model : statics.ContactModel
        The contacts about the nominal pose for loads (batched presets of spring clamps).
    equilibrium : statics.Equilibrium
        The seated states under ``model``.
    """
    cs = kern.cs
    clamp = np.array([r == Role.CLAMP for r in cs.roles], bool)
    F = np.atleast_2d(np.asarray(clamp_force, float))
    base = kernel.static_model(kern, np.zeros(cs.k))
    seating = dc_replace(base, controlled=clamp, clamp_force=F)
    w = np.broadcast_to(np.asarray(gravity, float), (len(F), base.n))
    # Hertz locators touching at zero force have zero stiffness: the first Newton step
    # uses their secant stiffness at the mean force the clamps and the weight ask for
    n_force = 2 if kern.planar else 3
    elastic = ~clamp
    # (each entry its own: a batch entry's solve must not depend on the others in it)
    demand = (F.sum(axis=1) + np.linalg.norm(w[:, :n_force], axis=1))[:, None] / max(
        int(elastic.sum()), 1
    )
    surrogate = np.where(elastic, demand / np.maximum(cs.law.finv(demand), 1e-300), 0.0)
    eq = statics.solve(seating, w, surrogate=surrogate, strict=strict)
    q = np.nan_to_num(eq.state.q)
    moved = statics.approach(seating, q) - seating.delta0
    spring = clamp & ~cs.controlled
    target = cs.law.finv(F) + cs.compliance * F
    delta0 = np.where(spring, target - moved, np.broadcast_to(base.delta0, F.shape))
    model = dc_replace(base, clamp_force=F, delta0=delta0)
    st = statics.state(model, q)
    return model, statics.Equilibrium(statics.masked(st, eq.ok), eq.residual, eq.iterations, eq.ok)


def clamped_state(kern: kernel.Kernel, gravity: np.ndarray | None) -> BaseState:
    """The part under its clamps and gravity (restricted to the analysed DOF, [N, N·m]),
    starting from the nominal pose where it touches every locator at zero force
    (:func:`seat`).

    Raises
    ------
    EquilibriumError
        The locators cannot hold the clamps and the weight.
    """
    base, _ = clamped_states(kern, gravity, strict=True)
    return dc_replace(base, q=base.q[0], wrench=base.wrench[0], in_contact=base.in_contact[0])


def clamped_states(
    kern: kernel.Kernel, gravity: np.ndarray | None, *, strict: bool = False
) -> tuple[BaseState, np.ndarray]:
    """:func:`clamped_state` of a kernel of B variants (its contact set with a leading
    batch axis and clamp forces ``cs.clamp_force`` (B, k); one fixture is a batch of
    one), each seated on its own; the state's ``q``, ``wrench`` and ``in_contact`` have
    the batch axis and ``residual`` is the largest over the seated entries.  Also returns
    which variants have an equilibrium (B,) (the others' states are NaN; ``strict``
    raises the EquilibriumError instead)."""
    cs = kern.cs
    w = np.zeros(kern.grad.shape[-1]) if gravity is None else np.asarray(gravity, float)
    F = np.broadcast_to(cs.clamp_force, cs.p.shape[:-1])
    model, eq = seat(kern, F, w, strict=strict)
    st = eq.state
    W = np.broadcast_to(w, st.q.shape).copy()
    in_contact = (st.forces > 0) & ~cs.controlled
    residual = float(np.max(eq.residual[eq.ok])) if np.any(eq.ok) else np.nan
    return BaseState(model, st.q, st, W, in_contact, eq.iterations, residual), eq.ok


def preloaded_state(
    kern: kernel.Kernel, forces: np.ndarray, hess: np.ndarray | None = None
) -> BaseState:
    """A paper grasp at its nominal pose with contact forces ``forces`` (k,) [N]; its
    balance wrench is taken as the external one, so that q = 0 is the equilibrium.
    ``hess``: the overlap Hessians at those forces when known (``kernel.State.hess``).

    A kernel of B variants (its contact set with a leading batch axis) takes ``forces``
    (B, k); the state's ``q``, ``wrench`` and ``in_contact`` then have that axis too."""
    model = kernel.static_model(kern, forces, hess)
    F = np.asarray(forces, float)
    B = len(F) if F.ndim == 2 else 1
    st = statics.state(model, np.zeros((B, model.n)))
    if F.ndim == 2:
        w = np.einsum("bk,bki->bi", st.forces, st.grad)
        return BaseState(model, st.q, st, w, st.forces > 0, 0, 0.0)
    w = np.einsum("k,ki->i", st.forces[0], model.g)
    return BaseState(model, st.q[0], st, w, st.forces[0] > 0, 0, 0.0)


def full_load(
    base: BaseState, wrenches: np.ndarray, linear: np.ndarray, select: np.ndarray | None = None
) -> statics.Equilibrium:
    """The states under whole loads: ``wrenches`` (B, n) [N, N·m] on top of the base,
    each solved from its linear twist ``linear`` (B, n) [m, rad]; ``ok`` False where there
    is no equilibrium.  ``select`` (B,) int: the base's batch entries the loads act on
    (a base of one: every load on it)."""
    q, w, model = np.atleast_2d(base.q), np.atleast_2d(base.wrench), base.model
    if select is not None:
        q, w, model = q[select], w[select], model.rows(select)
    W = np.atleast_2d(np.asarray(wrenches, float))
    return statics.solve(model, w + W, q + np.atleast_2d(linear), strict=False)


@dataclass(frozen=True)
class LoadResponse:
    """The part under one load, solved on the full nonlinear contact model.

    Attributes
    ----------
    twist : (n,) float [m, rad]
        Displacement from the base state.
    max_point_deflection : float [m]
        Largest point displacement over the part for ``twist``.
    max_point : int
        Index of that point in the kernel's points.
    contact_forces : (k,) float [N]
    lifted_off : tuple of int
        Contacts in contact at the base state that carry no force under the load.
    lift_off_factor : float or None
        Smallest multiple of the load at which a contact lifts off (None: none up to
        :data:`MAX_LOAD_FACTOR`; NaN: not searched).
    first_lift_off : int or None
        The contact that lifts off first.
    escaped : bool
        No equilibrium under the load: the contacts cannot hold it.
    """

    twist: np.ndarray
    max_point_deflection: float
    max_point: int
    contact_forces: np.ndarray
    lifted_off: tuple[int, ...]
    lift_off_factor: float | None
    first_lift_off: int | None
    escaped: bool


def _solve_at(
    base: BaseState, wrench: np.ndarray, factor: float, guess: np.ndarray
) -> statics.ContactState | None:
    """The state under ``factor * wrench`` on top of the base (None: no equilibrium)."""
    try:
        eq = statics.solve(base.model, (base.wrench + factor * wrench)[None], guess[None])
    except EquilibriumError:
        return None
    return eq.state


#: What the plain Newton steps of a trial leave for its path point: the equilibrium, the
#: statics Jacobian there and its out-of-balance wrench.
_Corrected = tuple[statics.ContactState, np.ndarray, np.ndarray]


def _corrected(
    base: BaseState, wrench: np.ndarray, s: float, guess: np.ndarray
) -> _Corrected | None:
    """The equilibrium under ``s * wrench`` by plain Newton steps from ``guess`` (a point
    on the tangent of a nearby equilibrium; :func:`fixstiff.mechanics.statics.polish`),
    with J and the residual there; None where they do not converge: the search then calls
    :func:`_solve_at`."""
    W = (base.wrench + s * wrench)[None]
    return statics.polish(
        base.model, W, guess, rtol=SOLVE_RTOL, max_iterations=CORRECTOR_ITERATIONS
    )


def _trial(
    base: BaseState,
    wrench: np.ndarray,
    s: float,
    start: _PathPoint | None,
    fallback: np.ndarray,
) -> tuple[statics.ContactState | None, tuple[np.ndarray, np.ndarray] | None]:
    """The equilibrium under ``s * wrench`` (None: none found) and, where plain Newton
    steps reached it, J and the residual there: the steps from ``start``'s tangent
    (:func:`_corrected`), else the globalised solve from that tangent, else the
    globalised solve from ``fallback`` (n,) [m, rad]."""
    if start is not None:
        guess = start.predict(s)
        near = _corrected(base, wrench, s, guess)
        if near is not None:
            return near[0], near[1:]
        st = _solve_at(base, wrench, s, guess)
        if st is not None:
            return st, None
    return _solve_at(base, wrench, s, fallback), None


@dataclass(frozen=True)
class _PathPoint:
    """An equilibrium q(s) on the load path ``w_base + s w``, its tangent and the
    linearised approaches of the contacts that held at the base (docs/equations.md,
    "Lift-off factor").

    Attributes
    ----------
    s : float
        Load factor.
    q : (n,) float [m, rad]
        The equilibrium, corrected by the Newton step ``-J^-1 r`` of the solve's residual r.
    tangent : (n,) float [m, rad]
        ``dq/ds = J^-1 w`` (J the statics Jacobian at q).
    approach : (m,) float [m]
        The held contacts' approaches at the corrected q (to first order).
    rate : (m,) float [m]
        ``d approach / ds = grad_i(q) . dq/ds``.
    free, free_rate : (m,) float [m]
        The approach contact i would have on the path where it carries no force (the
        path past its lift-off: J without its force's terms, by Woodbury's identity), and
        its rate in s; approach and rate where that J is not positive definite (the
        others cannot hold the part without contact i).
    """

    s: float
    q: np.ndarray
    tangent: np.ndarray
    approach: np.ndarray
    rate: np.ndarray
    free: np.ndarray
    free_rate: np.ndarray

    def predict(self, s: float) -> np.ndarray:
        """(n,) [m, rad] -- the equilibrium at load factor ``s`` to first order."""
        return self.q + (s - self.s) * self.tangent

    @property
    def margin(self) -> float:
        """Smallest approach [m] of the held contacts (<= 0: one has lifted off)."""
        return float(np.min(self.approach))

    def crossing(self) -> tuple[float, int] | None:
        """The Newton prediction of the lift-off: the least ``s + ds`` at which a held
        contact's approach on its force-free path, ``free_i + free_rate_i ds``, reaches
        zero while decreasing, and that contact (its index among the held ones); None
        when none decreases."""
        down = self.free_rate < 0.0
        if not np.any(down):
            return None
        ds = np.where(down, -self.free / np.where(down, self.free_rate, 1.0), np.inf)
        i = int(np.argmin(ds))
        return self.s + float(ds[i]), i


def _path_point(
    base: BaseState,
    wrench: np.ndarray,
    s: float,
    st: statics.ContactState,
    Jr: tuple[np.ndarray, np.ndarray] | None = None,
) -> _PathPoint | None:
    """The path point of the equilibrium ``st`` under ``s * wrench`` (None where its
    Jacobian is singular: no tangent); ``Jr``: the statics Jacobian and residual at
    ``st`` when known."""
    m, held = base.model, base.in_contact
    if Jr is None:
        J = statics.jacobian(m, st)[0]
        r = statics.residual(m, st, (base.wrench + s * wrench)[None])[0]
    else:
        J, r = Jr
    G = st.grad[0][held]
    k = st.stiffness[0][held]
    # each held contact's terms of J that vanish with its force (docs/equations.md,
    # "Lift-off factor"): k_i grad_i grad_i^T, and a line's tilting spring
    # L^2/12 k_i e_i e_i^T (a flat pad's tilting spring stays until its approach is 0)
    lines = m.tilt_lever[held] > 0.0
    lever = np.where(st.approach[0][held] > 0.0, m.tilt_lever[held] * k, 0.0)
    E = m.tilt_rows[held, 0, :][lines]
    sol = statics.jacobian_solve(m, J, np.concatenate([np.stack([wrench, r]), G, E]))
    if sol is None or not np.all(np.isfinite(sol)):
        return None
    tangent, correction = sol[0], sol[1]
    JG, JE = sol[2 : 2 + len(k)], sol[2 + len(k) :]
    a0 = st.approach[0][held]
    approach_ = a0 - G @ correction
    rate = G @ tangent
    q = st.q[0] - correction
    F = st.forces[0][held] + k * (approach_ - a0)  # at the corrected q
    b = np.einsum("hn,hn->h", G, JG)  # grad_i^T J^-1 grad_i
    d = 1.0 - k * b
    if not np.any(lines):
        # rank one: (J - k g g^T)^-1 g = J^-1 g / d (Sherman-Morrison)
        ok = d > 0.0
        dd = np.where(ok, d, 1.0)
        free = np.where(ok, approach_ + F * b / dd, approach_)
        free_rate = np.where(ok, rate / dd, rate)
        return _PathPoint(s, q, tangent, approach_, rate, free, free_rate)
    # rank two for a line, U_i = [grad_i, e_i], C_i = diag(k_i, L^2/12 k_i): Woodbury,
    # (J - U C U^T)^-1 = J^-1 + J^-1 U Z U^T J^-1 with Z = C (I - M C)^-1, M = U^T J^-1 U
    h = len(k)
    U = np.zeros((h, 2, len(q)))
    JU = np.zeros_like(U)
    U[:, 0], JU[:, 0] = G, JG
    U[lines, 1], JU[lines, 1] = E, JE
    C = np.stack([k, lever], axis=-1)
    M = np.einsum("hjn,hkn->hjk", U, JU)
    A = np.eye(2) - M * C[:, None, :]
    ok = np.linalg.det(A) > 0.0  # J without contact i's terms is positive definite
    Z = C[:, :, None] * np.linalg.inv(np.where(ok[:, None, None], A, np.eye(2)))
    # contact i's part of the residual, U_i phi_i: its force and a line's tilting moment
    phi = np.stack([F, lever * np.einsum("hn,n->h", U[:, 1], q)], axis=-1)
    Mphi = np.einsum("hjk,hk->hj", M, phi)
    shift = Mphi + np.einsum("hjk,hkl,hl->hj", M, Z, Mphi)
    free = np.where(ok, approach_ + shift[:, 0], approach_)
    uw = np.einsum("hjn,n->hj", U, tangent)
    free_rate = np.where(ok, rate + np.einsum("hjk,hkl,hl->hj", M, Z, uw)[:, 0], rate)
    return _PathPoint(s, q, tangent, approach_, rate, free, free_rate)


def _margin(base: BaseState, st: statics.ContactState | None) -> float:
    """Smallest approach [m] of the contacts that held at the base (< 0: one lifted off;
    -inf: no equilibrium)."""
    if st is None:
        return -np.inf
    if not np.any(base.in_contact):
        return np.inf
    return float(np.min(st.approach[0][base.in_contact]))


def respond(
    kern: kernel.Kernel,
    base: BaseState,
    wrench: np.ndarray,
    linear: np.ndarray,
    *,
    search: bool = True,
):
    """Nonlinear response to ``wrench`` (n,) [N, N·m], started from the linear twist
    ``linear`` (n,) [m, rad] (K^-1 w at the base state).  ``search=False`` skips the
    lift-off factor (a root search of nonlinear solves); it is then NaN."""
    eq = full_load(base, wrench, linear)
    st = eq.state if eq.ok[0] else None
    factor, last = _lift_off(base, wrench, st) if search else (np.nan, None)
    first = None
    if factor is not None and not np.isnan(factor):
        probe = factor * (1.0 + 1e-6)
        # from the search's last equilibrium along its tangent, else the linear guess
        at, _ = _trial(base, wrench, probe, last, base.q + factor * linear)
        if at is not None:
            gap = np.where(base.in_contact, at.approach[0], np.inf)
            first = int(np.argmin(gap))
    if st is None:
        k = len(base.forces)
        return LoadResponse(
            np.full(len(linear), np.nan), np.nan, -1, np.full(k, np.nan), (), factor, first, True
        )
    twist = st.q[0] - base.q
    d, i = kernel.displacement(kern, twist[None])
    lifted = tuple(int(j) for j in np.flatnonzero(base.in_contact & (st.forces[0] <= 0)))
    return LoadResponse(twist, float(d[0]), int(i[0]), st.forces[0], lifted, factor, first, False)


def lift_off_factor(
    base: BaseState,
    wrench: np.ndarray,
    linear: np.ndarray,
    at_one: statics.ContactState | None,
) -> float | None:
    """Smallest ``s > 0`` at which a contact holding at the base state reaches zero force
    under ``s * wrench`` (the root of the smallest approach in s, to :data:`LIFT_OFF_RTOL`
    relative); None when none does up to :data:`MAX_LOAD_FACTOR`.  ``at_one`` is the state
    under the whole load, ``_solve_at(base, wrench, 1.0, base.q + linear)`` (None: no
    equilibrium), which the caller has solved already.  ``linear`` (K^-1 w) is not needed
    by the search (it takes the statics Jacobian's tangent) and kept for the callers."""
    del linear
    return _lift_off(base, wrench, at_one)[0]


def _secant(a: _PathPoint, b: _PathPoint, j: int) -> tuple[float, int] | None:
    """The zero of contact j's force-free approach by the secant through ``a`` and ``b``
    (None: it does not fall between them)."""
    slope = (b.free[j] - a.free[j]) / (b.s - a.s)
    return (b.s - float(b.free[j] / slope), j) if slope < 0.0 else None


def _lift_off(
    base: BaseState, wrench: np.ndarray, at_one: statics.ContactState | None
) -> tuple[float | None, _PathPoint | None]:
    """:func:`lift_off_factor`, and the last equilibrium of the search next to the
    factor (None: none).

    A safeguarded Newton iteration on the load factor (docs/equations.md, "Lift-off
    factor"): from an equilibrium q(s) the held contacts' approaches on their force-free
    paths (:meth:`_PathPoint.crossing`) give the next s; every trial is a nonlinear solve
    warm-started on the tangent.  The bracket [lo, hi] (lo holds, hi does not: a contact
    lifted, or no equilibrium) is kept; the step is taken from the end evaluated last,
    else from the other, and where neither stays inside the bracket it is replaced by the
    midpoint (bisection on "still held", as before).  A Newton trial without equilibrium
    (the load passes a limit point, or snaps through) stops the Newton steps until a
    trial finds a lifted equilibrium; the bisection then ends at :data:`ESCAPE_RTOL`."""
    held = base.in_contact
    if not np.any(held) or not np.any(wrench):
        return None, None
    lo, hi = 0.0, np.inf  # holds at lo; not at hi
    # the path points at lo and hi (None: no equilibrium or no tangent there), the
    # relative Newton step that led to each (inf: none), and which was evaluated last
    ends: dict[str, _PathPoint | None] = {"lo": _path_point(base, wrench, 0.0, base.state)}
    ends["hi"] = None
    steps = {"lo": np.inf, "hi": np.inf}
    order = ["hi", "lo"]
    holding = base.q  # the equilibrium at lo
    lifted = False  # hi is an equilibrium with a held contact lifted (else none there)
    newton = True  # Newton trials are made
    previous: _PathPoint | None = None  # the point at lo before the current one

    def evaluate(
        s: float,
        st: statics.ContactState | None,
        step: float,
        Jr: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> bool:
        """Classify the trial at s (reached by a relative Newton ``step``, inf: none);
        whether it has an equilibrium."""
        nonlocal lo, hi, holding, lifted, newton, previous
        pt = None if st is None else _path_point(base, wrench, s, st, Jr)
        margin = _margin(base, st) if pt is None else pt.margin
        if margin > 0.0:
            assert st is not None
            lo, end = s, "lo"
            holding = st.q[0] if pt is None else pt.q
        else:
            hi, end, lifted = s, "hi", st is not None
            newton |= lifted
        if end == "lo" and ends["lo"] is not None and pt is not None:
            previous = ends["lo"]
        elif end == "lo":
            previous = None
        ends[end], steps[end] = pt, step
        order.remove(end)
        order.append(end)
        return st is not None

    evaluate(1.0, at_one, np.inf)
    for _ in range(MAX_SEARCH_SOLVES):
        if np.isfinite(hi) and hi - lo <= (LIFT_OFF_RTOL if lifted else ESCAPE_RTOL) * hi:
            return hi, ends["lo"] or ends["hi"]
        if not np.isfinite(hi) and lo >= MAX_LOAD_FACTOR:
            return None, ends["lo"]
        s, step, source = np.nan, np.inf, None
        for end in reversed(order) if newton else ():
            pt = ends[end]
            guess = None if pt is None else pt.crossing()
            if guess is None:
                continue
            assert pt is not None
            step = abs(guess[0] - pt.s) / abs(guess[0])
            if end == "lo" and previous is not None and step > SECANT_RATIO * steps["lo"]:
                # converging linearly (the rate is off: the Jacobian is not exact, or
                # the others barely hold the part without the lifting contact)
                guess = _secant(previous, pt, guess[1]) or guess
                step = abs(guess[0] - pt.s) / abs(guess[0])
            # the step estimates the error of pt, and step^2 / (the step before) that of
            # the guess (for quadratic convergence an overestimate; for linear
            # convergence, as on a line contact's inexact Jacobian, its value)
            if step <= LIFT_OFF_RTOL or step * step <= LIFT_OFF_RTOL * min(steps[end], 1.0):
                # (a guess just outside the bracket: see "Lift-off factor" on line contacts)
                return min(max(guess[0], lo), hi), pt
            if lo < guess[0] < min(hi, MAX_LOAD_FACTOR):
                s, source = guess[0], pt
                break
        if source is None:
            step = np.inf
            if np.isfinite(hi):
                s = 0.5 * (lo + hi)
            elif np.isnan(s) or s <= lo:
                s = min(2.0 * max(lo, 0.5), MAX_LOAD_FACTOR)
            else:  # predicted past the largest factor searched: is it held there?
                s = MAX_LOAD_FACTOR
        st, Jr = _trial(base, wrench, s, source or ends["lo"], holding)
        if not evaluate(s, st, step, Jr) and source is not None:
            newton = False
    # the iteration did not settle: the bracket's upper end, as bisection would give
    return (hi if np.isfinite(hi) else None), ends["lo"]


__all__ = [
    "BaseState",
    "LoadResponse",
    "clamped_state",
    "lift_off_factor",
    "preloaded_state",
    "respond",
]
