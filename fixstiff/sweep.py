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

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from dataclasses import replace as dc_replace
from itertools import combinations
from typing import Any, Protocol

import numpy as np

from fixstiff import kernel
from fixstiff.analysis import (
    DOF_NAMES_3D,
    DOF_NAMES_PLANAR,
    default_length,
    fixture_kernel,
    gravity_load,
    solve_preload,
)
from fixstiff.errors import EquilibriumError, FixtureFileError
from fixstiff.geometry import contacts as contacts_mod
from fixstiff.geometry.contacts import ContactSet
from fixstiff.mechanics import contact_models
from fixstiff.mechanics.deflection import describe_motion
from fixstiff.mechanics.stability import CLASSES
from fixstiff.model import Fixture
from fixstiff.numerics import bracketed_root
from fixstiff.tolerances import DEFAULT, Tolerances
from fixstiff.vocabulary import LinearFrom, Model

LINEAR_FROM = LinearFrom.values()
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
    held : dict of str -> (n,) bool
        Per load, every contact's first-order force under it stays positive (False where
        the grasp is not stable).
    lift_off_onset : dict of str -> float [N] or None
        Per load, the smallest preload in the range from which it is held (None: held
        nowhere in the range).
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
    held: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    lift_off_onset: dict[str, float | None] = field(default_factory=dict)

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


# ------------------------------------------------------------------------ the levels
class Family(Protocol):
    """States along one scalar force level f [N]: total preload, total clamp force."""

    def state(self, f: np.ndarray, *, vectors: bool = False) -> kernel.State: ...

    def words(self, vec: np.ndarray) -> str: ...


class _Levels:
    """One fixture's kernel (:mod:`fixstiff.kernel`) and its forces as affine functions of
    the total preload, ``F(f_T) = F_0 + f_T F_1``."""

    def __init__(self, kern: kernel.Kernel, force_map: tuple[np.ndarray, np.ndarray], loads):
        self.kern = kern
        self.F0, self.F1 = force_map
        self.loads = loads
        self.wrenches = np.array([np.asarray(ld.wrench, float) for ld in loads])

    @property
    def planar(self) -> bool:
        return self.kern.planar

    def forces(self, f: np.ndarray) -> np.ndarray:
        """(n, k) contact forces [N] at total preloads ``f`` (n,) [N]."""
        return self.F0 + np.asarray(f, float)[:, None] * self.F1

    def state(self, f: np.ndarray, *, vectors: bool = False) -> kernel.State:
        """The kernel at levels ``f`` (n,) [N]."""
        F = self.forces(f)
        if np.any(F <= 0):
            raise EquilibriumError(
                "a contact force is not positive at this preload",
                field="preload",
                value=float(np.min(f)),
            )
        return kernel.evaluate(self.kern, F, vectors=vectors)

    def evaluate(self, f: np.ndarray) -> dict[str, Any]:
        """Eigenvalues, class indices and deflections at levels ``f`` (n,) [N]."""
        st = self.state(f)
        out = {"lam": st.eigenvalues, "lam1": st.eigenvalues_K1, "cls": st.cls, "defl": {}}
        if self.loads:
            ok = st.stable
            d = np.full((len(f), len(self.loads)), np.nan)
            held = np.zeros((len(f), len(self.loads)), bool)
            if np.any(ok):
                resp = kernel.respond(self.kern, st, self.wrenches, ok)
                d[ok] = resp.max_point_deflection
                held[ok] = np.all(resp.contact_forces > 0, axis=-1)
            out["defl"] = {ld.name: d[:, j] for j, ld in enumerate(self.loads)}
            out["held"] = {ld.name: held[:, j] for j, ld in enumerate(self.loads)}
        return out

    def holds(self, f: float, j: int) -> bool:
        """Load j held at preload f [N] (every first-order contact force positive)."""
        return bool(self.evaluate(np.array([f])).get("held", {}).get(self.loads[j].name, [0])[0])

    def words(self, vec: np.ndarray) -> str:
        """A scaled eigenvector in words (as :func:`analyze` describes it)."""
        k = self.kern
        return describe_motion(vec * k.length, k.planar, k.origin, float(k.l_c))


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
        if m not in Model.values():
            raise FixtureFileError(
                f"unknown contact model {m!r}",
                field="model",
                value=m,
                expected=Model.choices() + " | all",
            )
        if m not in out:
            out.append(m)
    if not out:
        raise FixtureFileError(
            "no contact model given",
            field="model",
            expected=Model.choices() + " | all",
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
        self.surfaces = contacts_mod.locate(fixture, tol)
        self._cs: dict[str, ContactSet] = {}
        self._l_c: float | None = None

    @property
    def l_c(self) -> float:
        """l_c: the fixture's, else the part's size (known once contacts are built)."""
        if self._l_c is None:
            self._l_c = self.fixture.l_c or default_length(
                self.fixture, self.contacts(self.fixture.model)
            )
        return self._l_c

    def contacts(self, model: str) -> ContactSet:
        if model not in self._cs:
            self._cs[model] = contacts_mod.build(
                self.fixture.replace(model=model), self.surfaces, tol=self.tol
            )
        return self._cs[model]

    def kernel(self, cs: ContactSet, model: str) -> _Levels:
        fx = self.fixture.replace(model=model)
        fm = _force_map(fx, cs, self.l_c, float(self.f.max()), self.tol)
        _check_feasible(*fm, self.f, cs.names)
        return _Levels(fixture_kernel(fx, cs, self.l_c, self.tol), fm, fx.loads)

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
                expected=LinearFrom.choices(),
            )
        hz = self.contacts("hertz")
        F = self.kernel(hz, "hertz").forces(np.array([nominal]))[0]
        delta = hz.law.finv(F)
        kappa = F / delta if linear_from == "secant" else hz.law.df(delta)
        cs = dc_replace(hz, law=contact_models.linear(kappa), hertz=None, model="linear")
        return self.kernel(cs, "linear"), kappa, linear_from


