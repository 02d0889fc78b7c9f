"""Fixture layout optimisation (``fixstiff optimize``): move the fixels the file's
``optimize:`` section names, each over its region, to improve one objective subject to
the file's requirements.

Every trial layout is the file's fixture with the moved fixels' points replaced
(``Fixture.replace``), analysed by :func:`fixstiff.analysis.analyze` and checked by
:func:`fixstiff.check.evaluate` -- the pipeline ``analyze`` and ``check`` run, not a second
one.  The search is scipy's differential evolution (Storn and Price, J. Global Optim.
11, 1997) with Lampinen's constraint handling (scipy's ``constraints=``): a layout that
meets the requirements beats one that does not, and of two that do not, the one with the
smaller violation wins.  The violation of a layout (docs/equations.md, "Layout
optimisation") is

* ``REGION + d`` when a trial point leaves its region by ``d`` (a distance over l or an
  angle in rad) -- such a layout is not analysed;
* ``UNANALYSABLE`` when the analysis refuses the layout (a point on an edge, a contact
  that cannot carry its load);
* the sum over failed requirements of the relative gap ``|value - limit| / |limit|``
  (capped at 1; 1 for a rule without a number, such as a stability class), at least
  :data:`FAILED_RULE`, plus 1 when the objective itself is not defined (a deflection of
  a layout that is not stable).

The search is serial (``workers=1``) with ``updating="immediate"``, so a seed gives one
result.  The initial layout is a member of the first population, so the best layout is
never worse than the file's.  The best layout is written back into the file's text
(:func:`fixstiff.io.layout.rewrite`), parsed and analysed again: the reported best
objective is that of the written file.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from fixstiff.errors import FixstiffError
from fixstiff.io.fixture_file import FixtureDocument, parse_fixture
from fixstiff.io.optimize_spec import OptimizeSpec
from fixstiff.model import Fixture
from fixstiff.tolerances import DEFAULT, Tolerances
from fixstiff.vocabulary import Objective

log = logging.getLogger(__name__)

#: Violation of a layout whose trial point left its region (plus how far it left).
REGION = 10.0
#: Violation of a layout the analysis refuses.
UNANALYSABLE = 10.0
#: Least violation of a failed requirement (a rule that fails at its limit still fails).
FAILED_RULE = 1e-9
#: Violation added when the objective is not defined for the layout.
NO_OBJECTIVE = 1.0

#: Unit of each objective's value, for reports.
UNITS: dict[str, str] = {
    Objective.MIN_SCALED_EIGENVALUE: "",
    Objective.MAX_DEFLECTION: "m",
    Objective.MAX_LOCATING_ERROR: "m",
}


def sense(objective: str) -> float:
    """+1 where the objective is lowered, -1 where it is raised (the eigenvalue)."""
    return -1.0 if objective == Objective.MIN_SCALED_EIGENVALUE else 1.0


def objective_value(analysis: Any, objective: str) -> float:
    """The objective of an analysis (NaN where it is not defined).

    * ``min_scaled_eigenvalue``: the smallest eigenvalue of the scaled K~ (Section V-A),
      as ``analyze`` reports it;
    * ``max_deflection``: the largest point deflection over the load cases [m], each as
      the ``max_deflection`` requirement measures it (:func:`fixstiff.check.compared_deflection`:
      ``K^-1 w``, or the nonlinear deflection where the load is not small; Section VI;
      NaN when K is not positive definite or a load is not held);
    * ``max_locating_error``: the worst-case point error over the locators' tolerance box
      [m] (Asada and By; NaN when the location is not deterministic).
    """
    if objective == Objective.MIN_SCALED_EIGENVALUE:
        return float(analysis.stability.eigenvalues[0])
    if objective == Objective.MAX_DEFLECTION:
        from fixstiff.check import compared_deflection

        if not analysis.loads or not all(d.holds for d in analysis.loads):
            return math.nan
        return max(compared_deflection(d) for d in analysis.loads)
    loc = analysis.locating
    if loc is None or loc.worst_point_error is None:
        return math.nan
    return float(loc.worst_point_error)


def rule_violation(result: Any) -> float:
    """How far a failed :class:`fixstiff.check.RuleResult` misses its limit (0 if passed)."""
    if result.passed:
        return 0.0
    v, lim = result.measured, result.limit
    numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (v, lim))
    if not numeric or not (math.isfinite(v) and math.isfinite(lim)):
        return 1.0
    gap = abs(v - lim) / (abs(lim) if lim != 0 else 1.0)
    return min(max(gap, FAILED_RULE), 1.0)


@dataclass(frozen=True)
class Evaluation:
    """One trial layout.

    Attributes
    ----------
    points : (m, 3) float [m]
        The moved fixels' points, in region order (NaN where none could be placed).
    value : float
        The objective (NaN where not defined or not analysed).
    violation : float
        0 for a layout that meets every requirement (see the module docstring).
    failed : tuple of str
        The failed requirements, or why the layout is infeasible.
    """

    points: np.ndarray
    value: float
    violation: float
    failed: tuple[str, ...]

    @property
    def feasible(self) -> bool:
        return self.violation == 0.0


def moved_fixture(fixture: Fixture, spec: OptimizeSpec, points: np.ndarray) -> Fixture:
    """The fixture with each region's fixel at its row of ``points`` (m, 3) [m]."""
    fixels = list(fixture.fixels)
    for region, p in zip(spec.regions, points, strict=True):
        fixels[region.index] = replace(fixels[region.index], point=np.asarray(p, float))
    return fixture.replace(fixels=tuple(fixels))


