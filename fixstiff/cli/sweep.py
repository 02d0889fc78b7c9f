"""``fixstiff sweep``: a fixture over a range of total preloads.

Registered on :data:`fixstiff.cli.app` by the import at the bottom of :mod:`fixstiff.cli`.
Top-level imports stay light (typer only); numpy, the sweep, rich and matplotlib are
imported when the command runs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from fixstiff.cli.app import (
    COMMAND_LINE,
    ExampleOpt,
    FileArg,
    JsonOpt,
    NoCacheOpt,
    app,
    check_outputs,
    console,
    fail,
    guarded,
    load_document,
    plain_output,
)
from fixstiff.errors import FixstiffError

RangeOpt = Annotated[
    str | None,
    typer.Option(
        "--preload",
        "-p",
        help="Preload range START:STOP:N with units, e.g. '100 N:5 kN:200', N at most "
        "10000 (default: f_T/10 : 10 f_T : 200 around the file's preload, with --log).",
    ),
]
LogOpt = Annotated[bool, typer.Option("--log", help="Geometric spacing (log preload axis).")]
ModelsOpt = Annotated[
    str | None,
    typer.Option(
        "--model",
        "-m",
        help="Contact models, comma-separated: hertz,linear,power, or 'all' "
        "(power only where every fixel has {c, p}). Default: the file's model.",
    ),
]
LinearFromOpt = Annotated[
    str,
    typer.Option(
        "--linear-from",
        help="Spring stiffness for 'linear' when the fixels give none, from "
        "Hertz at the nominal preload: secant F/delta (same overlap, Example 9) or tangent f' "
        "(same stiffness).",
    ),
]
NominalOpt = Annotated[
    str | None,
    typer.Option(
        "--nominal",
        help="Nominal preload where a derived spring matches Hertz "
        "(default: the file's preload, else the geometric mean of the range).",
    ),
]
CsvOpt = Annotated[
    Path | None, typer.Option("--csv", help="Write every level to a CSV file.", dir_okay=False)
]
FormatOpt = Annotated[
    str | None,
    typer.Option(
        "--format",
        "-f",
        help="Machine-readable output instead of the report, written while the levels are "
        "evaluated: json (the --json object), ndjson (one JSON object per line) or csv. "
        "Alone (no --plot/--html) up to 10,000,000 levels at constant memory.",
        show_default=False,
    ),
]
OutputOpt = Annotated[
    Path | None,
    typer.Option(
        "--output",
        "-o",
        help="Write the --json / --format output to this file (whole or not at all) "
        "instead of stdout.",
        dir_okay=False,
        show_default=False,
    ),
]
PlotOpt = Annotated[
    Path | None,
    typer.Option(
        "--plot",
        help="Write a plot (.png, .svg or .pdf): eigenvalues, physical stiffness, "
        "deflections vs preload; nominal preload, yield onset and limits marked.",
        dir_okay=False,
    ),
]
HtmlOpt = Annotated[
    Path | None,
    typer.Option(
        "--html",
        help="Write a self-contained interactive HTML page of the curves.",
        dir_okay=False,
    ),
]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="One line per model.")]
ClampScaleOpt = Annotated[
    str | None,
    typer.Option(
        "--clamp-scale",
        help="Scale every clamp force instead of the preload: START:STOP:N, e.g. "
        "'0.2:3:100'; reports critical clamp forces, the least clamp force that holds "
        "each load, and yield onset.",
    ),
]

STYLE = {
    "first-order-stable": "green",
    "second-order-stable": "green",
    "unstable": "bold red",
    "neutral": "yellow",
}
ROWS = 12  # sampled rows per model table
#: Most preload levels of a sweep that is reported, plotted or drawn.  Critical preloads
#: are refined by root finding to 1e-10 whatever the number of levels, and neither a plot
#: nor a table shows more than a few thousand; the report keeps every level's arrays.
MAX_LEVELS = 10_000
#: Most levels of a sweep whose outputs are all streamed (--json or --format, with or
#: without --csv; no report, plot or page): memory is the chunk's plus ~10 bytes per
#: level (the preload and a class index per model), so 10 million levels stay near
#: 200 MB -- while the output is ~1-2 GB of text.
MAX_STREAM_LEVELS = 10_000_000
PLOT_FORMATS = (".png", ".svg", ".pdf")


# ------------------------------------------------------------------------ parsing
def parse_range(
    spec: str,
    log: bool,
    *,
    flag: str = "--preload",
    dimension: str = "force",
    max_levels: int = MAX_LEVELS,
):
    """``START:STOP:N`` -> (n,) levels (preloads [N], or clamp-force scales), N at most
    ``max_levels``; exits 2 with a message naming the flag."""
    import numpy as np

    from fixstiff.units import parse_quantity

    shown = spec if len(spec) <= 60 else spec[:57] + "..."
    parts = spec.split(":")
    if len(parts) != 3:
        example = "'100 N:5 kN:200'" if dimension == "force" else "'0.2:3:100'"
        raise fail(f"{flag} {shown!r}: expected START:STOP:N, e.g. {example}")
    try:
        start, stop = (
            parse_quantity(p.strip(), dimension, field=flag, size=dimension == "force")
            for p in parts[:2]
        )
    except FixstiffError as err:
        raise fail(
            f"{flag} {shown!r}: {err.message}"
            + (f" (expected {err.expected})" if err.expected else "")
        ) from None
    try:
        n = int(parts[2].strip().replace("_", ""))
    except ValueError:
        raise fail(
            f"{flag} {shown!r}: N must be a whole number of levels, got {parts[2].strip()[:20]!r}"
        ) from None
    if n < 2:
        raise fail(f"{flag} {shown!r}: N must be at least 2 levels, got {n}")
    if n > max_levels:
        more = (
            f"; up to {MAX_STREAM_LEVELS:,} with --json or --format and no --plot or --html"
            if max_levels < MAX_STREAM_LEVELS and flag == "--preload"
            else ""
        )
        raise fail(
            f"{flag} {shown!r}: at most {max_levels} levels, got {n} (critical preloads "
            f"are refined to 1e-10 between levels anyway, and each level costs memory{more})"
        )
    if not 0 < start < stop:
        raise fail(
            f"{flag} {shown!r}: need 0 N < START < STOP, got START = {start:g} N, STOP = {stop:g} N"
            if dimension == "force"
            else f"{flag} {shown!r}: need 0 < START < STOP, got {start:g}, {stop:g}"
        )
    return np.geomspace(start, stop, n) if log else np.linspace(start, stop, n)


def _default_range(fixture, log: bool):
    import numpy as np

    if fixture.preload is None:
        raise fail(
            "give --preload START:STOP:N (the fixture has no total preload to "
            "centre a default range on)"
        )
    f = fixture.preload
    return np.geomspace(f / 10, 10 * f, 200) if log else np.linspace(f / 10, 10 * f, 200)


# ------------------------------------------------------------------------ output
def _spring_words(r) -> str:
    from fixstiff.units import format_quantity as q

    if r.linear_from is None:
        return ""
    k = r.linear_stiffness
    kap = (
        q(float(k[0]), "N/m")
        if k.min() == k.max()
        else f"{q(float(k.min()), 'N/m')} .. {q(float(k.max()), 'N/m')}"
    )
    if r.linear_from == "user":
        return f"springs from the file, kappa = {kap}"
    what = "F/delta, same overlap" if r.linear_from == "secant" else "f', same stiffness"
    return (
        f"{r.linear_from} springs from Hertz at {q(r.nominal_preload, 'N')} ({what}): kappa = {kap}"
    )


def _sample_rows(r) -> list[int]:
    import numpy as np

    n = len(r.preloads)
    rows = set(np.unique(np.linspace(0, n - 1, min(n, ROWS)).round().astype(int)).tolist())
    for cp in r.critical:
        j = int(np.searchsorted(r.preloads, cp.preload))
        rows.update(x for x in (j - 1, j) if 0 <= x < n)
    return sorted(rows)


def _model_table(r, bx, plain: bool):
    from rich.table import Table
    from rich.text import Text

    from fixstiff.units import format_quantity as q

    spring = _spring_words(r)
    t = Table(
        title=f"{r.model}"
        + (f" ({spring})" if spring else "")
        + f": {len(r.preloads)} levels, sampled rows",
        box=bx,
        title_justify="left",
        caption="lambda~: eigenvalues of the scaled stiffness K~ = S^T K S "
        "(dimensionless, Section V-A); deflection: largest point displacement",
        caption_justify="left",
    )
    t.add_column("f_T", justify="right")
    t.add_column("class")
    for j in range(r.eigenvalues.shape[1]):
        t.add_column(f"lambda~{j + 1}", justify="right")
    for load in r.deflections:  # a header string is markup: the name goes in as Text
        t.add_column(Text(f"{load} deflection"), justify="right")
    for i in _sample_rows(r):
        cls = r.classes[i]
        style = "" if plain else STYLE[cls]
        t.add_row(
            q(r.preloads[i], "N"),
            f"[{style}]{cls}[/{style}]" if style else cls,
            *(f"{x:.4g}" for x in r.eigenvalues[i]),
            *("-" if not d[i] == d[i] else q(d[i], "m") for d in r.deflections.values()),
        )
    return t


def _range_words(f, log: bool) -> str:
    from fixstiff.units import format_quantity as q

    spacing = "log" if log else "linear"
    return f"f_T = {q(f[0], 'N')} .. {q(f[-1], 'N')}, {len(f)} levels ({spacing})"


def render_sweep(
    results: dict, comparison: list, con, *, title: str, source: str, log: bool, plain: bool
) -> None:
    """The human report: verdict changes first, then one table per model, then the
    comparison (where verdicts differ, deflection ratios and exponents)."""
    from rich import box
    from rich.markup import escape

    bx = box.ASCII2 if plain else box.SIMPLE_HEAVY
    f = next(iter(results.values())).preloads
    head = f"[bold]{escape(title)}[/bold]"
    con.print(head + (f"  ({escape(source)})" if source and title != source else ""))
    con.print(f"preload sweep {_range_words(f, log)}; models: {', '.join(results)}", markup=False)
    flips = [(m, cp) for m, r in results.items() for cp in r.critical]
    if flips:
        head = "verdict changes inside the range:"
        con.print(head if plain else f"[bold red]{head}[/bold red]")
        for m, cp in flips:
            con.print(f"  {m}: {cp.description}", markup=False)
    else:
        con.print(
            "no critical preload in the range: "
            + "; ".join(
                f"{m} {'/'.join(dict.fromkeys(r.classes))} throughout" for m, r in results.items()
            ),
            markup=False,
        )
    for r in results.values():
        con.print(_model_table(r, bx, plain))
    _render_comparison(results, comparison, con)


def _render_comparison(results: dict, comparison: list, con) -> None:
    import numpy as np

    from fixstiff.sweep import deflection_exponents
    from fixstiff.units import format_quantity as q

    for c in comparison:
        a, b = c["models"]
        if c["intervals"]:
            for iv in c["intervals"]:
                v = iv["verdicts"]
                con.print(
                    f"{a} vs {b}: verdicts differ for f_T in {q(iv['start'], 'N')} .. "
                    f"{q(iv['stop'], 'N')} ({a} {v[a]}, {b} {v[b]})",
                    markup=False,
                )
        else:
            con.print(f"{a} vs {b}: same stability verdict at every level", markup=False)
        f = results[a].preloads
        for load, ratio in c["deflection_ratio"].items():
            ok = np.isfinite(ratio)
            if np.any(ok):
                i, j = np.flatnonzero(ok)[[0, -1]]
                con.print(
                    f"  deflection ratio {a}/{b} ({load}): {ratio[i]:.3g} at "
                    f"{q(f[i], 'N')} .. {ratio[j]:.3g} at {q(f[j], 'N')}",
                    markup=False,
                )
    lines = []
    for m, r in results.items():
        for load, e in deflection_exponents(r).items():
            if e == e:
                lines.append(f"{m} {load} ~ f_T^{e:+.3f}")
    if lines:
        con.print(
            "deflection vs preload (least-squares over stable levels; Example 8: "
            "Hertz -1/3, linear ~0): " + "; ".join(lines),
            markup=False,
        )


def _quiet_lines(results: dict, source: str) -> list[str]:
    from fixstiff.units import format_quantity as q

    out = []
    for m, r in results.items():
        if r.critical:
            steps = ", ".join(f"{c.before} -> {c.after} at {q(c.preload, 'N')}" for c in r.critical)
            out.append(f"{source}: {m}: {steps}")
        else:
            f = r.preloads
            out.append(
                f"{source}: {m}: {'/'.join(dict.fromkeys(r.classes))} over "
                f"{q(f[0], 'N')} .. {q(f[-1], 'N')} (no critical preload)"
            )
    return out


# ------------------------------------------------------------------------ the command
def _output_format(json_out: bool, fmt: str | None) -> str | None:
    """The streamed format asked for: ``--json`` is ``--format json``."""
    from fixstiff.vocabulary import SweepFormat

    if fmt is not None and fmt not in SweepFormat.values():
        raise fail(f"--format {fmt!r}: expected {SweepFormat.choices()}")
    if json_out and fmt not in (None, SweepFormat.JSON):
        raise fail(f"--json and --format {fmt} ask for two outputs on stdout; give one")
    return SweepFormat.JSON.value if json_out else fmt


def _stream(run, doc, path: str, fmt, output, csv, *, keep: bool, bar, stdout=None):
    """Every level of ``run`` through the streamed writers (``--csv``, and ``--json`` /
    ``--format`` on ``stdout`` (default ``sys.stdout``) or ``--output``), files written
    atomically; with ``keep`` also collected into SweepResults (for the report, plot or
    page), else None."""
    import contextlib
    import sys

    from fixstiff.io import sweep_stream
    from fixstiff.io.atomic import atomic_write
    from fixstiff.sweep import Collector

    collect = Collector(run) if keep else None

    def work():
        try:
            with contextlib.ExitStack() as stack:
                writers: list = []
                if csv is not None:
                    fh = stack.enter_context(atomic_write(csv))
                    writers.append(sweep_stream.CsvWriter(run, fh))
                if fmt is not None:
                    out = (
                        (stdout or sys.stdout)
                        if output is None
                        else stack.enter_context(atomic_write(output))
                    )
                    writers.append(sweep_stream.writer(fmt, run, out, path))
                if collect is not None:
                    writers.append(collect)
                return sweep_stream.stream(run, writers, progress=bar)[0]
        except BrokenPipeError:
            raise
        except OSError as err:  # a full disk names no file: name the outputs
            where = err.filename or ", ".join(str(p) for p in (output, csv) if p) or "stdout"
            raise fail(f"{where}: {err.strerror or err}") from None

    summaries = guarded(work, doc=doc)
    return None if collect is None else collect.results(summaries)


@app.command()
def sweep(
    file: FileArg = None,
    example: ExampleOpt = None,
    preload: RangeOpt = None,
    log: LogOpt = False,
    model: ModelsOpt = None,
    linear_from: LinearFromOpt = "secant",
    nominal: NominalOpt = None,
    json_out: JsonOpt = False,
    fmt: FormatOpt = None,
    output: OutputOpt = None,
    csv: CsvOpt = None,
    plot: PlotOpt = None,
    html: HtmlOpt = None,
    quiet: QuietOpt = False,
    clamp_scale: ClampScaleOpt = None,
    no_cache: NoCacheOpt = False,
) -> None:
    """Sweep the total preload: stability class, scaled eigenvalues and deflections at
    each level, critical preloads (coin snapping, Section VI) and contact-model
    comparison (Section VII)."""
    from fixstiff.vocabulary import LinearFrom

    if linear_from not in LinearFrom.values():
        raise fail(f"--linear-from {linear_from!r}: expected {LinearFrom.choices()}")
    if plot is not None and plot.suffix.lower() not in PLOT_FORMATS:
        raise fail(
            f"--plot {plot}: unsupported format {plot.suffix or '(none)'!r}; "
            "use a .png, .svg or .pdf file name"
        )
    streamed = _output_format(json_out, fmt)
    if output is not None and streamed is None:
        raise fail("--output writes the --json or --format output: give one of them")
    if clamp_scale is not None:
        if preload is not None or model is not None:
            raise fail("--clamp-scale sweeps the clamps: give no --preload or --model with it")
        if plot is not None or html is not None:
            raise fail(
                "--plot and --html draw preload sweeps; a clamp-force sweep is reported as "
                "text, --json or --csv"
            )
        if fmt is not None or output is not None:
            raise fail(
                "--format and --output stream preload sweeps; with --clamp-scale use --json "
                "or --csv"
            )
        from fixstiff.cli.clamp_sweep import run_clamp_sweep

        scales = parse_range(clamp_scale, log, flag="--clamp-scale", dimension="dimensionless")
        run_clamp_sweep(
            file, example, scales, json_out=json_out, csv=csv, quiet=quiet, no_cache=no_cache
        )
        return
    # only streamed outputs: nothing keeps every level, so many more levels are fine
    stream_only = streamed is not None and plot is None and html is None
    preloads = (
        None
        if preload is None
        else parse_range(preload, log, max_levels=MAX_STREAM_LEVELS if stream_only else MAX_LEVELS)
    )
    nominal_n = None
    if nominal is not None:
        from fixstiff.units import parse_quantity

        nominal_n = guarded(
            lambda: parse_quantity(nominal, "force", field="--nominal", size=True),
            path=COMMAND_LINE,
        )
        if not nominal_n > 0:
            raise fail(f"{COMMAND_LINE}: --nominal: must be > 0, got {nominal!r}")
    from fixstiff.cli.progress import Progress, wanted

    quiet_bar = streamed is not None or quiet
    with Progress("reading the fixture", enabled=wanted(quiet_bar)):
        doc, path = load_document(file, example, no_cache=no_cache)
    check_outputs([path, *doc.inputs], csv, plot, html, output)
    if preloads is None:
        preloads = _default_range(doc.fixture, log=True)
        log = True
    from fixstiff.sweep import SweepRun, compare_models, resolve_models

    models = guarded(
        lambda: resolve_models(doc.fixture, model),
        doc=None if model is not None else doc,
        path=COMMAND_LINE,
    )
    run = guarded(
        lambda: SweepRun(
            doc.fixture,
            preloads,
            models=models,
            linear_from=linear_from,
            nominal_preload=nominal_n,
        ),
        doc=doc,
    )
    # with a plot or page, stdout's JSON waits for them: a plot that fails (exit 2) must not
    # follow a complete JSON document (at most 10,000 levels here: held in memory)
    import io
    import sys

    held = io.StringIO() if streamed is not None and output is None and not stream_only else None
    with Progress("sweeping preload levels", 1, enabled=wanted(quiet_bar)) as bar:
        results = _stream(
            run, doc, path, streamed, output, csv, keep=not stream_only, bar=bar, stdout=held
        )
    if results is None:
        return
    comparison = compare_models(results) if len(results) > 1 else []
    if plot is not None or html is not None:
        from fixstiff.render.sweep_plot import level_physics

        physics = guarded(
            lambda: {m: level_physics(doc.fixture, r) for m, r in results.items()}, doc=doc
        )
        title = doc.fixture.name or Path(path).name
        nominal_f = nominal_n or doc.fixture.preload
    if plot is not None:
        from fixstiff.render.sweep_plot import save_sweep_plot

        guarded(
            lambda: save_sweep_plot(
                results,
                plot,
                log=log,
                title=title,
                physics=physics,
                nominal=nominal_f,
                requirements=doc.requirements,
            ),
            path=str(plot),
        )
    if html is not None:
        from fixstiff.io.atomic import atomic_write
        from fixstiff.render.html import sweep_html

        page = sweep_html(results, title=title, source=path, nominal=nominal_f, physics=physics)

        def _write() -> None:
            with atomic_write(html) as fh:
                fh.write(page)

        guarded(_write, path=str(html))
    if held is not None:
        sys.stdout.write(held.getvalue())
    if streamed is not None:
        return
    con = console()
    if quiet:
        for line in _quiet_lines(results, path):
            con.print(line, markup=False)
        return
    render_sweep(
        results,
        comparison,
        con,
        title=doc.fixture.name or path,
        source=path,
        log=log,
        plain=plain_output(),
    )
    for w in doc.warnings:
        con.print(f"warning: {w}", markup=False)
