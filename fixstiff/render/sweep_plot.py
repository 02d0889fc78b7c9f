"""Plots of preload sweeps, with matplotlib's Agg canvas (no display needed).

:func:`sweep_figure` returns a :class:`matplotlib.figure.Figure` (tests inspect it);
:func:`save_sweep_plot` writes PNG or SVG by the file's extension.  matplotlib is imported
inside the functions so that importing fixstiff stays fast.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from fixstiff.render.figures import literal_text, save_figure
from fixstiff.sweep import SweepResult, verdict
from fixstiff.units import format_quantity

#: Band colours by verdict.
BAND = {"stable": "#2ca02c", "unstable": "#d62728", "neutral": "#ff7f0e"}
MODEL_COLOURS = ("#1f77b4", "#9467bd", "#8c564b", "#e377c2")
FORMATS = ("png", "svg", "pdf")


# ------------------------------------------------------------ per-level physics
@dataclass(frozen=True)
class LevelPhysics:
    """What a sweep implies beyond its eigenvalues, per level.

    Contact forces are affine in the total preload (Lemma 4.2, gravity an extra finger:
    ``F(f_T) = F0 + f_T F1``), found exactly from two analyses at the ends of the range.
    Each contact's stiffness and Hertz peak pressure then follow its force law at fixed
    geometry: ``f' ~ F^e`` with e = 1/3 (Hertz), 0 (linear), (p - 1)/p (power), and
    ``p0 ~ F^(1/3)`` (Hertz, Johnson eq. 4.23).

    Attributes
    ----------
    names : tuple of str
        Contact names.
    forces : (n, k) float [N]
    stiffness : (n,) float [N/m]
        ``k_c lambda_1(K~)``: the smallest eigenvalue of K in the scaled metric (rotations
        as arc length at l_c), so a physical stiffness of the softest direction.
    pressure_ratio : (n, k) float or None
        Peak pressure over first yield of each contact (None: no Hertz pressure known).
    """

    names: tuple[str, ...]
    forces: np.ndarray
    stiffness: np.ndarray
    pressure_ratio: np.ndarray | None


def _law_exponent(model: str, fixel) -> float:
    if model == "hertz":
        return 1.0 / 3.0
    if model == "power" and isinstance(fixel.stiffness, tuple):
        p = float(fixel.stiffness[1])
        return (p - 1.0) / p
    return 0.0


def level_physics(fixture, res: SweepResult) -> LevelPhysics:
    """Forces, physical stiffness and pressure ratios at every level of ``res``.

    Parameters
    ----------
    fixture : Fixture
        The swept fixture.
    res : SweepResult

    Returns
    -------
    LevelPhysics
    """
    from fixstiff.analysis import analyze

    f = np.asarray(res.preloads, float)
    lo, hi = float(f[0]), float(f[-1])
    # the swept model, except linear springs derived from Hertz (the fixels carry none)
    own = res.model != "linear" or all(fx.stiffness is not None for fx in fixture.fixels)
    base = replace(fixture, model=res.model if own else fixture.model, loads=())

    def at(level: float):
        if fixture.forces is not None:  # measured forces are swept by scaling them
            F = np.asarray(fixture.forces, float)
            return analyze(replace(base, forces=F * (level / F.sum())))
        return analyze(replace(base, preload=level))

    a_lo, a_hi = at(lo), at(hi)
    F_lo = np.array([c.force for c in a_lo.contacts])
    F_hi = np.array([c.force for c in a_hi.contacts])
    F1 = (F_hi - F_lo) / (hi - lo)
    F = F_lo + (f[:, None] - lo) * F1
    ratio = np.clip(F / F_lo, 0.0, None)
    if res.model == "linear" and res.linear_stiffness is not None:
        df = np.broadcast_to(np.asarray(res.linear_stiffness, float), F.shape)
    else:
        e = np.array([_law_exponent(res.model, fx) for fx in fixture.fixels])
        df = np.array([c.stiffness for c in a_lo.contacts]) * ratio**e
    k_c = fixture.k_c or df.mean(axis=1)
    stiffness = np.asarray(k_c) * res.eigenvalues[:, 0]
    pr = None
    if res.model == "hertz":
        p_lo = np.array(
            [c.pressure_ratio if c.pressure_ratio is not None else np.nan for c in a_lo.contacts]
        )
        if np.any(np.isfinite(p_lo)):
            pr = p_lo * np.cbrt(ratio)
    return LevelPhysics(tuple(c.name for c in a_lo.contacts), F, stiffness, pr)


def yield_onsets(phys: LevelPhysics, preloads: np.ndarray) -> list[tuple[float, str]]:
    """Preloads [N] inside the range where a contact's peak pressure reaches first yield
    (pressure ratio 1), with the contact's name; exact for the affine forces and the
    cube-root law (ratio = 1 where F = F_lo / ratio_lo^3)."""
    if phys.pressure_ratio is None:
        return []
    f = np.asarray(preloads, float)
    out = []
    for i, name in enumerate(phys.names):
        r = phys.pressure_ratio[:, i]
        above = r >= 1.0
        if not np.any(above) or above[0]:
            continue  # never yields in the range, or already yielding at its start
        F_lo, slope = phys.forces[0, i], (phys.forces[-1, i] - phys.forces[0, i]) / (f[-1] - f[0])
        F_yield = F_lo / r[0] ** 3
        out.append((float(f[0] + (F_yield - F_lo) / slope), name))
    return sorted(out)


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
    """Log y when the eigenvalues are positive and span decades; symmetric log when they
    also change sign."""
    lam = np.concatenate([r.eigenvalues.ravel() for r in results.values()])
    nz = np.abs(lam[np.abs(lam) > 0])
    if not nz.size or nz.max() / nz.min() <= 100:
        return
    if np.all(lam > 0):
        ax.set_yscale("log")
    else:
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


def sweep_figure(
    results: dict[str, SweepResult],
    *,
    log: bool = False,
    title: str = "",
    physics: dict[str, LevelPhysics] | None = None,
    nominal: float | None = None,
    requirements: dict | None = None,
):
    """Two panels over total preload f_T: scaled eigenvalues of K~ (verdict bands shaded,
    critical preloads marked and labelled) and the maximal point deflection per model and
    load case (only where stable).

    Parameters
    ----------
    results : dict of str -> SweepResult
        From :func:`fixstiff.sweep.sweep`.
    log : bool
        Logarithmic preload axis (also chosen when the range spans 50x or more).
    physics : dict of str -> LevelPhysics, optional
        From :func:`level_physics`: the physical stiffness ``k_c lambda_1`` [N/um] on a
        second axis and the yield onsets marked.
    nominal : float [N], optional
        The nominal preload (the file's), marked.
    requirements : dict, optional
        Parsed ``requirements:`` (SI): ``min_scaled_eigenvalue`` and ``max_deflection``
        are drawn as limits.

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
    _eigen_scale(top, results)
    if top.get_yscale() != "log":
        top.axhline(0.0, color="k", lw=0.6)
    f_all = np.concatenate([r.preloads for r in results.values()])
    log = log or f_all.max() / f_all.min() >= 50
    _marks(top, bottom, results, physics or {}, nominal, requirements or {})
    top.set_ylabel("scaled eigenvalues of K~ = S^T K S [-]")
    top.set_title(title or "Preload sweep", fontsize=10)
    _legend(top, list(results))
    bottom.set_ylabel("max point deflection [µm]")
    bottom.set_xlabel("total preload f_T [N]")
    if bottom.get_lines():
        bottom.legend(fontsize=7)
        y = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in bottom.get_lines()])
        y = y[np.isfinite(y)]
        if y.size and y.min() > 0 and (log or y.max() / y.min() > 30):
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


