"""The human report of a tolerance study (rich tables on a terminal, plain text when
piped) and its JSON object.  Nothing here prints: it writes to the console it is given.
"""

from __future__ import annotations

import math
from typing import Any

from fixstiff.study.run import StudyResult
from fixstiff.study.spec import Spread, Variable
from fixstiff.study.stats import QUANTILES, Summary
from fixstiff.units import format_quantity as q

#: Drivers listed per measure in the text report.
TOP_DRIVERS = 5


def _value(x: float, unit: str) -> str:
    if math.isnan(x):
        return "-"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return q(x, unit) if unit else f"{x:.4g}"


def _spread_text(v) -> str:
    width = q(v.spread.width, "m") if v.unit else f"{100 * v.spread.width:.3g} %"
    sym = "sigma" if v.spread.distribution == "normal" else "+-"
    return f"{v.spread.distribution} ({sym} {width})"


def _scatter_groups(variables) -> list[tuple[str, list[str], Variable]]:
    """Rows of the ``scattered`` table: one per quantity and spread, naming the fixels (or
    loads) it applies to, in order (a point's u and v are one row)."""
    rows: dict[tuple[str, Spread], list[str]] = {}
    first: dict[tuple[str, Spread], Variable] = {}
    for v in variables:
        owner = v.name.split(".", 1)[1] if v.kind == "load" else v.name.split(".", 1)[0]
        key = (str(v.kind), v.spread)
        names = rows.setdefault(key, [])
        if owner not in names:
            names.append(owner)
        first.setdefault(key, v)
    what = {"point": "point (tangent plane)"}
    return [
        (what.get(kind, kind), [] if kind == "preload" else names, first[(kind, spread)])
        for (kind, spread), names in rows.items()
    ]


def verdict(result: StudyResult, summary: Summary) -> tuple[bool | None, str]:
    """Whether the study meets ``max_failure_probability`` (None: no limit given), and the
    verdict line."""
    overall = next(f for f in summary.failures if f.rule == "passed")
    p_max = result.spec.max_failure_probability
    head = (
        f"P(fail) = {overall.probability:.3%} ({overall.failures} of {overall.n}; 95 % "
        f"interval {overall.low:.3%} to {overall.high:.3%})"
    )
    if p_max is None:
        return None, head
    ok = overall.high <= p_max
    rel = "<=" if ok else ">"
    return ok, f"{head}: upper bound {rel} max_failure_probability {p_max:.3%}"


def lines(result: StudyResult, summary: Summary, source: str) -> list[str]:
    """The report's findings as lines of text (``--quiet`` prints the first)."""
    ok, text = verdict(result, summary)
    tag = "" if ok is None else ("PASS: " if ok else "FAIL: ")
    out = [tag + text]
    done = f"{result.n} of {result.spec.samples} samples"
    if result.interrupted:
        out.append(f"interrupted: {done} were done (the sample file holds them)")
    rate = result.n / result.elapsed if result.elapsed > 0 else math.nan
    if result.scheduler is not None:
        where = f"the Dask cluster at {result.scheduler}"
    else:
        where = f"{result.workers} worker process(es)" if result.workers > 1 else "this process"
    out.append(
        f"{done}, seed {result.spec.seed}, in {result.elapsed:.3g} s ({rate:.3g} samples/s, "
        f"{where})"
    )
    if result.batched:
        alone = f"; {result.alone} evaluated one by one" if result.alone else ""
        out.append(f"evaluated as a batch{alone}")
    else:
        out.append(f"evaluated sample by sample: {result.unbatched}")
    if summary.n_invalid:
        out.append(f"{summary.n_invalid} invalid sample(s), counted as failing:")
        out += [f"  {count} x {msg}" for msg, count in summary.invalid_messages]
    return out


