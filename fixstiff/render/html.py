"""Self-contained HTML reports: ``analyze --html`` and ``sweep --html``.

One file, no network: the styles are inline and plotly.js is inlined by plotly's offline
writer (``include_plotlyjs=True``).  plotly is used for the interactive views because it
is a well-kept library whose offline HTML embeds everything (a WebGL 3-D scene with
rotate/zoom/hover, and 2-D curves with zoom and toggled traces) and whose Python side
builds the figures from numpy arrays; three.js would need a vendored build plus our own
scene, camera controls, legends and axes.

The deflected shape and the modes are animated in the browser: the page carries the
rigid-body twists (6 numbers each) and the undeformed vertices, and a small script moves
the part by ``p + a g (v + omega x (p - o))`` as the slider sets ``a``, so the file holds
no frame per step.  Every table cell of a number carries its full-precision SI value in
``data-value`` (the numbers of ``--json``).

plotly is imported inside the functions.
"""

from __future__ import annotations

import html
import json
import math
from typing import Any

import numpy as np

from fixstiff.linalg import length_scaling
from fixstiff.mechanics.deflection import full_twist, point_displacements
from fixstiff.render import view3d
from fixstiff.units import format_quantity as q

#: Triangles of the part in the interactive view (WebGL draws far more; the file stays
#: small).
HTML_FACES = 20_000
ROLE_COLOURS = {"locator": "#d62728", "clamp": "#ff9f1c"}


def _asset(name: str) -> str:
    """A file of ``fixstiff/render/assets`` (inlined into the page)."""
    from importlib.resources import files

    return (files("fixstiff.render") / "assets" / name).read_text(encoding="utf-8")


def _e(s: Any) -> str:
    return html.escape(str(s), quote=True)


def _num_cell(value: Any, unit: str, digits: int = 4) -> str:
    """A table cell showing ``value`` with its unit, carrying the SI value."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '<td data-value="">-</td>'
    v = float(value)
    shown = q(v, unit) if unit else f"{v:.{digits}g}"
    return f'<td data-value="{v!r}">{_e(shown)}</td>'


def _table(head: list[str], rows: list[list[str]], id_: str) -> str:
    th = "".join(
        f'<th class="t">{_e(h)}</th>' if i == 0 else f"<th>{_e(h)}</th>" for i, h in enumerate(head)
    )
    body = "".join("<tr>" + "".join(r) + "</tr>" for r in rows)
    return f'<table id="{id_}"><thead><tr>{th}</tr></thead><tbody>{body}</tbody></table>'


def _page(title: str, body: str) -> str:
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{_e(title)}</title><style>{_asset('report.css')}</style></head>"
        f"<body>{body}</body></html>\n"
    )


# ---------------------------------------------------------------- analyze
def _shapes(an) -> list[dict[str, Any]]:
    """The motions the slider animates: every load case's twist, then every mode."""
    out = []
    for d in an.loads:
        out.append(
            {
                "name": f"load '{d.name}'",
                "twist": full_twist(d.twist, an.fixture.planar),
                "load": True,
            }
        )
    S = length_scaling(an.fixture.planar, an.scaling.l_c)
    vecs = an.stability.eigenvectors
    for j in range(vecs.shape[1]):
        y = vecs[:, j] * S
        lam = an.stability.eigenvalues[j]
        out.append(
            {
                "name": f"mode {j + 1} (scaled eigenvalue {lam:.4g})",
                "twist": full_twist(y, an.fixture.planar),
                "load": False,
            }
        )
    return out


