"""The picture of a tolerance study: for each headline measure (the smallest scaled
eigenvalue, the deflection under each load) its histogram with the requirement's limit,
beside a tornado chart of the variables that drive it (Spearman rank correlations); a
last row ranks what drives failing when any sample fails.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fixstiff.errors import OutputPathError
from fixstiff.render.figures import save_figure
from fixstiff.study.run import StudyResult
from fixstiff.study.stats import Summary

FORMATS = ("png", "svg", "pdf")
#: Bars per tornado chart.
TORNADO_BARS = 8
#: Histogram bins (at most; fewer for few samples).
BINS = 40


def _limit(requirements: dict, name: str) -> float | None:
    if name == "min_scaled_eigenvalue":
        return requirements.get("min_scaled_eigenvalue")
    limit = requirements.get("max_deflection")
    if isinstance(limit, dict):
        return limit.get(name.removeprefix("deflection."))
    return limit


def _rows(summary: Summary) -> list[str]:
    names = [
        d.name
        for d in summary.distributions
        if d.n and (d.name == "min_scaled_eigenvalue" or d.name.startswith("deflection."))
    ]
    if any(f.failures for f in summary.failures) and summary.drivers.get("failure"):
        names.append("failure")
    return names


def _label(name: str) -> tuple[str, float]:
    """Axis label and the factor from SI to the axis unit."""
    if name == "min_scaled_eigenvalue":
        return "smallest scaled eigenvalue of K~", 1.0
    return f"largest point deflection under {name.removeprefix('deflection.')} [µm]", 1e6


def _histogram(ax, result: StudyResult, name: str) -> None:
    label, scale = _label(name)
    x = result.columns[name].astype(float)
    x = x[np.isfinite(x)] * scale
    limit = _limit(result.requirements, name)
    # the bins span the axis (the data and the limit line), so bars keep one width
    span = (
        (x.min(), x.max())
        if limit is None
        else (min(x.min(), limit * scale), max(x.max(), limit * scale))
    )
    bins = min(BINS, max(5, len(x) // 10))
    ax.hist(x, bins=bins, range=span, color="#4878a8", edgecolor="white")
    if limit is not None:
        ax.axvline(limit * scale, color="#c03030", lw=2, label="requirement")
        ax.legend(loc="best", fontsize=8)
    ax.set_xlabel(label)
    ax.set_ylabel("samples")


def _tornado(ax, summary: Summary, name: str) -> None:
    drivers = summary.drivers.get(name, ())[:TORNADO_BARS][::-1]
    y = np.arange(len(drivers))
    rho = np.array([d.rho for d in drivers])
    ax.barh(y, rho, color=np.where(rho >= 0, "#d08030", "#3080a0"))
    ax.set_yticks(y, [d.variable for d in drivers], fontsize=8)
    ax.axvline(0.0, color="black", lw=0.8)
    ax.set_xlim(-1.0, 1.0)
    what = "failing" if name == "failure" else _label(name)[0].split(" [")[0]
    ax.set_xlabel(f"rank correlation with {what}")


def study_figure(result: StudyResult, summary: Summary, *, title: str = ""):
    """The figure (matplotlib, Agg): one row per headline measure."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = _rows(summary)
    fig = Figure(figsize=(11.0, 2.8 * max(1, len(rows)) + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_2d(fig.subplots(max(1, len(rows)), 2, squeeze=False))
    for k, name in enumerate(rows):
        left, right = axes[k]
        if name == "failure":
            overall = next(f for f in summary.failures if f.rule == "passed")
            left.axis("off")
            left.text(
                0.5,
                0.5,
                f"{overall.failures} of {overall.n} samples fail\n"
                f"P(fail) {overall.probability:.2%} (95 %: {overall.low:.2%} - {overall.high:.2%})",
                ha="center",
                va="center",
                fontsize=11,
            )
        else:
            _histogram(left, result, name)
        _tornado(right, summary, name)
    fig.suptitle(
        f"{title or result.fixture_name}: {result.n} samples, seed {result.spec.seed}",
        fontsize=12,
    )
    return fig


def save_study_plot(result: StudyResult, summary: Summary, path: str | Path, *, title: str = ""):
    """Write :func:`study_figure` to ``path`` (``.png``, ``.svg`` or ``.pdf``), atomically."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise OutputPathError(
            f"plot format {path.suffix or '(none)'!r} not supported",
            field="--plot",
            value=str(path),
            expected=" or ".join("." + f for f in FORMATS),
        )
    return save_figure(study_figure(result, summary, title=title), path, fmt, dpi=130)
