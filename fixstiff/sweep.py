"""Preload sweeps (Section VI): scaled eigenvalues, stability class and deflections of a
fixture over a range of total preloads f_T, critical preloads and model comparison
(Section VII).

The geometry of a fixture does not depend on the preload: points, normals, curvature
matrices and the overlap gradients (eq. 8) are computed once (:func:`fixstiff.contacts.build`).
Only the overlaps delta_i, the forces F_i, the stiffnesses f'_i and ``L_Abar`` change, and
:func:`fixstiff.analysis.stiffness_at` evaluates those for all levels at once.  The contact
forces are affine in f_T: ``F = gamma f_T`` (Lemma 4.2), or ``F = F_0 + f_T F_1`` with
gravity (Section IV-D), so one preload solution gives every level.

Each level is scaled as :func:`fixstiff.analysis.analyze` scales it (``k_c`` = the mean
f'_i at that level unless ``fixture.k_c`` is set; ``l_c`` fixed), so the eigenvalues and
classes here are exactly those ``analyze`` reports at the same preload.

Linear springs need a stiffness.  When the fixels carry none, ``sweep`` derives one per
fixel from the Hertz contact at a nominal preload (``linear_from``):

* ``secant`` -- ``kappa_i = F_i / delta_i``: both models have the same overlap at the
  nominal preload (the comparison of Example 9 and eq. 18);
* ``tangent`` -- ``kappa_i = f'_i(delta_i) = 3 F_i / (2 delta_i)``: both have the same
  contact stiffness (the same K1) at the nominal preload.

Nothing here prints; :mod:`fixstiff.cli_sweep` reports and :mod:`fixstiff.plotting` plots.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from dataclasses import replace as dc_replace
from itertools import combinations
from typing import Any

import numpy as np

from fixstiff.analysis import (
    DOF_NAMES_3D,
    DOF_NAMES_PLANAR,
    default_length,
    deflection_points,
    gravity_load,
    solve_preload,
    stiffness_at,
)
from fixstiff.analysis import center_of_mass_offset as p_cm
from fixstiff.errors import EquilibriumError, FixtureFileError
from fixstiff.geometry import contacts as contacts_mod
from fixstiff.geometry.contacts import ContactSet
from fixstiff.linalg import dof_indices, length_scaling
from fixstiff.mechanics import contact_models
from fixstiff.mechanics.deflection import describe_motion, full_twist
from fixstiff.mechanics.overlap import grad_delta
from fixstiff.mechanics.stability import CLASSES, classify_eigenvalues, zero_threshold
from fixstiff.mechanics.stiffness import gravity_hessian
from fixstiff.model import Fixture
from fixstiff.tolerances import DEFAULT, Tolerances

LINEAR_FROM = ("secant", "tangent")
#: Preload levels evaluated at once (bounds the memory of the batched Hessians).
CHUNK = 4096
#: Relative accuracy of a refined critical preload (the root finder's xtol over f_T).
CRITICAL_RTOL = 1e-10

_STABLE, _UNSTABLE, _NEUTRAL = 0, 1, 2  # verdict groups


@dataclass(frozen=True)
class CriticalPreload:
    """A preload at which the stability class changes.

    Attributes
    ----------
    preload : float [N]
        f_T where an eigenvalue of K~ (or of K~1) crosses the zero threshold, refined by
        Brent's method to :data:`CRITICAL_RTOL` relative.
    before, after : str
        Stability classes just below / above (one of :data:`fixstiff.stability.CLASSES`).
    mode : str
        The crossing eigenvector in words (:func:`fixstiff.deflection.describe_motion`).
    description : str
        One sentence, e.g. "stable below 3.21 kN; above it curvature destabilises
        translation along y".
    """

    preload: float
    before: str
    after: str
    mode: str
    description: str


@dataclass(frozen=True)
class SweepResult:
    """One contact model over a range of preloads.

    Attributes
    ----------
    model : str
    preloads : (n,) float [N]
        Total preloads f_T, ascending.
    eigenvalues : (n, dof) float
        Eigenvalues of K~ = S^T K S at each level (ascending, dimensionless).
    classes : tuple of str, length n
        Stability class at each level.
    deflections : dict of str -> (n,) float [m]
        Per load case, the maximal point deflection (NaN where the grasp is not stable).
    critical : tuple of CriticalPreload
        Every class change inside the range, ascending.
    linear_stiffness : (k,) float [N/m] or None
        Spring stiffnesses used by model ``linear``.
    linear_from : str or None
        Where they came from: ``user`` (the fixels' own), ``secant`` or ``tangent``
        (derived from Hertz at :attr:`nominal_preload`); None for other models.
    nominal_preload : float [N] or None
        Preload at which a derived linear stiffness matches Hertz.
    dof : tuple of str
        Names of the eigenvalue's DOF space (``x, y, z, rx, ry, rz`` or ``x, y, theta``).
    eigenvalues_K1 : (n, dof) float
        Eigenvalues of K~1 (ascending).
    """

    model: str
    preloads: np.ndarray
    eigenvalues: np.ndarray
    classes: tuple[str, ...]
    deflections: dict[str, np.ndarray]
    critical: tuple[CriticalPreload, ...]
    linear_stiffness: np.ndarray | None = None
    linear_from: str | None = None
    nominal_preload: float | None = None
    dof: tuple[str, ...] = ()
    eigenvalues_K1: np.ndarray | None = field(default=None, repr=False)

    @property
    def stable(self) -> np.ndarray:
        """(n,) bool -- first- or second-order stable at each level."""
        return np.array([verdict(c) == "stable" for c in self.classes], bool)

    @property
    def critical_values(self) -> list[float]:
        """The critical preloads [N] as plain numbers."""
        return [c.preload for c in self.critical]


def verdict(cls: str) -> str:
    """``stable`` (first- or second-order), ``unstable`` or ``neutral``."""
    return "stable" if cls in CLASSES[:2] else cls


# ----------------------------------------------------------------------- batched kernel
class _Kernel:
    """Everything of one fixture and one contact law that a preload level needs."""

    def __init__(
        self, fixture: Fixture, cs: ContactSet, l_c: float, force_map, tol: Tolerances = DEFAULT
    ):
        self.fixture, self.cs, self.tol = fixture, cs, tol
        self.planar = fixture.planar
        self.dof = dof_indices(self.planar)
        self.l_c = l_c
        self.exact = fixture.curvature == "exact"
        self.grad = grad_delta(cs.p, cs.N)[:, self.dof]
        self.F0, self.F1 = force_map
        self.length = length_scaling(self.planar, l_c)
        self.K_g = np.zeros((len(self.dof),) * 2)
        if gravity_load(fixture) is not None:
            self.K_g = gravity_hessian(fixture.part.mass, fixture.gravity, p_cm(fixture))[
                np.ix_(self.dof, self.dof)
            ]
        self.origin = np.asarray(fixture.part.origin, float)
        self.loads = fixture.loads
        self.points = deflection_points(fixture, cs) if fixture.loads else None
        self._features = None if self.points is None else _point_features(self.points, self.origin)

    def forces(self, f: np.ndarray) -> np.ndarray:
        """(n, k) contact forces [N] at total preloads ``f`` (n,) [N]."""
        return self.F0 + np.asarray(f, float)[:, None] * self.F1

    def matrices(self, f: np.ndarray):
        """Unscaled K and scaled K~, K~1 at levels ``f`` (n,): (n, dof, dof) each."""
        F = self.forces(f)
        if np.any(F <= 0):
            raise EquilibriumError(
                "a contact force is not positive at this preload",
                field="preload",
                value=float(np.min(f)),
            )
        K1, K2, _, df, _ = stiffness_at(self.cs, F, exact=self.exact, grad=self.grad)
        K = K1 + K2 + self.K_g
        k_c = np.broadcast_to(self.fixture.k_c or np.mean(df, axis=-1), F.shape[:1])
        s = self.length / np.sqrt(k_c)[:, None]
        ss = s[:, :, None] * s[:, None, :]
        return K, K * ss, K1 * ss, s

    def evaluate(self, f: np.ndarray, deflections: bool = True) -> dict[str, Any]:
        """Eigenvalues, class indices and deflections at levels ``f`` (n,) [N]."""
        K, Ks, K1s, _ = self.matrices(f)
        lam = np.linalg.eigvalsh(Ks)
        lam1 = np.linalg.eigvalsh(K1s)
        zero = zero_threshold(lam1, lam, self.tol)
        cls = classify_eigenvalues(lam[:, 0], lam1[:, 0], zero)
        out = {"lam": lam, "lam1": lam1, "zero": zero, "cls": cls, "defl": {}}
        if deflections and self.loads:
            ok = cls <= 1
            for ld in self.loads:
                d = np.full(len(f), np.nan)
                if np.any(ok):
                    d[ok] = self._max_deflection(K[ok], np.asarray(ld.wrench, float))
                out["defl"][ld.name] = d
        return out

    def _max_deflection(self, K: np.ndarray, wrench: np.ndarray) -> np.ndarray:
        """Largest ``|v + omega x (x - origin)|`` over the part's points, (n,) [m]."""
        twist = np.linalg.solve(K, np.broadcast_to(wrench, K.shape[:-1])[..., None])[..., 0]
        return _max_displacement(full_twist(twist, self.planar), self._features)

    def words(self, vec: np.ndarray) -> str:
        """A scaled eigenvector in words (as :func:`analyze` describes it)."""
        return describe_motion(vec * self.length, self.planar, self.origin, self.l_c)


def _point_features(points: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """(10, M) features of the points so that ``|v + w x r|^2 = c(t) @ X`` (see
    :func:`_coefficients`); r = points - origin [m]."""
    r = np.asarray(points, float) - origin
    x, y, z = r.T
    return np.vstack([np.ones_like(x), x, y, z, x * x, y * y, z * z, x * y, x * z, y * z])


def _coefficients(t6: np.ndarray) -> np.ndarray:
    """(n, 10) coefficients with ``|v + w x r|^2 = |v|^2 + 2 r.(v x w) + |w|^2 |r|^2 -
    (w.r)^2 = C @ X`` for twists t6 (n, 6) [m, rad]."""
    v, w = t6[:, :3], t6[:, 3:]
    w2 = np.sum(w * w, axis=1)
    wx, wy, wz = w.T
    return np.column_stack(
        [
            np.sum(v * v, axis=1),
            2.0 * np.cross(v, w),
            w2 - wx * wx,
            w2 - wy * wy,
            w2 - wz * wz,
            -2 * wx * wy,
            -2 * wx * wz,
            -2 * wy * wz,
        ]
    )


#: Levels per block of the pruned maximum in :func:`_max_displacement`.
PRUNE_BLOCK = 128


def _max_displacement(t6: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Exact ``max_m |v + w x r_m|`` [m] for twists t6 (n, 6), pruning points per block.

    ``d_m(t) = |B_m t|`` with ``B_m = [I, -r_m^]`` is a seminorm, so for unit twists u, u0
    (rotations weighted by ``l = max |r|``) ``|d_m(u) - d_m(u0)| <= ||B_m|| |u - u0|`` and
    ``||B_m|| = sqrt(1 + |r_m|^2 / l^2)``.  In a block of levels around u0 a point can be
    the farthest only if ``d_m(u0) + ||B_m|| eps >= min_i d_m*(u_i)`` (m* the farthest at
    u0, eps the block's largest ``|u_i - u0|``); the maximum is taken exactly over those.
    """
    r2 = X[4] + X[5] + X[6]
    ell = float(np.sqrt(r2.max())) or 1.0
    L = np.sqrt(1.0 + r2 / ell**2)
    wt = np.r_[np.ones(3), np.full(3, ell)]
    out = np.empty(len(t6))
    for i in range(0, len(t6), PRUNE_BLOCK):
        t = t6[i : i + PRUNE_BLOCK]
        size = np.linalg.norm(t * wt, axis=1)
        u = t / np.where(size > 0, size, 1.0)[:, None]
        u0 = u[len(u) // 2]
        d0 = np.sqrt(np.maximum(_coefficients(u0[None]) @ X, 0.0))[0]
        eps = float(np.max(np.linalg.norm((u - u0) * wt, axis=1)))
        m_star = int(np.argmax(d0))
        lower = np.sqrt(np.maximum(_coefficients(u) @ X[:, m_star], 0.0)).min()
        keep = d0 + L * eps >= lower
        d2 = (_coefficients(u) @ X[:, keep]).max(axis=1)
        out[i : i + PRUNE_BLOCK] = size * np.sqrt(np.maximum(d2, 0.0))
    return out


# ------------------------------------------------------------------ forces and contacts
def _force_map(
    fixture: Fixture, cs: ContactSet, l_c: float, f_ref: float, tol: Tolerances
) -> tuple[np.ndarray, np.ndarray]:
    """(F_0, F_1) with ``F(f_T) = F_0 + f_T F_1`` [N, 1] (exact: the map is affine)."""
    if fixture.forces is not None:
        if gravity_load(fixture) is not None:
            raise EquilibriumError(
                "cannot sweep measured contact forces under gravity: scaling them breaks "
                "equilibrium with the weight",
                field="preload.forces",
                hint="give a total preload instead (preload: f_T), or drop gravity",
            )
        F = np.asarray(fixture.forces, float)
        return np.zeros_like(F), F / F.sum()
    f_ref = 1.0 if not np.isfinite(f_ref) or f_ref <= 0 else f_ref
    a, _ = solve_preload(fixture.replace(preload=f_ref), cs, l_c, tol)
    if a.source == "gravity":
        raise EquilibriumError(
            "the part's weight alone fixes the contact forces: there is no preload to sweep",
            field="preload",
            hint="remove gravity or add a clamp whose force is free",
        )
    if gravity_load(fixture) is None:
        return np.zeros_like(a.forces), np.asarray(a.gamma, float)
    b, _ = solve_preload(fixture.replace(preload=2.0 * f_ref), cs, l_c, tol)
    F1 = (b.forces - a.forces) / f_ref
    return a.forces - f_ref * F1, F1


def _check_feasible(F0: np.ndarray, F1: np.ndarray, f: np.ndarray, names) -> None:
    """Every force positive over the range; else name the smallest feasible preload."""
    F = F0 + f.min() * F1
    if np.all(F > 0):
        return
    with np.errstate(divide="ignore", invalid="ignore"):
        need = np.where(F1 > 0, -F0 / F1, np.inf)
    bad = F <= 0
    i = int(np.flatnonzero(bad)[np.argmax(need[bad])])
    from fixstiff.units import format_quantity

    start = float(np.max(need[bad]))
    raise EquilibriumError(
        f"at f_T = {format_quantity(float(f.min()), 'N')} contact {names[i]} would have to "
        "pull (the weight takes more than the preload gives)",
        field="preload",
        value=float(f.min()),
        expected=(
            f"a sweep starting above {format_quantity(start, 'N')}"
            if np.isfinite(start)
            else "contacts that can hold the weight at any preload"
        ),
    )


def _stiffness_of(fixture: Fixture, kind: str) -> bool:
    """Do all fixels carry a stiffness usable by model ``kind`` (linear | power)?"""
    if kind == "linear":
        return all(f.stiffness is not None and np.isscalar(f.stiffness) for f in fixture.fixels)
    return all(f.stiffness is not None and not np.isscalar(f.stiffness) for f in fixture.fixels)


def resolve_models(fixture: Fixture, models: str | Sequence[str] | None) -> list[str]:
    """The model names a sweep runs: None -> the fixture's; ``"all"`` -> hertz, linear
    and power (power only where every fixel has ``{c, p}``); a comma list; a sequence."""
    if models is None:
        return [fixture.model]
    if isinstance(models, str):
        if models.strip() == "all":
            out = ["hertz", "linear"]
            return out + (["power"] if _stiffness_of(fixture, "power") else [])
        models = [m.strip() for m in models.split(",") if m.strip()]
    out = []
    for m in models:
        if m not in contact_models.MODELS:
            raise FixtureFileError(
                f"unknown contact model {m!r}",
                field="model",
                value=m,
                expected=" | ".join(contact_models.MODELS) + " | all",
            )
        if m not in out:
            out.append(m)
    if not out:
        raise FixtureFileError(
            "no contact model given",
            field="model",
            expected=" | ".join(contact_models.MODELS) + " | all",
        )
    return out


def _check_preloads(preloads) -> np.ndarray:
    f = np.sort(np.atleast_1d(np.asarray(preloads, float)).ravel())
    if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise FixtureFileError(
            "preloads must be finite and > 0",
            field="preload",
            value=None if f.size == 0 else float(f.min()),
            expected="one or more total preloads f_T > 0 N",
        )
    return f


class _Setup:
    """Contacts located once; one kernel per model."""

    def __init__(self, fixture: Fixture, f: np.ndarray, tol: Tolerances):
        self.fixture, self.f, self.tol = fixture, f, tol
        self.surfaces = contacts_mod.locate(fixture)
        self._cs: dict[str, ContactSet] = {}
        self.l_c = None

    def contacts(self, model: str) -> ContactSet:
        if model not in self._cs:
            self._cs[model] = contacts_mod.build(self.fixture.replace(model=model), self.surfaces)
            if self.l_c is None:
                self.l_c = self.fixture.l_c or default_length(self.fixture, self._cs[model])
        return self._cs[model]

    def kernel(self, cs: ContactSet, model: str) -> _Kernel:
        fx = self.fixture.replace(model=model)
        fm = _force_map(fx, cs, self.l_c, float(self.f.max()), self.tol)
        _check_feasible(*fm, self.f, cs.names)
        return _Kernel(fx, cs, self.l_c, fm, self.tol)

    def linear(self, linear_from: str, nominal: float):
        """Kernel of linear springs: the fixels' own or derived from Hertz at ``nominal``."""
        if _stiffness_of(self.fixture, "linear"):
            cs = self.contacts("linear")
            return self.kernel(cs, "linear"), cs.law.c.copy(), "user"
        if linear_from not in LINEAR_FROM:
            raise FixtureFileError(
                f"unknown linear_from {linear_from!r}",
                field="linear_from",
                value=linear_from,
                expected=" | ".join(LINEAR_FROM),
            )
        hz = self.contacts("hertz")
        F = self.kernel(hz, "hertz").forces(np.array([nominal]))[0]
        delta = hz.law.finv(F)
        kappa = F / delta if linear_from == "secant" else hz.law.df(delta)
        cs = dc_replace(hz, law=contact_models.linear(kappa), hertz=None, model="linear")
        return self.kernel(cs, "linear"), kappa, linear_from


# ------------------------------------------------------------------------ the sweep
def sweep(
    fixture: Fixture,
    preloads,
    *,
    models: str | Sequence[str] | None = None,
    linear_from: str = "secant",
    nominal_preload: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    tol: Tolerances = DEFAULT,
) -> dict[str, SweepResult]:
    """Scaled eigenvalues, stability and deflections over a range of total preloads.

    Parameters
    ----------
    fixture : Fixture
        Its ``preload`` is ignored except as the default nominal preload.
    preloads : (n,) array_like [N]
        Total preloads f_T > 0 (sorted ascending in the result).
    models : None, str or sequence of str
        None: the fixture's model.  ``"hertz,linear"``, ``["hertz", "power"]`` or
        ``"all"`` (see :func:`resolve_models`).
    linear_from : {"secant", "tangent"}
        How model ``linear`` gets a stiffness when the fixels carry none (module docs).
    nominal_preload : float [N], optional
        Where the derived spring matches Hertz; default ``fixture.preload``, else the
        geometric mean of the range.
    progress : callable(done, total), optional
        Called after each chunk of levels (total = levels x models).

    Returns
    -------
    dict of str -> SweepResult
        In the order of ``models``.

    Raises
    ------
    FixstiffError
        Bad preloads, a model without the stiffness it needs, contact forces that are
        not positive somewhere in the range, an overlap exceeding a tip radius.
    """
    f = _check_preloads(preloads)
    names = resolve_models(fixture, models)
    setup = _Setup(fixture, f, tol)
    nominal = nominal_preload or fixture.preload or float(np.sqrt(f[0] * f[-1]))
    total, done, out = len(f) * len(names), 0, {}

    def tick(n):
        nonlocal done
        done += n
        if progress is not None:
            progress(done, total)

    for m in names:
        kappa = src = None
        if m == "linear":
            kern, kappa, src = setup.linear(linear_from, nominal)
        else:
            kern = setup.kernel(setup.contacts(m), m)
        out[m] = _run(kern, f, m, tick, kappa, src, nominal if src in LINEAR_FROM else None)
    return out


def _run(kern: _Kernel, f: np.ndarray, model: str, tick, kappa, src, nominal) -> SweepResult:
    parts = []
    for i in range(0, len(f), CHUNK):
        parts.append(kern.evaluate(f[i : i + CHUNK]))
        tick(len(parts[-1]["cls"]))
    lam = np.concatenate([p["lam"] for p in parts])
    lam1 = np.concatenate([p["lam1"] for p in parts])
    cls = np.concatenate([p["cls"] for p in parts])
    defl = {ld.name: np.concatenate([p["defl"][ld.name] for p in parts]) for ld in kern.loads}
    crit = _critical(kern, f, cls)
    dof = DOF_NAMES_PLANAR if kern.planar else DOF_NAMES_3D
    return SweepResult(
        model=model,
        preloads=f,
        eigenvalues=lam,
        classes=tuple(CLASSES[int(c)] for c in cls),
        deflections=defl,
        critical=crit,
        linear_stiffness=kappa,
        linear_from=src,
        nominal_preload=nominal,
        dof=dof,
        eigenvalues_K1=lam1,
    )


# ------------------------------------------------------------------ critical preloads
def _group(c: int) -> int:
    return _STABLE if c <= 1 else (_UNSTABLE if c == 2 else _NEUTRAL)


def _boundary(a: int, b: int) -> tuple[str, float]:
    """Which eigenvalue crosses between classes a and b, and at which multiple of the
    zero threshold: ("K", 0) smallest of K~ through 0, ("K", +-1) through +-zero,
    ("K1", 1) smallest of K~1 through +zero."""
    ga, gb = _group(a), _group(b)
    if ga == gb:
        return "K1", 1.0
    if {ga, gb} == {_STABLE, _UNSTABLE}:
        return "K", 0.0
    return "K", (1.0 if _STABLE in (ga, gb) else -1.0)


def _crossing(kern: _Kernel, which: str, offset: float):
    """g(f) whose root is the class boundary; also returns the crossing eigenvector."""

    def g(x, vector=False):
        _, Ks, K1s, _ = kern.matrices(np.array([x]))
        M = (Ks if which == "K" else K1s)[0]
        zero = float(
            zero_threshold(np.linalg.eigvalsh(K1s[0]), np.linalg.eigvalsh(Ks[0]), kern.tol)
        )
        if vector:
            lam, vec = np.linalg.eigh(M)
            return vec[:, int(np.argmin(np.abs(lam - offset * zero)))]
        return float(np.linalg.eigvalsh(M)[0] - offset * zero)

    return g


def _transitions(cls: np.ndarray) -> list[tuple[int, int]]:
    """Index pairs (i, j) of levels between which the class changes.  A neutral run
    between a stable and an unstable level (a sample that hit the crossing) is one change."""
    runs = np.flatnonzero(np.r_[True, cls[1:] != cls[:-1]])  # first index of each run
    ends = np.r_[runs[1:] - 1, len(cls) - 1]
    out, k = [], 0
    while k < len(runs) - 1:
        i, j = ends[k], runs[k + 1]
        if (
            cls[j] == 3
            and k + 2 < len(runs)
            and {_group(cls[i]), _group(cls[runs[k + 2]])} == {_STABLE, _UNSTABLE}
        ):
            out.append((int(i), int(runs[k + 2])))
            k += 2
            continue
        out.append((int(i), int(j)))
        k += 1
    return out


def _critical(kern: _Kernel, f: np.ndarray, cls: np.ndarray) -> tuple[CriticalPreload, ...]:
    from scipy.optimize import brentq

    out = []
    for i, j in _transitions(cls):
        a, b = int(cls[i]), int(cls[j])
        which, offset = _boundary(a, b)
        g = _crossing(kern, which, offset)
        lo, hi = float(f[i]), float(f[j])
        ga, gb = g(lo), g(hi)
        if ga == 0.0 or gb == 0.0 or np.sign(ga) == np.sign(gb):
            root = lo if ga == 0.0 else hi
        else:
            root = brentq(g, lo, hi, xtol=CRITICAL_RTOL * lo, rtol=CRITICAL_RTOL, maxiter=200)
        mode = kern.words(g(root, vector=True))
        k1_pd = bool(np.linalg.eigvalsh(kern.matrices(np.array([hi]))[2][0])[0] > 0)
        out.append(
            CriticalPreload(
                root,
                CLASSES[a],
                CLASSES[b],
                mode,
                describe_critical(root, CLASSES[a], CLASSES[b], mode, k1_pd),
            )
        )
    return tuple(out)


def _words(cls: str) -> str:
    return {
        "first-order-stable": "first-order stable",
        "second-order-stable": "second-order stable",
    }.get(cls, cls)


def describe_critical(f: float, before: str, after: str, mode: str, k1_pd: bool) -> str:
    """One sentence for a class change at preload ``f`` [N] (increasing preload).

    ``k1_pd``: K~1 is positive definite above ``f`` (then only curvature can destabilise).
    """
    from fixstiff.units import format_quantity

    at = format_quantity(f, "N")
    vb, va = verdict(before), verdict(after)
    if vb == va:
        return f"{_words(before)} below {at}; above it {_words(after)} ({mode})"
    if vb == "stable" and va == "unstable":
        why = f"curvature destabilises {mode}" if k1_pd else f"the part escapes by {mode}"
        return f"stable below {at}; above it {why}"
    if vb == "unstable" and va == "stable":
        how = "the contact stiffness holds" if k1_pd else "curvature stabilises"
        return f"unstable below {at} (the part escapes by {mode}); above it {how} it"
    if va == "neutral":
        return f"{vb} below {at}; above it {mode} is free (neutral)"
    return f"neutral below {at} ({mode} is free); above it {va}"


def critical_preloads(
    fixture: Fixture,
    f_min: float,
    f_max: float,
    *,
    model: str | None = None,
    n: int = 200,
    log: bool = True,
    tol: Tolerances = DEFAULT,
) -> tuple[CriticalPreload, ...]:
    """Every preload in ``[f_min, f_max]`` [N] where the stability class changes.

    The range is sampled at ``n`` levels (geometric spacing with ``log``), and each class
    change between neighbours is refined by Brent's method; two changes closer together
    than the sampling step can be missed.  ``model`` defaults to the fixture's.
    """
    if not (0 < f_min < f_max) or not np.isfinite(f_max) or n < 2:
        raise FixtureFileError(
            "need 0 < f_min < f_max and n >= 2", field="preload", value=(f_min, f_max, n)
        )
    f = np.geomspace(f_min, f_max, n) if log else np.linspace(f_min, f_max, n)
    res = sweep(fixture.replace(loads=()), f, models=[model or fixture.model], tol=tol)
    return next(iter(res.values())).critical


# ------------------------------------------------------------------ model comparison
def compare_models(results: dict[str, SweepResult]) -> list[dict[str, Any]]:
    """Where different contact models disagree (Section VII), pair by pair.

    Parameters
    ----------
    results : dict of str -> SweepResult
        From one :func:`sweep` (same preload levels).

    Returns
    -------
    list of dict, one per pair ``(a, b)`` in the order of ``results``, with keys

    ``models`` : (str, str)
    ``disagree`` : (n,) bool -- the verdicts (stable / unstable / neutral) differ
    ``intervals`` : list of dict ``{"start": N, "stop": N, "verdicts": {a: cls, b: cls}}``
        -- maximal preload intervals of disagreement, with ends at the models' critical
        preloads (or the ends of the range)
    ``deflection_ratio`` : dict of load -> (n,) float -- deflection of a over that of b
        (NaN where either is not stable)
    ``deflection_exponents`` : dict of model -> dict of load -> float -- slope of
        log(deflection) against log(f_T) over the stable levels (Example 8: Hertz -1/3,
        linear about 0); NaN with fewer than two stable levels
    """
    out = []
    for (na, a), (nb, b) in combinations(results.items(), 2):
        if a.preloads.shape != b.preloads.shape or not np.allclose(a.preloads, b.preloads):
            raise ValueError(f"{na} and {nb} were swept over different preloads")
        va = np.array([verdict(c) for c in a.classes])
        vb = np.array([verdict(c) for c in b.classes])
        dis = va != vb
        ratio = {}
        for load in a.deflections:
            if load in b.deflections:
                with np.errstate(invalid="ignore", divide="ignore"):
                    ratio[load] = a.deflections[load] / b.deflections[load]
        out.append(
            {
                "models": (na, nb),
                "disagree": dis,
                "intervals": _intervals(a, b, dis),
                "deflection_ratio": ratio,
                "deflection_exponents": {na: deflection_exponents(a), nb: deflection_exponents(b)},
            }
        )
    return out


def _intervals(a: SweepResult, b: SweepResult, dis: np.ndarray) -> list[dict[str, Any]]:
    f = a.preloads
    crit = sorted(a.critical_values + b.critical_values)
    out = []
    i, n = 0, len(f)
    while i < n:
        if not dis[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and dis[j + 1]:
            j += 1
        start = f[0] if i == 0 else _edge(crit, f[i - 1], f[i])
        stop = f[-1] if j == n - 1 else _edge(crit, f[j], f[j + 1])
        out.append(
            {
                "start": float(start),
                "stop": float(stop),
                "verdicts": {a.model: a.classes[i], b.model: b.classes[i]},
            }
        )
        i = j + 1
    return out


def _edge(crit: list[float], lo: float, hi: float) -> float:
    inside = [c for c in crit if lo <= c <= hi]
    return inside[0] if inside else 0.5 * (lo + hi)


def deflection_exponents(r: SweepResult) -> dict[str, float]:
    """Per load, the least-squares slope of log(max deflection) over log(f_T) where stable."""
    out = {}
    for load, d in r.deflections.items():
        ok = np.isfinite(d) & (d > 0)
        if np.count_nonzero(ok) < 2 or np.ptp(r.preloads[ok]) == 0:
            out[load] = float("nan")
            continue
        out[load] = float(np.polyfit(np.log(r.preloads[ok]), np.log(d[ok]), 1)[0])
    return out


__all__ = [
    "CriticalPreload",
    "SweepResult",
    "compare_models",
    "critical_preloads",
    "deflection_exponents",
    "resolve_models",
    "sweep",
    "verdict",
]
