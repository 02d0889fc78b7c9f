"""``fixstiff analyze``: the full report of one fixture."""

from __future__ import annotations

import sys

from fixstiff.cli.app import (
    PLAIN_WIDTH,
    ExampleOpt,
    FileArg,
    HtmlOpt,
    JsonOpt,
    ModelOpt,
    NoCacheOpt,
    PlotOpt,
    PreloadOpt,
    QuietOpt,
    VerboseOpt,
    app,
    check_outputs,
    console,
    fail,
    guarded,
    load_document,
    overrides_from,
    plain_output,
    write_json,
)


@app.command()
def analyze(
    file: FileArg = None,
    example: ExampleOpt = None,
    model: ModelOpt = None,
    preload: PreloadOpt = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
    verbose: VerboseOpt = False,
    plot: PlotOpt = None,
    html: HtmlOpt = None,
    no_cache: NoCacheOpt = False,
) -> None:
    """Analyse one fixture: contact forces, K = K1 + K2, stability and deflections."""
    if plot is not None and plot.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise fail(
            f"--plot {plot}: unsupported format {plot.suffix or '(none)'!r}; "
            "use a .png, .svg or .pdf file name"
        )
    from fixstiff.analysis import analyze as run
    from fixstiff.cli.progress import Progress, wanted

    show = wanted(quiet or json_out)
    with Progress("reading and analysing the fixture", enabled=show):
        doc, path = load_document(file, example, overrides_from(model, preload), no_cache=no_cache)
        check_outputs([path, *doc.inputs], plot, html)
        an = guarded(lambda: run(doc.fixture), doc=doc)
    warnings = list(doc.warnings) + list(an.warnings)
    if plot is not None:
        from fixstiff.render.fixture_plot import save_fixture_plot

        with Progress(f"drawing {plot.name}", enabled=show):
            guarded(lambda: save_fixture_plot(an, plot), path=str(plot))
    if html is not None:
        with Progress(f"writing {html.name}", enabled=show):
            _write_html(an, doc, path, warnings, html)
    if json_out:
        from fixstiff.io.serialize import analysis_to_dict  # json only: ~7 ms of imports

        out = analysis_to_dict(an)
        out["file"] = path
        out["warnings"] = warnings
        write_json(out)
        return
    plain = plain_output()
    if plain:  # without rich where its bytes are certain (fixstiff.render.plain)
        from fixstiff.render.plain import NeedsRich, PlainConsole

        text = PlainConsole(PLAIN_WIDTH)
        try:
            _report(an, doc, path, text, quiet=quiet, verbose=verbose, plain=True)
        except NeedsRich:
            pass
        else:
            sys.stdout.write(text.text())
            return
    _report(an, doc, path, console(), quiet=quiet, verbose=verbose, plain=plain)


def _report(an, doc, path: str, con, *, quiet: bool, verbose: bool, plain: bool) -> None:
    """The report (or with ``quiet`` its one line) on ``con``, a rich console or a
    :class:`~fixstiff.render.plain.PlainConsole`."""
    from fixstiff.render.report import render
    from fixstiff.units import format_quantity as q

    if quiet:
        worst = an.worst_load
        tail = (
            ""
            if worst is None
            else f"; max deflection {q(worst.max_point_deflection, 'm')} ({worst.name})"
        )
        con.print(f"{path}: {an.stability.cls}{tail}", markup=False)
        return
    render(an, con, source=path, verbose=verbose, plain=plain)
    for w in doc.warnings:
        con.print(f"warning: {w}", markup=False)


def _write_html(an, doc, path: str, warnings: list[str], out) -> None:
    """The self-contained HTML report, with the file's requirements evaluated."""
    from fixstiff.check import evaluate
    from fixstiff.io.atomic import atomic_write
    from fixstiff.render.html import analysis_html

    rules = guarded(lambda: evaluate(an, doc.requirements), doc=doc) if doc.requirements else ()
    page = analysis_html(an, source=path, requirements=rules, warnings=warnings)

    def write() -> None:
        with atomic_write(out) as fh:
            fh.write(page)

    guarded(write, path=str(out))
