"""Plots of preload sweeps, with matplotlib's Agg canvas (no display needed).

:func:`sweep_figure` returns a :class:`matplotlib.figure.Figure` (tests inspect it);
:func:`save_sweep_plot` writes PNG or SVG by the file's extension.  matplotlib is imported
inside the functions so that importing fixstiff stays fast.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fixstiff.render.figures import literal_text, save_figure
from fixstiff.sweep import SweepResult, verdict
from fixstiff.units import format_quantity

#: Band colours by verdict.
BAND = {"stable": "#2ca02c", "unstable": "#d62728", "neutral": "#ff7f0e"}
MODEL_COLOURS = ("#1f77b4", "#9467bd", "#8c564b", "#e377c2")
FORMATS = ("png", "svg")


def _runs(values: list[str]):
    """(start, stop, value) index runs of equal consecutive values."""
    start = 0
    for i in range(1, len(values) + 1):
        if i == len(values) or values[i] != values[start]:
            yield start, i - 1, values[start]
            start = i


def _band_edges(f: np.ndarray, i: int, j: int, crit: list[float]) -> tuple[float, float]:
    """x extent [N] of levels i..j: out to the critical preload (or midpoint) on each side."""

    def edge(lo, hi):
        inside = [c for c in crit if lo <= c <= hi]
        return inside[0] if inside else 0.5 * (lo + hi)

    left = f[0] if i == 0 else edge(f[i - 1], f[i])
    right = f[-1] if j == len(f) - 1 else edge(f[j], f[j + 1])
    return left, right


def _shade(ax, res: SweepResult, row: int, rows: int) -> None:
    """Verdict bands of one model: full height (faint) for the first, plus a strip."""
    f, crit = res.preloads, res.critical_values
    verdicts = [verdict(c) for c in res.classes]
    for i, j, v in _runs(verdicts):
        left, right = _band_edges(f, i, j, crit)
        if row == 0:
            ax.axvspan(left, right, color=BAND[v], alpha=0.08, lw=0)
        h = 0.035
        ax.axvspan(
            left,
            right,
            ymin=row * h,
            ymax=(row + 1) * h,
            color=BAND[v],
            alpha=0.6,
            lw=0,
            label=f"{res.model} {v}",
        )


def _mark_critical(ax, res: SweepResult, colour: str, k: int) -> None:
    for n, cp in enumerate(res.critical):
        ax.axvline(cp.preload, color=colour, ls="--", lw=1.0)
        ax.annotate(
            f"{format_quantity(cp.preload, 'N')}\n{res.model}: "
            f"{verdict(cp.before)} -> {verdict(cp.after)}",
            xy=(cp.preload, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(3, -12 - 24 * ((k + n) % 3)),
            textcoords="offset points",
            fontsize=7,
            color=colour,
            va="top",
        )


def _eigen_scale(ax, results: dict[str, SweepResult]) -> None:
    """Symmetric log y when the eigenvalues span decades or change sign."""
    lam = np.concatenate([r.eigenvalues.ravel() for r in results.values()])
    nz = np.abs(lam[np.abs(lam) > 0])
    if nz.size and (np.any(lam < 0) or nz.max() / nz.min() > 100):
        ax.set_yscale("symlog", linthresh=float(max(np.percentile(nz, 5), 1e-12)))


def _legend(ax, names: list[str]) -> None:
    """Model lines (lambda_1 of each) plus the verdict colours of the bands and strips."""
    from matplotlib.patches import Patch

    first = [h for h in ax.get_lines() if h.get_label().endswith(" λ1")]
    labels = [f"{h.get_label()[:-3]} (λ1 solid, others faint)" for h in first]
    strips = ", ".join(names) + " from the bottom" if len(names) > 1 else names[0]
    bands = [Patch(color=BAND["stable"], alpha=0.6), Patch(color=BAND["unstable"], alpha=0.6)]
    ax.legend(
        first + bands,
        labels + [f"stable (strips: {strips})", "unstable"],
        fontsize=7,
        loc="lower left",
        bbox_to_anchor=(0.0, 0.08),
    )


def sweep_figure(results: dict[str, SweepResult], *, log: bool = False, title: str = ""):
    """Two panels over total preload f_T: scaled eigenvalues of K~ (verdict bands shaded,
    critical preloads marked and labelled) and the maximal point deflection per model and
    load case (only where stable).

    Parameters
    ----------
    results : dict of str -> SweepResult
        From :func:`fixstiff.sweep.sweep`.
    log : bool
        Logarithmic preload axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 7.0), layout="constrained")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[3, 2])
    for k, (name, res) in enumerate(results.items()):
        colour = MODEL_COLOURS[k % len(MODEL_COLOURS)]
        _shade(top, res, k, len(results))
        for j in range(res.eigenvalues.shape[1]):
            top.plot(
                res.preloads,
                res.eigenvalues[:, j],
                color=colour,
                lw=1.2,
                ls=("-", "--", ":", "-.")[k % 4] if j else "-",
                alpha=1.0 if j == 0 else 0.55,
                label=f"{name} λ{j + 1}",
            )
        _mark_critical(top, res, colour, k)
        for n, (load, d) in enumerate(res.deflections.items()):
            bottom.plot(
                res.preloads,
                d * 1e6,
                color=colour,
                ls=("-", "--", ":", "-.")[n % 4],
                label=f"{name} {load}",
            )
    top.axhline(0.0, color="k", lw=0.6)
    _eigen_scale(top, results)
    top.set_ylabel("scaled eigenvalues of K~ = S^T K S [-]")
    top.set_title(title or "Preload sweep", fontsize=10)
    _legend(top, list(results))
    bottom.set_ylabel("max point deflection [µm]")
    bottom.set_xlabel("total preload f_T [N]")
    if bottom.get_lines():
        bottom.legend(fontsize=7)
        y = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in bottom.get_lines()])
        if log and np.any(np.isfinite(y)) and np.nanmin(y) > 0:
            bottom.set_yscale("log")
    else:
        bottom.text(
            0.5,
            0.5,
            "no load cases in the fixture",
            transform=bottom.transAxes,
            ha="center",
            va="center",
        )
    if log:
        top.set_xscale("log")
    for ax in (top, bottom):
        ax.grid(True, which="both", alpha=0.25)
    return literal_text(fig)


def save_sweep_plot(
    results: dict[str, SweepResult], path: str | Path, *, log: bool = False, title: str = ""
) -> Path:
    """Write :func:`sweep_figure` to ``path`` (``.png`` or ``.svg``); returns the path."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise ValueError(
            f"plot format {path.suffix or '(none)'!r} not supported: use "
            f"{' or '.join('.' + f for f in FORMATS)}"
        )
    return save_figure(sweep_figure(results, log=log, title=title), path, fmt, dpi=150)


__all__ = ["sweep_figure", "save_sweep_plot"]
