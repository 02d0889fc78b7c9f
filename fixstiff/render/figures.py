"""What every fixstiff figure shares: text shown as written, and a whole-or-nothing save.

matplotlib is imported by the callers (the plot modules), not here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fixstiff.io.atomic import atomic_write


def literal_text(fig: Any) -> Any:
    """Show every text of ``fig`` as written: no mathtext (``$^$`` in a fixel name would
    raise a parse error), no TeX (a user's ``text.usetex: True`` rcParam would hand the
    name to LaTeX).  Call it once the figure is complete; returns ``fig``.
    """
    from matplotlib.text import Text

    # tick labels are matplotlib's own (log axes write 10^k in mathtext): left as they are
    ticks: set[int] = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                ticks.update((id(tick.label1), id(tick.label2)))
    for artist in fig.findobj(Text):
        if id(artist) in ticks:
            continue
        artist.set_parse_math(False)
        artist.set_usetex(False)
    return fig


def save_figure(fig: Any, path: str | Path, fmt: str, **savefig_kw: Any) -> Path:
    """Write ``fig`` as ``fmt`` (``png`` or ``svg``) through
    :func:`~fixstiff.io.atomic.atomic_write`: an interrupt or a full disk leaves the
    previous file.  The format is passed explicitly (the temporary file's name has none)."""
    path = Path(path)
    with atomic_write(path, "wb") as fh:
        literal_text(fig).savefig(fh, format=fmt, **savefig_kw)
    return path