def _view_figure(an, surface: view3d.Surface):
    import plotly.graph_objects as go

    v, f = surface.vertices, surface.faces
    mm = 1e3
    traces = [
        go.Mesh3d(
            x=v[:, 0] * mm,
            y=v[:, 1] * mm,
            z=v[:, 2] * mm,
            i=f[:, 0],
            j=f[:, 1],
            k=f[:, 2],
            intensity=np.zeros(len(v)),
            colorscale="Blues",
            cmin=0,
            cmax=1,
            colorbar={"title": {"text": "|u| [µm]"}, "len": 0.6},
            flatshading=False,
            lighting={"ambient": 0.55, "diffuse": 0.7, "specular": 0.15},
            name="part",
            hoverinfo="skip",
            showlegend=True,
        )
    ]
    P = np.array([c.point for c in an.contacts]) * mm
    N = np.array([c.normal for c in an.contacts])
    F = np.array([c.force for c in an.contacts])
    size = 0.5 * float(np.linalg.norm(np.ptp(v, axis=0))) * mm
    roles = [str(fx.role) for fx in an.fixture.fixels]
    tip = np.array([float(np.min(np.abs(fx.tip.radii))) for fx in an.fixture.fixels]) * mm
    # the ball's centre, outside the part (the contact point itself is on the surface)
    rad = np.clip(np.where(np.isfinite(tip), tip, 0.0), 0.035 * size, 0.09 * size)
    C = P - N * rad[:, None]
    for role in dict.fromkeys(roles):
        idx = [i for i, r in enumerate(roles) if r == role]
        traces.append(
            go.Scatter3d(
                x=C[idx, 0],
                y=C[idx, 1],
                z=C[idx, 2],
                mode="markers+text",
                marker={
                    "size": 9,
                    "color": ROLE_COLOURS.get(role, "#7f7f7f"),
                    "line": {"width": 1, "color": "#222"},
                },
                text=[an.contacts[i].name for i in idx],
                textposition="top center",
                hovertext=[f"{an.contacts[i].name}: {q(F[i], 'N')}" for i in idx],
                hoverinfo="text",
                name=f"{role}s",
            )
        )
    if len(F) and F.max() > 0:
        L = 0.4 * size * F / F.max()
        tails = P - N * L[:, None]
        xs, ys, zs = [], [], []
        for t, p in zip(tails, P):
            xs += [t[0], p[0], None]
            ys += [t[1], p[1], None]
            zs += [t[2], p[2], None]
        traces.append(
            go.Scatter3d(
                x=xs,
                y=ys,
                z=zs,
                mode="lines",
                line={"color": "#111", "width": 5},
                name=f"contact forces (longest {q(F.max(), 'N')})",
                hoverinfo="skip",
            )
        )
        head = 0.07 * size
        traces.append(
            go.Cone(
                x=P[:, 0] - N[:, 0] * head,
                y=P[:, 1] - N[:, 1] * head,
                z=P[:, 2] - N[:, 2] * head,
                u=N[:, 0] * head,
                v=N[:, 1] * head,
                w=N[:, 2] * head,
                anchor="tail",
                sizemode="raw",
                sizeref=1.0,
                showscale=False,
                colorscale=[[0, "#111"], [1, "#111"]],
                hoverinfo="skip",
                showlegend=False,
            )
        )
    fig = go.Figure(traces)
    scene: dict[str, Any] = {
        "aspectmode": "data",
        "camera": {"eye": {"x": 1.3, "y": -1.3, "z": 0.9}},
        "xaxis": {"title": {"text": "x [mm]"}},
        "yaxis": {"title": {"text": "y [mm]"}},
        "zaxis": {"title": {"text": "z [mm]"}},
    }
    if an.fixture.planar:  # a flat part: seen from above, slightly tilted, z kept thin
        span = np.ptp(np.vstack([v * mm, C]), axis=0)[:2]
        scene["aspectmode"] = "manual"
        scene["aspectratio"] = {"x": 1.0, "y": float(span[1] / span[0]), "z": 0.15}
        scene["zaxis"]["range"] = [-0.5 * size, 0.5 * size]
        scene["camera"] = {"eye": {"x": 0.0, "y": -0.9, "z": 1.6}}
    fig.update_layout(
        scene=scene,
        margin={"l": 0, "r": 0, "t": 10, "b": 0},
        height=620,
        legend={"x": 0.0, "y": 1.0},
    )
    return fig