def render(result: StudyResult, summary: Summary, con, *, source: str) -> None:
    """The full report: findings, variables, classes, distributions, failures, drivers."""
    from rich import box
    from rich.table import Table
    from rich.text import Text

    title = result.fixture_name or source
    con.print(Text(f"tolerance study: {title}", style="bold"), Text(f"  ({source})"))
    for line in lines(result, summary, source):
        con.print(Text(line))

    t = Table(box=box.ASCII2, title="scattered", title_justify="left")
    for col in ("quantity", "of", "spread", "unit"):
        t.add_column(col)
    for what, names, v in _scatter_groups(result.spec.variables):
        t.add_row(what, Text(", ".join(names)), _spread_text(v), v.unit or "factor")
    con.print(t)

    con.print(
        Text(
            "classes: "
            + ", ".join(
                f"{name} {n} ({n / max(summary.n, 1):.1%})" for name, n in summary.classes.items()
            )
        )
    )

    t = Table(
        box=box.ASCII2,
        title="distributions",
        title_justify="left",
        caption="empirical quantiles of the valid samples; mean and std of the finite "
        "values (inf: no lift-off or slip up to 1000 x the load)",
        caption_justify="left",
    )
    t.add_column("measure")
    t.add_column("n", justify="right")
    for col in ("mean", "std", "min", *(f"p{100 * p:g}" for p in QUANTILES), "max"):
        t.add_column(col, justify="right")
    for d in summary.distributions:
        t.add_row(
            Text(d.name),
            str(d.n),
            _value(d.mean, d.unit),
            _value(d.std, d.unit),
            _value(d.minimum, d.unit),
            *(_value(x, d.unit) for x in d.quantiles),
            _value(d.maximum, d.unit),
        )
    con.print(t)

    t = Table(box=box.ASCII2, title="failure probability", title_justify="left")
    for col in ("requirement", "failures", "P(fail)", "95 % interval"):
        t.add_column(col, justify="left" if col == "requirement" else "right")
    for f in summary.failures:
        t.add_row(
            Text(f.rule),
            f"{f.failures} / {f.n}",
            f"{f.probability:.3%}",
            f"{f.low:.3%} - {f.high:.3%}",
        )
    con.print(t)

    t = Table(
        box=box.ASCII2,
        title="drivers (Spearman rank correlation)",
        title_justify="left",
        caption="rho > 0: the measure grows with the variable; failure: with failing",
        caption_justify="left",
    )
    for col in ("measure", "variable", "rho"):
        t.add_column(col, justify="right" if col == "rho" else "left")
    for name in _headline(summary):
        for drv in summary.drivers.get(name, ())[:TOP_DRIVERS]:
            t.add_row(Text(name), Text(drv.variable), f"{drv.rho:+.3f}")
    con.print(t)


def _headline(summary: Summary) -> list[str]:
    """Measures whose drivers are shown: the eigenvalue, the deflections, failing."""
    names = [
        d.name
        for d in summary.distributions
        if d.name == "min_scaled_eigenvalue" or d.name.startswith("deflection.")
    ]
    if any(f.failures for f in summary.failures):
        names.append("failure")
    return names


def _finite(x: float) -> Any:
    return x if math.isfinite(x) else None


def to_dict(result: StudyResult, summary: Summary, source: str, output: str | None) -> dict:
    """The ``--json`` object (SI units; null: not defined or infinite, see ``n_infinite``)."""
    ok, text = verdict(result, summary)
    return {
        "file": source,
        "fixture": result.fixture_name,
        "samples": result.n,
        "requested": result.spec.samples,
        "seed": result.spec.seed,
        "interrupted": result.interrupted,
        "elapsed_s": result.elapsed,
        "workers": result.workers,
        "scheduler": result.scheduler,
        "batched": result.batched,
        "unbatched_reason": result.unbatched or None,
        "evaluated_alone": result.alone,
        "output": output,
        "variables": [
            {
                "name": v.name,
                "kind": str(v.kind),
                "distribution": v.spread.distribution,
                "width": v.spread.width,
                "unit": v.unit,
            }
            for v in result.spec.variables
        ],
        "classes": summary.classes,
        "measures": [
            {
                "name": d.name,
                "unit": d.unit,
                "n": d.n,
                "n_infinite": d.n_infinite,
                "mean": _finite(d.mean),
                "std": _finite(d.std),
                "min": _finite(d.minimum),
                "max": _finite(d.maximum),
                "quantiles": {f"{p:g}": _finite(x) for p, x in zip(QUANTILES, d.quantiles)},
            }
            for d in summary.distributions
        ],
        "failures": [
            {
                "rule": f.rule,
                "failures": f.failures,
                "n": f.n,
                "probability": _finite(f.probability),
                "low": f.low,
                "high": f.high,
            }
            for f in summary.failures
        ],
        "drivers": {
            name: [{"variable": d.variable, "rho": d.rho, "n": d.n} for d in ds]
            for name, ds in summary.drivers.items()
        },
        "invalid": [{"message": m, "count": c} for m, c in summary.invalid_messages],
        "n_invalid": summary.n_invalid,
        "verdict": {
            "max_failure_probability": result.spec.max_failure_probability,
            "passed": ok,
            "message": text,
        },
    }
