"""Formats of a :class:`~fixstiff.check.CheckReport`: text table, JSON, JUnit XML and GitHub
Actions annotations.  Pure functions returning strings; nothing here prints.
"""

from __future__ import annotations

from typing import Any

from fixstiff.check import NO_REQUIREMENTS, CheckReport, FileReport, RuleResult
from fixstiff.units import format_quantity as q

FORMATS = ("text", "json", "junit", "github")
#: How a rule's measured value is compared with its limit, for the "limit" column.
RELATION = {
    "min_scaled_eigenvalue": ">=",
    "max_deflection": "<=",
    "max_pressure_ratio": "<=",
    "hertz_valid": "<=",
    "min_contact_force": ">=",
    "max_clamping_displacement": "<=",
    "no_lift_off": ">=",
    "min_slip_margin": ">=",
    "no_slip": ">=",
    "deterministic_location": ">=",
    "max_locating_error": "<=",
}
_COLUMNS = ("file", "requirement", "measured", "limit", "result")


# ------------------------------------------------------------------------ values


def value_text(value: Any, unit: str = "") -> str:
    """A measured value or limit in words: ``"12.4 µm"``, ``"first-order-stable"``, ``"-"``.

    Parameters
    ----------
    value : float, str, bool, list, dict or None
    unit : str
        SI unit of the numbers.
    """
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value
    if isinstance(value, dict):
        return ", ".join(f"{k}: {value_text(v, unit)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return ", ".join(value_text(v, unit) for v in value) if value else "none"
    if unit:
        return q(float(value), unit)
    return f"{float(value):.4g}"


def measured_text(r: RuleResult) -> str:
    """The "measured" column of a result."""
    key = r.rule.split(".", 1)[0]
    if key == "min_contact_force" and not r.unit and r.measured is not None:
        return f"{100 * float(r.measured):.3g} % of clamped"
    if key == "no_lift_off" and r.measured is not None:
        x = float(r.measured)
        return "none up to 1000 x" if x == float("inf") else f"{x:.4g} x the load"
    if key == "no_slip" and r.measured is not None:
        x = float(r.measured)
        return "none" if x == float("inf") else f"{x:.4g} x the load"
    return value_text(r.measured, r.unit)


def limit_text(r: RuleResult) -> str:
    """The "limit" column: the limit with its relation (``"<= 20 µm"``)."""
    key = r.rule.split(".", 1)[0]
    if key == "stable_over_preload":
        lo, hi = r.limit
        return f"none in [{q(lo, 'N')}, {q(hi, 'N')}]"
    if key == "model_independent":
        return "same class: " + ", ".join(r.limit)
    rel = RELATION.get(key)
    text = value_text(r.limit, r.unit)
    if key == "min_contact_force" and not r.unit:
        text = f"{100 * float(r.limit):.3g} %"
    if key in ("no_lift_off", "no_slip"):
        text = f"{float(r.limit):.4g} x"
    return f"{rel} {text}" if rel else text


def _summary(report: CheckReport) -> str:
    c = report.counts()
    files = f"{c['files']} file{'s' * (c['files'] != 1)}"
    text = f"{files}, {c['requirements']} requirements: {c['passed']} passed, {c['failed']} failed"
    if c["errors"]:
        text += f"; {c['errors']} file{'s' * (c['errors'] != 1)} with bad input"
    return text


def _rows(report: CheckReport) -> list[tuple[str, ...]]:
    rows: list[tuple[str, ...]] = []
    for f in report.files:
        if f.error is not None:
            rows.append((f.path, "(file)", "-", "-", "ERROR"))
        elif not f.results:
            rows.append((f.path, "(none)", "-", "-", "pass"))
        for r in f.results:
            rows.append(
                (f.path, r.rule, measured_text(r), limit_text(r), "pass" if r.passed else "FAIL")
            )
    return rows


def _details(report: CheckReport, errors: bool = True) -> list[str]:
    lines = []
    for f in report.files:
        if f.error is not None and errors:
            where = "" if f.error.startswith(f.path) else f"{f.path}: "
            lines.append(f"ERROR {where}{f.error}")
        for r in f.failures:
            flag = " (flag)" if r.from_flag else ""
            lines.append(f"FAIL {f.path}:{r.line}: {r.rule}{flag}: {r.message}")
        lines += [f"warning: {f.path}: {w}" for w in f.warnings]
    return lines


# -------------------------------------------------------------------------- text


def format_text(
    report: CheckReport, *, color: bool = False, width: int = 160, errors: bool = True
) -> str:
    """The summary table file x requirement, the failures and warnings, a summary line.

    Parameters
    ----------
    report : CheckReport
    color : bool
        Rich table with colour (a terminal); else plain ASCII.
    width : int
        Width of the table in characters.
    errors : bool
        Also the bad-input messages after the table (the CLI says them once on stderr,
        so its text on stdout leaves them out).
    """
    import io

    from rich import box
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    t = Table(box=box.SIMPLE_HEAVY if color else box.ASCII2, title_justify="left")
    for col in _COLUMNS:
        t.add_column(col, overflow="fold")
    styles = {"pass": "green", "FAIL": "bold red", "ERROR": "bold red"}
    for row in _rows(report):
        style = styles[row[-1]] if color else None
        # cells hold file and load names as written: Text, never markup ("clamp [/]")
        t.add_row(*(Text(c) for c in row[:-1]), f"[{style}]{row[-1]}[/]" if style else row[-1])
    buf = io.StringIO()
    con = Console(
        file=buf,
        width=width,
        force_terminal=color,
        no_color=not color,
        color_system="standard" if color else None,
        highlight=False,
        markup=color,
        emoji=False,
    )
    con.print(t)
    for line in _details(report, errors):
        con.print(line, markup=False, soft_wrap=True)
    verdict = {0: "all requirements met", 1: "requirements failed", 2: "bad input"}
    con.print(f"{_summary(report)} -- {verdict[report.exit_code]}", markup=False, soft_wrap=True)
    return buf.getvalue()


# -------------------------------------------------------------------------- JSON


def format_json(report: CheckReport) -> str:
    """One JSON object: ``files`` (results per file, SI), ``summary``, ``exit_code``."""
    from fixstiff.io.serialize import check_report_to_dict, dumps

    return dumps(check_report_to_dict(report))


# ------------------------------------------------------------------------- JUnit


def format_junit(report: CheckReport, *, name: str = "fixstiff check") -> str:
    """JUnit XML: a test suite per file, a test case per requirement.

    A failing requirement is a ``<failure>`` carrying the measured value and the limit; a
    file that cannot be read or analysed is one test case ``(file)`` with an ``<error>``;
    a file without requirements one ``(none)`` case, ``<skipped>``.
    """
    import xml.etree.ElementTree as ET

    root = ET.Element("testsuites", name=name)
    totals = dict.fromkeys(("tests", "failures", "errors", "skipped"), 0)
    for f in report.files:
        suite = _junit_suite(f)
        root.append(suite)
        for k in totals:
            totals[k] += int(suite.get(k))
    for k, v in totals.items():
        root.set(k, str(v))
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def _junit_suite(f: FileReport):
    import xml.etree.ElementTree as ET

    suite = ET.Element("testsuite", name=f.path)
    counts = dict.fromkeys(("tests", "failures", "errors", "skipped"), 0)

    def case(rule: str, line: int):
        counts["tests"] += 1
        return ET.SubElement(
            suite, "testcase", classname=f.path, name=rule, file=f.path, line=str(line)
        )

    if f.error is not None:
        counts["errors"] += 1
        ET.SubElement(
            case("(file)", f.error_line), "error", message=f.error, type="BadInput"
        ).text = f.error
    elif not f.results:
        counts["skipped"] += 1
        ET.SubElement(case("(none)", 1), "skipped", message="no requirements")
    for r in f.results:
        tc = case(r.rule, r.line)
        if not r.passed:
            counts["failures"] += 1
            ET.SubElement(tc, "failure", message=r.message, type="RequirementFailed").text = (
                f"measured: {measured_text(r)}\nlimit: {limit_text(r)}\n"
                f"{f.path}:{r.line}: {r.message}"
            )
    for k, v in counts.items():
        suite.set(k, str(v))
    if f.warnings:
        ET.SubElement(suite, "system-out").text = "\n".join(f"warning: {w}" for w in f.warnings)
    return suite


# ------------------------------------------------------------------------ GitHub


def _escape_data(text: str) -> str:
    return text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def _escape_property(text: str) -> str:
    return _escape_data(text).replace(":", "%3A").replace(",", "%2C")


def annotation(kind: str, file: str, line: int, title: str, message: str) -> str:
    """One GitHub Actions workflow command, ``::error file=...,line=...,title=...::msg``."""
    props = ",".join(
        f"{k}={_escape_property(str(v))}"
        for k, v in (("file", file), ("line", line), ("title", title))
    )
    return f"::{kind} {props}::{_escape_data(message)}"


def format_github(report: CheckReport) -> str:
    """GitHub Actions annotations: an ``::error`` at the line of each failing requirement's
    key (line 1 for flag rules), at the error for bad input, a ``::warning`` for a file
    without requirements; then the summary line."""
    lines = []
    for f in report.files:
        if f.error is not None:
            lines.append(
                annotation("error", f.path, f.error_line, "fixstiff check: bad input", f.error)
            )
        elif not f.results:
            lines.append(
                annotation(
                    "warning",
                    f.path,
                    1,
                    "fixstiff check: no requirements",
                    "no requirements: add a requirements: section",
                )
            )
        for r in f.failures:
            title = (
                "fixstiff check: no requirements"
                if r.rule == NO_REQUIREMENTS
                else f"fixstiff check: {r.rule}"
            )
            msg = (
                r.message
                if r.measured is None
                else (f"{r.message} (measured {measured_text(r)}, limit {limit_text(r)})")
            )
            lines.append(annotation("error", f.path, r.line, title, msg))
    lines.append(_summary(report))
    return "\n".join(lines) + "\n"


def format_report(
    report: CheckReport, fmt: str = "text", *, color: bool = False, errors: bool = True
) -> str:
    """The report in one of :data:`FORMATS` (``color`` and ``errors`` apply to ``text``
    only; see :func:`format_text`)."""
    if fmt == "text":
        return format_text(report, color=color, errors=errors)
    return {"json": format_json, "junit": format_junit, "github": format_github}[fmt](report)


__all__ = [
    "FORMATS",
    "annotation",
    "format_github",
    "format_json",
    "format_junit",
    "format_report",
    "format_text",
    "limit_text",
    "measured_text",
    "value_text",
]
