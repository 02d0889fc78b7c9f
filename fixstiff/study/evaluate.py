"""One sample of a study: the variant's analysis reduced to the study's measures.

Every sample goes through :func:`fixstiff.analysis.analyze` and the requirements through
:func:`fixstiff.check.evaluate` -- the same pipeline and the same rules as ``fixstiff
analyze`` and ``fixstiff check`` -- so a sample's verdict is the verdict ``check`` gives
the variant's file.  A variant that cannot be analysed (no equilibrium with positive
forces, a moved fixel off the part, a Hertz contact at an edge) is an *invalid* sample:
it fails every requirement, and its message is kept.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from fixstiff.errors import FixstiffError
from fixstiff.model import Fixture
from fixstiff.tolerances import DEFAULT, Tolerances

#: The ``class`` of a sample that could not be analysed.
INVALID = "invalid"


@dataclass(frozen=True)
class Measure:
    """One per-sample result column.

    Attributes
    ----------
    name : str
        Column name: ``class``, ``min_scaled_eigenvalue``, ``deflection.<load>``,
        ``lift_off_factor.<load>``, ``slip_factor.<load>``, ``max_pressure_ratio``,
        ``min_slip_margin``, ``locating_error``, ``pass.<rule>``, ``passed``.
    unit : str
        SI unit (``""``: dimensionless, a class or a verdict).
    kind : str
        ``float``, ``bool`` or ``str``.
    description : str
    """

    name: str
    unit: str
    kind: str
    description: str


def measures(
    fixture: Fixture, rules: tuple[str, ...], lift_off: bool = True
) -> tuple[Measure, ...]:
    """The result columns of a study of ``fixture`` with requirement keys ``rules``
    (``lift_off``: with each load's lift-off factor)."""
    out = [
        Measure("class", "", "str", "stability class"),
        Measure("min_scaled_eigenvalue", "", "float", "smallest eigenvalue of the scaled K"),
    ]
    for ld in fixture.loads:
        out.append(
            Measure(f"deflection.{ld.name}", "m", "float", f"largest point deflection, {ld.name}")
        )
        if lift_off:
            out.append(
                Measure(
                    f"lift_off_factor.{ld.name}",
                    "",
                    "float",
                    f"multiple of {ld.name} at which a contact lifts off (inf: none)",
                )
            )
    friction = any(fx.friction is not None for fx in fixture.fixels)
    if friction:
        for ld in fixture.loads:
            out.append(
                Measure(
                    f"slip_factor.{ld.name}",
                    "",
                    "float",
                    f"multiple of {ld.name} at which a contact slips (inf: none)",
                )
            )
        out.append(Measure("min_slip_margin", "", "float", "least slip margin over the loads"))
    out.append(
        Measure("max_pressure_ratio", "", "float", "largest peak pressure / first-yield pressure")
    )
    if any(fx.tolerance is not None for fx in fixture.fixels):
        out.append(Measure("locating_error", "m", "float", "worst-case locating point error"))
    for rule in rules:
        out.append(Measure(f"pass.{rule}", "", "bool", f"requirement {rule} met"))
    out.append(Measure("passed", "", "bool", "every requirement met"))
    return tuple(out)


def rule_keys(requirements: dict, fixture: Fixture) -> tuple[str, ...]:
    """The requirement keys a study reports, in :data:`fixstiff.check.RULES` order, plus
    ``loads_held`` when the fixture has loads (the implicit rule of ``check``)."""
    from fixstiff.check import LOADS_HELD, RULES

    keys = tuple(k for k in RULES if k in requirements)
    return keys + ((LOADS_HELD,) if fixture.loads else ())


def _factor(x: float | None) -> float:
    return np.inf if x is None else float(x)


def _values(an: Any) -> dict[str, Any]:
    from fixstiff.check import compared_deflection

    row: dict[str, Any] = {
        "class": str(an.stability.cls),
        "min_scaled_eigenvalue": float(an.stability.eigenvalues[0]),
    }
    for d in an.loads:
        row[f"deflection.{d.name}"] = compared_deflection(d) if d.holds else np.nan
        row[f"lift_off_factor.{d.name}"] = _factor(d.lift_off_factor)
    margins = []
    for f in an.friction:
        row[f"slip_factor.{f.name}"] = _factor(f.slip_factor)
        margins += [m for m in np.asarray(f.slip_margin, float) if not np.isnan(m)]
    row["min_slip_margin"] = min(margins) if margins else np.nan
    ratios = [c.pressure_ratio for c in an.contacts if c.tip_type != "pad"]
    known = [r for r in ratios if r is not None]
    row["max_pressure_ratio"] = max(known) if known and len(known) == len(ratios) else np.nan
    loc = an.locating
    worst = None if loc is None else loc.worst_point_error
    row["locating_error"] = np.nan if worst is None else float(worst)
    return row


def evaluate_sample(
    fixture: Fixture,
    requirements: dict,
    ms: tuple[Measure, ...],
    tol: Tolerances = DEFAULT,
    lift_off: bool = True,
) -> tuple[dict[str, Any], str]:
    """Analyse one variant and measure it.

    Parameters
    ----------
    fixture : Fixture
        The variant.
    requirements : dict
        Parsed rules (``FixtureDocument.requirements``), SI.
    ms : tuple of Measure
        :func:`measures` of the study.
    tol : Tolerances
    lift_off : bool
        Search the lift-off factors (``analyze(lift_off_search=...)``).

    Returns
    -------
    row : dict
        Measure name -> value (NaN / ``""`` where a measure does not apply; every ``pass``
        false for an invalid sample).
    error : str
        ``""``, or the message of the error that makes the sample invalid.
    """
    from fixstiff.analysis import analyze
    from fixstiff.check import evaluate, loads_held

    try:
        an = analyze(fixture, tol=tol, lift_off_search=lift_off)
        results = evaluate(an, requirements, tol=tol) + loads_held(an)
    except FixstiffError as err:
        return invalid(ms, err)
    values = _values(an)
    passed: dict[str, bool] = {}
    for r in results:
        key = r.rule.split(".", 1)[0]
        passed[key] = passed.get(key, True) and bool(r.passed)
    row = {}
    for m in ms:
        if m.name.startswith("pass."):
            row[m.name] = passed.get(m.name[5:], True)
        elif m.name == "passed":
            row[m.name] = all(passed.values())
        else:
            row[m.name] = values.get(m.name, blank(m))
    return row, ""


def invalid(ms: tuple[Measure, ...], err: FixstiffError) -> tuple[dict[str, Any], str]:
    """The row of a sample that cannot be analysed, and its message."""
    row = {m.name: blank(m) for m in ms}
    row["class"] = INVALID
    return row, err.format()


def blank(m: Measure) -> Any:
    """The value of measure ``m`` where it does not apply: NaN, False or ``""``."""
    return {"float": np.nan, "bool": False, "str": ""}[m.kind]


def column(m: Measure, items: list) -> np.ndarray:
    """The values ``items`` of measure ``m`` as an array of its kind."""
    dtype = {"float": float, "bool": bool, "str": object}[m.kind]
    return np.array(items, dtype=dtype)
