"""Fixture design rules for CI pipelines: ``fixstiff check``.

A fixture file's ``requirements:`` section (see ``docs/fixture-format.md``), or the same
rules given as flags, is evaluated against :func:`fixstiff.analysis.analyze`:

========================  ==============================================================
rule                      passes when
========================  ==============================================================
``stability``             the grasp has this class (``stable``: either stable class)
``min_scaled_eigenvalue`` the smallest eigenvalue of the scaled K~ is at least the limit
``max_deflection``        every (or the named) load case's largest point deflection is at
                          most the limit [m]
``max_pressure_ratio``    every contact's peak Hertz pressure over the first-yield
                          pressure of the softer body is at most the limit
``hertz_valid``           every contact's semi-axis over the smallest radius (and l_c) is
                          at most ``Tolerances.hertz_size_ratio``
``stable_over_preload``   no critical preload in ``[f_min, f_max]``
                          (:func:`fixstiff.sweep.critical_preloads`)
``model_independent``     the same stability class under every listed contact model
``deterministic_location`` the locators fix every DOF (locating Jacobian of full rank)
``max_locating_error``    the worst-case point error of the part over the locators'
                          tolerance box is at most the limit [m]
========================  ==============================================================

A requirement is never passed on an invalid result: a deflection under a load the
fixture does not hold (a contact lifts off, or no equilibrium: :attr:`Deflection.holds`),
or a measured value that is not finite, fails the rule; where the load is not small (the
nonlinear deflection exceeds ``K^-1 w`` by more than ``LINEAR_AGREEMENT``) the nonlinear
deflection is the one compared.  And whatever the rules say, a load case the fixture does
not hold fails the check (:data:`LOADS_HELD`, added to the rules of every file that has
any).

Everything here returns data (:class:`RuleResult`, :class:`FileReport`,
:class:`CheckReport`); :mod:`fixstiff.check_report` formats it and
:mod:`fixstiff.cli_check` is the command.
"""

from __future__ import annotations

import glob
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from fixstiff.errors import FixstiffError, Location
from fixstiff.io.fixture_file import COMMAND_LINE, FixtureDocument, load_fixture, parse_requirements
from fixstiff.response import LINEAR_AGREEMENT, MAX_LOAD_FACTOR
from fixstiff.tolerances import DEFAULT, Tolerances
from fixstiff.units import format_quantity as _q

#: Requirement keys, in the order they are reported.
RULES = (
    "stability",
    "min_scaled_eigenvalue",
    "max_deflection",
    "max_pressure_ratio",
    "hertz_valid",
    "stable_over_preload",
    "model_independent",
    "min_contact_force",
    "max_clamping_displacement",
    "no_lift_off",
    "min_slip_margin",
    "no_slip",
    "deterministic_location",
    "max_locating_error",
)
#: Rule name of the synthetic result that ``strict`` adds for a file without requirements.
NO_REQUIREMENTS = "requirements"
#: Rule name of the implicit result that fails a file when a load lifts a contact off.
LOADS_HELD = "loads_held"
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


# --------------------------------------------------------------------------- results


@dataclass(frozen=True)
class RuleResult:
    """Outcome of one requirement on one fixture.

    Attributes
    ----------
    rule : str
        The requirement key; per-load deflection limits are ``max_deflection.<load>``.
    passed : bool
    measured : float, str, list, dict or None
        The measured value, SI (None when it could not be measured; see ``message``).
    limit : float, str, bool or list
        The required value, SI.
    unit : str
        SI unit of ``measured`` and ``limit`` (``""`` for dimensionless or words).
    message : str
        One line in words: what was measured against what, or why it fails.
    line : int
        Line of the requirement's key in the file; 1 for a rule given as a flag.
    from_flag : bool
        The rule was given on the command line.
    """

    rule: str
    passed: bool
    measured: Any
    limit: Any
    unit: str = ""
    message: str = ""
    line: int = 1
    from_flag: bool = False


