"""Quantities with units, as written in fixture files: ``"5 mm"``, ``"73 GPa"``, ``0.005``.

Every number fixstiff computes with is SI (m, N, Pa, kg, N/m, m/s^2, N*m, rad).  A bare
number is taken as SI; a string carries its unit.  The parser is deliberately small: a
number followed by one unit from a fixed table per dimension.  Compound units are
spelled as in the table (``N/mm``, ``N*m``, ``m/s^2``); ``·``, ``**`` and ``²`` are
accepted as spellings of ``*``, ``^`` and ``^2``.
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fixstiff.errors import UnitError

#: Unit spelling (normalised, see :func:`_normalise_unit`) -> factor to SI, per dimension.
UNITS: dict[str, dict[str, float]] = {
    "length": {
        "m": 1.0,
        "km": 1e3,
        "cm": 1e-2,
        "mm": 1e-3,
        "um": 1e-6,
        "micron": 1e-6,
        "nm": 1e-9,
        "in": 0.0254,
        "inch": 0.0254,
        "ft": 0.3048,
    },
    "force": {
        "N": 1.0,
        "mN": 1e-3,
        "kN": 1e3,
        "MN": 1e6,
        "lbf": 4.4482216152605,
    },
    "pressure": {
        "Pa": 1.0,
        "kPa": 1e3,
        "MPa": 1e6,
        "GPa": 1e9,
        "psi": 6894.757293168,
        "ksi": 6894757.293168,
        "N/m^2": 1.0,
        "N/mm^2": 1e6,
        "bar": 1e5,
    },
    "mass": {"kg": 1.0, "g": 1e-3, "mg": 1e-6, "t": 1e3, "lb": 0.45359237},
    "stiffness": {
        "N/m": 1.0,
        "N/mm": 1e3,
        "N/um": 1e6,
        "kN/m": 1e3,
        "kN/mm": 1e6,
        "MN/m": 1e6,
        "lbf/in": 175.126835246,
    },
    "acceleration": {"m/s^2": 1.0, "mm/s^2": 1e-3, "g0": 9.80665},
    "torque": {
        "N*m": 1.0,
        "Nm": 1.0,
        "N*mm": 1e-3,
        "Nmm": 1e-3,
        "N*cm": 1e-2,
        "kN*m": 1e3,
        "kNm": 1e3,
        "mN*m": 1e-3,
        "lbf*in": 0.112984829,
        "lbf*ft": 1.3558179483,
    },
    "angle": {"rad": 1.0, "mrad": 1e-3, "deg": math.pi / 180.0, "°": math.pi / 180.0},
    "dimensionless": {"": 1.0, "%": 1e-2},
}

#: What to show in error messages as an acceptable value, per dimension.
EXAMPLES: dict[str, str] = {
    "length": "a length such as 5 mm or 0.005",
    "force": "a force such as 2 kN or 2000",
    "pressure": "a pressure or modulus such as 73 GPa or 7.3e10",
    "mass": "a mass such as 400 g or 0.4",
    "stiffness": "a stiffness such as 2e6 N/m or 2 kN/mm",
    "acceleration": "an acceleration such as 9.81 m/s^2",
    "torque": "a torque such as 0.5 N*m or 500 N*mm",
    "angle": "an angle such as 3 deg or 0.05 (rad)",
    "dimensionless": "a plain number such as 0.3",
}


@dataclass(frozen=True)
class Plausible:
    """The magnitudes a quantity of one kind may have in a fixture description.

    Attributes
    ----------
    smallest : float [SI]
        Smallest magnitude of a *size* (a radius, a modulus, a preload, a stiffness: a
        quantity that must be positive); ``0`` when there is no lower bound.  Coordinates
        and load components may be as small as they like (``3e-18 mm`` is a round-off 0).
    largest : float [SI]
        Largest magnitude of any finite value of this kind.
    why : str
        What the bounds cover.
    """

    smallest: float
    largest: float
    why: str


#: The plausible range of every kind of quantity, in one place.  A finite value
#: beyond ``largest`` (after the unit factor: ``1e308 kN`` is 1e311 N) or a size below
#: ``smallest`` is refused at its key.  The bounds are far wider than any real fixture or
#: grasp, and narrow enough that every product the analysis forms (``f' l^2`` in K, the
#: Hertz ``E R^1/2 delta^3/2``, ``m g l``) stays dozens of decades inside double precision,
#: so an absurd number is named at its key instead of surfacing as inf, NaN or a wrong
#: verdict far downstream.  Keys are the dimensions of :data:`UNITS` plus three kinds with
#: their own range (``scale``, ``power_coefficient``, ``exponent``).
PLAUSIBLE: dict[str, Plausible] = {
    "length": Plausible(1e-9, 1e4, "a 1 nm tip radius to a 10 km part"),
    "force": Plausible(1e-9, 1e9, "micro-grippers to the largest presses"),
    "pressure": Plausible(1.0, 1e13, "moduli and strengths from soft gels to beyond diamond"),
    "mass": Plausible(1e-9, 1e9, "1 µg to a million tonnes"),
    "stiffness": Plausible(1e-6, 1e15, "any contact or spring"),
    "acceleration": Plausible(0.0, 1e7, "up to a million g, as in centrifuges"),
    "torque": Plausible(0.0, 1e13, "the largest force times the largest length"),
    "angle": Plausible(0.0, 1e3, "a few hundred turns"),
    "dimensionless": Plausible(0.0, 1e12, "components, ratios and margins"),
    "scale": Plausible(1e-9, 1e9, "mesh units to metres, 0.001 for millimetres"),
    "power_coefficient": Plausible(1e-30, 1e60, "c of F = c delta^p in N/m^p: p varies"),
    "exponent": Plausible(0.0, 10.0, "power-law exponents; Hertz is 1.5"),
}

_INF_HINT = "write .inf for an infinite value (a flat surface)"

#: The SI unit of each dimension, for messages.
SI_UNIT: dict[str, str] = {
    "length": "m",
    "force": "N",
    "pressure": "Pa",
    "mass": "kg",
    "stiffness": "N/m",
    "acceleration": "m/s^2",
    "torque": "N*m",
    "angle": "rad",
    "dimensionless": "",
}


def _shown(x: float, dimension: str) -> str:
    unit = SI_UNIT.get(dimension, "")
    if unit == "kg":  # format_quantity shows kg as grams: "1e+12 g" reads badly
        return f"{x:g} kg"
    return format_quantity(x, unit)


def check_plausible(
    x: float,
    dimension: str,
    *,
    field: str,
    value: Any = None,
    size: bool = False,
    kind: str | None = None,
    allow_inf: bool = False,
) -> float:
    """Refuse a finite SI value outside the plausible range of its kind (:data:`PLAUSIBLE`).

    Parameters
    ----------
    x : float [SI]
        The converted value; ``inf`` passes (whether it is allowed is the caller's rule).
    dimension : str
        Its dimension, for the message.
    field : str
        Path of the value, for the message.
    value : Any
        The value as written (default ``x``).
    size : bool
        ``x`` is a size (radius, modulus, preload, ...): also refuse ``0 < |x| < smallest``.
    kind : str, optional
        A :data:`PLAUSIBLE` key other than the dimension (``scale``, ...).
    allow_inf : bool
        Infinity is allowed here: a value too large says to write ``.inf``.

    Returns
    -------
    x : float [SI]

    Raises
    ------
    UnitError
    """
    if math.isinf(x):
        return x
    kind = kind or dimension
    rng = PLAUSIBLE[kind]
    what = dimension if kind == dimension else kind.replace("_", " ")
    if abs(x) > rng.largest or (size and x != 0 and abs(x) < rng.smallest):
        side = "beyond" if abs(x) > rng.largest else "below"
        raise UnitError(
            f"{_shown(x, dimension)} is {side} the plausible range of {_article(what)} {what}",
            field=field,
            value=x if value is None else value,
            expected=plausible_text(dimension, size=size, kind=kind),
            hint=_INF_HINT if allow_inf and side == "beyond" else None,
        )
    return x


def plausible_text(dimension: str, *, size: bool = False, kind: str | None = None) -> str:
    """The plausible range of a kind in words, for messages: ``1.00 nm to 10.0 km (...)``."""
    rng = PLAUSIBLE[kind or dimension]
    top = _shown(rng.largest, dimension)
    span = (
        f"{_shown(rng.smallest, dimension)} to {top}"
        if size and rng.smallest > 0
        else f"a magnitude up to {top}"
    )
    return f"{span}: {rng.why}"


_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_INF = r"[+-]?\.?(?:infinity|inf)"
_QUANTITY = re.compile(rf"^\s*(?P<num>{_NUMBER}|{_INF})\s*(?P<unit>.*?)\s*$", re.IGNORECASE)

_PREFIXES = [
    (-12, "p"),
    (-9, "n"),
    (-6, "µ"),
    (-3, "m"),
    (0, ""),
    (3, "k"),
    (6, "M"),
    (9, "G"),
    (12, "T"),
]


def _normalise_unit(unit: str) -> str:
    """One spelling per unit: no blanks, ``*`` for products, ``^`` for powers, ``u`` for µ."""
    u = unit.strip()
    for a, b in (
        ("·", "*"),
        ("⋅", "*"),
        ("×", "*"),
        ("**", "^"),
        ("²", "^2"),
        ("µ", "u"),
        ("μ", "u"),
    ):
        u = u.replace(a, b)
    return re.sub(r"\s+", "", u)


def _check_dimension(dimension: str) -> dict[str, float]:
    try:
        return UNITS[dimension]
    except KeyError:
        raise ValueError(f"unknown dimension {dimension!r}; one of {sorted(UNITS)}") from None


def _dimension_of(unit: str) -> str | None:
    """The dimension a (normalised) unit belongs to, if any."""
    for dim, table in UNITS.items():
        if unit in table:
            return dim
    return None


def _number(value: Any, dimension: str, field: str, allow_inf: bool) -> float:
    """Validate a bare number (taken as SI)."""
    try:
        x = float(value)
    except OverflowError:
        raise UnitError(
            "the number is too large for a float",
            field=field,
            value=str(value)[:20] + "...",
            expected=EXAMPLES[dimension],
        ) from None
    if math.isnan(x):
        raise UnitError(
            "NaN is not a quantity", field=field, value=value, expected=EXAMPLES[dimension]
        )
    if math.isinf(x) and not allow_inf:
        raise UnitError(
            "an infinite value is not allowed here",
            field=field,
            value=value,
            expected=f"a finite value: {EXAMPLES[dimension]}",
        )
    return x


def _parse_string(text: str, dimension: str, field: str, allow_inf: bool) -> float:
    table = UNITS[dimension]
    m = _QUANTITY.match(text)
    if m is None:
        raise UnitError(
            f"cannot read {text!r} as a quantity",
            field=field,
            value=text,
            expected=EXAMPLES[dimension],
        )
    num, unit = m.group("num"), _normalise_unit(m.group("unit"))
    factor = 1.0 if unit == "" else table.get(unit)  # a bare number is SI
    if factor is None and _dimension_of(unit) is None:
        # "gpa", "MM": accept a case slip when it is unambiguous ("Nm" is a torque, not nm)
        folded = [f for u, f in table.items() if u.lower() == unit.lower()]
        factor = folded[0] if len(folded) == 1 else None
    if factor is None:
        other = _dimension_of(unit)
        if other is not None:
            msg = f"{text!r} is {_article(other)} {other}, not {_article(dimension)} {dimension}"
        else:
            msg = f"unknown unit {m.group('unit')!r} in {text!r}"
        raise UnitError(
            msg,
            field=field,
            value=text,
            expected=EXAMPLES[dimension],
            hint=f"units accepted here: {', '.join(u or '(none)' for u in table)}",
        )
    if "inf" in num.lower():
        x = math.copysign(math.inf, -1.0 if num.startswith("-") else 1.0)
        return _number(x, dimension, field, allow_inf)
    si = float(num) * factor
    if math.isinf(si):  # "1e308 kN", "1e400": finite as written, not "inf"
        raise UnitError(
            f"{text!r} overflows to infinity in SI units",
            field=field,
            value=text,
            expected=plausible_text(dimension),
            hint=_INF_HINT if allow_inf else None,
        )
    return si


def has_unit(text: str) -> bool:
    """Does a quantity string carry a unit (``"1 mm"``, not ``"1e-3"``)?"""
    m = _QUANTITY.match(text)
    return m is not None and bool(m.group("unit"))


def _article(word: str) -> str:
    return "an" if word[0] in "aeiou" else "a"


def parse_quantity(
    value: Any,
    dimension: str,
    *,
    field: str,
    allow_inf: bool = False,
    size: bool = False,
    kind: str | None = None,
) -> float:
    """Read one quantity and return it in SI units, checked against :data:`PLAUSIBLE`.

    Parameters
    ----------
    value : int, float or str
        A number (taken as SI) or a string such as ``"5 mm"``, ``"73 GPa"``, ``"inf"``.
    dimension : str
        One of ``length``, ``force``, ``pressure``, ``mass``, ``stiffness``,
        ``acceleration``, ``torque``, ``angle`` (returned in rad), ``dimensionless``.
    field : str
        Path of the value in the fixture description, for error messages.
    allow_inf : bool
        Whether ``inf`` / ``.inf`` / ``-inf`` (and infinite floats) are accepted; a finite
        number that overflows in SI (``1e308 kN``) is never taken as infinite.
    size : bool
        The quantity is a size (must be positive to its caller): a magnitude below the
        kind's ``smallest`` is refused too.
    kind : str, optional
        The :data:`PLAUSIBLE` range to use instead of the dimension's.

    Returns
    -------
    x : float [SI]

    Raises
    ------
    UnitError
        Wrong dimension, unknown unit, unreadable text, bool, NaN, inf where not allowed,
        or a value outside the plausible range (after the unit factor).
    """
    x = _read_quantity(value, dimension, field, allow_inf)
    return check_plausible(
        x, dimension, field=field, value=value, size=size, kind=kind, allow_inf=allow_inf
    )


def _read_quantity(value: Any, dimension: str, field: str, allow_inf: bool) -> float:
    _check_dimension(dimension)
    if isinstance(value, (bool, np.bool_)):
        raise UnitError(
            "a true/false value is not a quantity",
            field=field,
            value=value,
            expected=EXAMPLES[dimension],
        )
    if isinstance(value, numbers.Real):
        return _number(value, dimension, field, allow_inf)
    if isinstance(value, str):
        return _parse_string(value, dimension, field, allow_inf)
    raise UnitError(
        f"a {type(value).__name__} is not a quantity",
        field=field,
        value=value,
        expected=EXAMPLES[dimension],
    )


def parse_vector(
    value: Any,
    n: int | None,
    dimension: str,
    *,
    field: str,
    allow_inf: bool = False,
    size: bool = False,
) -> np.ndarray:
    """Read a list of quantities (each item a number or a unit string) into SI.

    Parameters
    ----------
    value : sequence of (int, float or str)
        E.g. ``[10, "5 mm", 0]`` or ``["10 mm", "0 mm", "5 mm"]``.  Bare numbers are SI,
        so mixing ``"10 mm"`` with ``5`` means 5 m: write the unit on every item.
    n : int or None
        Required length; ``None`` accepts any non-empty length.
    dimension : str
        As for :func:`parse_quantity`.
    field : str
        Path of the list; items are reported as ``field[i]``.
    allow_inf : bool
        Whether infinite items are accepted.
    size : bool
        The items are sizes (see :func:`parse_quantity`).

    Returns
    -------
    x : (n,) float [SI]
    """
    _check_dimension(dimension)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        want = f"a list of {n} items" if n else "a list"
        raise UnitError(
            f"expected a list, got {type(value).__name__} {value!r}",
            field=field,
            value=value,
            expected=f"{want}, each {EXAMPLES[dimension]}",
        )
    if (n is not None and len(value) != n) or len(value) == 0:
        raise UnitError(
            f"expected {n or 'at least one'} items, got {len(value)}",
            field=field,
            value=value,
            expected=f"a list of {n or 'one or more'} items, each {EXAMPLES[dimension]}",
        )
    return np.array(
        [
            parse_quantity(v, dimension, field=f"{field}[{i}]", allow_inf=allow_inf, size=size)
            for i, v in enumerate(value)
        ],
        dtype=float,
    )


def format_quantity(x: float, unit: str, *, digits: int = 3) -> str:
    """Format an SI value with an SI prefix for reports: ``"3.21 kN"``, ``"12.4 µm"``.

    Parameters
    ----------
    x : float [SI]
        The value, in the SI unit ``unit``.
    unit : str
        The SI unit (``m``, ``N``, ``Pa``, ``N/m``, ``N*m``, ``kg``, ...).  ``kg`` is
        prefixed as grams; ``rad`` and ``""`` get no prefix.
    digits : int
        Significant digits.

    Returns
    -------
    text : str
    """
    if unit == "kg":
        x, unit = x * 1e3, "g"
    if not math.isfinite(x) or x == 0.0:
        return f"{x:g} {unit}".rstrip()
    if unit in ("", "rad", "%", "deg"):
        return f"{_digits(x, digits)} {unit}".rstrip()
    if not 1e-30 <= abs(x) <= 1e30:  # no prefix; and 10**exp3 of a subnormal x underflows
        return f"{x:.{digits - 1}e} {unit}"
    exp3 = 3 * math.floor(math.log10(abs(x)) / 3)
    mantissa = x / 10.0**exp3
    rounded = float(_digits(mantissa, digits))
    if abs(rounded) >= 1000.0:  # rounding carried into the next prefix (999.96 -> 1.00 k)
        exp3 += 3
        mantissa = rounded / 1000.0
    prefix = dict(_PREFIXES).get(exp3)
    if prefix is None:
        return f"{x:.{digits - 1}e} {unit}"
    return f"{_digits(mantissa, digits)} {prefix}{unit}"


def _digits(x: float, digits: int) -> str:
    """``x`` with ``digits`` significant digits in fixed notation (keeps trailing zeros)."""
    if x == 0.0:
        return "0"
    decimals = max(0, digits - 1 - math.floor(math.log10(abs(x))))
    text = f"{x:.{decimals}f}"
    if abs(x) >= 10.0 ** (digits + 4) or abs(x) < 10.0 ** (-digits - 4):
        text = f"{x:.{digits - 1}e}"
    return text


def unit_of_scale(scale: float) -> str | None:
    """The length unit whose factor to metres is ``scale`` (``0.0254`` -> ``"in"``), if
    any: how the units of a mesh or CAD file with a ``scale`` are named in messages."""
    for name, factor in UNITS["length"].items():
        if math.isclose(scale, factor, rel_tol=1e-12):
            return name
    return None


def format_length(x: float, unit: str | None = None, *, digits: int = 4) -> str:
    """A length for messages in the input's unit, with millimetres beside when that unit
    is not a metric one: ``"0.25 in (6.35 mm)"``, ``"6.35 mm"``.

    Parameters
    ----------
    x : float [m]
    unit : str, optional
        A length unit of :data:`UNITS` (the file's or fixture's); default mm.
    digits : int
        Significant digits.
    """
    unit = unit if unit in UNITS["length"] else "mm"
    text = f"{x / UNITS['length'][unit]:.{digits}g} {unit}"
    if unit in ("in", "inch", "ft"):
        text += f" ({x * 1e3:.{digits}g} mm)"
    return text


def format_point(
    p: Sequence[float] | np.ndarray, unit: str | None = None, *, digits: int = 6
) -> str:
    """A point [m] for messages in the input's unit (mm beside a non-metric one):
    ``"(1, 2, 0.5) in ((25.4, 50.8, 12.7) mm)"``."""
    unit = unit if unit in UNITS["length"] else "mm"
    p = np.asarray(p, dtype=float)

    def coords(factor: float) -> str:
        return "(" + ", ".join(f"{v / factor:.{digits}g}" for v in p) + ")"

    text = f"{coords(UNITS['length'][unit])} {unit}"
    if unit in ("in", "inch", "ft"):
        text += f" ({coords(1e-3)} mm)"
    return text
