"""``fixstiff locate FILE|PART --point x,y,z``: snap a point onto a part and show its geometry.

A fixture designer points near where a locator should touch; this prints the surface
point, the face it lies on, the inward normal and the signed principal radii and
directions there, and how they were obtained (exact B-rep geometry, or the mesh fit and
its residual), in the input's length unit; ``--json`` gives the same in SI.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from fixstiff.cli.app import (
    COMMAND_LINE,
    JsonOpt,
    NoCacheOpt,
    app,
    fail,
    guarded,
    mesh_cache,
    write_json,
)

if TYPE_CHECKING:  # numpy is imported where it is used: `--help` must not pay for it
    import numpy as np

#: Suffixes read as fixture files; every other one is a part file (mesh or CAD).
FIXTURE_SUFFIXES = (".yaml", ".yml")
#: A mesh file carries no unit: CAD exports are mostly in millimetres.
MESH_DEFAULT_UNIT = "mm"

TargetArg = Annotated[
    Path,
    typer.Argument(
        help="A fixture file (.yaml: its part) or a part file (.step/.stp/.iges/.igs, or a "
        "mesh: .stl/.obj/.ply/...).",
        show_default=False,
    ),
]
PointOpt = Annotated[
    str,
    typer.Option(
        "--point",
        "-p",
        help="The point x,y,z in --units (items may carry their own unit: '1 in,0,0').",
        show_default=False,
    ),
]
UnitsOpt = Annotated[
    str | None,
    typer.Option(
        "--units",
        "-u",
        help="Length unit of --point and of the output (mm, in, m, ...). Default: the "
        "part's (a STEP header's unit, a fixture's part.scale; mm for a bare mesh, whose "
        "file numbers are then read in it).",
        show_default=False,
    ),
]
FaceOpt = Annotated[
    int | None,
    typer.Option(
        "--face",
        help="Snap onto this face only: a STEP face number (from 1) or a mesh triangle (from 0).",
        show_default=False,
    ),
]


@app.command()
def locate(
    target: TargetArg,
    point: PointOpt,
    units: UnitsOpt = None,
    face: FaceOpt = None,
    json_out: JsonOpt = False,
    no_cache: NoCacheOpt = False,
) -> None:
    """Snap a point onto a part: surface point, face, normal, principal radii and directions."""
    from fixstiff.units import UNITS

    if not target.exists():
        raise fail(f"{target}: no such file")
    if target.is_dir():
        raise fail(f"{target}: is a directory, not a fixture or part file")
    if units is not None and units not in UNITS["length"]:
        raise fail(f"--units {units}: not a length unit (one of {', '.join(UNITS['length'])})")
    with mesh_cache(no_cache):
        locator, kind, part_unit, warnings = guarded(lambda: _load(target, units), path=str(target))
    unit = units or part_unit
    near = guarded(lambda: _parse_point(point, UNITS["length"][unit]), path=COMMAND_LINE)
    from fixstiff.geometry.snap import snap

    found = guarded(lambda: snap(locator, near, face=face, field="--point"), path=COMMAND_LINE)
    if json_out:
        write_json(_to_json(target, kind, unit, near, found, locator, warnings))
        return
    _print(target, kind, unit, near, found, locator, warnings)


def _load(target: Path, units: str | None) -> tuple[Any, str, str, list[str]]:
    """(locator, kind, length unit, warnings) of a fixture file or a part file."""
    from fixstiff.geometry.step import IGES_SUFFIXES, STEP_SUFFIXES
    from fixstiff.units import UNITS

    suffix = target.suffix.lower()
    if suffix in FIXTURE_SUFFIXES:
        from fixstiff.io.fixture_file import load_fixture

        doc = load_fixture(target)
        part = doc.fixture.part
        locator = part.mesh if part.mesh is not None else part.shape
        if locator is None:
            raise _no_geometry(target)
        kind = _kind(locator)
        unit = doc.length_unit or "mm"
        return locator, kind, unit, list(doc.warnings)
    if suffix in STEP_SUFFIXES + IGES_SUFFIXES:
        from fixstiff.geometry.step import load_step

        cad = load_step(target, field=str(target))
        return cad, "step", cad.unit or "mm", list(cad.warnings)
    from fixstiff.geometry.mesh import load_mesh

    unit = units or MESH_DEFAULT_UNIT
    mesh = load_mesh(target, UNITS["length"][unit], field=str(target))
    return mesh, "mesh", unit, list(mesh.warnings)


def _no_geometry(target: Path):
    from fixstiff.errors import FixtureFileError

    return FixtureFileError(
        "the fixture's part has no shape, mesh or STEP file to locate on",
        field="part",
        value=str(target),
        expected="part.shape, part.mesh or part.step",
    )


def _kind(locator: Any) -> str:
    from fixstiff.geometry.mesh import PartMesh
    from fixstiff.geometry.step import StepPart

    if isinstance(locator, StepPart):
        return "step"
    if isinstance(locator, PartMesh):
        return "mesh"
    return f"shape:{locator.type_name}"


def _parse_point(text: str, factor: float) -> np.ndarray:
    """``x,y,z`` in the unit of ``factor`` [m per unit]; an item with letters carries its
    own unit."""
    import numpy as np

    from fixstiff.errors import UnitError
    from fixstiff.units import parse_quantity

    items = [t.strip() for t in text.split(",")]
    if len(items) != 3 or not all(items):
        raise UnitError(
            f"expected 3 coordinates x,y,z, got {len(items)}",
            field="--point",
            value=text,
            expected="x,y,z such as 10,0,5 (in --units)",
        )
    out = []
    for i, item in enumerate(items):
        if any(c.isalpha() for c in item.replace("e", "").replace("E", "")):
            out.append(parse_quantity(item, "length", field=f"--point[{i}]"))
        else:
            out.append(parse_quantity(item, "dimensionless", field=f"--point[{i}]") * factor)
    return np.array(out)


def _fit_text(sp, locator, unit: str) -> tuple[str, float | None]:
    """How the geometry was obtained, and the fit residual [m] (0 for exact geometry)."""
    from fixstiff.units import format_length

    fit = sp.fit
    if sp.source.startswith("step:"):
        u, v = fit["uv"]
        return (
            f"exact: the surface's fundamental forms at (u, v) = ({u:.6g}, {v:.6g}); residual 0",
            0.0,
        )
    if "residual" in fit:
        if fit.get("degree") == 1:
            how = f"plane through {fit['n_vertices']} vertices (all faces coplanar)"
        elif fit.get("primitive"):  # a faceted cylinder or cone, fitted as one
            how = (
                f"{fit['primitive']} through {fit['n_vertices']} vertices within "
                f"{format_length(fit['radius'], unit)}"
            )
        else:
            how = (
                f"degree-{fit['degree']} height fit of {fit['n_vertices']} vertices within "
                f"{format_length(fit['radius'], unit)}"
            )
        return f"{how}; residual {format_length(fit['residual'], unit)}", float(fit["residual"])
    return f"exact: analytic {locator.type_name}; residual 0", 0.0


def _radius_text(r: float, unit: str) -> str:
    from fixstiff.units import format_length

    if math.isinf(r):
        return "inf (flat)"
    return format_length(r, unit) + (" (convex)" if r > 0 else " (concave)")


def _vec(v: np.ndarray) -> str:
    import numpy as np

    return "(" + ", ".join(f"{x:.6g}" for x in np.where(np.abs(v) < 1e-15, 0.0, v)) + ")"


def _print(target, kind, unit, near, found, locator, warnings) -> None:
    from fixstiff.units import format_length, format_point

    sp = found.surface
    how, _ = _fit_text(sp, locator, unit)
    lines = [
        f"{target} ({kind}); lengths in {unit}",
        f"point       {format_point(sp.point, unit)}",
        f"from        {format_point(near, unit)}, {format_length(sp.distance, unit)} away",
        f"face        {found.where}",
        f"normal      {_vec(sp.normal)} (inward: into the part)",
    ]
    for k in range(2):
        lines.append(
            f"radius {k + 1}    {_radius_text(float(sp.radii[k]), unit)} along "
            f"{_vec(sp.directions[k])}"
        )
    lines.append(f"geometry    {how}")
    lines.extend(f"warning: {w}" for w in warnings)
    sys.stdout.write("\n".join(lines) + "\n")


def _to_json(target, kind, unit, near, found, locator, warnings) -> dict:
    from fixstiff.io.serialize import json_array, json_number, jsonable

    sp = found.surface
    _, residual = _fit_text(sp, locator, unit)
    return {
        "file": str(target),
        "kind": kind,
        "input_units": unit,
        "near": json_array(near),
        "point": json_array(sp.point),
        "distance": json_number(sp.distance),
        "face": found.face,
        "face_type": found.face_type,
        "normal": json_array(sp.normal),
        "radii": json_array(sp.radii),
        "directions": json_array(sp.directions),
        "geometry_source": sp.source,
        "residual": json_number(residual),
        "fit": jsonable(sp.fit),
        "warnings": warnings,
    }