@dataclass(frozen=True)
class FileReport:
    """All requirements of one fixture file.

    Attributes
    ----------
    path : str
    results : tuple of RuleResult
    error : str or None
        Bad input (the file does not parse or cannot be analysed): the located message.
    error_line : int
        Line of the error (1 when unknown).
    warnings : tuple of str
        The parser's and the analysis' warnings, and "no requirements".
    """

    path: str
    results: tuple[RuleResult, ...] = ()
    error: str | None = None
    error_line: int = 1
    warnings: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        """No bad input and every requirement met."""
        return self.error is None and all(r.passed for r in self.results)

    @property
    def status(self) -> str:
        """``"error"`` (bad input), ``"fail"`` or ``"pass"``."""
        if self.error is not None:
            return "error"
        return "pass" if self.passed else "fail"

    @property
    def failures(self) -> tuple[RuleResult, ...]:
        return tuple(r for r in self.results if not r.passed)


@dataclass(frozen=True)
class CheckReport:
    """The outcome of ``fixstiff check`` over several files.

    Attributes
    ----------
    files : tuple of FileReport
    """

    files: tuple[FileReport, ...]

    @property
    def exit_code(self) -> int:
        """2 if any file is bad input, else 1 if any requirement fails, else 0."""
        if any(f.error is not None for f in self.files):
            return EXIT_BAD_INPUT
        return EXIT_OK if all(f.passed for f in self.files) else EXIT_FAILED

    def counts(self) -> dict[str, int]:
        """Numbers of files, requirements checked, passed, failed and bad-input files."""
        results = [r for f in self.files for r in f.results]
        failed = sum(not r.passed for r in results)
        return {
            "files": len(self.files),
            "requirements": len(results),
            "passed": len(results) - failed,
            "failed": failed,
            "errors": sum(f.error is not None for f in self.files),
        }


# ----------------------------------------------------------------------------- rules


def _stability(an, required: str, **_: Any) -> list[RuleResult]:
    cls = an.stability.cls
    ok = an.stability.stable if required == "stable" else cls == required
    verb = "is" if ok else "is not"
    want = "stable (either stable class)" if required == "stable" else required
    return [
        RuleResult(
            "stability", ok, cls, required, message=f"the grasp is {cls}, which {verb} {want}"
        )
    ]


def _min_eig(an, limit: float, **_: Any) -> list[RuleResult]:
    lam = float(an.stability.eigenvalues[0])
    if not np.isfinite(lam):
        return [_not_finite("min_scaled_eigenvalue", lam, limit, "", "smallest scaled eigenvalue")]
    ok = lam >= limit
    rel = ">=" if ok else "<"
    return [
        RuleResult(
            "min_scaled_eigenvalue",
            ok,
            lam,
            limit,
            message=f"smallest scaled eigenvalue {lam:.4g} {rel} {limit:.4g}",
        )
    ]


def _not_finite(rule: str, x: float, limit: Any, unit: str, what: str) -> RuleResult:
    return RuleResult(rule, False, x, limit, unit, f"{what} is {x}: not a valid result")


def not_held(d) -> str:
    """Why the fixture does not hold the part under a load case, in words ("" when it
    does): no equilibrium under the load, or contacts that lift off (the nonlinear solve of
    :mod:`fixstiff.analysis`, :attr:`Deflection.holds`)."""
    if d.escaped:
        return "has no equilibrium under it (the part leaves the locators)"
    if d.lifted_off:
        at = "" if d.lift_off_factor is None else f" from {d.lift_off_factor:.3g} x the load"
        return f"lifts {', '.join(d.lifted_off)} off{at}"
    return ""


