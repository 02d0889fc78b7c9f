"""The plain (piped, NO_COLOR) report written without rich: the same bytes as rich's
console in the CLI's plain mode (no terminal, ``soft_wrap``, width
:data:`fixstiff.cli.app.PLAIN_WIDTH`, ``box.ASCII2`` tables), for the subset of rich the
reports use, and only where those bytes are certain.

Importing rich's console and table and laying out the tables is ~80 ms of CPU in an
``analyze`` whose piped report is a few ASCII tables that fit the width (BENCHMARKS.md,
"Start-up", branch ``startup2``).  Anything this module cannot reproduce exactly -- a
markup bracket or backslash, a character whose cell width is not one, a control
character, blanks at the ends of a text or cell, a table wider than the console (rich
would shrink and wrap its columns), a title wider than its table, a table without rows
-- raises :class:`NeedsRich` before anything is written, and the caller renders with
rich instead.
"""

from __future__ import annotations

import re

#: Text every character of which takes one terminal cell and passes rich untouched:
#: printable ASCII, Latin-1 without the soft hyphen, Greek.  Anything else (wide or
#: zero-width characters, tabs, control codes, newlines) goes to rich.
_ONE_CELL = re.compile("[\x20-\x7e\xa0-\xac\xae-\xff\u0391-\u03c9]*")

#: The only markup the plain reports contain besides escaped text (the title).
_TAGS = ("[bold]", "[/bold]")


class NeedsRich(Exception):
    """The text or table is outside what this module reproduces byte for byte."""


def _checked(text: str) -> str:
    # rich strips the blanks at a justified cell's ends (and of lines it wraps): leading
    # or trailing blanks are left to it
    if not _ONE_CELL.fullmatch(text) or text != text.strip(" "):
        raise NeedsRich(text)
    return text


def escape(text: str) -> str:
    """rich.markup.escape for text without markup brackets or backslashes (where it is
    the identity); other text needs rich."""
    if "[" in text or "\\" in text:
        raise NeedsRich(text)
    return text


def _from_markup(text: str) -> str:
    for tag in _TAGS:
        text = text.replace(tag, "")
    return escape(text)


class PlainTable:
    """The subset of :class:`rich.table.Table` the reports use: a left-justified title,
    columns justified left or right, one-line cells; drawn as ``box.ASCII2``."""

    def __init__(self, title: str = "", box: object = None, title_justify: str = "left") -> None:
        if title_justify != "left" or not title:
            raise NeedsRich(title_justify)
        self.title = _checked(_from_markup(title))
        self.headers: list[str] = []
        self.justify: list[str] = []
        self.rows: list[tuple[str, ...]] = []

    def add_column(self, header: str = "", justify: str = "left") -> None:
        if justify not in ("left", "right"):
            raise NeedsRich(justify)
        self.headers.append(_checked(_from_markup(header)))
        self.justify.append(justify)

    def add_row(self, *cells: str) -> None:
        if len(cells) != len(self.headers):
            raise NeedsRich(cells)
        self.rows.append(tuple(_checked(_from_markup(c)) for c in cells))

    def lines(self, width: int) -> list[str]:
        """The table's lines, or NeedsRich where rich would lay it out otherwise."""
        if not self.rows or not self.headers:
            raise NeedsRich(self.title)
        cols = range(len(self.headers))
        widths = [max(len(r[i]) for r in (self.headers, *self.rows)) for i in cols]
        # rich's natural width: each column's widest cell plus padding (1, 1), and the
        # len + 1 vertical lines; beyond the console's width rich collapses columns
        total = sum(widths) + 3 * len(widths) + 1
        if total > width or len(self.title) > total:
            raise NeedsRich(self.title)
        rule = "+" + "+".join("-" * (w + 2) for w in widths) + "+"

        def row(cells: tuple[str, ...] | list[str]) -> str:
            return (
                "| "
                + " | ".join(
                    c.rjust(w) if j == "right" else c.ljust(w)
                    for c, w, j in zip(cells, widths, self.justify)
                )
                + " |"
            )

        out = [self.title, rule, row(self.headers), rule]
        out += [row(r) for r in self.rows]
        out.append(rule)
        return out


class PlainConsole:
    """Collects the report's lines as the CLI's plain rich console would print them;
    :meth:`text` gives them once the whole report is known to be reproducible."""

    def __init__(self, width: int) -> None:
        self.width = width
        self._lines: list[str] = []

    def print(self, obj: str | PlainTable, markup: bool = True) -> None:
        if isinstance(obj, PlainTable):
            self._lines.extend(obj.lines(self.width))
            return
        self._lines.append(_checked(_from_markup(obj) if markup else obj))

    def text(self) -> str:
        return "".join(line + "\n" for line in self._lines)
