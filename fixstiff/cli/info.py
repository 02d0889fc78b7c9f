"""``fixstiff schema``, ``materials`` and ``examples``: what the tool knows."""

from __future__ import annotations

from fixstiff.cli.app import JsonOpt, app, console, examples_dir, write_json


@app.command()
def schema() -> None:
    """Print the JSON Schema of the fixture-file format (for editors)."""
    from fixstiff.io.schema import fixture_schema

    write_json(fixture_schema())


@app.command()
def materials(json_out: JsonOpt = False) -> None:
    """List the material library (E, nu, yield strength, source)."""
    from rich.table import Table

    from fixstiff.mechanics.materials import list_materials
    from fixstiff.units import format_quantity as q

    mats = list_materials()
    if json_out:
        write_json(
            [
                {
                    "name": m.name,
                    "E": None if m.rigid else m.E,
                    "nu": m.nu,
                    "yield_strength": m.yield_strength,
                    "source": m.source,
                }
                for m in mats
            ]
        )
        return
    t = Table(title="Materials (name them in a fixture file, e.g. material: steel-1045)")
    for col in ("name", "E", "nu", "yield", "source"):
        t.add_column(col, justify="right" if col in ("E", "nu", "yield") else "left")
    for m in mats:
        t.add_row(
            m.name,
            "rigid" if m.rigid else q(m.E, "Pa"),
            f"{m.nu:g}",
            "-" if m.yield_strength is None else q(m.yield_strength, "Pa"),
            m.source,
        )
    console().print(t)


@app.command()
def examples() -> None:
    """List the shipped example fixtures (run one with `fixstiff analyze --example NAME`)."""
    import yaml

    root = examples_dir()
    con = console()
    for p in sorted(root.glob("*.yaml")):
        with open(p, encoding="utf-8") as fh:
            first = fh.readline().lstrip("# ").strip()
        try:
            name = (yaml.safe_load(p.read_text(encoding="utf-8")) or {}).get("name", "")
        except yaml.YAMLError:
            name = ""
        con.print(f"{p.stem:32s} {name or first}", markup=False)