def _deflection(an, limit: float | dict, **_: Any) -> list[RuleResult]:
    by_name = {d.name: d for d in an.loads}
    why = _no_deflection(an)
    if isinstance(limit, Mapping):
        return [
            _deflection_one(f"max_deflection.{name}", by_name.get(name), lim, why)
            for name, lim in limit.items()
        ]
    if not an.loads:
        return [_deflection_one("max_deflection", None, float(limit), why)]
    # every load against the one limit: an invalid one fails the rule, whichever is largest
    each = [_deflection_one("max_deflection", d, float(limit), why) for d in an.loads]
    bad = [r for r in each if not r.passed]
    invalid = [r for r in bad if r.measured is None or not np.isfinite(r.measured)]
    if invalid or bad:
        return [(invalid or bad)[0]]
    return [max(each, key=lambda r: r.measured)]


def _no_deflection(an) -> str:
    """Why a load case has no deflection (when it has none)."""
    if not an.fixture.loads:
        return "the fixture has no load cases (add loads: to the file)"
    return f"deflections not computed: the grasp is {an.stability.cls}"


def _deflection_one(rule: str, d, limit: float, why: str) -> RuleResult:
    if d is None:
        return RuleResult(rule, False, None, limit, "m", why)
    x = float(d.max_point_deflection)
    if not np.isfinite(x):
        return _not_finite(rule, x, limit, "m", f"the deflection under load {d.name!r}")
    why_not = not_held(d)
    if why_not:
        return RuleResult(
            rule,
            False,
            None,
            limit,
            "m",
            f"load {d.name!r} {why_not}: the deflection ({_q(x, 'm')} to first order) is "
            "not valid, so the limit cannot be met",
        )
    how = ""
    compared = compared_deflection(d)
    if compared != x:
        how = f", nonlinear; K^-1 w gives {_q(x, 'm')}"
        x = compared
    ok = x <= limit
    rel = "<=" if ok else ">"
    return RuleResult(
        rule,
        ok,
        x,
        limit,
        "m",
        f"max deflection {_q(x, 'm')} ({d.name}{how}) {rel} {_q(limit, 'm')}",
    )


def compared_deflection(d) -> float:
    """The deflection [m] a limit is compared with: the largest point deflection
    ``K^-1 w``, or the nonlinear one where the load is not small (it exceeds ``K^-1 w`` by
    more than ``LINEAR_AGREEMENT``: K^-1 w is no valid answer there)."""
    nl = d.nonlinear_max_point_deflection
    return float(compared(d.max_point_deflection, np.nan if nl is None else nl))


def compared(linear, nonlinear):
    """:func:`compared_deflection` of arrays: the nonlinear deflection [m] where it is
    finite and exceeds the linear one by more than ``LINEAR_AGREEMENT``, else the linear."""
    lin = np.asarray(linear, float)
    nl = np.asarray(nonlinear, float)
    with np.errstate(invalid="ignore"):
        return np.where(np.isfinite(nl) & (nl > lin * (1 + LINEAR_AGREEMENT)), nl, lin)


def _pressure(an, limit: float, **_: Any) -> list[RuleResult]:
    rule = "max_pressure_ratio"
    # a flat pad is a rigid punch: its edge pressure is singular and not a Hertz ratio
    points = [c for c in an.contacts if c.tip_type != "pad"]
    if not points:
        msg = "no Hertz point contacts: every fixel is a flat pad (a rigid punch)"
        return [RuleResult(rule, False, None, limit, message=msg)]
    unknown = [c.name for c in points if c.pressure_ratio is None]
    if unknown:
        why = (
            "no Hertz pressure under model " + an.fixture.model
            if an.fixture.model != "hertz"
            else "yield strength of the softer body unknown"
        )
        return [
            RuleResult(
                rule,
                False,
                None,
                limit,
                message=f"cannot be checked at {', '.join(unknown)}: {why}",
            )
        ]
    ratios = {c.name: float(c.pressure_ratio or 0.0) for c in points}
    odd = [c for c in points if not np.isfinite(ratios[c.name])]
    if odd:
        return [_not_finite(rule, ratios[odd[0].name], limit, "", f"{odd[0].name}'s ratio")]
    worst = max(points, key=lambda c: ratios[c.name])
    x = ratios[worst.name]
    ok = x <= limit
    rel = "<=" if ok else ">"
    return [
        RuleResult(
            rule,
            ok,
            x,
            limit,
            message=f"peak pressure / first-yield pressure {x:.3g} at "
            f"{worst.name} ({_q(worst.max_pressure, 'Pa')} against "
            f"{_q(worst.yield_pressure, 'Pa')}) {rel} {limit:.3g}",
        )
    ]


