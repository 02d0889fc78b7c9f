"""Elastic materials of parts and fixels, and the effective modulus E* of eq. (4).

The library holds room-temperature handbook values.  Moduli of metals vary by a few
percent between sources and tempers; elastomer moduli are estimates from Shore hardness
and should be replaced by measured values when they matter.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from fixstiff.errors import FixtureFileError, MaterialError
from fixstiff.units import parse_quantity


@dataclass(frozen=True)
class Material:
    """An isotropic linear-elastic material.

    Attributes
    ----------
    name : str
    E : float [Pa]
        Young's modulus; ``math.inf`` for a rigid body.
    nu : float
        Poisson's ratio, ``-1 < nu <= 0.5``.
    yield_strength : float or None [Pa]
        Tensile yield strength (0.2 % offset), ``None`` where not defined (rigid,
        brittle cast iron, elastomers).
    source : str
        Where the values come from.
    """

    name: str
    E: float
    nu: float
    yield_strength: float | None = None
    source: str = "user"

    def __post_init__(self) -> None:
        _validate(self.E, self.nu, self.yield_strength, field=self.name)

    @property
    def rigid(self) -> bool:
        """True for an infinitely stiff body (``E = inf``)."""
        return math.isinf(self.E)

    @property
    def compliance(self) -> float:
        """``(1 - nu^2) / E`` [1/Pa], this body's share of ``1/E*`` (0 when rigid)."""
        return 0.0 if self.rigid else (1.0 - self.nu**2) / self.E


def _validate(E: float, nu: float, y: float | None, *, field: str, ykey: str = "yield") -> None:
    """Refuse impossible elastic constants; errors name ``field.E``, ``field.nu``, ..."""
    if not (E > 0.0):  # also catches NaN
        raise MaterialError(
            f"Young's modulus must be positive, got {E!r} Pa",
            field=f"{field}.E",
            value=E,
            expected="E > 0 (or inf for a rigid body)",
        )
    if not (-1.0 < nu <= 0.5):
        raise MaterialError(
            f"Poisson's ratio must be in (-1, 0.5], got {nu!r}",
            field=f"{field}.nu",
            value=nu,
            expected="-1 < nu <= 0.5",
        )
    if y is not None and not (0.0 < y < math.inf):
        raise MaterialError(
            f"yield strength must be positive and finite, got {y!r} Pa",
            field=f"{field}.{ykey}",
            value=y,
            expected="a yield strength such as 276 MPa",
        )


GPa, MPa = 1e9, 1e6
_MATWEB = "MatWeb material property data"
_ASM2 = "ASM Handbook Vol. 2 (Properties and Selection: Nonferrous Alloys)"
_ASM1 = "ASM Handbook Vol. 1 (Properties and Selection: Irons, Steels)"
_GENT = (
    "E from Shore hardness by Gent's relation (A. N. Gent, Trans. IRI 34, 1958); "
    "typical, measure for accurate work"
)

