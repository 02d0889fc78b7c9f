"""Clamp-force sweeps: the fixture analogue of the preload sweep.

Every clamp force is scaled by a common factor s; at each level the clamped state is
solved (:mod:`fixstiff.mechanics.statics`, all levels at once) and the stiffness matrix,
stability class and deflections come from the one kernel (:mod:`fixstiff.kernel`).  The
sweep reports where the verdict changes (critical total clamp forces, refined as critical
preloads are), the smallest scale at which each load is held without lift-off -- the
minimum clamping force for the operation -- with friction also the smallest scale at
which no contact slips under each load (docs/equations.md, "Friction"), and the scale at
which a contact's peak pressure first reaches first yield (docs/equations.md, "Clamped
state and loads").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from fixstiff import kernel
from fixstiff.analysis import (
    DOF_NAMES_3D,
    DOF_NAMES_PLANAR,
    default_length,
    first_yield_pressure,
    fixture_kernel,
    gravity_load,
)
from fixstiff.errors import FixtureError
from fixstiff.geometry import contacts as contacts_mod
from fixstiff.linalg import dof_indices
from fixstiff.mechanics import statics
from fixstiff.mechanics.deflection import describe_motion
from fixstiff.model import Fixture
from fixstiff.numerics import bracketed_root
from fixstiff.response import seat
from fixstiff.sweep import CriticalPreload, critical_levels
from fixstiff.tolerances import DEFAULT, Tolerances
from fixstiff.vocabulary import StabilityClass

#: Levels solved at once (bounds the memory of the batched Newton solve).
CHUNK = 1024
#: Relative accuracy of a refined onset scale (lift-off, yield).
ONSET_RTOL = 1e-9


@dataclass(frozen=True)
class ClampSweepResult:
    """A fixture over a range of clamp-force scales.

    Attributes
    ----------
    scales : (n,) float
        Common factors on every clamp force, ascending.
    clamp_force : (n,) float [N]
        Total clamp force at each level.
    eigenvalues, eigenvalues_K1 : (n, dof) float
        Ascending eigenvalues of K~ and K~1 (dimensionless).
    classes : tuple of str
    softest_stiffness : (n,) float [N/m]
        ``k_c lambda_1``: the smallest scaled eigenvalue in physical units (Section V-A).
    clamping_displacement : (n,) float [m]
        Largest point displacement of the part by clamping.
    max_pressure_ratio : (n,) float
        Largest p0 / first-yield pressure over the contacts in the clamped state (NaN
        without Hertz contacts or a known yield strength).
    deflections : dict of str -> (n,) float [m]
        Per load, the linear maximal point deflection (NaN where not stable).
    held : dict of str -> (n,) bool
        Per load, no contact lifts off and an equilibrium exists (nonlinear solve).
    min_scale : dict of str -> float or None
        Per load, the smallest scale in the range at which the load is held (refined to
        :data:`ONSET_RTOL`); None when it is held nowhere in the range.
    no_slip : dict of str -> (n,) bool
        Per load, with friction: ``K + K_t`` positive definite and no frictional contact
        slips under the load (slip factor > 1, the linear frictional response); empty
        without friction.
    min_slip_scale : dict of str -> float or None
        Per load, with friction: the smallest scale in the range from which the load does
        not make the part slip (refined to :data:`ONSET_RTOL`); None when it slips
        everywhere in the range; empty without friction.
    yield_onset : float or None
        The smallest scale at which a peak pressure reaches first yield; None when none
        does in the range.
    critical : tuple of CriticalPreload
        Class changes; their ``preload`` is the total clamp force [N] there.
    dof : tuple of str
    """

    scales: np.ndarray
    clamp_force: np.ndarray
    eigenvalues: np.ndarray
    eigenvalues_K1: np.ndarray
    classes: tuple[str, ...]
    softest_stiffness: np.ndarray
    clamping_displacement: np.ndarray
    max_pressure_ratio: np.ndarray
    deflections: dict[str, np.ndarray]
    held: dict[str, np.ndarray]
    min_scale: dict[str, float | None]
    yield_onset: float | None
    critical: tuple[CriticalPreload, ...]
    dof: tuple[str, ...]
    no_slip: dict[str, np.ndarray] = field(default_factory=dict)
    min_slip_scale: dict[str, float | None] = field(default_factory=dict)


class _Scaled:
    """The clamped fixture at clamp-force scales: a :class:`fixstiff.sweep.Family` over
    the total clamp force [N]."""

    def __init__(self, fixture: Fixture, tol: Tolerances):
        self.fixture = fixture
        self.cs = contacts_mod.build(fixture, tol=tol)
        l_c = fixture.l_c or default_length(fixture, self.cs)
        self.kern = fixture_kernel(fixture, self.cs, l_c, tol)
        g = gravity_load(fixture)
        n = len(dof_indices(fixture.planar))
        self.gravity = np.zeros(n) if g is None else g[dof_indices(fixture.planar)]
        self.total = float(self.cs.clamp_force.sum())
        self.wrenches = np.array([np.asarray(ld.wrench, float) for ld in fixture.loads])
        self.frictional = bool(np.any(self.cs.frictional))

    def clamped(
        self, s: np.ndarray, *, strict: bool = False
    ) -> tuple[statics.ContactModel, statics.Equilibrium]:
        """The seated states at clamp-force scales s (B,) (:func:`fixstiff.response.seat`)."""
        return seat(self.kern, s[:, None] * self.cs.clamp_force, self.gravity, strict=strict)

    def state(self, f: np.ndarray, *, vectors: bool = False) -> kernel.State:
        s = np.atleast_1d(np.asarray(f, float)) / self.total
        _, eq = self.clamped(s, strict=True)
        return kernel.evaluate(self.kern, eq.state.forces, vectors=vectors, grad=eq.state.grad)

    def words(self, vec: np.ndarray) -> str:
        k = self.kern
        return describe_motion(vec * k.length, k.planar, k.origin, float(k.l_c))

    def held(self, m: statics.ContactModel, eq: statics.Equilibrium, j: int) -> np.ndarray:
        """(B,) bool: load j held from the seated states ``eq`` of model ``m``."""
        st = eq.state
        in_contact = (st.forces > 0) & ~self.cs.controlled
        w = self.gravity + self.wrenches[j]
        loaded = statics.solve(
            m,
            np.broadcast_to(w, (len(st.q), len(w))),
            np.nan_to_num(st.q),
            strict=False,
        )
        gap = np.where(in_contact, loaded.state.approach, np.inf)
        return eq.ok & loaded.ok & np.all(np.nan_to_num(gap, nan=-1.0) > 0, axis=1)

    def slip_free(self, st: kernel.State) -> np.ndarray:
        """(B, L) bool: ``K + K_t`` positive definite and no contact slips under load j
        (slip factor > 1) at the states ``st`` (docs/equations.md "Friction")."""
        K_t, k_t = kernel.friction_stiffness(self.kern, st.forces)
        ok = kernel.friction_holds(st, K_t)
        out = np.zeros((len(ok), len(self.wrenches)), bool)
        if np.any(ok) and len(self.wrenches):
            r = kernel.respond_friction(self.kern, st, K_t, k_t, self.wrenches, ok)
            out[ok] = r.slip_factor > 1.0
        return out

    def pressure_ratio(self, eq: statics.Equilibrium) -> np.ndarray:
        """(B,) largest p0 / first-yield pressure in the clamped states."""
        cs, fx = self.cs, self.fixture
        if cs.hertz is None:
            return np.full(len(eq.ok), np.nan)
        delta = cs.law.finv(np.nan_to_num(eq.state.forces))
        ratios = []
        for i, hz in enumerate(cs.hertz):
            if hz is None:  # a flat pad: its rigid-punch edge pressure is singular
                continue
            py = first_yield_pressure(fx.fixels[i].material, fx.part.material)
            if py is None:
                continue
            with np.errstate(invalid="ignore", divide="ignore"):  # p0 = 0/0 at zero force
                p0 = np.nan_to_num(hz.max_pressure(delta[:, i]))
            ratios.append(p0 / py)
        if not ratios:
            return np.full(len(eq.ok), np.nan)
        return np.where(eq.ok, np.max(ratios, axis=0), np.nan)


def clamp_sweep(
    fixture: Fixture,
    scales,
    *,
    progress: Callable[[int, int], None] | None = None,
    tol: Tolerances = DEFAULT,
) -> ClampSweepResult:
    """Stability, deflections, lift-off and yield over clamp-force scales.

    Parameters
    ----------
    fixture : Fixture
        With at least one clamp.
    scales : (n,) array_like
        Factors > 0 on every clamp force (sorted ascending in the result).
    progress : callable(done, total), optional

    Raises
    ------
    FixstiffError
        No clamps, bad scales, or a fixture that cannot be analysed.
    """
    if not fixture.clamps:
        raise FixtureError(
            "a clamp-force sweep needs clamps",
            field="fixels",
            expected="fixels with role: clamp and a force (or sweep the preload instead)",
        )
    s = np.sort(np.atleast_1d(np.asarray(scales, float)).ravel())
    if s.size == 0 or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise FixtureError(
            "clamp-force scales must be finite and > 0",
            field="--clamp-scale",
            value=None if s.size == 0 else float(s.min()),
            expected="factors on every clamp force, e.g. 0.2:3:100",
        )
    fam = _Scaled(fixture, tol)
    names = [ld.name for ld in fixture.loads]
    parts: list[dict[str, np.ndarray]] = []
    for a in range(0, len(s), CHUNK):
        parts.append(_chunk(fam, s[a : a + CHUNK]))
        if progress is not None:
            progress(min(a + CHUNK, len(s)), len(s))
    col = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    cls = col["cls"].astype(int)
    crit = critical_levels(fam, s * fam.total, cls)
    held = {n: col[f"held:{n}"].astype(bool) for n in names}
    no_slip = {n: col[f"slip:{n}"].astype(bool) for n in names if fam.frictional}
    return ClampSweepResult(
        scales=s,
        clamp_force=s * fam.total,
        eigenvalues=col["lam"],
        eigenvalues_K1=col["lam1"],
        classes=tuple(StabilityClass.values()[c] for c in cls),
        softest_stiffness=col["kmin"],
        clamping_displacement=col["disp"],
        max_pressure_ratio=col["ratio"],
        deflections={n: col[f"defl:{n}"] for n in names},
        held=held,
        min_scale={
            n: _onset(fam, s, held[n], partial(_held_at, fam, j=j)) for j, n in enumerate(names)
        },
        yield_onset=_yield_onset(fam, s, col["ratio"]),
        critical=crit,
        dof=DOF_NAMES_PLANAR if fixture.planar else DOF_NAMES_3D,
        no_slip=no_slip,
        min_slip_scale={
            n: _onset(fam, s, no_slip[n], partial(_slip_free_at, fam, j=j))
            for j, n in enumerate(names)
            if fam.frictional
        },
    )


def _chunk(fam: _Scaled, s: np.ndarray) -> dict[str, np.ndarray]:
    m, eq = fam.clamped(s, strict=True)
    st = kernel.evaluate(fam.kern, eq.state.forces, grad=eq.state.grad)
    disp, _ = kernel.displacement(fam.kern, eq.state.q)
    out = {
        "lam": st.eigenvalues,
        "lam1": st.eigenvalues_K1,
        "cls": st.cls,
        "kmin": st.k_c * st.eigenvalues[:, 0],
        "disp": disp,
        "ratio": fam.pressure_ratio(eq),
    }
    stable = st.stable
    defl = np.full((len(s), len(fam.wrenches)), np.nan)
    if np.any(stable) and len(fam.wrenches):
        defl[stable] = kernel.respond(fam.kern, st, fam.wrenches, stable).max_point_deflection
    for j, ld in enumerate(fam.fixture.loads):
        out[f"defl:{ld.name}"] = defl[:, j]
        out[f"held:{ld.name}"] = fam.held(m, eq, j)
    if fam.frictional:
        free = fam.slip_free(st)
        for j, ld in enumerate(fam.fixture.loads):
            out[f"slip:{ld.name}"] = free[:, j]
    return out


def _slip_free_at(fam: _Scaled, x: float, *, j: int) -> bool:
    _, eq = fam.clamped(np.array([x]))
    if not eq.ok[0]:
        return False
    st = kernel.evaluate(fam.kern, eq.state.forces, grad=eq.state.grad)
    return bool(fam.slip_free(st)[0, j])


def _held_at(fam: _Scaled, x: float, *, j: int) -> bool:
    m, eq = fam.clamped(np.array([x]))
    return bool(eq.ok[0] and fam.held(m, eq, j)[0])


def _onset(fam: _Scaled, s: np.ndarray, held: np.ndarray, test: Callable[[float], bool]):
    """The smallest scale in the range from which the load is held: bisection between the
    last level that fails and the first that holds (None: held nowhere)."""
    if not np.any(held):
        return None
    i = int(np.argmax(held))
    if i == 0:
        return float(s[0])
    lo, hi = float(s[i - 1]), float(s[i])
    while hi - lo > ONSET_RTOL * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if test(mid) else (mid, hi)
    return hi


def _yield_onset(fam: _Scaled, s: np.ndarray, ratio: np.ndarray) -> float | None:
    """The smallest scale where the largest pressure ratio reaches 1 (Brent's method)."""
    over = np.nan_to_num(ratio, nan=-np.inf) >= 1.0
    if not np.any(over):
        return None
    i = int(np.argmax(over))
    if i == 0:
        return float(s[0])

    def g(x: float) -> float:
        return float(fam.pressure_ratio(fam.clamped(np.array([x]), strict=True)[1])[0]) - 1.0

    return bracketed_root(g, float(s[i - 1]), float(s[i]), rtol=ONSET_RTOL)


__all__ = ["ClampSweepResult", "clamp_sweep"]
