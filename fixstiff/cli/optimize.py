"""``fixstiff optimize FILE``: move the fixels of the file's ``optimize:`` section over their
regions to improve one objective subject to the requirements; write the best layout.

Exit codes: 0 the best layout meets the file's requirements, 1 it does not, 2 bad input.
Top-level imports stay light (typer only).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from fixstiff.cli.app import (
    EXIT_CHECK_FAILED,
    EXIT_OK,
    FileArg,
    JsonOpt,
    app,
    check_outputs,
    console,
    fail,
    guarded,
    load_document,
    write_json,
)

OutputOpt = Annotated[
    Path | None,
    typer.Option(
        "--output",
        "-o",
        help="Where to write the best layout (default: FILE's name with .optimized.yaml).",
        dir_okay=False,
        show_default=False,
    ),
]
SeedOpt = Annotated[
    int | None, typer.Option("--seed", min=0, help="Random seed (default: optimize.seed, 0).")
]
MaxiterOpt = Annotated[
    int | None,
    typer.Option("--maxiter", min=1, help="Most generations (default: optimize.maxiter, 40)."),
]
PopsizeOpt = Annotated[
    int | None,
    typer.Option(
        "--popsize", min=2, help="Population per variable (default: optimize.popsize, 10)."
    ),
]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="One line: the objectives.")]


def default_output(path: Path) -> Path:
    """``part.yaml`` -> ``part.optimized.yaml`` beside it."""
    return path.with_name(f"{path.stem}.optimized.yaml")


@app.command()
def optimize(
    file: FileArg = None,
    output: OutputOpt = None,
    seed: SeedOpt = None,
    maxiter: MaxiterOpt = None,
    popsize: PopsizeOpt = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Optimise the layout of the fixels named in the file's optimize: section."""
    from dataclasses import replace

    from fixstiff.cli.progress import Progress, wanted
    from fixstiff.io.optimize_spec import read_optimize
    from fixstiff.optimize import optimize as run

    if file is None:
        raise fail("give a fixture FILE with an optimize: section")
    show = wanted(json_out or quiet)
    with Progress("reading the fixture", enabled=show):
        doc, path = load_document(file, None)
        text = guarded(lambda: Path(path).read_text(encoding="utf-8"), path=path)
        spec = guarded(lambda: read_optimize(doc, text, Path(path).parent), doc=doc)
    flags = {"seed": seed, "maxiter": maxiter, "popsize": popsize}
    spec = replace(spec, **{k: v for k, v in flags.items() if v is not None})
    out = output if output is not None else default_output(Path(path))
    check_outputs([path, *doc.inputs], out)
    with Progress(f"optimising {len(spec.regions)} fixel(s)", 1, enabled=show) as bar:
        result = guarded(lambda: run(doc, text, spec, output=out, progress=bar), doc=doc)
    guarded(lambda: _write(out, result.text), path=str(out))
    code = EXIT_OK if result.best.feasible else EXIT_CHECK_FAILED
    if json_out:
        data = result_to_dict(result, doc.length_unit)
        data.update(file=path, output=str(out), warnings=[*doc.warnings, *spec.warnings])
        write_json(data)
        raise typer.Exit(code)
    _report(result, path, out, doc, spec, quiet)
    raise typer.Exit(code)


def _write(out: Path, text: str) -> None:
    from fixstiff.io.atomic import atomic_write

    with atomic_write(out) as fh:
        fh.write(text)


def _value(x: float, objective: str) -> str:
    import math

    from fixstiff.optimize import UNITS
    from fixstiff.units import format_quantity

    if not math.isfinite(x):
        return "undefined"
    unit = UNITS[objective]
    return format_quantity(x, unit, digits=5) if unit else f"{x:.5g}"


def result_to_dict(result: Any, unit: str | None = None) -> dict:
    """The JSON of an :class:`fixstiff.optimize.OptimizeResult` (SI units)."""
    from fixstiff.io.serialize import jsonable
    from fixstiff.optimize import UNITS

    def layout(ev) -> dict:
        return {
            "value": ev.value,
            "feasible": ev.feasible,
            "violation": ev.violation,
            "failed": list(ev.failed),
        }

    return jsonable(
        {
            "objective": result.objective,
            "unit": UNITS[result.objective],
            "sense": "maximise" if result.objective == "min_scaled_eigenvalue" else "minimise",
            "initial": layout(result.initial),
            "best": layout(result.best),
            "improvement": result.improvement,
            "moves": [
                {
                    "fixel": m.fixel,
                    "region": m.region,
                    "initial": m.initial,
                    "best": m.best,
                    "distance": m.distance,
                }
                for m in result.moves
            ],
            "evaluations": result.evaluations,
            "generations": result.generations,
            "seed": result.seed,
            "maxiter": result.maxiter,
            "popsize": result.popsize,
            "message": result.message,
            "passed": result.best.feasible,
        }
    )


def _report(result: Any, path: str, out: Path, doc: Any, spec: Any, quiet: bool) -> None:
    from rich.table import Table

    from fixstiff.units import format_length, format_point

    con = console()
    ini, best = result.initial, result.best
    verdict = "meets the requirements" if best.feasible else "FAILS " + ", ".join(best.failed)
    line = (
        f"{path}: {result.objective} {_value(ini.value, result.objective)} -> "
        f"{_value(best.value, result.objective)}; best layout {verdict}; written to {out}"
    )
    if quiet:
        con.print(line, markup=False)
        return
    unit = doc.length_unit
    head = Table(title=f"{doc.fixture.name or path}: {result.objective}", box=None)
    from fixstiff.optimize import UNITS

    scale = "objective (dimensionless)" if not UNITS[result.objective] else "objective"
    for col in ("layout", scale, "requirements"):
        head.add_column(col)
    for name, ev in (("initial", ini), ("best", best)):
        status = "pass" if ev.feasible else "fail: " + ", ".join(ev.failed)
        head.add_row(name, _value(ev.value, result.objective), status)
    con.print(head)
    moves = Table(title="moves", box=None)
    for col in ("fixel", "region", "from", "to", "moved"):
        moves.add_column(col)
    for m in result.moves:
        moves.add_row(
            m.fixel,
            m.region,
            format_point(m.initial[: 2 if doc.fixture.planar else 3], unit, digits=5),
            format_point(m.best[: 2 if doc.fixture.planar else 3], unit, digits=5),
            format_length(m.distance, unit),
        )
    con.print(moves)
    con.print(
        f"{result.evaluations} layouts analysed over {result.generations} generations "
        f"(seed {result.seed}, popsize {result.popsize}, maxiter {result.maxiter}): "
        f"{result.message}",
        markup=False,
    )
    con.print(f"best layout written to {out}", markup=False)
    for w in [*doc.warnings, *spec.warnings]:
        con.print(f"warning: {w}", markup=False)