def _hertz(an, required: bool, *, tol: Tolerances, **_: Any) -> list[RuleResult]:
    from fixstiff.analysis import hertz_size_ratio

    rule, limit = "hertz_valid", tol.hertz_size_ratio
    ratios = {c.name: hertz_size_ratio(c, an.scaling.l_c) for c in an.contacts}
    known = {k: v for k, v in ratios.items() if v is not None}
    if not known:
        return [
            RuleResult(
                rule,
                not required,
                None,
                limit,
                message=f"no Hertz contacts under model {an.fixture.model}",
            )
        ]
    odd = [k for k, v in known.items() if not np.isfinite(v)]
    if odd and required:
        return [_not_finite(rule, known[odd[0]], limit, "", f"{odd[0]}'s size ratio")]
    name = max(known, key=known.__getitem__)
    x = known[name]
    ok = x <= limit or not required
    rel = "<=" if x <= limit else ">"
    tail = "" if required else " (not required)"
    return [
        RuleResult(
            rule,
            ok,
            x,
            limit,
            message=f"contact semi-axis / smallest radius or l_c {x:.3g} at {name} "
            f"{rel} {limit:g}{tail}",
        )
    ]


def _preload_range(an, limits: np.ndarray, **_: Any) -> list[RuleResult]:
    from fixstiff.sweep import critical_preloads

    rule = "stable_over_preload"
    f_min, f_max = (float(x) for x in limits)
    span = f"[{_q(f_min, 'N')}, {_q(f_max, 'N')}]"
    lim = [f_min, f_max]
    try:
        found = critical_preloads(an.fixture, f_min, f_max)
    except FixstiffError as err:  # the rule cannot be evaluated: bad input, not a failure
        err.message = f"{rule}: cannot sweep the preload over {span}: {err.message}"
        raise
    values = [float(c.preload) for c in found]
    if not found:
        return [RuleResult(rule, True, values, lim, "N", f"no critical preload in {span}")]
    c = found[0]
    more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
    return [
        RuleResult(
            rule,
            False,
            values,
            lim,
            "N",
            f"critical preload {_q(c.preload, 'N')} in {span}: {c.before} -> "
            f"{c.after}; {c.description}{more}",
        )
    ]


def _models(an, models: list[str], *, tol: Tolerances, **_: Any) -> list[RuleResult]:
    from fixstiff.analysis import analyze

    verdicts: dict[str, str] = {}
    for m in models:
        if m == an.fixture.model:
            verdicts[m] = an.stability.cls
            continue
        try:
            verdicts[m] = analyze(an.fixture.replace(model=m), tol=tol).stability.cls
        except FixstiffError as err:  # as when the file's own rule names the model
            err.message = f"model_independent: model {m} cannot be analysed: {err.message}"
            raise
    classes = set(verdicts.values())
    ok = len(classes) == 1
    text = ", ".join(f"{m}: {c}" for m, c in verdicts.items())
    msg = f"same verdict under every model ({text})" if ok else f"verdicts differ ({text})"
    return [RuleResult("model_independent", ok, verdicts, list(models), message=msg)]


