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
from fixstiff.numerics import bracketed_root
from fixstiff.vocabulary import Role

#: Largest load factor searched for lift-off; beyond it the fixture is reported as
#: holding (lift_off_factor None).
MAX_LOAD_FACTOR = 1e3
#: Relative accuracy of a lift-off factor (Brent's method on the load scale).
LIFT_OFF_RTOL = 1e-10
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
    lift-off factor (most of the cost: a root search of nonlinear solves); it is then NaN."""
    eq = full_load(base, wrench, linear)
    st = eq.state if eq.ok[0] else None
    factor = lift_off_factor(base, wrench, linear, st) if search else np.nan
    first = None
    if factor is not None and not np.isnan(factor):
        at = _solve_at(base, wrench, factor * (1.0 + 1e-6), base.q + factor * linear)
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
    under ``s * wrench`` (root of the smallest approach in s, Brent's method to
    :data:`LIFT_OFF_RTOL`); None when none does up to :data:`MAX_LOAD_FACTOR`.
    ``at_one`` is the state under the whole load, ``_solve_at(base, wrench, 1.0, base.q +
    linear)`` (None: no equilibrium), which the caller has solved already."""
    if not np.any(base.in_contact) or not np.any(wrench):
        return None
    lo, hi = 0.0, 1.0
    guess_lo = base.q
    while True:
        if hi == 1.0:
            st = at_one
        else:
            st = _solve_at(base, wrench, hi, base.q + hi * linear)
        if _margin(base, st) <= 0.0:
            break
        if hi >= MAX_LOAD_FACTOR:
            return None
        assert st is not None
        lo, guess_lo, hi = hi, st.q[0], min(2.0 * hi, MAX_LOAD_FACTOR)
    # Brent on the smallest approach where it changes sign between two equilibria;
    # bisection on "still in contact" where it does not (no equilibrium at the upper end,
    # or a second equilibrium branch past a snap-through)
    cache = {"q": guess_lo}

    def h(s: float) -> float:
        st = _solve_at(base, wrench, s, cache["q"])
        m = _margin(base, st)
        if st is not None and m > 0:
            cache["q"] = st.q[0]
        return m

    h_lo, h_hi = h(lo), h(hi)
    if np.isfinite(h_hi) and h_lo > 0 > h_hi:
        try:
            # f(lo), f(hi) as h just gave them: h(lo) again would restart from the state it
            # converged to, h(hi) from the same guess -- the same solves
            return bracketed_root(h, lo, hi, rtol=LIFT_OFF_RTOL, fa=h_lo, fb=h_hi)
        except ValueError:  # h is not single-valued on the bracket
            pass
    while hi - lo > LIFT_OFF_RTOL * hi:
        mid = 0.5 * (lo + hi)
        if h(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return hi


__all__ = [
    "BaseState",
    "LoadResponse",
    "clamped_state",
    "lift_off_factor",
    "preloaded_state",
    "respond",
]