def _marks(top, bottom, results, physics, nominal, requirements) -> None:
    """Nominal preload, yield onsets, requirement limits and the physical stiffness."""
    trans = top.get_xaxis_transform()
    if nominal is not None:
        for ax in (top, bottom):
            ax.axvline(nominal, color="k", lw=1.4)
        top.annotate(
            f" nominal {format_quantity(nominal, 'N')}",
            xy=(nominal, 0.995),
            xycoords=trans,
            xytext=(2, 0),
            textcoords="offset points",
            fontsize=7,
            va="top",
            ha="left",
            rotation=90,
        )
    for res in results.values():  # first-order lift-off: below it the load is not held
        for load, f_l in res.lift_off_onset.items():
            if f_l is None or f_l <= res.preloads[0]:
                continue
            for ax in (top, bottom):
                ax.axvline(f_l, color="#6a3d9a", ls="-.", lw=1.2)
            top.axvspan(res.preloads[0], f_l, color="#6a3d9a", alpha=0.05, lw=0)
            top.annotate(
                f"{load} ({res.model}): lifts off below {format_quantity(f_l, 'N')}",
                xy=(f_l, 0.45),
                xycoords=trans,
                xytext=(-2, 0),
                textcoords="offset points",
                rotation=90,
                fontsize=7,
                color="#6a3d9a",
                ha="right",
                va="bottom",
            )
    for name, ph in physics.items():
        for f_y, who in yield_onsets(ph, results[name].preloads):
            for ax in (top, bottom):
                ax.axvline(f_y, color="#8b0000", ls=":", lw=1.2)
            # beyond the onset the contact yields: Hertz (elastic) no longer holds there
            top.axvspan(f_y, results[name].preloads[-1], color="#8b0000", alpha=0.06, lw=0)
            top.annotate(
                f" yield onset {who.replace('$', chr(92) + '$')} "
                f"{format_quantity(f_y, 'N')} ({name})",
                xy=(f_y, 0.5),
                xycoords=trans,
                xytext=(2, 0),
                textcoords="offset points",
                fontsize=7,
                rotation=90,
                va="center",
                ha="left",
                color="#8b0000",
            )
            break  # the first contact to yield is the onset
    lim = requirements.get("min_scaled_eigenvalue")
    if lim is not None:
        top.axhline(float(lim), color="#8b0000", lw=1.0, ls="-.")
        top.text(
            0.995,
            float(lim),
            "required min λ1",
            transform=top.get_yaxis_transform(),
            ha="right",
            va="bottom",
            fontsize=7,
            color="#8b0000",
        )
    dl = requirements.get("max_deflection")
    if dl is not None:
        limits = dl.items() if isinstance(dl, dict) else [("every load", dl)]
        for load, v in limits:
            bottom.axhline(float(v) * 1e6, color="#8b0000", lw=1.0, ls="-.")
            bottom.text(
                0.995,
                float(v) * 1e6,
                f"limit {load.replace('$', chr(92) + '$')}",
                transform=bottom.get_yaxis_transform(),
                ha="right",
                va="bottom",
                fontsize=7,
                color="#8b0000",
            )
    if physics:
        twin = top.twinx()
        vals = []
        for k, (name, ph) in enumerate(physics.items()):
            y = ph.stiffness * 1e-6
            vals.append(y)
            twin.plot(
                results[name].preloads,
                y,
                color=MODEL_COLOURS[k % len(MODEL_COLOURS)],
                lw=2.2,
                ls="-.",
                alpha=0.8,
                label=f"{name} k_c λ1 [N/µm]",
            )
        y = np.concatenate(vals)
        if y.min() > 0 and y.max() / y.min() > 30:
            twin.set_yscale("log")
        twin.set_ylabel("softest physical stiffness k_c λ1 [N/µm] (dash-dot)", fontsize=8)
        twin.legend(fontsize=7, loc="upper right")


def save_sweep_plot(
    results: dict[str, SweepResult],
    path: str | Path,
    *,
    log: bool = False,
    title: str = "",
    physics: dict[str, LevelPhysics] | None = None,
    nominal: float | None = None,
    requirements: dict | None = None,
) -> Path:
    """Write :func:`sweep_figure` to ``path`` (``.png``, ``.svg`` or ``.pdf``) through
    :func:`fixstiff.io.atomic.atomic_write`; returns the path."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise ValueError(
            f"plot format {path.suffix or '(none)'!r} not supported: use "
            f"{' or '.join('.' + f for f in FORMATS)}"
        )
    fig = sweep_figure(
        results, log=log, title=title, physics=physics, nominal=nominal, requirements=requirements
    )
    return save_figure(fig, path, fmt, dpi=150)


__all__ = ["sweep_figure", "save_sweep_plot", "level_physics", "yield_onsets", "LevelPhysics"]