_CANONICAL = [
    Material(
        "steel-1045", 205 * GPa, 0.29, 530 * MPa, f"AISI 1045, cold drawn; {_MATWEB}; {_ASM1}"
    ),
    Material(
        "steel-4140",
        205 * GPa,
        0.29,
        655 * MPa,
        f"AISI 4140, quenched and tempered; {_MATWEB}; {_ASM1}",
    ),
    Material(
        "tool-steel-d2",
        210 * GPa,
        0.30,
        2000 * MPa,
        "AISI D2, hardened 58-62 HRC; yield is the approximate compressive yield "
        f"strength (hardened tool steel has no tensile yield plateau); {_MATWEB}",
    ),
    Material(
        "stainless-304",
        193 * GPa,
        0.29,
        215 * MPa,
        f"AISI 304, annealed; {_MATWEB}; ASTM A240 minimum yield",
    ),
    Material("aluminium-6061", 68.9 * GPa, 0.33, 276 * MPa, f"6061-T6; {_MATWEB}; {_ASM2}"),
    Material("aluminium-7075", 71.7 * GPa, 0.33, 503 * MPa, f"7075-T6; {_MATWEB}; {_ASM2}"),
    Material(
        "titanium-ti6al4v",
        113.8 * GPa,
        0.342,
        880 * MPa,
        f"Ti-6Al-4V (grade 5), annealed; {_MATWEB}; {_ASM2}",
    ),
    Material(
        "brass-c360",
        97 * GPa,
        0.31,
        310 * MPa,
        f"C36000 free-cutting brass, half hard (H02); {_MATWEB}; {_ASM2}",
    ),
    Material(
        "cast-iron-grey",
        100 * GPa,
        0.26,
        None,
        "grey cast iron ASTM A48 class 30; brittle, no yield strength (tensile strength "
        f"214 MPa, compressive 752 MPa); E is stress dependent; {_ASM1}",
    ),
    Material(
        "polyurethane-90a",
        21 * MPa,
        0.49,
        None,
        f"polyurethane pad, Shore 90A; {_GENT}; nearly incompressible",
    ),
    Material(
        "rubber-nbr",
        5.5 * MPa,
        0.49,
        None,
        f"nitrile rubber pad, Shore 70A; {_GENT}; nearly incompressible",
    ),
    Material(
        "rigid",
        math.inf,
        0.0,
        None,
        "idealisation: an infinitely stiff body (contributes nothing to 1/E*)",
    ),
]

_ALIASES = {
    "aluminum-6061": "aluminium-6061",
    "aluminum-7075": "aluminium-7075",
    "steel-aisi-1045": "steel-1045",
    "steel-aisi-4140": "steel-4140",
    "ti6al4v": "titanium-ti6al4v",
    "cast-iron-gray": "cast-iron-grey",
}

#: Material name (lower case, hyphenated) -> Material, aliases included.
LIBRARY: dict[str, Material] = {m.name: m for m in _CANONICAL}
LIBRARY.update({alias: LIBRARY[name] for alias, name in _ALIASES.items()})

RIGID = LIBRARY["rigid"]

_MAPPING_KEYS = {"E", "nu", "yield", "yield_strength", "name", "source"}


def list_materials() -> list[Material]:
    """The library's materials (without aliases), in library order."""
    return list(_CANONICAL)


def _normalise_name(name: str) -> str:
    return "-".join(name.strip().lower().replace("_", " ").split())


def _from_name(spec: str, field: str) -> Material:
    key = _normalise_name(spec)
    if key in LIBRARY:
        return LIBRARY[key]
    close = difflib.get_close_matches(key, list(LIBRARY), n=3, cutoff=0.5)
    hint = (
        f"did you mean {' or '.join(repr(c) for c in close)}?"
        if close
        else ("or give {E: ..., nu: ...} for your own material")
    )
    raise MaterialError(
        f"unknown material {spec!r}",
        field=field,
        value=spec,
        expected="a library material (see `fixstiff materials`) or a mapping {E, nu, yield}",
        hint=hint,
    )


def _from_mapping(spec: Mapping[str, Any], field: str) -> Material:
    for key in spec:
        if key not in _MAPPING_KEYS:
            close = difflib.get_close_matches(str(key), sorted(_MAPPING_KEYS), n=1)
            raise FixtureFileError(
                f"unknown key {key!r} in a material",
                field=f"{field}.{key}",
                value=key,
                expected=f"one of {', '.join(sorted(_MAPPING_KEYS))}",
                hint=f"did you mean {close[0]!r}?" if close else None,
            )
    for key in ("E", "nu"):
        if key not in spec:
            raise FixtureFileError(
                f"a material needs {key!r}",
                field=field,
                value=dict(spec),
                expected="a mapping {E: 200 GPa, nu: 0.3, yield: 250 MPa}",
            )
    if "yield" in spec and "yield_strength" in spec:
        raise FixtureFileError(
            "give 'yield' or 'yield_strength', not both", field=field, value=dict(spec)
        )
    E = parse_quantity(spec["E"], "pressure", field=f"{field}.E", allow_inf=True, size=True)
    nu = parse_quantity(spec["nu"], "dimensionless", field=f"{field}.nu")
    ykey = "yield" if "yield" in spec else "yield_strength"
    y = spec.get(ykey)
    y = None if y is None else parse_quantity(y, "pressure", field=f"{field}.{ykey}", size=True)
    _validate(E, nu, y, field=field, ykey=ykey)
    return Material(str(spec.get("name", "custom")), E, nu, y, str(spec.get("source", "user")))


