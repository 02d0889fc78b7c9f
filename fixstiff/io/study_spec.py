"""The ``study:`` section of a fixture file (``fixstiff study``), read into a
:class:`~fixstiff.study.spec.StudySpec` in SI.

A spread is a quantity (a normal scatter with that standard deviation) or ``{normal: s}``
/ ``{uniform: w}`` (``+-w``).  Points take lengths; everything else is relative (``5 %``
or ``0.05``).  See docs/fixture-format.md, "Tolerance studies".
"""

from __future__ import annotations

from typing import Any

from fixstiff.errors import FixtureFileError
from fixstiff.io.fixture_file import _Reader, _wrong_type
from fixstiff.model import Fixture
from fixstiff.study.spec import Spread, StudySpec, Variable
from fixstiff.units import parse_quantity
from fixstiff.vocabulary import Distribution, Scatter

#: Most samples one study may ask for (a bound, as for sweep levels: a typo of a few
#: zeros must not start a run of days).
MAX_SAMPLES = 10_000_000
#: Per-fixel scatter keys, in the order their variables are drawn.
FIXEL_KEYS = (Scatter.POINT, Scatter.TIP_RADIUS, Scatter.MODULUS, Scatter.FORCE)


def _integer(value: Any, field: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise FixtureFileError(
            f"must be an integer from {low} to {high:,}, got {value!r}",
            field=field,
            value=value,
            expected=f"an integer in [{low}, {high:,}]",
        )
    return value


def read_spread(r: _Reader, raw: Any, field: str, kind: str) -> Spread | None:
    """One spread; None for a zero width (nothing scattered)."""
    dist = Distribution.NORMAL
    if isinstance(raw, dict):
        spec = r.mapping(raw, field, "spread")
        if len(spec) != 1:
            raise FixtureFileError(
                "a spread is one distribution",
                field=field,
                value=raw,
                expected="{normal: sigma} or {uniform: half-width}",
            )
        ((key, raw),) = spec.items()
        dist = Distribution(key)
        field = f"{field}.{key}"
    dimension = "length" if kind == Scatter.POINT else "dimensionless"
    width = parse_quantity(raw, dimension, field=field)
    if width < 0:
        raise FixtureFileError(
            f"a spread must be >= 0, got {raw!r}",
            field=field,
            value=raw,
            expected="a standard deviation or half-width >= 0",
        )
    if kind != Scatter.POINT:
        from fixstiff.study.sampling import TRUNCATION  # the sampler, only when it is used

        bound = 1.0 / TRUNCATION if dist == Distribution.NORMAL else 1.0
        if width >= bound:
            raise FixtureFileError(
                f"a relative {dist} spread of {width:g} can make the {kind} zero or negative",
                field=field,
                value=raw,
                expected=f"less than {bound:g} ({bound:.0%}): a normal scatter is truncated "
                f"at {TRUNCATION:g} sigma",
            )
    return Spread(dist, width) if width > 0 else None


def _fixel_spreads(r: _Reader, raw: Any, field: str) -> dict[str, Any]:
    spec = r.mapping(raw, field, "scatter")
    return {k: v for k, v in spec.items() if v is not None}


def _fixel_variables(
    r: _Reader, fixture: Fixture, defaults: dict, own: dict[str, dict]
) -> list[Variable]:
    out: list[Variable] = []
    for i, fx in enumerate(fixture.fixels):
        given = {**defaults, **own.get(fx.name, {})}
        for kind in FIXEL_KEYS:
            if kind not in given:
                continue
            field = (
                f"study.fixels.{fx.name}.{kind}"
                if kind in own.get(fx.name, {})
                else f"study.scatter.{kind}"
            )
            if kind == Scatter.FORCE and not fx.is_clamp:
                if kind in own.get(fx.name, {}):
                    raise FixtureFileError(
                        f"{fx.name} is a locator: its force follows from the clamps",
                        field=field,
                        expected="force scatter on a clamp (role: clamp)",
                    )
                continue
            spread = read_spread(r, given[kind], field, kind)
            if spread is None:
                continue
            if kind == Scatter.POINT:
                axes = ("u",) if fixture.planar else ("u", "v")
                out += [
                    Variable(f"{fx.name}.point.{a}", kind, spread, i, j) for j, a in enumerate(axes)
                ]
            else:
                out.append(Variable(f"{fx.name}.{kind}", kind, spread, i))
    return out


def _load_variables(r: _Reader, fixture: Fixture, raw: Any) -> list[Variable]:
    names = [ld.name for ld in fixture.loads]
    if not names:
        raise FixtureFileError(
            "the fixture has no load cases to scatter",
            field="study.loads",
            expected="loads: in the file, or no study.loads",
        )
    per_load = isinstance(raw, dict) and not set(raw) <= set(Distribution.values())
    if per_load:
        for name in raw:
            if name not in names:
                raise FixtureFileError(
                    f"no load case named {name!r}",
                    field=f"study.loads.{name}",
                    value=name,
                    expected=f"one of {', '.join(names)}",
                )
    out = []
    for j, name in enumerate(names):
        given = raw.get(name) if per_load else raw
        if given is None:
            continue
        field = f"study.loads.{name}" if per_load else "study.loads"
        spread = read_spread(r, given, field, Scatter.LOAD)
        if spread is not None:
            out.append(Variable(f"load.{name}", Scatter.LOAD, spread, j))
    return out


def parse_study(r: _Reader, value: Any, fixture: Fixture) -> StudySpec:
    """Read the ``study:`` section of ``fixture``'s file.

    Raises
    ------
    FixtureFileError
        Located at the offending key: an unknown fixel or load, force scatter on a
        locator, a preload scatter without a preload, a relative spread that could make a
        quantity non-positive, a sample count out of range.
    """
    spec = r.mapping(value, "study", "study")
    samples = _integer(spec.get("samples", 1000), "study.samples", 1, MAX_SAMPLES)
    seed = _integer(spec.get("seed", 0), "study.seed", 0, 2**63 - 1)
    p_max = spec.get("max_failure_probability")
    if p_max is not None:
        p_max = parse_quantity(p_max, "dimensionless", field="study.max_failure_probability")
        if not 0 <= p_max < 1:
            raise FixtureFileError(
                f"must be from 0 to below 1, got {spec['max_failure_probability']!r}",
                field="study.max_failure_probability",
                expected="a probability, e.g. 1 %",
            )
    defaults = (
        {} if spec.get("scatter") is None else _fixel_spreads(r, spec["scatter"], "study.scatter")
    )
    names = [fx.name for fx in fixture.fixels]
    own: dict[str, dict] = {}
    fixels = spec.get("fixels") or {}
    if not isinstance(fixels, dict):
        raise _wrong_type(fixels, "study.fixels", "a mapping fixel name -> scatter")
    for name, raw in fixels.items():
        if name not in names:
            raise FixtureFileError(
                f"no fixel named {name!r}",
                field=f"study.fixels.{name}",
                value=name,
                expected=f"one of {', '.join(names)}",
            )
        own[name] = _fixel_spreads(r, raw, f"study.fixels.{name}")
    variables = _fixel_variables(r, fixture, defaults, own)
    if spec.get("preload") is not None:
        if fixture.preload is None:
            raise FixtureFileError(
                "the fixture has no total preload to scatter (clamps or measured forces)",
                field="study.preload",
                expected="preload: f_T in the file; with clamps scatter scatter.force",
            )
        spread = read_spread(r, spec["preload"], "study.preload", Scatter.PRELOAD)
        if spread is not None:
            variables.append(Variable("preload", Scatter.PRELOAD, spread))
    if spec.get("loads") is not None:
        variables += _load_variables(r, fixture, spec["loads"])
    if not variables:
        raise FixtureFileError(
            "the study scatters nothing",
            field="study",
            expected="scatter: {point: 0.05 mm, ...}, fixels:, preload: or loads: with a "
            "spread > 0",
        )
    lift_off = spec.get("lift_off_factors")
    lift_off = False if lift_off is None else r.boolean(lift_off, "study.lift_off_factors")
    return StudySpec(tuple(variables), samples, seed, p_max, lift_off)