def analysis_html(an, *, source: str = "", requirements=(), warnings=()) -> str:
    """The ``analyze --html`` page.

    Parameters
    ----------
    an : Analysis
    source : str
        The fixture file, shown under the title.
    requirements : sequence of fixstiff.check.RuleResult
        Evaluated ``requirements:`` of the file (empty: none).
    warnings : sequence of str

    Returns
    -------
    str
        The whole HTML document.
    """
    import plotly.io as pio

    from fixstiff.io.serialize import analysis_to_dict

    data = analysis_to_dict(an)
    name = an.fixture.name or source or "fixture"
    st = an.stability
    ok = st.stable and all(r.passed for r in requirements)
    parts = [f"<h1>{_e(name)}</h1>", f'<div class="small">{_e(source)}</div>']
    verdict = f"{st.cls}: {st.reason}" if getattr(st, "reason", "") else st.cls
    parts.append(
        f'<div id="verdict" class="verdict {"pass" if ok else "fail"}">{_e(verdict)}</div>'
    )
    worst = an.worst_load
    if worst is not None:
        parts.append(
            f"<p>Worst load <b>{_e(worst.name)}</b>: maximal point deflection "
            f"{_e(q(worst.max_point_deflection, 'm'))}.</p>"
        )
    for w in warnings:
        parts.append(f'<div class="verdict warn">warning: {_e(w)}</div>')

    if requirements:
        rows = [
            [
                f'<td class="t">{_e(r.rule)}</td>',
                f'<td class="t {"pass" if r.passed else "fail"}">'
                + ("pass" if r.passed else "FAIL")
                + "</td>",
                f'<td class="t">{_e(r.message)}</td>',
            ]
            for r in requirements
        ]
        parts.append(
            "<h2>Requirements</h2>"
            + _table(["rule", "result", "measured against limit"], rows, "requirements")
        )

    parts.append("<h2>3-D view</h2>")
    surface = view3d.part_surface(an.fixture, target=HTML_FACES)
    # large flat faces (a hull, a planar outline) get inner vertices, so that the colour
    # of the displacement varies across them
    size = 0.5 * float(np.linalg.norm(np.ptp(surface.vertices, axis=0)))
    t = surface.vertices[surface.faces]
    if np.linalg.norm(t - np.roll(t, 1, axis=1), axis=2).max() > size / 10:
        surface = view3d.refine(surface, size / 10)
    fig = _view_figure(an, surface)
    shapes = _shapes(an)
    origin = np.asarray(an.fixture.part.origin, float)
    motions = []
    for s in shapes:
        u = point_displacements(s["twist"], surface.vertices, origin)
        umax = float(np.linalg.norm(u, axis=1).max())
        gain = 0.08 * size / umax if umax > 0 else 0.0
        motions.append(
            {
                "name": s["name"],
                "twist": s["twist"].tolist(),
                "gain": gain,
                "umax": umax,
                "load": s["load"],
            }
        )
    options = "".join(
        f'<option value="{i}">{_e(m["name"])}</option>' for i, m in enumerate(motions)
    )
    parts.append(
        '<div id="controls">shape: <select id="shape">' + options + "</select> "
        'amplitude <input id="amp" type="range" min="-1" max="1" step="0.02" value="1"> '
        '<button id="play" type="button">play</button> '
        '<span id="factor" class="small"></span></div>'
    )
    parts.append(
        pio.to_html(
            fig,
            full_html=False,
            include_plotlyjs=True,
            div_id="view",
            config={"displaylogo": False, "responsive": True},
        )
    )
    payload = {
        "vertices": (surface.vertices * 1e3).round(6).tolist(),
        "origin": (origin * 1e3).tolist(),
        "motions": motions,
    }
    parts.append(f"<script>const FIXSTIFF={json.dumps(payload, allow_nan=False)};</script>")
    parts.append(f"<script>{_asset('report.js')}</script>")
    if surface.note:
        parts.append(f'<div class="small">{_e(surface.note)}</div>')

    parts.append("<h2>Contacts</h2>")
    head = [
        "fixel",
        "role",
        "force",
        "stiffness f'",
        "overlap",
        "peak pressure p0",
        "p0 / first yield",
    ]
    head += [f"under '{d.name}'" for d in an.loads]
    rows = []
    for i, (c, cd) in enumerate(zip(an.contacts, data["contacts"])):
        role = str(an.fixture.fixels[i].role)
        row = [
            f'<td class="t">{_e(c.name)}</td>',
            f'<td class="t">{_e(role)}</td>',
            _num_cell(cd["force"], "N"),
            _num_cell(cd["stiffness"], "N/m"),
            _num_cell(cd["overlap"], "m"),
            _num_cell(cd["max_pressure"], "Pa"),
            _num_cell(cd["pressure_ratio"], ""),
        ]
        for ld in data["loads"]:
            fc = ld.get("contact_forces")
            row.append(_num_cell(None if fc is None else fc[i], "N"))
        rows.append(row)
    parts.append(_table(head, rows, "contacts"))

    parts.append(
        '<h2>Stiffness matrix K</h2><div class="small">N/m (translation), N (mixed), '
        "N·m/rad (rotation); DOF " + _e(", ".join(an.dof)) + "</div>"
    )
    K = data["K"]
    rows = [
        [f'<td class="t">{_e(an.dof[i])}</td>'] + [_num_cell(x, "", 6) for x in K[i]]
        for i in range(len(K))
    ]
    parts.append(_table([""] + list(an.dof), rows, "K"))
    eig = data["scaled"]["eigenvalues"]
    parts.append(
        "<div>scaled eigenvalues of K~ = S<sup>T</sup> K S: "
        + ", ".join(f"{x:.4g}" for x in eig if x is not None)
        + "</div>"
    )

    parts.append("<h2>Load cases</h2>")
    dof = list(an.dof)
    rows = []
    for ld in data["loads"]:
        row = [f'<td class="t">{_e(ld["name"])}</td>']
        row += [_num_cell(x, "", 4) for x in (ld["wrench"] or [])]
        row += [_num_cell(ld.get("max_point_deflection"), "m")]
        rows.append(row)
    parts.append(_table(["load"] + [f"w_{d}" for d in dof] + ["max deflection"], rows, "loads"))
    parts.append('<div class="small">wrench in N and N·m about the part origin</div>')
    return _page(name, "".join(parts))