def evaluate_fixture(
    fixture: Fixture, requirements: dict, objective: str, tol: Tolerances = DEFAULT
) -> tuple[float, float, tuple[str, ...], Any]:
    """Analyse and check one layout: (objective, violation, failed rules, analysis)."""
    from fixstiff.analysis import analyze
    from fixstiff.check import evaluate, loads_held

    try:
        an = analyze(fixture, tol=tol)
        results = (*evaluate(an, requirements, tol=tol), *loads_held(an))
    except FixstiffError as err:
        return math.nan, UNANALYSABLE, (f"not analysable: {err.message}",), None
    value = objective_value(an, objective)
    failed = tuple(r.rule for r in results if not r.passed)
    # a pad or line off its face is not the layout its law describes: infeasible
    failed += tuple(f"{name}: footprint off its face" for name in an.overhanging)
    gaps = sum(rule_violation(r) for r in results) + (0.0 if math.isfinite(value) else NO_OBJECTIVE)
    gaps += float(len(an.overhanging))
    # squashed below UNANALYSABLE: many failed rules (one per load each) must not rank an
    # analysed layout behind a refused one; 0 stays 0 and the order of gaps is kept
    violation = UNANALYSABLE * gaps / (1.0 + gaps)
    if not math.isfinite(value):
        failed += (f"no {objective}",)
    return value, violation, failed, an


class _Search:
    """The objective and the constraint of the search, each layout analysed once."""

    def __init__(
        self,
        doc: FixtureDocument,
        spec: OptimizeSpec,
        tol: Tolerances,
        progress: Callable[[int, int | None], None] | None,
        total: int,
    ) -> None:
        self.doc, self.spec, self.tol = doc, spec, tol
        self.progress, self.total = progress, total
        self.cache: dict[bytes, Evaluation] = {}
        self.sizes = [len(g.lower) for g in spec.regions]

    def split(self, x: np.ndarray) -> list[np.ndarray]:
        return np.split(np.asarray(x, float), np.cumsum(self.sizes)[:-1])

    def __call__(self, x: np.ndarray) -> Evaluation:
        key = np.asarray(x, float).tobytes()
        hit = self.cache.get(key)
        if hit is not None:
            return hit
        ev = self._evaluate(x)
        self.cache[key] = ev
        if self.progress is not None:
            self.progress(len(self.cache), self.total)
        return ev

    def _evaluate(self, x: np.ndarray) -> Evaluation:
        placed = [g.place(xi) for g, xi in zip(self.spec.regions, self.split(x), strict=True)]
        points = np.array([np.full(3, np.nan) if p.point is None else p.point for p in placed])
        outside = sum(p.violation for p in placed)
        if outside > 0:
            reasons = tuple(
                f"{g.fixel}: {p.reason}"
                for g, p in zip(self.spec.regions, placed, strict=True)
                if p.violation > 0
            )
            return Evaluation(points, math.nan, REGION + outside, reasons)
        fixture = moved_fixture(self.doc.fixture, self.spec, points)
        value, violation, failed, _ = evaluate_fixture(
            fixture, self.doc.requirements, self.spec.objective, self.tol
        )
        return Evaluation(points, value, violation, failed)

    def energy(self, x: np.ndarray) -> float:
        ev = self(x)
        return sense(self.spec.objective) * ev.value if ev.feasible else math.inf

    def violation(self, x: np.ndarray) -> float:
        return self(x).violation


@dataclass(frozen=True)
class Move:
    """Where one fixel went.

    Attributes
    ----------
    fixel : str
        Its name, as written.
    region : str
        ``points``, ``box`` or ``face``.
    initial, best : (3,) float [m]
        Its point in the file and in the best layout.
    distance : float [m]
    """

    fixel: str
    region: str
    initial: np.ndarray
    best: np.ndarray
    distance: float


@dataclass(frozen=True)
class OptimizeResult:
    """What :func:`optimize` found.

    Attributes
    ----------
    objective : str
    initial, best : Evaluation
        The file's layout and the best one (the written file's, parsed and analysed).
    moves : tuple of Move
    text : str
        The best layout as fixture-file text (the original with the points replaced).
    document : FixtureDocument
        ``text`` parsed.
    analysis : fixstiff.analysis.Analysis or None
        The best layout's analysis.
    evaluations : int
        Layouts analysed (or refused for leaving their region).
    generations : int
    seed, maxiter, popsize : int
    message : str
        scipy's reason for stopping.
    """

    objective: str
    initial: Evaluation
    best: Evaluation
    moves: tuple[Move, ...]
    text: str
    document: FixtureDocument
    analysis: Any
    evaluations: int
    generations: int
    seed: int
    maxiter: int
    popsize: int
    message: str

    @property
    def improvement(self) -> float:
        """Best minus initial objective, positive when it improved (raised eigenvalue,
        lowered deflection or error); NaN when either is undefined."""
        return sense(self.objective) * (self.initial.value - self.best.value)