def get_material(spec: str | Mapping[str, Any] | Material, *, field: str) -> Material:
    """Resolve a material from a fixture description.

    Parameters
    ----------
    spec : str, mapping or Material
        A library name (case-insensitive; blanks and underscores read as hyphens),
        ``"rigid"``, or a mapping ``{E, nu, yield?, name?, source?}`` whose values may be
        unit strings (``E: 200 GPa``; ``E: inf`` is rigid).
    field : str
        Path of the spec in the fixture description, for error messages.

    Returns
    -------
    Material

    Raises
    ------
    MaterialError
        Unknown name (with did-you-mean) or impossible values.
    FixtureFileError
        Unknown or missing keys, or a spec that is neither a name nor a mapping.
    """
    if isinstance(spec, Material):
        return spec
    if isinstance(spec, str):
        return _from_name(spec, field)
    if isinstance(spec, Mapping):
        return _from_mapping(spec, field)
    raise FixtureFileError(
        f"a material must be a name or a mapping, got {spec!r}",
        field=field,
        value=spec,
        expected="a name such as steel-1045 or {E: 200 GPa, nu: 0.3}",
    )


def effective_modulus(a: Material, b: Material) -> float:
    """Effective modulus E* of eq. (4): ``1/E* = (1-nu_a^2)/E_a + (1-nu_b^2)/E_b``.

    Parameters
    ----------
    a, b : Material
        The two bodies in contact; a rigid body contributes nothing.

    Returns
    -------
    E_star : float [Pa]

    Raises
    ------
    MaterialError
        Both bodies rigid: the contact has no Hertz compliance.
    """
    c = a.compliance + b.compliance
    if c == 0.0:
        raise MaterialError(
            f"two rigid bodies ({a.name} on {b.name}) have no Hertz compliance",
            value=(a.name, b.name),
            expected="at least one deformable body",
            hint="give the part or the fixel a real material",
        )
    return 1.0 / c


def effective_shear_modulus(a: Material, b: Material) -> float:
    """Effective shear modulus G* of Mindlin's tangential contact stiffness (Johnson,
    *Contact Mechanics*, 1985, sec. 7.2): ``1/G* = (2 - nu_a)/G_a + (2 - nu_b)/G_b`` with
    ``G = E / (2 (1 + nu))``; a rigid body contributes nothing (docs/equations.md
    "Friction").

    Returns
    -------
    G_star : float [Pa]

    Raises
    ------
    MaterialError
        Both bodies rigid.
    """
    c = sum(2.0 * (1.0 + m.nu) * (2.0 - m.nu) / m.E for m in (a, b) if not m.rigid)
    if c == 0.0:
        raise MaterialError(
            f"two rigid bodies ({a.name} on {b.name}) have no tangential compliance",
            value=(a.name, b.name),
            expected="at least one deformable body",
            hint="give the part or the fixel a real material, or stiffness_t",
        )
    return 1.0 / c


def softer(a: Material, b: Material) -> Material:
    """The body that yields first: the lower yield strength.

    A rigid body never yields.  A deformable body without a yield strength (brittle or
    elastomer) is ranked after any body with one; between two such bodies, or two rigid
    ones, the lower modulus is returned.

    Parameters
    ----------
    a, b : Material

    Returns
    -------
    Material
        ``a`` on ties.
    """

    def rank(m: Material) -> tuple[float, float, float]:
        y = m.yield_strength
        return (1.0 if m.rigid else 0.0, math.inf if y is None else y, m.E)

    return b if rank(b) < rank(a) else a