# ------------------------------------------------------------------------ the sweep
@dataclass(frozen=True)
class LevelChunk:
    """One model at a run of consecutive levels ``start .. start + len(preloads) - 1``.

    Attributes are those of :class:`SweepResult` at these levels; ``cls`` holds class
    indices into :data:`fixstiff.stability.CLASSES` (int8).
    """

    model: str
    start: int
    preloads: np.ndarray
    eigenvalues: np.ndarray
    eigenvalues_K1: np.ndarray
    cls: np.ndarray
    deflections: dict[str, np.ndarray]
    held: dict[str, np.ndarray]


@dataclass(frozen=True)
class ModelSummary:
    """What one model's sweep says once every level is done: the :class:`SweepResult`
    attributes that are not one value per level (same names and meanings)."""

    model: str
    critical: tuple[CriticalPreload, ...]
    linear_stiffness: np.ndarray | None
    linear_from: str | None
    nominal_preload: float | None
    dof: tuple[str, ...]
    lift_off_onset: dict[str, float | None]


class LogLogSlope:
    """Least-squares slope of log(y) over log(x), fed in chunks (constant memory).

    The slope of the straight-line fit is ``S_xy / S_xx`` with the centred sums
    ``S_xx = sum (x - mean x)^2`` and ``S_xy = sum (x - mean x)(y - mean y)``; chunks are
    merged by the pairwise update of Chan, Golub & LeVeque (1979), eq. (2.1):
    ``S_ab = S_a + S_b + d_x d_y n_a n_b / (n_a + n_b)`` with ``d`` the difference of
    the chunk means (docs/equations.md, "Deflection exponent").  Centring keeps it as
    accurate as a least-squares solve; a running sum of x^2 would cancel.
    """

    def __init__(self) -> None:
        self.n = 0
        self.mx = self.my = self.sxx = self.sxy = 0.0
        self.lo, self.hi = np.inf, -np.inf

    def add(self, x: np.ndarray, y: np.ndarray) -> None:
        """Points with ``x > 0`` and finite ``y > 0``; other y (NaN: not stable) are skipped."""
        ok = np.isfinite(y) & (y > 0)
        if not np.any(ok):
            return
        lx, ly = np.log(x[ok]), np.log(y[ok])
        nb = lx.size
        mxb, myb = float(lx.mean()), float(ly.mean())
        dx, dy = lx - mxb, ly - myb
        sxx, sxy = float(dx @ dx), float(dx @ dy)
        n = self.n + nb
        ex, ey = mxb - self.mx, myb - self.my
        w = self.n * nb / n
        self.sxx += sxx + ex * ex * w
        self.sxy += sxy + ex * ey * w
        self.mx += ex * nb / n
        self.my += ey * nb / n
        self.n = n
        self.lo, self.hi = min(self.lo, float(x[ok].min())), max(self.hi, float(x[ok].max()))

    @property
    def slope(self) -> float:
        """NaN with fewer than two points or a single x."""
        if self.n < 2 or self.hi == self.lo:
            return float("nan")
        return self.sxy / self.sxx