def optimize(
    doc: FixtureDocument,
    text: str,
    spec: OptimizeSpec,
    *,
    output: str | Path,
    progress: Callable[[int, int | None], None] | None = None,
    tol: Tolerances = DEFAULT,
) -> OptimizeResult:
    """Search the layout of ``spec``'s fixels over their regions.

    Parameters
    ----------
    doc : FixtureDocument
        The parsed file (``load_fixture``).
    text : str
        Its text (the best layout is written into it).
    spec : OptimizeSpec
        :func:`fixstiff.io.optimize_spec.read_optimize` of the file; its seed, maxiter and
        popsize drive the search.
    output : path-like
        Where the best layout will be written: its name and directory are those the new
        text is parsed with (relative part files are re-based to it).  Nothing is written.
    progress : callable(done, total), optional
        Called after each new layout is evaluated.
    tol : Tolerances

    Returns
    -------
    OptimizeResult
    """
    from scipy.optimize import NonlinearConstraint, differential_evolution

    lower = np.concatenate([g.lower for g in spec.regions])
    upper = np.concatenate([g.upper for g in spec.regions])
    integral = np.concatenate([g.integral for g in spec.regions])
    n = len(lower)
    # scipy's population is popsize x variables, at least 5 members
    total = (spec.maxiter + 1) * max(5, spec.popsize * n)
    search = _Search(doc, spec, tol, progress, total)
    initial_points = np.array([doc.fixture.fixels[g.index].point for g in spec.regions], float)
    x0 = np.concatenate([g.encode(p) for g, p in zip(spec.regions, initial_points, strict=True)])
    initial = _initial(doc, spec, initial_points, tol)
    res = differential_evolution(
        search.energy,
        bounds=list(zip(lower, upper, strict=True)),
        constraints=NonlinearConstraint(search.violation, -np.inf, 0.0),
        integrality=integral,
        x0=x0,
        seed=spec.seed,
        maxiter=spec.maxiter,
        popsize=spec.popsize,
        tol=spec.tol,
        polish=False,
        updating="immediate",
        workers=1,
        init="latinhypercube",
    )
    found = search(res.x)
    # the file's own layout may beat every trial (x0 is re-encoded, e.g. clipped to a box)
    best_points = found.points if _better(found, initial, spec.objective) else initial_points
    out = Path(output)
    new_text = _layout_text(doc, text, spec, best_points, out)
    best_doc = parse_fixture(new_text, filename=str(out), base_dir=out.parent)
    value, violation, failed, an = evaluate_fixture(
        best_doc.fixture, best_doc.requirements, spec.objective, tol
    )
    best_written = np.array([best_doc.fixture.fixels[g.index].point for g in spec.regions])
    best = Evaluation(best_written, value, violation, failed)
    moves = tuple(
        Move(g.fixel, str(g.kind), a, b, float(np.linalg.norm(b - a)))
        for g, a, b in zip(spec.regions, initial_points, best_written, strict=True)
    )
    log.info("optimize: %d layouts, %d generations: %s", len(search.cache), res.nit, res.message)
    return OptimizeResult(
        spec.objective,
        initial,
        best,
        moves,
        new_text,
        best_doc,
        an,
        len(search.cache),
        int(res.nit),
        spec.seed,
        spec.maxiter,
        spec.popsize,
        str(res.message),
    )


def _initial(
    doc: FixtureDocument, spec: OptimizeSpec, points: np.ndarray, tol: Tolerances
) -> Evaluation:
    value, violation, failed, _ = evaluate_fixture(
        doc.fixture, doc.requirements, spec.objective, tol
    )
    return Evaluation(points, value, violation, failed)


def _better(a: Evaluation, b: Evaluation, objective: str) -> bool:
    """``a`` beats ``b`` by Lampinen's rules (feasibility first, then the objective)."""
    if a.feasible and b.feasible:
        return sense(objective) * a.value <= sense(objective) * b.value
    if a.feasible != b.feasible:
        return a.feasible
    return a.violation <= b.violation


def _layout_text(
    doc: FixtureDocument, text: str, spec: OptimizeSpec, points: np.ndarray, out: Path
) -> str:
    from fixstiff.io.layout import rewrite

    return rewrite(
        text,
        doc.path,
        {g.index: p for g, p in zip(spec.regions, points, strict=True)},
        planar=doc.fixture.planar,
        source_dir=Path(doc.path).parent,
        target_dir=out.parent,
    )


__all__ = ["Evaluation", "Move", "OptimizeResult", "objective_value", "optimize"]
