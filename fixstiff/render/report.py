"""The human report of an :class:`~fixstiff.analysis.Analysis` (rich tables on a terminal,
plain ASCII text when piped or NO_COLOR is set); the ``--json`` object is built by
:mod:`fixstiff.io.serialize`.

Nothing here prints: :func:`render` writes to the rich console it is given.
"""

from __future__ import annotations

import math

import numpy as np

from fixstiff.units import format_quantity as q

UNIT_NOTE = (
    "units: translation rows/cols in N/m, rotation-rotation in N·m/rad, "
    "mixed entries in N (= N·m/m)"
)


# ------------------------------------------------------------------------ human report
def _fmt_radii(r) -> str:
    return ", ".join("flat" if not math.isfinite(x) else q(x, "m") for x in r)


def _opt(x, unit: str) -> str:
    return "-" if x is None else q(float(x), unit)


def _same_unit(values, unit: str, sep: str = ", ", brackets: tuple[str, str] = ("(", ")")) -> str:
    """Several values with one SI prefix, chosen by the largest: ``(714, 236, -565) nm``."""
    vals = np.asarray(values, dtype=float)
    big = float(np.max(np.abs(vals))) if vals.size else 0.0
    factor, prefixed = 1.0, unit
    if big > 0 and np.isfinite(big):
        number, prefixed = q(big, unit).split(" ", 1)
        factor = float(number) / big
    inner = sep.join(f"{v * factor:.3g}" for v in vals)
    return f"{brackets[0]}{inner}{brackets[1]} {prefixed}"


def _stability_style(cls: str) -> str:
    return {
        "first-order-stable": "bold green",
        "second-order-stable": "bold green",
        "unstable": "bold red",
        "neutral": "bold yellow",
    }[cls]


def _kit(console):
    """The table class and markup escape for ``console``: rich's, or those of the plain
    writer (:mod:`fixstiff.render.plain`, the same bytes without importing rich)."""
    from fixstiff.render import plain

    if isinstance(console, plain.PlainConsole):
        return plain.PlainTable, plain.escape
    from rich.markup import escape
    from rich.table import Table

    return Table, escape


def _box(console, plain: bool):
    from fixstiff.render.plain import PlainConsole

    if isinstance(console, PlainConsole):
        return None  # PlainTable draws box.ASCII2
    from rich import box

    return box.ASCII2 if plain else box.SIMPLE_HEAVY