class SweepRun:
    """A sweep evaluated chunk by chunk: memory bounded by the chunk, not the levels.

    Construction checks the preloads and models, locates the contacts and builds every
    model's kernel (and evaluates the two ends of the range, where an overlap is
    largest), so bad input fails before any level is produced.  :meth:`chunks` yields,
    per chunk of levels, one :class:`LevelChunk` per model; after it is exhausted
    :meth:`summaries` and :meth:`comparisons` give what needs every level (critical
    preloads, lift-off onsets, model comparison).  Kept per level: one class index per
    model (1 byte) besides the preloads themselves.  :func:`sweep` is this run collected
    into arrays.
    """

    def __init__(
        self,
        fixture: Fixture,
        preloads,
        *,
        models: str | Sequence[str] | None = None,
        linear_from: str = "secant",
        nominal_preload: float | None = None,
        tol: Tolerances = DEFAULT,
    ):
        f = _check_preloads(preloads)
        self.preloads = f
        self.models = resolve_models(fixture, models)
        setup = _Setup(fixture, f, tol)
        nominal = nominal_preload or fixture.preload or float(np.sqrt(f[0] * f[-1]))
        self._kern: dict[str, _Levels] = {}
        self._spring: dict[str, tuple] = {}
        for m in self.models:
            kappa = src = None
            if m == "linear":
                kern, kappa, src = setup.linear(linear_from, nominal)
            else:
                kern = setup.kernel(setup.contacts(m), m)
            kern.state(f[[0, -1]])  # an overlap past a tip radius fails here, before output
            self._kern[m] = kern
            self._spring[m] = (kappa, src, nominal if src in LINEAR_FROM else None)
        first = self._kern[self.models[0]]
        self.dof = DOF_NAMES_PLANAR if first.planar else DOF_NAMES_3D
        self.loads = tuple(ld.name for ld in first.loads)
        n = len(f)
        self._cls = {m: np.zeros(n, np.int8) for m in self.models}
        self._onset: dict[str, dict[str, int | None]] = {
            m: dict.fromkeys(self.loads) for m in self.models
        }
        self._slopes = {m: {ld: LogLogSlope() for ld in self.loads} for m in self.models}
        self._done = 0

    def chunks(
        self, size: int = CHUNK, progress: Callable[[int, int], None] | None = None
    ) -> Iterator[dict[str, LevelChunk]]:
        """Per chunk of ``size`` levels, ``{model: LevelChunk}``; ``progress(done,
        total)`` after each model's chunk (total = levels x models)."""
        f, total, done = self.preloads, len(self.preloads) * len(self.models), 0
        for i in range(0, len(f), size):
            out = {}
            for m in self.models:
                out[m] = c = self._evaluate(m, i, f[i : i + size])
                done += len(c.preloads)
                if progress is not None:
                    progress(done, total)
            yield out
            self._done = i + len(out[self.models[0]].preloads)

    def _evaluate(self, m: str, start: int, f: np.ndarray) -> LevelChunk:
        p = self._kern[m].evaluate(f)
        cls = np.asarray(p["cls"], np.int8)
        self._cls[m][start : start + len(f)] = cls
        held = p.get("held", {})
        for ld in self.loads:
            if self._onset[m][ld] is None and np.any(held[ld]):
                self._onset[m][ld] = start + int(np.argmax(held[ld]))
            self._slopes[m][ld].add(f, p["defl"][ld])
        return LevelChunk(m, start, f, p["lam"], p["lam1"], cls, p["defl"], held)

    def _check_done(self) -> None:
        if self._done != len(self.preloads):
            raise RuntimeError("the sweep's levels have not all been evaluated (run chunks())")

    def classes(self, model: str) -> np.ndarray:
        """(n,) int8 class indices of every level (after :meth:`chunks`)."""
        self._check_done()
        return self._cls[model]

    def summaries(self) -> dict[str, ModelSummary]:
        """Per model, the critical preloads (Brent on the crossing eigenvalue) and the
        lift-off onsets (bisection), in the order of :attr:`models`."""
        self._check_done()
        f, out = self.preloads, {}
        for m in self.models:
            kern, (kappa, src, nominal) = self._kern[m], self._spring[m]
            onset = {
                ld: _lift_off_onset(kern, f, self._onset[m][ld], j)
                for j, ld in enumerate(self.loads)
            }
            out[m] = ModelSummary(
                m, critical_levels(kern, f, self._cls[m]), kappa, src, nominal, self.dof, onset
            )
        return out

    def comparisons(self, summaries: dict[str, ModelSummary]) -> list[dict[str, Any]]:
        """Per pair of models, the whole-range part of :func:`compare_models`: ``models``,
        ``intervals`` and ``deflection_exponents`` (the per-level ``disagree`` and
        ``deflection_ratio`` come from :func:`pair_levels` on each chunk)."""
        self._check_done()
        out = []
        for na, nb in combinations(self.models, 2):
            ca, cb = self._cls[na], self._cls[nb]
            crit = summaries[na].critical + summaries[nb].critical
            out.append(
                {
                    "models": (na, nb),
                    "intervals": _intervals(self.preloads, na, nb, ca, cb, crit),
                    "deflection_exponents": {
                        m: {ld: s.slope for ld, s in self._slopes[m].items()} for m in (na, nb)
                    },
                }
            )
        return out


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
    run = SweepRun(
        fixture,
        preloads,
        models=models,
        linear_from=linear_from,
        nominal_preload=nominal_preload,
        tol=tol,
    )
    collect = Collector(run)
    for chunk in run.chunks(progress=progress):
        collect.add(chunk)
    return collect.results(run.summaries())