def _contact_force(an, limit: float | Mapping, **_: Any) -> list[RuleResult]:
    """The smallest locator force under any load, against a force or a fraction of the
    locator's base (clamped or preloaded) force."""
    if isinstance(limit, Mapping):
        fraction, lim, unit = True, float(limit["fraction"]), ""
    else:
        fraction, lim, unit = False, float(limit), "N"
    if not an.loads:
        return [RuleResult("min_contact_force", False, None, lim, unit, _no_deflection(an))]
    base = np.array([c.force for c in an.contacts])
    locators = np.array([c.role != "clamp" for c in an.contacts]) & (base > 0)
    worst: tuple[float, str, str] | None = None
    for d in an.loads:
        why = not_held(d)
        if why:
            msg = f"load {d.name!r} {why}: the contact forces are not valid"
            return [RuleResult("min_contact_force", False, None, lim, unit, msg)]
        F = np.asarray(d.contact_forces, float)
        value = F / np.where(base > 0, base, 1.0) if fraction else F
        for i in np.flatnonzero(locators):
            if worst is None or value[i] < worst[0]:
                worst = (float(value[i]), an.contacts[i].name, d.name)
    if worst is None:
        msg = "no locator carries force"
        return [RuleResult("min_contact_force", False, None, lim, unit, msg)]
    x, contact, load = worst
    ok = x >= lim
    rel = ">=" if ok else "<"
    if fraction:
        msg = (
            f"{contact} keeps {100 * x:.3g} % of its clamped force under {load!r} "
            f"({rel} {100 * lim:.3g} %)"
        )
    else:
        msg = f"{contact} keeps {_q(x, 'N')} under {load!r} ({rel} {_q(lim, 'N')})"
    return [RuleResult("min_contact_force", ok, x, lim, unit, msg)]


def _clamping(an, limit: float, **_: Any) -> list[RuleResult]:
    c = an.clamping
    x = 0.0 if c is None else float(c.max_point_displacement)
    ok = x <= limit
    src = "no clamps: the part is not moved by clamping" if c is None else "clamping displaces"
    msg = f"{src} {_q(x, 'm')} at most ({'<=' if ok else '>'} {_q(limit, 'm')})"
    if c is None:
        msg = f"{src} ({_q(x, 'm')} <= {_q(limit, 'm')})"
    return [RuleResult("max_clamping_displacement", ok, x, limit, "m", msg)]


def _lift_off(an, factor: float, **_: Any) -> list[RuleResult]:
    if not an.loads:
        return [RuleResult("no_lift_off", False, None, factor, "", _no_deflection(an))]
    worst = min(an.loads, key=lambda d: np.inf if d.lift_off_factor is None else d.lift_off_factor)
    x = np.inf if worst.lift_off_factor is None else float(worst.lift_off_factor)
    ok = x >= factor
    if np.isinf(x):
        msg = f"no contact lifts off below {MAX_LOAD_FACTOR:g} x any load (>= {factor:g})"
    else:
        who = f"{worst.first_lift_off} lifts off" if worst.first_lift_off else "a contact lifts off"
        msg = f"{who} at {x:.4g} x load {worst.name!r} ({'>=' if ok else '<'} {factor:g})"
    return [RuleResult("no_lift_off", ok, x, factor, "", msg)]


def _no_friction(an) -> str:
    """Why a friction rule has nothing to measure (empty: it has)."""
    if not any(c.tangential_stiffness is not None for c in an.contacts):
        return "no contact has friction (friction: on the fixels or the fixture)"
    if not an.fixture.loads:
        return "no loads: nothing can make a contact slip"
    if not an.friction:
        return "no frictional response: K + K_t is not positive definite"
    return ""


def _slip_margin(an, limit: float, **_: Any) -> list[RuleResult]:
    why = _no_friction(an)
    if why:
        return [RuleResult("min_slip_margin", False, None, limit, "", why)]
    worst: tuple[float, str, str] | None = None
    for f in an.friction:
        m = np.asarray(f.slip_margin, float)
        for i in np.flatnonzero(~np.isnan(m)):
            if worst is None or m[i] < worst[0]:
                worst = (float(m[i]), an.contacts[i].name, f.name)
    if worst is None:
        msg = "no frictional contact carries force"
        return [RuleResult("min_slip_margin", False, None, limit, "", msg)]
    x, contact, load = worst
    if not np.isfinite(x):
        msg = f"{contact} loses its normal force under {load!r}: it slips"
        return [RuleResult("min_slip_margin", False, None, limit, "", msg)]
    ok = x >= limit
    msg = f"{contact} has slip margin {x:.4g} under {load!r} ({'>=' if ok else '<'} {limit:g})"
    return [RuleResult("min_slip_margin", ok, x, limit, "", msg)]


