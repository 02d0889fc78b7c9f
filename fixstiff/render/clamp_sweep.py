"""Reports of a clamp-force sweep (:mod:`fixstiff.clamp_sweep`): text tables and CSV.

Nothing here prints: the functions write to the rich console or the file they are given.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fixstiff.units import format_quantity as q

#: Rows sampled into the text table.
ROWS = 12


def clamp_sweep_lines(r, source: str) -> list[str]:
    """The headline findings, one line each (``--quiet`` and the text report's head)."""
    lo, hi = r.clamp_force[0], r.clamp_force[-1]
    lines = [
        f"{source}: clamp forces x{r.scales[0]:.4g} to x{r.scales[-1]:.4g} "
        f"(total {q(lo, 'N')} to {q(hi, 'N')}), {len(r.scales)} levels"
    ]
    if r.critical:
        lines += [f"  verdict change: {c.description} (total clamp force)" for c in r.critical]
    else:
        lines.append(f"  {'/'.join(dict.fromkeys(r.classes))} throughout the range")
    total = r.clamp_force[0] / r.scales[0]
    for load, s in r.min_scale.items():
        if s is None:
            why = "frictionless statics" if r.min_slip_scale else "a contact lifts off"
            lines.append(f"  load {load!r}: not held anywhere in the range ({why})")
        elif s <= r.scales[0]:
            lines.append(f"  load {load!r}: held over the whole range")
        else:
            lines.append(
                f"  load {load!r}: held from x{s:.4g} of the clamp forces (total "
                f"{q(s * total, 'N')}): below it a contact lifts off"
            )
    for load, s in r.min_slip_scale.items():
        if s is None:
            lines.append(f"  load {load!r}: the part slips everywhere in the range")
        elif s <= r.scales[0]:
            lines.append(f"  load {load!r}: no contact slips over the whole range")
        else:
            lines.append(
                f"  load {load!r}: no slip from x{s:.4g} of the clamp forces (total "
                f"{q(s * total, 'N')}): below it a frictional contact slips"
            )
    if r.yield_onset is None:
        lines.append("  no contact reaches first yield in the range")
    else:
        lines.append(
            f"  first yield from x{r.yield_onset:.4g} of the clamp forces (total "
            f"{q(r.yield_onset * total, 'N')})"
        )
    return lines


def _sample(n: int) -> list[int]:
    return sorted(set(np.linspace(0, n - 1, min(n, ROWS)).round().astype(int).tolist()))


def render_clamp_sweep(r, con, *, title: str, source: str) -> None:
    """The human report: findings, then a sampled table of the levels."""
    from rich import box
    from rich.table import Table
    from rich.text import Text

    con.print(Text(title, style="bold"), Text(f"  ({source})" if source != title else ""))
    for line in clamp_sweep_lines(r, source):
        con.print(line, markup=False)
    t = Table(
        box=box.ASCII2,
        title="sampled levels",
        title_justify="left",
        caption="lambda~1: smallest eigenvalue of the scaled K~; k_c lambda~1 in physical "
        "units; clamping: largest point displacement by clamping; p0/yield: largest "
        "peak pressure over first yield",
        caption_justify="left",
    )
    for col in (
        "scale",
        "clamp force",
        "class",
        "lambda~1",
        "k_c lambda~1",
        "clamping",
        "p0/yield",
    ):
        t.add_column(col, justify="left" if col == "class" else "right")
    for load in r.deflections:
        t.add_column(Text(f"{load}"), justify="right")
    for i in _sample(len(r.scales)):
        cells = [
            f"{r.scales[i]:.4g}",
            q(r.clamp_force[i], "N"),
            r.classes[i],
            f"{r.eigenvalues[i, 0]:.4g}",
            q(r.softest_stiffness[i], "N/m"),
            q(r.clamping_displacement[i], "m"),
            "-" if not np.isfinite(r.max_pressure_ratio[i]) else f"{r.max_pressure_ratio[i]:.3g}",
        ]
        for load, d in r.deflections.items():
            held = r.held[load][i]
            cells.append(
                ("-" if not np.isfinite(d[i]) else q(d[i], "m")) + ("" if held else " lifts")
            )
        t.add_row(*cells)
    con.print(t)


def write_clamp_csv(r, path: Path) -> None:
    """One row per level: scale, clamp_force_N, class, lambda_1..n, softest_stiffness_N_m,
    clamping_m, pressure_ratio, then per load deflection_<load>_m and held_<load>."""
    import csv

    from fixstiff.io.atomic import atomic_write

    n = r.eigenvalues.shape[1]
    head = ["scale", "clamp_force_N", "class", *(f"lambda_{j + 1}" for j in range(n))]
    head += ["softest_stiffness_N_m", "clamping_m", "pressure_ratio"]
    for load in r.deflections:
        head += [f"deflection_{load}_m", f"held_{load}"]
    with atomic_write(path) as fh:
        w = csv.writer(fh)
        w.writerow(head)
        for i in range(len(r.scales)):
            row: list[object] = [
                repr(float(r.scales[i])),
                repr(float(r.clamp_force[i])),
                r.classes[i],
            ]
            row += [repr(float(x)) for x in r.eigenvalues[i]]
            row += [repr(float(r.softest_stiffness[i])), repr(float(r.clamping_displacement[i]))]
            ratio = r.max_pressure_ratio[i]
            row.append("" if not np.isfinite(ratio) else repr(float(ratio)))
            for load, d in r.deflections.items():
                row += [
                    "" if not np.isfinite(d[i]) else repr(float(d[i])),
                    str(bool(r.held[load][i])).lower(),
                ]
            w.writerow(row)
