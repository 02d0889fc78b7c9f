"""``fixstiff sweep FILE --clamp-scale START:STOP:N``: the clamp-force sweep's report."""

from __future__ import annotations

from pathlib import Path

from fixstiff.cli.app import check_outputs, console, guarded, load_document, write_json


def run_clamp_sweep(
    file: Path | None,
    example: str | None,
    scales,
    *,
    json_out: bool,
    csv: Path | None,
    quiet: bool,
    no_cache: bool = False,
) -> None:
    """Sweep the clamp forces of a fixture file; report as text, JSON or CSV."""
    from fixstiff.clamp_sweep import clamp_sweep
    from fixstiff.cli.progress import Progress, wanted

    show = wanted(json_out or quiet)
    with Progress("reading the fixture", enabled=show):
        doc, path = load_document(file, example, no_cache=no_cache)
    check_outputs([path, *doc.inputs], csv)
    with Progress("sweeping clamp forces", 1, enabled=show) as bar:
        result = guarded(lambda: clamp_sweep(doc.fixture, scales, progress=bar), doc=doc)
    if csv is not None:
        from fixstiff.render.clamp_sweep import write_clamp_csv

        guarded(lambda: write_clamp_csv(result, csv), path=str(csv))
    if json_out:
        from fixstiff.io.serialize import clamp_sweep_to_dict

        out = clamp_sweep_to_dict(result)
        out["file"] = path
        write_json(out)
        return
    from fixstiff.render.clamp_sweep import clamp_sweep_lines, render_clamp_sweep

    con = console()
    if quiet:
        for line in clamp_sweep_lines(result, path):
            con.print(line, markup=False)
        return
    render_clamp_sweep(result, con, title=doc.fixture.name or path, source=path)
