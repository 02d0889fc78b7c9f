"""Unit sanity of a part read from a file: is its size or its density plausible?

A mesh or CAD file in inches read as millimetres (or the reverse) still analyses -- with
every length, radius and lever arm wrong by the same factor.  These checks turn such a
slip into a warning: a part whose bounding box is larger than a machine tool or smaller
than a grain of rice, or whose stated mass in its volume gives a density no solid has.
"""

from __future__ import annotations

from fixstiff.units import UNITS, format_length

#: Bounding-box diagonals [m] outside this range draw a warning (fixture parts are
#: between a few millimetres and a few metres).
PLAUSIBLE_DIAGONAL = (5e-3, 5.0)
#: Densities [kg/m^3] of solid parts: foams and woods (100) to tungsten and gold (19300).
#: A unit slip changes the volume by 25.4^3 (inch vs mm) or 1e9 (m vs mm): far outside.
PLAUSIBLE_DENSITY = (100.0, 25000.0)
#: Units suggested when a density or size is implausible.
_CANDIDATES = ("mm", "cm", "m", "in", "ft")


def unit_warnings(
    diagonal: float | None,
    volume: float | None,
    mass: float | None,
    *,
    unit: str | None,
    key: str,
) -> list[str]:
    """Warnings about the size and density of a part read with a length unit.

    Parameters
    ----------
    diagonal : float [m] or None
        Bounding-box diagonal of the part after scaling (None: not checked).
    volume : float [m^3] or None
        Enclosed volume (None for an open surface).
    mass : float [kg] or None
        The stated ``part.mass``.
    unit : str or None
        Length unit the file was read in (``mm``, ``in``, ...), None when unknown.
    key : str
        The fixture key that sets the unit (``part.scale``), named in the hints.

    Returns
    -------
    list of str
    """
    out = []
    low, high = PLAUSIBLE_DIAGONAL
    read = f"read in {unit}" if unit else "as read"
    if diagonal is not None and not low <= diagonal <= high:
        kind = "large" if diagonal > high else "small"
        fits = _units_within(diagonal, unit, lambda d: low <= d <= high, power=1)
        out.append(
            f"the part's bounding-box diagonal is {format_length(diagonal, unit)} ({read}): "
            f"implausibly {kind} for a fixtured part"
            + (f"; if the file is in {' or '.join(fits)}, set {key}: 1 {fits[0]}" if fits else "")
        )
    if mass is not None and volume is not None and volume > 0:
        rho = mass / volume
        lo_rho, hi_rho = PLAUSIBLE_DENSITY
        if not lo_rho <= rho <= hi_rho:
            fits = _units_within(volume, unit, lambda v: lo_rho <= mass / v <= hi_rho, power=3)
            out.append(
                f"part.mass {mass:.4g} kg in the part's volume {volume:.4g} m^3 ({read}) "
                f"is a density of {rho:.3g} kg/m^3, where solids have "
                f"{lo_rho:g} to {hi_rho:g}: check the file's unit or part.mass"
                + (
                    f"; with the file in {' or '.join(fits)} ({key}: 1 {fits[0]}) it is plausible"
                    if fits
                    else ""
                )
            )
    return out


def _units_within(value: float, unit: str | None, ok, *, power: int) -> list[str]:
    """Candidate units other than ``unit`` with which ``value`` (a length, or a volume with
    ``power=3``) would satisfy ``ok``."""
    if unit not in UNITS["length"]:
        return []
    here = UNITS["length"][unit]
    return [
        u for u in _CANDIDATES if u != unit and ok(value * (UNITS["length"][u] / here) ** power)
    ]