def _slip(an, factor: float, **_: Any) -> list[RuleResult]:
    why = _no_friction(an)
    if why:
        return [RuleResult("no_slip", False, None, factor, "", why)]
    worst = min(an.friction, key=lambda f: np.inf if f.slip_factor is None else f.slip_factor)
    x = np.inf if worst.slip_factor is None else float(worst.slip_factor)
    ok = x >= factor
    if np.isinf(x):
        msg = f"no contact slips under any multiple of any load (>= {factor:g})"
    else:
        rel = ">=" if ok else "<"
        msg = f"{worst.first_slip} slips at {x:.4g} x load {worst.name!r} ({rel} {factor:g})"
    return [RuleResult("no_slip", ok, x, factor, "", msg)]


def _deterministic(an, required: bool, **_: Any) -> list[RuleResult]:
    loc = an.locating
    n = loc.jacobian.shape[1]
    ok = loc.deterministic or not required
    if loc.deterministic:
        msg = f"the locators fix all {n} DOF (rank {n})"
    else:
        msg = f"the locators fix {loc.rank} of {n} DOF; free: {'; '.join(loc.unconstrained)}"
    tail = "" if required else " (not required)"
    # measured: the rank, against n (0 when not required, which any rank meets)
    return [
        RuleResult("deterministic_location", ok, loc.rank, n if required else 0, "", msg + tail)
    ]


def _locating_error(an, limit: float, **_: Any) -> list[RuleResult]:
    rule, loc = "max_locating_error", an.locating
    if not loc.deterministic:
        free = "; ".join(loc.unconstrained)
        msg = f"the location is not deterministic (free: {free}): the error is unbounded"
        return [RuleResult(rule, False, None, limit, "m", msg)]
    if loc.missing_tolerances:
        msg = (
            f"no tolerance on {', '.join(loc.missing_tolerances)}: give tolerance: on each "
            "locator or a locating_tolerance: default"
        )
        return [RuleResult(rule, False, None, limit, "m", msg)]
    x = float(loc.worst_point_error)
    if not np.isfinite(x):
        return [_not_finite(rule, x, limit, "m", "the worst-case locating error")]
    ok = x <= limit
    bound = "" if loc.worst_exact else " (an upper bound)"
    msg = f"worst-case locating error {_q(x, 'm')}{bound} {'<=' if ok else '>'} {_q(limit, 'm')}"
    return [RuleResult(rule, ok, x, limit, "m", msg)]


#: rule key -> evaluator(analysis, parsed rule value, *, tol) -> results
_RULE_FUNCTIONS: dict[str, Callable[..., list[RuleResult]]] = {
    "stability": _stability,
    "min_scaled_eigenvalue": _min_eig,
    "max_deflection": _deflection,
    "max_pressure_ratio": _pressure,
    "hertz_valid": _hertz,
    "stable_over_preload": _preload_range,
    "model_independent": _models,
    "min_contact_force": _contact_force,
    "max_clamping_displacement": _clamping,
    "no_lift_off": _lift_off,
    "min_slip_margin": _slip_margin,
    "no_slip": _slip,
    "deterministic_location": _deterministic,
    "max_locating_error": _locating_error,
}


# ------------------------------------------------------------------------ evaluation