class Collector:
    """Chunks of a :class:`SweepRun` gathered into :class:`SweepResult` arrays."""

    def __init__(self, run: SweepRun):
        self.run = run
        self.parts: dict[str, list[LevelChunk]] = {m: [] for m in run.models}

    def add(self, chunk: dict[str, LevelChunk]) -> None:
        for m, c in chunk.items():
            self.parts[m].append(c)

    def results(self, summaries: dict[str, ModelSummary]) -> dict[str, SweepResult]:
        return {m: _result(self.parts[m], summaries[m], self.run) for m in self.run.models}


def _result(parts: list[LevelChunk], s: ModelSummary, run: SweepRun) -> SweepResult:
    def cat(get):
        return np.concatenate([get(p) for p in parts])

    return SweepResult(
        model=s.model,
        preloads=run.preloads,
        eigenvalues=cat(lambda p: p.eigenvalues),
        classes=tuple(CLASSES[int(c)] for c in run.classes(s.model)),
        deflections={ld: cat(lambda p, ld=ld: p.deflections[ld]) for ld in run.loads},
        critical=s.critical,
        linear_stiffness=s.linear_stiffness,
        linear_from=s.linear_from,
        nominal_preload=s.nominal_preload,
        dof=s.dof,
        eigenvalues_K1=cat(lambda p: p.eigenvalues_K1),
        held={ld: cat(lambda p, ld=ld: p.held[ld]) for ld in run.loads},
        lift_off_onset=s.lift_off_onset,
    )


def _lift_off_onset(kern: _Levels, f: np.ndarray, first: int | None, j: int) -> float | None:
    """The smallest preload [N] in the range from which load j is held -- below it a
    contact's first-order force under the load reaches zero (it lifts off) -- refined by
    bisection to :data:`CRITICAL_RTOL`, from ``first``, the first level at which it is
    held; None when it is held nowhere in the range."""
    if first is None:
        return None
    i = first
    if i == 0:
        return float(f[0])
    lo, hi = float(f[i - 1]), float(f[i])
    while hi - lo > CRITICAL_RTOL * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if kern.holds(mid, j) else (mid, hi)
    return hi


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


def _crossing(kern: Family, which: str, offset: float):
    """g(f) whose root is the class boundary; also returns the crossing eigenvector."""

    def g(x, vector=False):
        st = kern.state(np.array([x]), vectors=vector)
        lam = (st.eigenvalues if which == "K" else st.eigenvalues_K1)[0]
        target = offset * float(st.zero[0])
        if vector:
            vec = st.eigenvectors if which == "K" else st.eigenvectors_K1
            assert vec is not None  # asked for with vectors=True
            return vec[0][:, int(np.argmin(np.abs(lam - target)))]
        return float(lam[0] - target)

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


