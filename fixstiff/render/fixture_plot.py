"""A picture of an analysed fixture: the part, the contacts with their forces, and the
part displaced by the worst load case (or by the softest mode when there is no load or
the grasp is not stable), exaggerated so that it can be seen.

matplotlib (Agg canvas, no display) is imported inside the functions.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fixstiff.linalg import length_scaling
from fixstiff.mechanics.deflection import full_twist, point_displacements
from fixstiff.render.figures import literal_text, save_figure
from fixstiff.units import format_quantity

FORMATS = ("png", "svg")


def _part_points(an) -> np.ndarray:
    from fixstiff.analysis import deflection_points
    from fixstiff.geometry.contacts import build

    return deflection_points(an.fixture, build(an.fixture))


def _motion(an) -> tuple[np.ndarray, str]:
    """Twist (6,) to draw and its label: the worst load, else the softest mode."""
    worst = an.worst_load
    if worst is not None:
        return full_twist(worst.twist, an.fixture.planar), f"under load {worst.name!r}"
    y = an.stability.eigenvectors[:, 0] * length_scaling(an.fixture.planar, an.scaling.l_c)
    return full_twist(y, an.fixture.planar), f"softest mode ({an.softest_mode})"


def fixture_figure(an, *, title: str = ""):
    """Figure of the part (points), contacts (arrows along N, length ~ force) and the
    displaced part.

    Parameters
    ----------
    an : Analysis
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    planar = an.fixture.planar
    origin = np.asarray(an.fixture.part.origin, float)
    pts = _part_points(an)
    twist, label = _motion(an)
    u = point_displacements(twist, pts, origin)
    size = an.scaling.l_c
    umax = float(np.linalg.norm(u, axis=-1).max()) or 1.0
    gain = 0.15 * size / umax
    moved = pts + gain * u

    P = np.array([c.point for c in an.contacts])
    N = np.array([c.normal for c in an.contacts])
    F = np.array([c.force for c in an.contacts])
    arrow = 0.25 * size * F / F.max()
    tails = P - N * arrow[:, None]  # fixels push along N into the part

    fig = Figure(figsize=(7.5, 6.5))
    mm = 1e3
    dot = 2 if len(pts) > 200 else 6  # dense shape samples vs a few given points
    if planar:
        ax = fig.add_subplot()
        ax.plot(pts[:, 0] * mm, pts[:, 1] * mm, ".", ms=dot, color="0.55", label="part")
        ax.plot(
            moved[:, 0] * mm,
            moved[:, 1] * mm,
            ".",
            ms=dot,
            color="#d62728",
            label=f"displaced x{gain:.3g}, {label}",
        )
        ax.quiver(
            tails[:, 0] * mm,
            tails[:, 1] * mm,
            N[:, 0] * arrow * mm,
            N[:, 1] * arrow * mm,
            angles="xy",
            scale_units="xy",
            scale=1,
            color="#1f77b4",
            width=0.006,
            label="contact forces",
        )
        for c, t in zip(an.contacts, tails):
            ax.annotate(
                f"{c.name}\n{format_quantity(c.force, 'N')}",
                t[:2] * mm,
                fontsize=8,
                ha="center",
                va="center",
                color="#1f77b4",
            )
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
    else:
        ax = fig.add_subplot(projection="3d")
        ax.scatter(*(pts.T * mm), s=dot**2 / 4, color="0.55", label="part")
        ax.scatter(
            *(moved.T * mm), s=dot**2 / 4, color="#d62728", label=f"displaced x{gain:.3g}, {label}"
        )
        d = N * arrow[:, None]
        ax.quiver(*(tails.T * mm), *(d.T * mm), color="#1f77b4", label="contact forces")
        for c, t in zip(an.contacts, tails):
            ax.text(
                *(t * mm), f"{c.name} {format_quantity(c.force, 'N')}", fontsize=7, color="#1f77b4"
            )
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_zlabel("z [mm]")
        ax.set_box_aspect(np.ptp(np.vstack([pts, tails]), axis=0) + 1e-12)
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(title or f"{an.fixture.name or 'fixture'}: {an.stability.cls}", fontsize=10)
    return literal_text(fig)


def save_fixture_plot(an, path: str | Path, *, title: str = "") -> Path:
    """Write :func:`fixture_figure` as PNG or SVG (by the file's extension)."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise ValueError(f"plot format {fmt!r}: expected one of {FORMATS}")
    fig = fixture_figure(an, title=title)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    return save_figure(fig, path, fmt, dpi=120, bbox_inches="tight")
