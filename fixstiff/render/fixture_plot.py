"""A drawing sheet of an analysed fixture: the part as shaded triangles coloured by its
displacement under the worst load (or in its softest mode), the deformed outline
magnified, the fixels as glyphs (locators and clamps in two colours), the contact forces
as arrows to a stated scale, and labels placed so that they do not overlap.

3-D fixtures get the isometric view plus the top, front and right views (third-angle
arrangement, one common scale); planar fixtures one view of the plane.  matplotlib (Agg
canvas, no display) is imported inside the functions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fixstiff.linalg import length_scaling
from fixstiff.mechanics.deflection import full_twist, point_displacements
from fixstiff.render import view3d
from fixstiff.render.figures import literal_text
from fixstiff.units import format_quantity

FORMATS = ("png", "svg", "pdf")

#: Fixel colours by ``Fixel.role``.
ROLE_COLOURS = {"locator": "#d62728", "clamp": "#ff9f1c"}
OTHER_ROLE = "#7f7f7f"
ARROW = "#111111"
DEFORMED = "#c2185b"
#: Part colour map: light to dark blue with displacement, leaving red/orange to fixels.
CMAP = "Blues"
CMAP_RANGE = (0.18, 0.85)
LIGHT = np.array([-0.35, 0.45, 0.82])  # screen coordinates: from the upper left, front
#: Largest deformation drawn, as a fraction of the part's size.
DEFORM_FRACTION = 0.08
#: Longest force arrow, as a fraction of the part's size.
ARROW_FRACTION = 0.45


def tip_kind(fixel) -> str:
    """Glyph of a fixel: its tip's ``kind`` when the model has one, else ``sphere`` for a
    finite tip radius and ``pad`` for a flat tip."""
    kind = getattr(fixel.tip, "kind", None)
    if kind:
        return str(kind)
    return "sphere" if np.all(np.isfinite(fixel.tip.radii)) else "pad"


@dataclass(frozen=True)
class Motion:
    """What the colours and the deformed outline show.

    Attributes
    ----------
    twist : (6,) float [m, rad]
    label : str
    forces : (k,) float [N] or None
        Contact forces under the load (None for a mode).
    load : bool
        A load case's twist (a real amplitude), else a mode (amplitude arbitrary).
    """

    twist: np.ndarray
    label: str
    forces: np.ndarray | None
    load: bool = True


def motion_of(an) -> Motion:
    """The worst load's twist, else the softest mode's (scaled back to a twist)."""
    worst = an.worst_load
    if worst is not None:
        return Motion(
            full_twist(worst.twist, an.fixture.planar),
            f"under load '{worst.name}'",
            None if worst.contact_forces is None else np.asarray(worst.contact_forces, float),
        )
    y = an.stability.eigenvectors[:, 0] * length_scaling(an.fixture.planar, an.scaling.l_c)
    y = y / max(float(np.abs(y).max()), 1e-300)
    return Motion(
        full_twist(y, an.fixture.planar), f"softest mode ({an.softest_mode})", None, load=False
    )


@dataclass(frozen=True)
class Scene:
    """Everything a view draws, in body coordinates [m]."""

    surface: view3d.Surface  # outlines (shared vertices)
    fine: view3d.Surface  # coloured triangles
    normals: np.ndarray  # of ``fine``
    outline_normals: np.ndarray  # of ``surface``
    edge_vertices: np.ndarray
    edge_faces: np.ndarray
    u: np.ndarray  # (n, 3) displacement of the vertices of ``surface`` [m]
    u_fine: np.ndarray  # (n', 3) of ``fine``
    gain: float
    motion: Motion
    names: list[str]
    roles: list[str]
    kinds: list[str]
    points: np.ndarray  # (k, 3) contact points
    normals_in: np.ndarray  # (k, 3) inward normals
    radii: np.ndarray  # (k,) glyph radii [m]
    forces: np.ndarray  # (k,) preload forces [N]
    arrow_per_newton: float  # [m/N]
    size: float


def build_scene(an) -> Scene:
    surface = view3d.part_surface(an.fixture)
    origin = np.asarray(an.fixture.part.origin, float)
    mo = motion_of(an)
    u = point_displacements(mo.twist, surface.vertices, origin)
    v = surface.vertices
    size = 0.5 * float(np.linalg.norm(np.ptp(v, axis=0))) or an.scaling.l_c
    umax = float(np.linalg.norm(u, axis=1).max())
    gain = DEFORM_FRACTION * size / umax if umax > 0 else 0.0
    ev, ef = view3d.edges(surface)
    fine = view3d.refine(surface, size / 14)
    P = np.array([c.point for c in an.contacts], float)
    N = np.array([c.normal for c in an.contacts], float)
    F = np.array([c.force for c in an.contacts], float)
    fixels = an.fixture.fixels
    tip_r = np.array([float(np.min(np.abs(fx.tip.radii))) for fx in fixels])
    # true tip size where it reads; clamped so a huge crown or a flat pad stays a glyph
    radii = np.clip(np.where(np.isfinite(tip_r), tip_r, 0.0), 0.035 * size, 0.09 * size)
    peak = float(np.max(np.abs(F))) if len(F) else 0.0
    return Scene(
        surface=surface,
        fine=fine,
        normals=fine.normals(),
        outline_normals=surface.normals(),
        edge_vertices=ev,
        edge_faces=ef,
        u=u,
        u_fine=point_displacements(mo.twist, fine.vertices, origin),
        gain=gain,
        motion=mo,
        names=[c.name for c in an.contacts],
        roles=[str(fx.role) for fx in fixels],
        kinds=[tip_kind(fx) for fx in fixels],
        points=P,
        normals_in=N,
        radii=radii,
        forces=F,
        arrow_per_newton=ARROW_FRACTION * size / peak if peak > 0 else 0.0,
        size=size,
    )


# ---------------------------------------------------------------- drawing one view
def _extent(scene: Scene, view: view3d.View) -> np.ndarray:
    """(2, 2) screen box [[xmin, ymin], [xmax, ymax]] of part, deformed part, glyphs and
    arrows in ``view``."""
    s = scene
    pts = [s.surface.vertices, s.surface.vertices + s.gain * s.u]
    if len(s.points):
        tails = s.points - s.normals_in * (s.forces * s.arrow_per_newton)[:, None]
        centres = s.points - s.normals_in * s.radii[:, None]
        pts += [tails, centres + s.radii[:, None], centres - s.radii[:, None]]
    xy = view3d.project(np.vstack(pts), view)[:, :2]
    return np.vstack([xy.min(axis=0), xy.max(axis=0)])


def _shade(scene: Scene, view: view3d.View, order: np.ndarray, norm, cmap) -> np.ndarray:
    """RGBA of the faces in ``order``: colour of the mean vertex displacement, dimmed by
    Lambert shading with the light in screen coordinates."""
    umag = np.linalg.norm(scene.u_fine, axis=1)[scene.fine.faces[order]].mean(axis=1)
    rgba = cmap(norm(umag))
    light = LIGHT / np.linalg.norm(LIGHT)
    n_screen = scene.normals[order] @ view.basis.T
    lam = np.abs(n_screen @ light)  # open surfaces are lit from either side
    rgba[:, :3] *= (0.62 + 0.38 * lam)[:, None]
    return rgba


def _outline_segments(scene: Scene, view: view3d.View, vertices: np.ndarray, normals):
    facing = normals @ view.basis[2]
    mask = view3d.silhouette(scene.edge_faces, facing)
    seg = vertices[scene.edge_vertices[mask]]
    return view3d.project(seg, view)[..., :2]


def _face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    t = vertices[faces]
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    return n / np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]


def draw_view(ax, scene: Scene, view: view3d.View, norm, cmap, limits) -> list:
    """Draw the part, deformed outline, fixels and arrows of one view on ``ax``; return
    the label anchors [(screen xy, text, colour)]."""
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.patches import Circle, FancyArrowPatch, Rectangle

    s = scene
    order, _ = view3d.painter(s.fine, view, s.normals)
    xy = view3d.project(s.fine.vertices, view)[:, :2]
    polys = PolyCollection(
        xy[s.fine.faces[order]],
        facecolors=_shade(s, view, order, norm, cmap),
        edgecolors="none",
        antialiased=False,  # no hairline seams between neighbouring triangles
        zorder=2,
    )
    polys.set_rasterized(True)  # vector files stay small; lines and text stay vector
    ax.add_collection(polys)
    ax.add_collection(
        LineCollection(
            _outline_segments(s, view, s.surface.vertices, s.outline_normals),
            colors="0.15",
            linewidths=0.7,
            zorder=3,
        )
    )
    if s.gain > 0:
        moved = s.surface.vertices + s.gain * s.u
        seg = _outline_segments(s, view, moved, _face_normals(moved, s.surface.faces))
        ax.add_collection(LineCollection(seg, colors=DEFORMED, linewidths=1.1, zorder=4))
    anchors = []
    toward = view.basis[2]
    for i, name in enumerate(s.names):
        colour = ROLE_COLOURS.get(s.roles[i], OTHER_ROLE)
        r = s.radii[i]
        centre3 = s.points[i] - s.normals_in[i] * r
        cx, cy = view3d.project(centre3, view)[:2]
        c = np.array([cx, cy])
        # a glyph on the far side of the part is hidden: drawn dashed on top, faint
        visible = not s.surface.closed or float(-s.normals_in[i] @ toward) > -0.25
        z = 6 if visible else 1.5
        if s.kinds[i] == "sphere":
            ax.add_patch(Circle((cx, cy), r, facecolor=colour, edgecolor="0.1", lw=0.6, zorder=z))
            if visible:  # a highlight so that it reads as a ball
                ax.add_patch(
                    Circle(
                        c + r * np.array([-0.3, 0.3]),
                        0.35 * r,
                        color="white",
                        alpha=0.45,
                        lw=0,
                        zorder=z + 0.1,
                    )
                )
        else:
            ax.add_patch(
                Rectangle(c - r, 2 * r, 2 * r, facecolor=colour, edgecolor="0.1", lw=0.6, zorder=z)
            )
        if not visible:
            ax.add_patch(
                Circle(
                    (cx, cy), r, fill=False, edgecolor=colour, lw=0.8, ls="--", alpha=0.8, zorder=5
                )
            )
        length = s.forces[i] * s.arrow_per_newton
        head = view3d.project(s.points[i], view)[:2]
        tail = view3d.project(s.points[i] - s.normals_in[i] * length, view)[:2]
        segment = None
        if np.linalg.norm(head - tail) > 0.02 * s.size:
            segment = (tail, head)
            ax.add_patch(
                FancyArrowPatch(
                    (float(tail[0]), float(tail[1])),
                    (float(head[0]), float(head[1])),
                    arrowstyle="-|>",
                    mutation_scale=9,
                    color=ARROW,
                    lw=1.1,
                    shrinkA=0,
                    shrinkB=0,
                    zorder=7 if visible else 1.6,
                    alpha=1.0 if visible else 0.4,
                )
            )
        text = f"{name} {format_quantity(s.forces[i], 'N')}"
        if s.motion.forces is not None:
            fl = s.motion.forces[i]
            text += "\n-> lifts off" if fl <= 0 else f"\n-> {format_quantity(fl, 'N')}"
        anchors.append((c, r, text, colour, visible, segment))
    ax.set_xlim(limits[0])
    ax.set_ylim(limits[1])
    return anchors


# ---------------------------------------------------------------- labels
def place_labels(ax, anchors, fontsize: float = 7.0) -> None:
    """Greedy label placement: each label, largest first, takes the candidate position
    around its glyph that overlaps least with labels already placed, with the glyphs, the
    force arrows and the axes edge, preferring short leaders pointing away from the
    drawing's centre."""
    if not anchors:
        return
    fig = ax.figure
    to_pt = 72.0 / fig.dpi
    pix = ax.transData.transform(np.array([a[0] for a in anchors]))
    pt = pix * to_pt
    rad = np.array(
        [
            np.linalg.norm(ax.transData.transform(a[0] + [a[1], 0]) - ax.transData.transform(a[0]))
            * to_pt
            for a in anchors
        ]
    )
    # points along every arrow [pt], which a label should not cover
    t = np.linspace(0.0, 1.0, 12)[:, None]
    arrows = [
        ax.transData.transform(a[5][0] + t * (a[5][1] - a[5][0])) * to_pt
        for a in anchors
        if a[5] is not None
    ]
    arrow_pts = np.vstack(arrows) if arrows else np.zeros((0, 2))
    box = ax.get_window_extent()
    x0, y0, x1, y1 = (np.array([box.x0, box.y0, box.x1, box.y1]) * to_pt).tolist()
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    sizes = []
    for _, _, text, *_ in anchors:
        lines = text.split("\n")
        sizes.append(
            (0.62 * fontsize * max(len(ln) for ln in lines) + 4, 1.25 * fontsize * len(lines) + 3)
        )
    placed: list[tuple[float, float, float, float]] = []
    angles = np.deg2rad(np.arange(0, 360, 22.5))
    order = np.argsort([-(w * h) for w, h in sizes])
    for i in order:
        w, h = sizes[i]
        out = pt[i] - centre
        out = out / (np.linalg.norm(out) or 1.0)
        best: tuple[float, float, float, float] = (0.0, 0.0, w, h)
        best_cost = math.inf
        for dist in (6.0, 16.0, 30.0, 48.0):
            for a in angles:
                d = np.array([math.cos(a), math.sin(a)])
                # the box's nearest corner sits ``dist`` beyond the glyph along d
                cx = pt[i][0] + d[0] * (rad[i] + dist + w / 2)
                cy = pt[i][1] + d[1] * (rad[i] + dist + h / 2)
                bx = (cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
                cost = 0.02 * dist - 0.5 * float(d @ out)
                for p in placed:
                    cost += 10.0 * _overlap(bx, p) / (w * h)
                for j in range(len(anchors)):
                    g = (pt[j][0] - rad[j], pt[j][1] - rad[j], pt[j][0] + rad[j], pt[j][1] + rad[j])
                    cost += 3.0 * _overlap(bx, g) / (w * h)
                covered = (
                    (arrow_pts[:, 0] > bx[0])
                    & (arrow_pts[:, 0] < bx[2])
                    & (arrow_pts[:, 1] > bx[1])
                    & (arrow_pts[:, 1] < bx[3])
                )
                cost += 0.25 * float(covered.sum())
                inside = _overlap(bx, (x0, y0, x1, y1))
                cost += 20.0 * (1.0 - inside / (w * h))
                if cost < best_cost:
                    best, best_cost = bx, cost
        placed.append(best)
        pos = np.array([(best[0] + best[2]) / 2, (best[1] + best[3]) / 2])
        c, _, text, colour, visible, _ = anchors[i]
        ax.annotate(
            text,
            xy=c,
            xytext=(pos - pt[i]),
            textcoords="offset points",
            ha="center",
            va="center",
            fontsize=fontsize,
            color="0.05",
            alpha=1.0 if visible else 0.6,
            bbox={
                "boxstyle": "round,pad=0.2",
                "fc": "white",
                "ec": colour,
                "lw": 0.6,
                "alpha": 0.85,
            },
            arrowprops={"arrowstyle": "-", "color": colour, "lw": 0.6, "shrinkA": 0, "shrinkB": 2},
            zorder=9,
            annotation_clip=False,
        )


def _overlap(a, b) -> float:
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    return w * h if w > 0 and h > 0 else 0.0


# ---------------------------------------------------------------- the sheet
def _limits(extents: list[np.ndarray], boxes: list[tuple[float, float]], pad: float = 0.12):
    """Axis limits of every view at one common scale [m per inch] that fits them all."""
    scale = 0.0
    for e, (w, h) in zip(extents, boxes):
        span = (e[1] - e[0]) * (1 + 2 * pad)
        scale = max(scale, span[0] / w, span[1] / h)
    out = []
    for e, (w, h) in zip(extents, boxes):
        mid = 0.5 * (e[0] + e[1])
        out.append(
            (
                (mid[0] - 0.5 * w * scale, mid[0] + 0.5 * w * scale),
                (mid[1] - 0.5 * h * scale, mid[1] + 0.5 * h * scale),
            )
        )
    return out, scale


def _mm_axis(ax, view: view3d.View) -> None:
    from matplotlib.ticker import FuncFormatter

    if not view.axes[0]:
        ax.set_axis_off()
        return
    fmt = FuncFormatter(lambda x, _: f"{x * 1e3:g}")
    ax.xaxis.set_major_formatter(fmt)
    ax.yaxis.set_major_formatter(fmt)
    ax.set_xlabel(f"{view.axes[0]} [mm]", fontsize=8, labelpad=1)
    ax.set_ylabel(f"{view.axes[1]} [mm]", fontsize=8, labelpad=1)
    ax.tick_params(labelsize=7)
    for sp in ax.spines.values():
        sp.set_color("0.6")
    ax.grid(True, alpha=0.15, lw=0.5)


def _triad(ax, view: view3d.View) -> None:
    """Body axes in the lower left corner of the view."""
    o = np.array([0.08, 0.1])
    for k, name in enumerate("xyz"):
        d = view.basis[:2, k] * 0.06
        if np.linalg.norm(d) < 1e-3:
            continue
        ax.annotate(
            "",
            xy=o + d,
            xytext=o,
            xycoords="axes fraction",
            arrowprops={"arrowstyle": "-|>", "color": "0.25", "lw": 0.8, "mutation_scale": 7},
        )
        ax.text(
            *(o + 1.35 * d),
            name,
            transform=ax.transAxes,
            fontsize=7,
            color="0.25",
            ha="center",
            va="center",
        )


def fixture_figure(an, *, title: str = ""):
    """The drawing sheet of an analysis.

    Parameters
    ----------
    an : Analysis
    title : str
        Heading; default the fixture's name and stability class.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.figure import Figure

    scene = build_scene(an)
    base = colormaps[CMAP]
    cmap = ListedColormap(base(np.linspace(*CMAP_RANGE, 256)))
    umag = np.linalg.norm(scene.u, axis=1)
    norm = Normalize(0.0, float(umag.max()) or 1.0)

    if an.fixture.planar:
        fig = Figure(figsize=(9.0, 7.6))
        rects = {"top": (0.08, 0.14, 0.76, 0.78)}
        views = {"top": view3d.VIEWS["top"]}
    else:
        fig = Figure(figsize=(12.0, 10.0))
        rects = {
            "top": (0.05, 0.565, 0.42, 0.36),
            "iso": (0.5, 0.565, 0.42, 0.36),
            "front": (0.05, 0.13, 0.42, 0.36),
            "right": (0.5, 0.13, 0.42, 0.36),
        }
        views = {k: view3d.VIEWS[k] for k in rects}
    FigureCanvasAgg(fig)
    W, H = fig.get_size_inches()
    boxes = [(rects[k][2] * W, rects[k][3] * H) for k in views]
    limits, _ = _limits([_extent(scene, v) for v in views.values()], boxes)
    for (key, view), lim in zip(views.items(), limits):
        ax = fig.add_axes(rects[key])
        anchors = draw_view(ax, scene, view, norm, cmap, lim)
        _mm_axis(ax, view)
        ax.set_title(
            view.name + ("" if not view.axes[0] else f" ({view.axes[0]}-{view.axes[1]})"),
            fontsize=9,
            loc="left",
        )
        if key == "iso":
            _triad(ax, view)
        place_labels(ax, anchors)
    _legend(fig, scene, an, cmap, norm, limits, boxes)
    name = an.fixture.name or "fixture"
    fig.suptitle(
        title and title or f"{name}: {an.stability.cls}",
        x=0.05,
        y=0.975,
        ha="left",
        fontsize=12,
    )
    return literal_text(fig)


def _legend(fig, scene: Scene, an, cmap, norm, limits, boxes) -> None:
    base = "clamped" if an.clamping is not None else "preload"
    from matplotlib.cm import ScalarMappable
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyArrowPatch

    s = scene
    cax = fig.add_axes((0.94, 0.2, 0.015, 0.6) if not an.fixture.planar else (0.88, 0.3, 0.02, 0.5))
    if s.motion.load:
        unit, factor = _length_unit(float(norm.vmax))
        sm = ScalarMappable(norm=type(norm)(0.0, norm.vmax * factor), cmap=cmap)
        label = f"|displacement| [{unit}], {s.motion.label}"
    else:  # a mode has no amplitude: relative colours
        sm = ScalarMappable(norm=type(norm)(0.0, 1.0), cmap=cmap)
        label = f"relative |displacement|, {s.motion.label}"
    cb = fig.colorbar(sm, cax=cax)
    cb.set_label(label, fontsize=8)
    cb.ax.tick_params(labelsize=7)
    handles, labels = [], []
    roles = list(dict.fromkeys(s.roles))
    for r in ("locator", "clamp"):
        if r in roles or r == "locator":
            handles.append(Line2D([], [], ls="", marker="o", ms=8, mfc=ROLE_COLOURS[r], mec="0.1"))
            labels.append(f"{r}s" if r in roles else f"{r}s (none)")
    for r in roles:
        if r not in ROLE_COLOURS:
            handles.append(Line2D([], [], ls="", marker="o", ms=8, mfc=OTHER_ROLE, mec="0.1"))
            labels.append(r)
    handles.append(Line2D([], [], color=DEFORMED, lw=1.2))
    if s.gain > 0:
        labels.append(
            f"deformed outline, displacement magnified x{_factor(s.gain)}"
            if s.motion.load
            else f"deformed outline, mode shape at {DEFORM_FRACTION:.0%} of the part's size"
        )
    else:
        labels.append("deformed outline (no displacement)")
    handles.append(Line2D([], [], color="0.15", lw=0.8))
    labels.append("part outline" + (f"; {s.surface.note}" if s.surface.note else ""))
    y = 0.02 if not an.fixture.planar else 0.02
    leg = fig.legend(
        handles,
        labels,
        loc="lower left",
        bbox_to_anchor=(0.05, y),
        fontsize=8,
        frameon=False,
        ncol=2,
    )
    leg.set_zorder(10)
    # force scale: an arrow of a round force at the sheet's common scale
    if s.arrow_per_newton > 0:
        f_ref = _round_force(float(np.max(s.forces)))
        (xlim, _), (w, _) = limits[0], boxes[0]
        m_per_inch = (xlim[1] - xlim[0]) / w
        W = fig.get_size_inches()[0]
        while f_ref * s.arrow_per_newton / m_per_inch > 0.15 * W:  # a short reference
            f_ref = _round_force(0.99 * f_ref)
        length_in = f_ref * s.arrow_per_newton / m_per_inch
        x0, y0 = 0.62, 0.06
        fig.patches.append(
            FancyArrowPatch(
                (x0, y0),
                (x0 + length_in / W, y0),
                transform=fig.transFigure,
                arrowstyle="-|>",
                mutation_scale=9,
                color=ARROW,
                lw=1.1,
            )
        )
        fig.text(
            x0 + length_in / W + 0.01,
            y0,
            f"= {format_quantity(f_ref, 'N')} contact force ({base})",
            fontsize=8,
            va="center",
        )
        if s.motion.forces is not None:
            fig.text(
                x0,
                y0 - 0.025,
                f"labels: {base} force -> force under the load",
                fontsize=7,
                color="0.3",
            )


def _factor(g: float) -> str:
    return f"{g:,.0f}" if g >= 100 else f"{g:.3g}"


def _round_force(f: float) -> float:
    """1, 2 or 5 times a power of ten at or below ``f``."""
    if f <= 0:
        return 1.0
    e = 10 ** math.floor(math.log10(f))
    return max(m * e for m in (1, 2, 5) if m * e <= f)


def _length_unit(x: float) -> tuple[str, float]:
    """Unit and factor for a colour bar of lengths up to ``x`` metres."""
    if x >= 1e-3:
        return "mm", 1e3
    if x >= 1e-6:
        return "µm", 1e6
    return "nm", 1e9


def save_fixture_plot(an, path: str | Path, *, title: str = "") -> Path:
    """Write :func:`fixture_figure` as PNG, SVG or PDF (by the file's extension), through
    :func:`fixstiff.io.atomic.atomic_write`."""
    from fixstiff.io.atomic import atomic_write

    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise ValueError(f"plot format {fmt!r}: expected one of {FORMATS}")
    fig = fixture_figure(an, title=title)
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format=fmt, dpi=130)
    return path