def critical_levels(kern: Family, f: np.ndarray, cls: np.ndarray) -> tuple[CriticalPreload, ...]:
    """Every class change between neighbouring levels ``f`` (n,) [N] of a family of
    states, refined by Brent's method on the crossing eigenvalue (Section VI)."""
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
            root = bracketed_root(g, lo, hi, rtol=CRITICAL_RTOL)
        mode = kern.words(g(root, vector=True))
        k1_pd = bool(kern.state(np.array([hi])).eigenvalues_K1[0, 0] > 0)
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
def _groups(cls: np.ndarray) -> np.ndarray:
    """Verdict groups (:func:`verdict`) of class indices, vectorised :func:`_group`."""
    c = np.asarray(cls)
    return np.where(c <= 1, _STABLE, np.where(c == 2, _UNSTABLE, _NEUTRAL))


def pair_levels(
    cls_a: np.ndarray, cls_b: np.ndarray, defl_a: dict, defl_b: dict
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Per level, whether two models' verdicts differ, and per load common to both the
    ratio of their deflections (a over b; NaN where either is not stable)."""
    dis = _groups(cls_a) != _groups(cls_b)
    ratio = {}
    for load in defl_a:
        if load in defl_b:
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio[load] = defl_a[load] / defl_b[load]
    return dis, ratio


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
    index = {c: i for i, c in enumerate(CLASSES)}
    out = []
    for (na, a), (nb, b) in combinations(results.items(), 2):
        if a.preloads.shape != b.preloads.shape or not np.allclose(a.preloads, b.preloads):
            raise ValueError(f"{na} and {nb} were swept over different preloads")
        ca = np.array([index[c] for c in a.classes], np.int8)
        cb = np.array([index[c] for c in b.classes], np.int8)
        dis, ratio = pair_levels(ca, cb, a.deflections, b.deflections)
        out.append(
            {
                "models": (na, nb),
                "disagree": dis,
                "intervals": _intervals(a.preloads, na, nb, ca, cb, a.critical + b.critical),
                "deflection_ratio": ratio,
                "deflection_exponents": {na: deflection_exponents(a), nb: deflection_exponents(b)},
            }
        )
    return out


def _intervals(
    f: np.ndarray,
    na: str,
    nb: str,
    ca: np.ndarray,
    cb: np.ndarray,
    critical: tuple[CriticalPreload, ...],
) -> list[dict[str, Any]]:
    """Maximal runs of levels where the verdicts of models ``na`` and ``nb`` (class
    indices ``ca``, ``cb``) differ, with ends at a critical preload inside the gap."""
    dis = _groups(ca) != _groups(cb)
    crit = sorted(c.preload for c in critical)
    out = []
    starts = np.flatnonzero(dis & ~np.r_[False, dis[:-1]])
    stops = np.flatnonzero(dis & ~np.r_[dis[1:], False])
    n = len(f)
    for i, j in zip(starts.tolist(), stops.tolist()):
        start = f[0] if i == 0 else _edge(crit, f[i - 1], f[i])
        stop = f[-1] if j == n - 1 else _edge(crit, f[j], f[j + 1])
        out.append(
            {
                "start": float(start),
                "stop": float(stop),
                "verdicts": {na: CLASSES[int(ca[i])], nb: CLASSES[int(cb[i])]},
            }
        )
    return out


def _edge(crit: list[float], lo: float, hi: float) -> float:
    inside = [c for c in crit if lo <= c <= hi]
    return inside[0] if inside else 0.5 * (lo + hi)


def deflection_exponents(r: SweepResult) -> dict[str, float]:
    """Per load, the least-squares slope of log(max deflection) over log(f_T) where stable
    (:class:`LogLogSlope`)."""
    out = {}
    for load, d in r.deflections.items():
        fit = LogLogSlope()
        fit.add(r.preloads, d)
        out[load] = fit.slope
    return out


__all__ = [
    "Collector",
    "CriticalPreload",
    "LevelChunk",
    "LogLogSlope",
    "ModelSummary",
    "SweepResult",
    "SweepRun",
    "compare_models",
    "critical_preloads",
    "deflection_exponents",
    "pair_levels",
    "resolve_models",
    "sweep",
    "verdict",
]