def render(an, console, *, source: str = "", verbose: bool = False, plain: bool = False) -> None:
    """Write the report of an analysis to a rich console.

    Parameters
    ----------
    an : Analysis
    console : rich.console.Console or fixstiff.render.plain.PlainConsole
        A plain console raises :class:`~fixstiff.render.plain.NeedsRich` where only rich
        can give the report's bytes (then render on rich's console).
    source : str
        File the fixture came from (shown in the header).
    verbose : bool
        Also show K1, K2, scaled matrices and the Section V margins.
    plain : bool
        ASCII tables without colour (pipes, NO_COLOR).
    """
    Table, escape = _kit(console)
    bx = _box(console, plain)
    fx, sc, st = an.fixture, an.scaling, an.stability
    title = escape(fx.name or source or "fixture")
    console.print(f"[bold]{title}[/bold]" + (f"  ({escape(source)})" if source and fx.name else ""))
    console.print(
        f"model {fx.model}, {'planar (x, y, theta)' if fx.planar else '3-D (6 DOF)'}, "
        f"{len(an.contacts)} fixels, preload f_T = {q(an.preload.total, 'N')} "
        f"({an.preload.source}), curvature {fx.curvature}"
    )
    c = an.clamping
    if c is not None:
        lifted = f"; no force on {', '.join(c.lifted_off)}" if c.lifted_off else ""
        console.print(
            f"clamped state: the clamps move the part by up to "
            f"{q(c.max_point_displacement, 'm')} (at "
            f"{_same_unit(c.max_point[: 2 if fx.planar else 3], 'm')}){lifted}",
            markup=False,
        )

    t = Table(title="Contacts", box=bx, title_justify="left")
    for col in (
        "fixel",
        "force",
        "overlap",
        "stiffness f'",
        "contact ellipse a x b",
        "peak pressure p0",
        "p0 / yield",
        "geometry",
    ):
        t.add_column(col, justify="left" if col in ("fixel", "geometry") else "right")
    for c in an.contacts:
        ellipse = (
            "-"
            if c.semi_axes is None
            else _same_unit(c.semi_axes, "m", sep=" x ", brackets=("", ""))
        )
        p0 = "-" if c.max_pressure is None else q(c.max_pressure, "Pa")
        ratio = c.pressure_ratio
        rtxt = "-" if ratio is None else f"{ratio:.2f}"
        if ratio is not None and ratio > 1 and not plain:
            rtxt = f"[red]{rtxt}[/red]"
        t.add_row(
            escape(c.name),
            q(c.force, "N"),
            q(c.overlap, "m"),
            q(c.stiffness, "N/m"),
            ellipse,
            p0,
            rtxt,
            escape(c.source),
        )
    console.print(t)

    fitted = [c for c in an.contacts if "residual" in c.fit]  # mesh fits, not exact CAD
    if fitted:
        ft = Table(
            title="Contact geometry from the mesh (fit quality)", box=bx, title_justify="left"
        )
        for col in (
            "fixel",
            "source",
            "part radii",
            "fit residual",
            "neighbourhood",
            "vertices",
            "degree",
        ):
            ft.add_column(col, justify="left" if col in ("fixel", "source") else "right")
        for c in fitted:
            f = c.fit
            ft.add_row(
                escape(c.name),
                escape(c.source),
                _fmt_radii(c.part_radii),
                _opt(f.get("residual"), "m"),
                _opt(f.get("radius"), "m"),
                str(f.get("n_vertices", "-")),
                str(f.get("degree", "-")),
            )
        console.print(ft)

    style = "" if plain else _stability_style(st.cls)
    verdict = f"[{style}]{st.cls}[/{style}]" if style else st.cls
    console.print(f"Stability: {verdict} -- {escape(st.reason)}")
    console.print(
        f"Softest motion: {escape(an.softest_mode)} (scaled eigenvalue {st.eigenvalues[0]:.4g})"
    )

    if an.locating is not None:
        console.print("Locating: " + escape(locating_line(an.locating)))

    km = Table(
        title="Stiffness matrix K = K1 + K2" + (" + gravity" if an.K_gravity.any() else ""),
        box=bx,
        title_justify="left",
    )
    km.add_column("")
    for name in an.dof:
        km.add_column(name, justify="right")
    for name, row in zip(an.dof, an.K):
        km.add_row(name, *(f"{x:.4g}" for x in row))
    console.print(km)
    console.print(UNIT_NOTE)
    console.print(
        "Scaled eigenvalues of K~ = S^T K S: "
        + ", ".join(f"{x:.4g}" for x in st.eigenvalues)
        + f"   (k_c = {q(sc.k_c, 'N/m')}, l_c = {q(sc.l_c, 'm')}, "
        f"delta_c = {q(sc.delta_c, 'm')})"
    )
    if verbose:
        _render_verbose(an, console, bx)

    if an.loads:
        lt = Table(
            title="Load cases (twist = K^-1 w about the origin)", box=bx, title_justify="left"
        )
        cols = ("load", "translation", "rotation", "max point deflection", "at point")
        for col in (*cols, "nonlinear", "lift-off at"):
            lt.add_column(col, justify="left" if col == "load" else "right")
        worst = an.worst_load
        for d in an.loads:
            tw = np.asarray(d.twist)
            v, w = (tw[:2], tw[2:]) if fx.planar else (tw[:3], tw[3:])
            vt = _same_unit(v, "m")
            wt = "(" + ", ".join(f"{x * 1e6:.3g}" for x in w) + ") µrad"
            mark = " (worst)" if d is worst and len(an.loads) > 1 else ""
            pt = _same_unit(d.max_point[: 2 if fx.planar else 3], "m")
            nl = d.nonlinear_max_point_deflection
            nonlinear = "no equilibrium" if d.escaped else ("-" if nl is None else q(nl, "m"))
            factor = d.lift_off_factor
            lift = (
                "-"
                if factor is None
                else f"{factor:.3g} x"
                + (f" ({escape(d.first_lift_off)})" if d.first_lift_off else "")
            )
            lt.add_row(
                escape(d.name) + mark, vt, wt, q(d.max_point_deflection, "m"), pt, nonlinear, lift
            )
        console.print(lt)
        _render_load_forces(an, console, bx)
    _render_friction(an, console, bx)
    for w in an.warnings:
        console.print(("warning: " if plain else "[yellow]warning:[/yellow] ") + escape(w))


def locating_line(loc) -> str:
    """The locating accuracy in one line (docs/equations.md, "Locating accuracy")."""
    n = loc.jacobian.shape[1]
    if not loc.deterministic:
        return f"not deterministic (rank {loc.rank} of {n}): the locators leave free " + "; ".join(
            loc.unconstrained
        )
    head = f"deterministic (rank {n})"
    missing = loc.missing_tolerances
    if missing:
        return f"{head}; no tolerance on {', '.join(missing)} (tolerance: or locating_tolerance:)"
    bound = "" if loc.worst_exact else " (upper bound: too many locators to enumerate)"
    pt = _same_unit(loc.worst_point, "m")
    return (
        f"{head}; worst-case point error {q(loc.worst_point_error, 'm')}{bound} at {pt}, "
        f"RMS {q(loc.rms_point_error, 'm')} ({loc.distribution}), from locator tolerances "
        + _same_unit(loc.tolerances, "m")
    )


