"""``fixstiff check FILE...``: the fixture's design rules as a CI gate.

Exit codes: 0 every requirement met, 1 a requirement failed, 2 bad input (a file that does
not parse or cannot be analysed; the other files are still checked and reported).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import typer

from fixstiff.cli.app import (
    NoCacheOpt,
    app,
    check_outputs,
    fail,
    guarded,
    mesh_cache,
    plain_output,
)

FilesArg = Annotated[
    list[str],
    typer.Argument(
        help="Fixture files or glob patterns (quoted globs are expanded, ** recursive).",
        show_default=False,
    ),
]
FormatOpt = Annotated[
    str, typer.Option("--format", "-f", help="Report format: text | json | junit | github.")
]
OutputOpt = Annotated[
    Path | None,
    typer.Option(
        "--output",
        "-o",
        help="Write the report to this file (the text table still goes to "
        "stdout for json/junit/github).",
        show_default=False,
    ),
]
StabilityOpt = Annotated[
    str | None,
    typer.Option(
        "--stability",
        help="Required class: stable | first-order-stable | second-order-stable "
        "| unstable | neutral.",
        show_default=False,
    ),
]
EigOpt = Annotated[
    str | None,
    typer.Option(
        "--min-scaled-eigenvalue",
        help="Smallest admissible eigenvalue of the scaled K.",
        show_default=False,
    ),
]
DeflectionOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--max-deflection",
        help="Deflection limit, e.g. '20 um' (every load case) or "
        "'drilling=20 um' (one load case; repeat the flag for more).",
        show_default=False,
    ),
]
PressureOpt = Annotated[
    str | None,
    typer.Option(
        "--max-pressure-ratio",
        help="Largest p0 / first-yield pressure (1.0: no yield).",
        show_default=False,
    ),
]
HertzOpt = Annotated[
    bool | None,
    typer.Option(
        "--hertz-valid/--no-hertz-valid",
        help="Require small contacts (Hertz validity).",
        show_default=False,
    ),
]
PreloadRangeOpt = Annotated[
    str | None,
    typer.Option(
        "--stable-over-preload",
        help="F1:F2, e.g. '10 N:2 kN': no critical preload inside.",
        show_default=False,
    ),
]
ModelsOpt = Annotated[
    str | None,
    typer.Option(
        "--model-independent",
        help="Comma-separated models with the same verdict, e.g. hertz,linear.",
        show_default=False,
    ),
]
ContactForceOpt = Annotated[
    str | None,
    typer.Option(
        "--min-contact-force",
        help="Least locator force under every load, e.g. '20 N'.",
        show_default=False,
    ),
]
ClampingOpt = Annotated[
    str | None,
    typer.Option(
        "--max-clamping-displacement",
        help="Largest displacement of the part by clamping, e.g. '5 um'.",
        show_default=False,
    ),
]
LiftOffOpt = Annotated[
    str | None,
    typer.Option(
        "--no-lift-off",
        help="Safety factor on every load against lift-off, e.g. 1.5.",
        show_default=False,
    ),
]
SlipMarginOpt = Annotated[
    str | None,
    typer.Option(
        "--min-slip-margin",
        help="Smallest slip margin 1 - |f_t| / (mu f_n) of every frictional contact under "
        "every load, e.g. 0.3.",
        show_default=False,
    ),
]
NoSlipOpt = Annotated[
    str | None,
    typer.Option(
        "--no-slip",
        help="Safety factor on every load against slip of a frictional contact, e.g. 2 (true: 1).",
        show_default=False,
    ),
]
DeterministicOpt = Annotated[
    bool | None,
    typer.Option(
        "--deterministic-location/--no-deterministic-location",
        help="Require the locators to fix every DOF (Asada and By).",
        show_default=False,
    ),
]
LocatingErrorOpt = Annotated[
    str | None,
    typer.Option(
        "--max-locating-error",
        help="Largest worst-case point error from the locator tolerances, e.g. '10 um'.",
        show_default=False,
    ),
]
StrictOpt = Annotated[bool, typer.Option("--strict", help="A file without any requirement fails.")]


def _deflection_flag(values: list[str] | None) -> Any:
    """``--max-deflection`` values -> one limit, or a mapping load name -> limit."""
    if not values:
        return None
    per_load = [v for v in values if "=" in v]
    if per_load and len(per_load) != len(values):
        raise fail(
            "--max-deflection: give one limit for every load case or NAME=LIMIT pairs, not both"
        )
    if not per_load:
        return values[-1]
    pairs = (v.split("=", 1) for v in values)
    return {name.strip(): limit.strip() for name, limit in pairs}


def _range_flag(value: str | None) -> list[str] | None:
    if value is None:
        return None
    parts = value.split(":")
    if len(parts) != 2:
        raise fail(f"--stable-over-preload: expected F1:F2 (e.g. '10 N:2 kN'), got {value!r}")
    return [p.strip() for p in parts]


def flag_rules(
    stability: str | None = None,
    min_scaled_eigenvalue: str | None = None,
    max_deflection: list[str] | None = None,
    max_pressure_ratio: str | None = None,
    hertz_valid: bool | None = None,
    stable_over_preload: str | None = None,
    model_independent: str | None = None,
    min_contact_force: str | None = None,
    max_clamping_displacement: str | None = None,
    no_lift_off: str | None = None,
    deterministic_location: bool | None = None,
    max_locating_error: str | None = None,
    min_slip_margin: str | None = None,
    no_slip: str | None = None,
) -> dict[str, Any]:
    """The rule flags as a raw requirements mapping (for :func:`fixstiff.check.check_paths`)."""
    models = (
        None
        if model_independent is None
        else [m.strip() for m in model_independent.split(",") if m.strip()]
    )
    raw = {
        "stability": stability,
        "min_scaled_eigenvalue": min_scaled_eigenvalue,
        "max_deflection": _deflection_flag(max_deflection),
        "max_pressure_ratio": True
        if str(max_pressure_ratio).lower() == "true"
        else max_pressure_ratio,
        "hertz_valid": hertz_valid,
        "stable_over_preload": _range_flag(stable_over_preload),
        "model_independent": models,
        "min_contact_force": min_contact_force,
        "max_clamping_displacement": max_clamping_displacement,
        "no_lift_off": True if str(no_lift_off).lower() == "true" else no_lift_off,
        "deterministic_location": deterministic_location,
        "max_locating_error": max_locating_error,
        "min_slip_margin": min_slip_margin,
        "no_slip": True if str(no_slip).lower() == "true" else no_slip,
    }
    return {k: v for k, v in raw.items() if v is not None}


@app.command()
def check(
    files: FilesArg,
    fmt: FormatOpt = "text",
    output: OutputOpt = None,
    stability: StabilityOpt = None,
    min_scaled_eigenvalue: EigOpt = None,
    max_deflection: DeflectionOpt = None,
    max_pressure_ratio: PressureOpt = None,
    hertz_valid: HertzOpt = None,
    stable_over_preload: PreloadRangeOpt = None,
    model_independent: ModelsOpt = None,
    min_contact_force: ContactForceOpt = None,
    max_clamping_displacement: ClampingOpt = None,
    no_lift_off: LiftOffOpt = None,
    deterministic_location: DeterministicOpt = None,
    max_locating_error: LocatingErrorOpt = None,
    min_slip_margin: SlipMarginOpt = None,
    no_slip: NoSlipOpt = None,
    strict: StrictOpt = False,
    no_cache: NoCacheOpt = False,
) -> None:
    """Check fixture files against their requirements (and rule flags): a CI gate.

    Flags add rules or replace the file's rule of the same name.  Exit 0 when every
    requirement is met, 1 when one fails, 2 on bad input.
    """
    from fixstiff.check import CheckReport, check_file, expand_paths, parse_flag_rules
    from fixstiff.cli.progress import Progress, wanted
    from fixstiff.io.atomic import atomic_write
    from fixstiff.render.check_formats import FORMATS, format_report

    fmt = fmt.lower()
    if fmt not in FORMATS:
        raise fail(f"--format: unknown format {fmt!r} (expected {' | '.join(FORMATS)})")
    raw = flag_rules(
        stability,
        min_scaled_eigenvalue,
        max_deflection,
        max_pressure_ratio,
        hertz_valid,
        stable_over_preload,
        model_independent,
        min_contact_force,
        max_clamping_displacement,
        no_lift_off,
        deterministic_location,
        max_locating_error,
        min_slip_margin=min_slip_margin,
        no_slip=no_slip,
    )
    guarded(lambda: parse_flag_rules(raw))  # a bad flag is a usage error, once
    paths = expand_paths(files)
    check_outputs(paths, output)  # `check f.yaml -o f.yaml` would destroy f
    # as check_paths, file by file, so that a long run shows its progress
    with Progress("checking files", len(paths), enabled=wanted()) as bar, mesh_cache(no_cache):
        report = CheckReport(tuple(check_file(p, raw, strict=strict) for p in bar.track(paths)))
    # bad input is said once, on stderr; the text report on stdout only marks it ERROR
    if output is None:
        color = fmt == "text" and not plain_output()
        sys.stdout.write(format_report(report, fmt, color=color, errors=False))
    else:

        def write() -> None:
            with atomic_write(output, "w") as fh:
                fh.write(format_report(report, fmt))

        guarded(write, path=str(output))
        if fmt != "text":
            sys.stdout.write(format_report(report, "text", color=not plain_output(), errors=False))
    for f in report.files:
        if f.error is not None:
            sys.stderr.write(f"fixstiff: error: {f.error}\n")
    raise typer.Exit(report.exit_code)