def evaluate(
    analysis, requirements: Mapping[str, Any], *, tol: Tolerances = DEFAULT
) -> tuple[RuleResult, ...]:
    """Evaluate parsed requirements against an analysis.

    Parameters
    ----------
    analysis : fixstiff.analysis.Analysis
        ``analyze(fixture)`` of the fixture the requirements belong to.
    requirements : mapping
        Parsed rules, SI (``FixtureDocument.requirements`` or
        :func:`parse_flag_rules`), keys among :data:`RULES`.
    tol : Tolerances
        ``hertz_size_ratio`` is the Hertz-validity limit.

    Returns
    -------
    tuple of RuleResult
        In :data:`RULES` order, with ``line`` 1 (see :func:`check_document` for lines).
    """
    out: list[RuleResult] = []
    for key in RULES:
        if key in requirements:
            out += _RULE_FUNCTIONS[key](analysis, requirements[key], tol=tol)
    return tuple(out)


def parse_flag_rules(
    raw: Mapping[str, Any] | None, *, load_names: Iterable[str] | None = None
) -> dict:
    """Read rules given as flags (unit strings allowed), as the ``requirements:`` section.

    Parameters
    ----------
    raw : mapping
        Requirement key -> raw value (``None`` values are dropped).
    load_names : iterable of str, optional
        The fixture's load names, checked against per-load ``max_deflection`` keys.

    Returns
    -------
    dict
        As :attr:`FixtureDocument.requirements`.

    Raises
    ------
    FixtureFileError
        Located at ``<command line>``, the field named as the flag (``--max-deflection``).
    """
    names = None if load_names is None else list(load_names)
    out: dict[str, Any] = {}
    for key, value in (raw or {}).items():
        if value is None:
            continue
        try:
            out.update(parse_requirements({key: value}, load_names=names))
        except FixstiffError as err:
            flag = "--" + key.replace("_", "-")
            err.field = flag + (err.field or "").removeprefix(f"requirements.{key}")
            if err.location is None:
                err.located(Location(COMMAND_LINE))
            raise
    return out


def _key_line(doc: FixtureDocument, rule: str) -> int:
    loc = doc.source_map.key_location(f"requirements.{rule}")
    return loc.line or 1


def _located(
    results: Iterable[RuleResult], doc: FixtureDocument, flags: Mapping[str, Any]
) -> tuple[RuleResult, ...]:
    from dataclasses import replace

    out = []
    for r in results:
        key = r.rule.split(".", 1)[0]
        if key in flags:
            out.append(replace(r, line=1, from_flag=True))
        else:
            out.append(replace(r, line=_key_line(doc, r.rule)))
    return tuple(out)


def check_document(
    doc: FixtureDocument,
    flags: Mapping[str, Any] | None = None,
    *,
    strict: bool = False,
    tol: Tolerances = DEFAULT,
) -> FileReport:
    """Check a parsed fixture file against its requirements and the flag rules.

    Parameters
    ----------
    doc : FixtureDocument
    flags : mapping, optional
        Parsed flag rules (:func:`parse_flag_rules`); each replaces the file's rule of the
        same key.
    strict : bool
        A file without any requirement fails (instead of passing with a warning).
    tol : Tolerances

    Returns
    -------
    FileReport
        With ``error`` set when the fixture cannot be analysed.
    """
    from fixstiff.analysis import analyze

    flags = dict(flags or {})
    rules = {**doc.requirements, **flags}
    warnings = list(doc.warnings)
    if not rules:
        return _no_requirements(doc.path, warnings, strict)
    try:
        an = analyze(doc.fixture, tol=tol)
        results = evaluate(an, rules, tol=tol)
    except FixstiffError as err:
        return _error_report(doc.path, err, doc, warnings)
    warnings += an.warnings
    located = _located(results, doc, flags) + loads_held(an, doc)
    return FileReport(doc.path, located, warnings=tuple(warnings))