def _render_load_forces(an, console, bx) -> None:
    """Contact forces under each load case (the nonlinear equilibrium of the unilateral
    contacts, :mod:`fixstiff.response`); zero is a fixel that lifts off."""
    Table, escape = _kit(console)

    loads = [d for d in an.loads if d.contact_forces is not None]
    if not loads:
        return
    t = Table(title="Contact forces under each load", box=bx, title_justify="left")
    t.add_column("fixel")
    t.add_column("clamped" if an.clamping is not None else "preload", justify="right")
    for d in loads:
        t.add_column(escape(d.name), justify="right")
    for i, c in enumerate(an.contacts):
        cells = []
        for d in loads:
            f = float(d.contact_forces[i])
            if d.escaped:
                cells.append("-")
            else:
                cells.append(q(f, "N") + (" lifts off" if f <= 0 else ""))
        t.add_row(escape(c.name), q(c.force, "N"), *cells)
    console.print(t)


def _render_friction(an, console, bx) -> None:
    """The frictional response to each load ((K + K_t)^-1 w, no slip; docs/equations.md
    "Friction"): deflection and slip factor per load, then the slip margin of every
    frictional contact under each load."""
    Table, escape = _kit(console)

    if not an.friction:
        return
    t = Table(title="With friction (twist = (K + K_t)^-1 w, no slip)", box=bx, title_justify="left")
    for col in ("load", "max point deflection", "at point", "slips at"):
        t.add_column(col, justify="left" if col == "load" else "right")
    for f in an.friction:
        slip = (
            "-"
            if f.slip_factor is None
            else f"{f.slip_factor:.3g} x" + (f" ({escape(f.first_slip)})" if f.first_slip else "")
        )
        pt = _same_unit(f.max_point[: 2 if an.fixture.planar else 3], "m")
        t.add_row(escape(f.name), q(f.max_point_deflection, "m"), pt, slip)
    console.print(t)
    m = Table(
        title="Slip margins 1 - |f_t| / (mu f_n) under each load", box=bx, title_justify="left"
    )
    m.add_column("fixel")
    m.add_column("k_t", justify="right")
    for f in an.friction:
        m.add_column(escape(f.name), justify="right")
    for i, c in enumerate(an.contacts):
        if c.tangential_stiffness is None:
            continue
        cells = []
        for f in an.friction:
            x = float(f.slip_margin[i])
            cells.append("-" if math.isnan(x) else ("slips" if x < 0 else f"{x:.3g}"))
        m.add_row(escape(c.name), q(c.tangential_stiffness, "N/m"), *cells)
    console.print(m)


def _render_verbose(an, console, bx) -> None:
    Table, escape = _kit(console)

    for label, M in (
        ("K1 (first order)", an.K1),
        ("K2 (curvature)", an.K2),
        ("K~ scaled", an.K_scaled),
    ):
        t = Table(title=label, box=bx, title_justify="left")
        t.add_column("")
        for name in an.dof:
            t.add_column(name, justify="right")
        for name, row in zip(an.dof, M):
            t.add_row(name, *(f"{x:.4g}" for x in row))
        console.print(t)
    m = an.margins
    console.print(
        f"Condition (15)/(17): LHS {m.first_order_lhs:.3g} vs RHS {m.first_order_rhs:.3g}"
        f" (ratio {m.condition_15:.3g}; >> 1 means first-order stability implies "
        "stability, Prop. 5.2)"
    )
    console.print(
        f"Condition (19): LHS {m.second_order_lhs:.3g} vs RHS {m.second_order_rhs:.3g} "
        f"(ratio {m.condition_19:.3g})"
    )
    if m.null_curvature is not None:
        console.print(
            f"Prop. 7.2: lambda_min(U^T K~2^0 U) = {m.null_curvature:.3g} vs "
            f"(delta_c/l_c)^2 = {(an.scaling.delta_c / an.scaling.l_c) ** 2:.3g}"
        )
    chis = [(c.name, c.chi) for c in an.contacts if c.chi is not None]
    if chis:
        console.print(
            "Curvature-effect indicator chi (Definition 5.1, as Table I computes it): "
            + ", ".join(f"{escape(n)} {x:.3g}" for n, x in chis)
        )