# ---------------------------------------------------------------- sweep
def sweep_html(
    results: dict, *, title: str, source: str = "", nominal: float | None = None, physics=None
) -> str:
    """The ``sweep --html`` page: interactive curves of the scaled eigenvalues, the
    smallest eigenvalue of K (N/um), the deflections and the peak pressure ratio over the
    total preload, with the critical preloads and the nominal preload marked, and a table
    of the critical preloads.

    Parameters
    ----------
    results : dict of str -> SweepResult
    title, source : str
    nominal : float [N] or None
    physics : dict of str -> fixstiff.render.sweep_plot.LevelPhysics, optional
    """
    import plotly.graph_objects as go
    import plotly.io as pio
    from plotly.subplots import make_subplots

    from fixstiff.render.sweep_plot import yield_onsets

    colours = ("#1f77b4", "#9467bd", "#8c564b", "#e377c2")
    physics = physics or {}
    fig = make_subplots(
        rows=4,
        cols=1,
        shared_xaxes=True,
        vertical_spacing=0.05,
        subplot_titles=(
            "scaled eigenvalues of K~ [-]",
            "softest physical stiffness k_c λ1 [N/µm]",
            "max point deflection [µm]",
            "peak pressure / first yield, worst contact [-]",
        ),
    )
    rows = []
    for k, (name, r) in enumerate(results.items()):
        c = colours[k % len(colours)]
        for j in range(r.eigenvalues.shape[1]):
            fig.add_trace(
                go.Scatter(
                    x=r.preloads.tolist(),
                    y=r.eigenvalues[:, j].tolist(),
                    name=f"{name} λ{j + 1}",
                    line={
                        "color": c,
                        "width": 2 if j == 0 else 1,
                        "dash": "solid" if j == 0 else "dot",
                    },
                    legendgroup=name,
                ),
                row=1,
                col=1,
            )
        for n, (load, d) in enumerate(r.deflections.items()):
            fig.add_trace(
                go.Scatter(
                    x=r.preloads.tolist(),
                    y=(d * 1e6).tolist(),
                    name=f"{name} {load}",
                    line={"color": c, "dash": ("solid", "dash", "dot")[n % 3]},
                    legendgroup=name,
                ),
                row=3,
                col=1,
            )
        ph = physics.get(name)
        if ph is not None:
            fig.add_trace(
                go.Scatter(
                    x=r.preloads.tolist(),
                    y=(ph.stiffness * 1e-6).tolist(),
                    name=f"{name} k_c λ1",
                    line={"color": c},
                    legendgroup=name,
                ),
                row=2,
                col=1,
            )
            if ph.pressure_ratio is not None:
                fig.add_trace(
                    go.Scatter(
                        x=r.preloads.tolist(),
                        y=np.nanmax(ph.pressure_ratio, axis=1).tolist(),
                        name=f"{name} max p0/p_y",
                        line={"color": c},
                        legendgroup=name,
                    ),
                    row=4,
                    col=1,
                )
        for cp in r.critical:
            fig.add_vline(x=cp.preload, line={"color": c, "dash": "dash", "width": 1})
            rows.append(
                [
                    f'<td class="t">{_e(name)}</td>',
                    _num_cell(cp.preload, "N"),
                    f'<td class="t">{_e(cp.before)} -> {_e(cp.after)}</td>',
                    f'<td class="t">{_e(cp.description)}</td>',
                ]
            )
        for f_y, who in yield_onsets(ph, r.preloads) if ph is not None else []:
            fig.add_vline(x=f_y, line={"color": "#b00", "dash": "dot", "width": 1})
            rows.append(
                [
                    f'<td class="t">{_e(name)}</td>',
                    _num_cell(f_y, "N"),
                    '<td class="t">yield onset</td>',
                    f'<td class="t">{_e(who)} reaches first yield</td>',
                ]
            )
    fig.add_hline(y=1.0, line={"color": "#b00", "dash": "dot", "width": 1}, row=4, col=1)
    if nominal is not None:
        fig.add_vline(x=nominal, line={"color": "#000", "width": 1.5})
    f = next(iter(results.values())).preloads
    log = f[-1] / f[0] > 20
    fig.update_xaxes(type="log" if log else "linear")
    fig.update_xaxes(title_text="total preload f_T [N]", row=4, col=1)
    fig.update_layout(height=1100, margin={"l": 60, "r": 20, "t": 40, "b": 40})
    body = [f"<h1>{_e(title)}</h1>", f'<div class="small">{_e(source)}</div>']
    body.append(
        f"<p>preload f_T = {_e(q(f[0], 'N'))} .. {_e(q(f[-1], 'N'))}, {len(f)} levels; "
        f"models: {_e(', '.join(results))}"
        + ("" if nominal is None else f"; nominal {_e(q(nominal, 'N'))} (solid black line)")
        + "</p>"
    )
    body.append("<h2>Critical preloads and yield onset</h2>")
    body.append(
        _table(["model", "preload", "change", "description"], rows, "critical")
        if rows
        else "<p>none in the range</p>"
    )
    body.append("<h2>Curves</h2>")
    body.append(
        pio.to_html(
            fig,
            full_html=False,
            include_plotlyjs=True,
            div_id="curves",
            config={"displaylogo": False},
        )
    )
    return _page(title, "".join(body))
