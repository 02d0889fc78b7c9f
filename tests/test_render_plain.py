"""The plain report without rich (fixstiff.render.plain) gives rich's bytes, or defers.

The reference is always rich itself: the CLI's plain console (stdout not a terminal,
``soft_wrap``, width PLAIN_WIDTH) rendering the same report or table.
"""

import functools
import importlib
import io
import json
import random
import sys
from pathlib import Path

import pytest
from rich.table import Table
from typer.testing import CliRunner

from fixstiff.analysis import analyze
from fixstiff.cli import app
from fixstiff.io.fixture_file import load_fixture
from fixstiff.render import plain
from fixstiff.render.plain import NeedsRich, PlainConsole, PlainTable
from fixstiff.render.report import render

EXAMPLES = Path(__file__).resolve().parents[1] / "fixstiff" / "examples"
cli_app = importlib.import_module("fixstiff.cli.app")


def rich_console(monkeypatch):
    """The console the CLI prints a piped report on, writing into a buffer."""
    buf = io.StringIO()
    monkeypatch.setattr(sys, "stdout", buf)
    return cli_app.console(), buf


@functools.cache
def analysed(path: Path):
    doc = load_fixture(path)
    return doc, analyze(doc.fixture)


@pytest.mark.parametrize("verbose", [False, True])
@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_report_is_rich_s_bytes_without_rich(monkeypatch, path, verbose):
    _, an = analysed(path)
    con, buf = rich_console(monkeypatch)
    render(an, con, source=str(path), verbose=verbose, plain=True)
    text = PlainConsole(cli_app.PLAIN_WIDTH)
    render(an, text, source=str(path), verbose=verbose, plain=True)  # no NeedsRich
    assert text.text() == buf.getvalue()


# cell text: mostly what the plain writer reproduces, sometimes what only rich does
_GOOD = "abcxyzABC0123456789 .,:;()+-*/=<>~_'\"%#µ·°²äÖßθλχ"
_BAD = ["[red]", "[", "\\", "名", "\t", "\xad", "\u0301", "\n", "😀"]


def _cell(rng: random.Random, long: bool) -> str:
    n = rng.randint(0, 70 if long else 12)
    s = "".join(rng.choice(_GOOD) for _ in range(n))
    if rng.random() < 0.9:  # blanks at the ends: rich strips them, the writer defers
        s = s.strip(" ")
    if rng.random() < 0.03:
        i = rng.randint(0, len(s))
        s = s[:i] + rng.choice(_BAD) + s[i:]
    return s


def test_random_tables_are_rich_s_bytes_or_defer(monkeypatch):
    """600 random tables (1-8 columns, 0-4 rows, cells up to 70 characters, some wider
    than the console, some with characters rich treats otherwise): each is either drawn
    exactly as rich draws it or refused with NeedsRich."""
    from rich import box

    rng = random.Random(18)
    same = refused = 0
    for _ in range(600):
        long = rng.random() < 0.3
        ncol, nrow = rng.randint(1, 8), rng.randint(0, 4)
        title = "T" + _cell(rng, long)
        header = [_cell(rng, False) for _ in range(ncol)]
        justify = [rng.choice(["left", "right"]) for _ in range(ncol)]
        rows = [[_cell(rng, long) for _ in range(ncol)] for _ in range(nrow)]
        con, buf = rich_console(monkeypatch)
        t = Table(title=title, box=box.ASCII2, title_justify="left")
        for h, j in zip(header, justify):
            t.add_column(h, justify=j)  # type: ignore[arg-type]
        for r in rows:
            t.add_row(*r)
        con.print(t)
        text = PlainConsole(cli_app.PLAIN_WIDTH)
        try:
            p = PlainTable(title=title, title_justify="left")
            for h, j in zip(header, justify):
                p.add_column(h, justify=j)
            for r in rows:
                p.add_row(*r)
            text.print(p)
        except NeedsRich:
            refused += 1
            continue
        assert text.text() == buf.getvalue(), (title, header, rows)
        same += 1
    assert same > 200 and refused > 100  # both paths exercised (239 and 361)


@pytest.mark.parametrize(
    "text",
    ["plain words, 1.5 µm (x · y)", "tail ", "a\tb", "wide 名", "zero\u0301", "x\ny"],
)
@pytest.mark.parametrize("markup", [True, False])
def test_printed_lines_are_rich_s_bytes_or_defer(monkeypatch, text, markup):
    con, buf = rich_console(monkeypatch)
    con.print(text, markup=markup)
    out = PlainConsole(cli_app.PLAIN_WIDTH)
    try:
        out.print(text, markup=markup)
    except NeedsRich:
        assert text != "plain words, 1.5 µm (x · y)"
        return
    assert out.text() == buf.getvalue()


def test_markup_is_refused_but_for_the_title_s_bold():
    assert plain.escape("P1") == "P1"
    for name in ("[bold]P1", "P1\\", "a[b"):
        with pytest.raises(NeedsRich):
            plain.escape(name)
    out = PlainConsole(160)
    out.print("[bold]Housing[/bold]  (housing.yaml)")
    assert out.text() == "Housing  (housing.yaml)\n"
    with pytest.raises(NeedsRich):
        out.print("[red]x[/red]")


@pytest.mark.parametrize(
    "name",
    ["[bold]P1", "P1\\", "名1", "P" * 150, ":ok:", "P1·µ"],
    ids=["markup", "backslash", "wide", "too-wide-table", "emoji-code", "one-cell-unicode"],
)
def test_cli_report_with_awkward_names_is_rich_s(monkeypatch, tmp_path, name):
    """A fixel name the plain writer cannot reproduce sends the whole report to rich
    (nothing written twice); one it can is written without rich -- the same bytes."""
    src = (EXAMPLES / "example4_triangle.yaml").read_text(encoding="utf-8")
    f = tmp_path / "awkward.yaml"
    f.write_text(src.replace("{name: A,", "{name: " + json.dumps(name) + ","), encoding="utf-8")
    doc = load_fixture(f)
    assert doc.fixture.fixels[0].name == name
    an = analyze(doc.fixture)
    con, buf = rich_console(monkeypatch)
    render(an, con, source=str(f), plain=True)
    for w in doc.warnings:
        con.print(f"warning: {w}", markup=False)
    monkeypatch.undo()
    r = CliRunner().invoke(app, ["analyze", str(f)])
    assert r.exit_code == 0, r.output
    assert r.stdout == buf.getvalue()


def test_cli_quiet_line_is_rich_s(monkeypatch):
    path = EXAMPLES / "housing_7fixel.yaml"
    r = CliRunner().invoke(app, ["analyze", str(path), "-q"])
    assert r.exit_code == 0
    con, buf = rich_console(monkeypatch)
    _, an = analysed(path)
    worst = an.worst_load
    from fixstiff.units import format_quantity as q

    con.print(
        f"{path}: {an.stability.cls}; max deflection "
        f"{q(worst.max_point_deflection, 'm')} ({worst.name})",
        markup=False,
    )
    assert r.stdout == buf.getvalue()