def loads_held(analysis, doc: FixtureDocument | None = None) -> tuple[RuleResult, ...]:
    """The implicit rule: one failing :data:`LOADS_HELD` result per load case the fixture
    does not hold (a contact lifts off, or no equilibrium), at the load's line in the file;
    none when every load is held."""
    index = {ld.name: i for i, ld in enumerate(analysis.fixture.loads)}
    out = []
    for d in analysis.loads:
        why_not = not_held(d)
        if not why_not:
            continue
        line = doc.location(f"loads[{index[d.name]}]").line if doc is not None else None
        out.append(
            RuleResult(
                f"{LOADS_HELD}.{d.name}",
                False,
                None,
                "every contact keeps a force under the load",
                "",
                f"load {d.name!r} exceeds what the fixture holds: it {why_not}; raise the "
                "preload or clamp force",
                line=line or 1,
            )
        )
    return tuple(out)


def _no_requirements(path: str, warnings: list[str], strict: bool) -> FileReport:
    msg = "no requirements: add a requirements: section or give rule flags"
    if strict:
        fail = RuleResult(
            NO_REQUIREMENTS, False, None, "at least one requirement", message=msg + " (--strict)"
        )
        return FileReport(path, (fail,), warnings=tuple(warnings))
    return FileReport(path, warnings=(*warnings, msg))


def _error_report(
    path: str, err: FixstiffError, doc: FixtureDocument | None = None, warnings: Iterable[str] = ()
) -> FileReport:
    if err.location is None and doc is not None:
        err.located(doc.location(err.field))
    line = err.location.line if err.location is not None else None
    if err.location is not None and err.location.file == COMMAND_LINE:
        line = None
    return FileReport(path, error=err.format(), error_line=line or 1, warnings=tuple(warnings))


def check_file(
    path: str,
    flags: Mapping[str, Any] | None = None,
    *,
    strict: bool = False,
    tol: Tolerances = DEFAULT,
) -> FileReport:
    """Read and check one fixture file; never raises :class:`FixstiffError`.

    Parameters
    ----------
    path : str
    flags : mapping, optional
        *Raw* flag rules (as for :func:`parse_flag_rules`), parsed against this file's
        load names.
    strict : bool
    tol : Tolerances

    Returns
    -------
    FileReport
        ``error`` set when the file does not parse, a flag does not fit it (a load name
        it lacks) or the fixture cannot be analysed.
    """
    try:
        doc = load_fixture(path)
        names = [ld.name for ld in doc.fixture.loads]
        parsed = parse_flag_rules(flags, load_names=names)
    except FixstiffError as err:
        return _error_report(str(path), err)
    return check_document(doc, parsed, strict=strict, tol=tol)


def expand_paths(patterns: Iterable[str]) -> list[str]:
    """Expand glob patterns (``**`` recursive), keeping plain names; no duplicates.

    A pattern that matches nothing is kept as given, so it is reported as a missing file.
    """
    out: dict[str, None] = {}
    for p in patterns:
        hits = sorted(glob.glob(p, recursive=True)) if glob.has_magic(p) else []
        for name in hits or [p]:
            out.setdefault(str(name), None)
    return list(out)


def check_paths(
    patterns: Iterable[str],
    flags: Mapping[str, Any] | None = None,
    *,
    strict: bool = False,
    tol: Tolerances = DEFAULT,
) -> CheckReport:
    """Check every file a list of names and glob patterns gives.

    Parameters
    ----------
    patterns : iterable of str
        File names and glob patterns (:func:`expand_paths`).
    flags : mapping, optional
        Raw flag rules applied to every file.
    strict : bool
    tol : Tolerances

    Returns
    -------
    CheckReport
    """
    return CheckReport(
        tuple(check_file(p, flags, strict=strict, tol=tol) for p in expand_paths(patterns))
    )


__all__ = [
    "LOADS_HELD",
    "RULES",
    "CheckReport",
    "FileReport",
    "RuleResult",
    "check_document",
    "check_file",
    "check_paths",
    "evaluate",
    "expand_paths",
    "loads_held",
    "not_held",
    "parse_flag_rules",
]
