"""Statistics of a study: distributions, failure probabilities and what drives them.

* Quantiles are empirical (``numpy.quantile``, ``inverted_cdf``: an order statistic of
  the samples, no interpolation -- a lift-off factor of ``inf``, no lift-off, stays one).
* A failure probability is the fraction of samples failing a requirement, with the
  Wilson score interval at :data:`CONFIDENCE` (Wilson 1927; Brown, Cai and DasGupta,
  Stat. Sci. 16, 2001, recommend it over the normal approximation, which collapses to
  zero width when no sample fails).  An invalid sample fails every requirement.
* The drivers of a measure are the variables' Spearman rank correlations with it (over
  the samples where it is defined): monotone, robust to the measure's scale, and cheap
  for any number of samples.  A variable's correlation with failing (0/1) ranks what
  makes a sample fail.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fixstiff.study.run import StudyResult

#: Confidence level of the failure-probability intervals.
CONFIDENCE = 0.95
#: The quantiles reported for every measure.
QUANTILES = (0.01, 0.05, 0.5, 0.95, 0.99)


@dataclass(frozen=True)
class MeasureStats:
    """A measure's distribution over the valid samples where it is defined.

    Attributes
    ----------
    name, unit : str
    n : int
        Samples with a value (not NaN).
    n_infinite : int
        Of those, how many are ``inf`` (a factor with no lift-off or slip).
    mean, std : float
        Over the finite values (NaN when there are none).
    minimum, maximum : float
    quantiles : tuple of float
        At :data:`QUANTILES`.
    """

    name: str
    unit: str
    n: int
    n_infinite: int
    mean: float
    std: float
    minimum: float
    maximum: float
    quantiles: tuple[float, ...]


@dataclass(frozen=True)
class Failure:
    """How often one requirement fails.

    Attributes
    ----------
    rule : str
        A requirement key, or ``passed`` for the file's verdict (all of them).
    failures, n : int
    probability : float
    low, high : float
        Wilson interval at :data:`CONFIDENCE`.
    """

    rule: str
    failures: int
    n: int
    probability: float
    low: float
    high: float


@dataclass(frozen=True)
class Driver:
    """A variable's Spearman rank correlation with a measure (or with failing)."""

    variable: str
    measure: str
    rho: float
    n: int


@dataclass(frozen=True)
class Summary:
    """Everything the report shows.

    Attributes
    ----------
    n, n_invalid : int
    classes : dict
        Stability class (or ``invalid``) -> count.
    distributions : tuple of MeasureStats
    failures : tuple of Failure
        Per requirement, then ``passed``.
    drivers : dict
        Measure name (or ``failure``) -> Drivers sorted by ``|rho|``, largest first.
    invalid_messages : tuple of (str, int)
        The most frequent reasons for invalid samples, with their counts.
    """

    n: int
    n_invalid: int
    classes: dict[str, int]
    distributions: tuple[MeasureStats, ...]
    failures: tuple[Failure, ...]
    drivers: dict[str, tuple[Driver, ...]]
    invalid_messages: tuple[tuple[str, int], ...]


def wilson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k / n``.

    Returns
    -------
    (low, high) : float
        ``(0, 1)`` when ``n == 0``.
    """
    if n == 0:
        return 0.0, 1.0
    from statistics import NormalDist

    z = NormalDist().inv_cdf(0.5 + confidence / 2.0)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation (average ranks for ties); NaN when either is constant
    or fewer than three pairs."""
    from scipy.stats import rankdata

    if len(x) < 3:
        return math.nan
    rx, ry = rankdata(x), rankdata(y)
    sx, sy = rx.std(), ry.std()
    if sx == 0 or sy == 0:
        return math.nan
    return float(np.mean((rx - rx.mean()) * (ry - ry.mean())) / (sx * sy))


def distribution(name: str, unit: str, values: np.ndarray) -> MeasureStats:
    """The :class:`MeasureStats` of one float column."""
    x = values[~np.isnan(values)]
    finite = x[np.isfinite(x)]
    if len(x) == 0:
        nan = math.nan
        return MeasureStats(name, unit, 0, 0, nan, nan, nan, nan, (nan,) * len(QUANTILES))
    q = np.quantile(x, QUANTILES, method="inverted_cdf")
    return MeasureStats(
        name,
        unit,
        len(x),
        len(x) - len(finite),
        float(finite.mean()) if len(finite) else math.nan,
        float(finite.std(ddof=1)) if len(finite) > 1 else math.nan,
        float(x.min()),
        float(x.max()),
        tuple(float(v) for v in q),
    )


def _drivers(result: StudyResult, name: str, y: np.ndarray) -> tuple[Driver, ...]:
    ok = ~np.isnan(y)
    out = []
    for j, var in enumerate(result.spec.variables):
        rho = spearman(result.values[ok, j], y[ok])
        if not math.isnan(rho):
            out.append(Driver(var.name, name, rho, int(ok.sum())))
    return tuple(sorted(out, key=lambda d: -abs(d.rho)))


def _invalid(result: StudyResult) -> tuple[tuple[str, int], ...]:
    counts: dict[str, int] = {}
    for _, msg in result.errors:
        first = msg.splitlines()[0] if msg else msg
        counts[first] = counts.get(first, 0) + 1
    return tuple(sorted(counts.items(), key=lambda kv: -kv[1])[:5])


def summarize(result: StudyResult) -> Summary:
    """The statistics of a study's samples."""
    n = result.n
    classes: dict[str, int] = {}
    for c in result.columns["class"]:
        classes[str(c)] = classes.get(str(c), 0) + 1
    dists, failures = [], []
    drivers: dict[str, tuple[Driver, ...]] = {}
    for m in result.measures:
        col = result.columns[m.name]
        if m.kind == "float":
            dists.append(distribution(m.name, m.unit, col))
            drivers[m.name] = _drivers(result, m.name, col)
        elif m.name.startswith("pass.") or m.name == "passed":
            k = int(n - np.count_nonzero(col))
            lo, hi = wilson(k, n)
            rule = m.name.removeprefix("pass.")
            failures.append(Failure(rule, k, n, k / n if n else math.nan, lo, hi))
    failed = (~result.columns["passed"].astype(bool)).astype(float)
    drivers["failure"] = _drivers(result, "failure", failed)
    return Summary(
        n,
        len(result.errors),
        classes,
        tuple(dists),
        tuple(failures),
        drivers,
        _invalid(result),
    )
