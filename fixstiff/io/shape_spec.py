"""Analytic part shapes from their fixture-file description: the unit strings and the
vocabulary of ``part.shape`` are read here; :mod:`fixstiff.geometry.shapes` takes SI
numbers only."""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from typing import Any

import numpy as np

from fixstiff.errors import FixstiffError, FixtureFileError
from fixstiff.geometry.shapes import (
    ArcPolygon,
    Box,
    Cylinder,
    Disk,
    Ellipse,
    Ellipsoid,
    Shape,
    Sphere,
)
from fixstiff.units import parse_quantity, parse_vector
from fixstiff.vocabulary import SHAPE_ALIASES, ShapeType

_TYPES: dict[ShapeType, tuple[type[Shape], tuple[str, ...], tuple[str, ...]]] = {
    ShapeType.SPHERE: (Sphere, ("radius",), ("center",)),
    ShapeType.ELLIPSOID: (Ellipsoid, ("semi_axes",), ("center",)),
    ShapeType.BOX: (Box, ("size",), ("center",)),
    ShapeType.CYLINDER: (Cylinder, ("radius", "height"), ("center",)),
    ShapeType.DISK: (Disk, ("radius",), ("center",)),
    ShapeType.ELLIPSE: (Ellipse, ("semi_axes",), ("center",)),
    ShapeType.ARC_POLYGON: (ArcPolygon, ("vertices",), ("edge_radii", "center")),
}


def shape_from_spec(spec: Mapping[str, Any], *, planar: bool, field: str = "part.shape") -> Shape:
    """Build a shape from its fixture-file description.

    Parameters
    ----------
    spec : mapping
        ``{type: ellipsoid, semi_axes: [40 mm, 30 mm, 20 mm], center: [...]}``; values
        may be unit strings.  Types and keys: ``sphere`` (radius), ``ellipsoid``
        (semi_axes), ``box`` (size), ``cylinder`` (radius, height), and planar ``disk``
        (radius), ``ellipse`` (semi_axes), ``arc_polygon`` (vertices, edge_radii); all
        take an optional ``center``.
    planar : bool
        Whether the fixture is planar; a shape of the other kind is refused.
    field : str
        Path of the spec, for error messages.

    Returns
    -------
    Shape

    Raises
    ------
    FixtureFileError
        Not a mapping, unknown type or key (with did-you-mean), missing key, or a planar
        shape in a 3-D fixture (or vice versa).
    GeometryError, UnitError
        Impossible or unreadable dimensions (field paths below ``field``).
    """
    if not isinstance(spec, Mapping):
        raise FixtureFileError(
            "a shape must be a mapping",
            field=field,
            value=spec,
            expected="{type: ellipsoid, semi_axes: [...]}",
        )
    if "type" not in spec:
        raise FixtureFileError(
            "a shape needs a 'type'",
            field=field,
            value=dict(spec),
            expected=f"type: one of {', '.join(_TYPES)}",
        )
    cls, required, optional = _shape_type(spec["type"], field)
    _check_keys(spec, required, optional, field, cls.type_name)
    if cls.planar != planar:
        kind = "planar" if cls.planar else "3-D"
        other = "a planar" if planar else "a 3-D"
        fits = [n for n, (c, _, _) in _TYPES.items() if c.planar == planar]
        raise FixtureFileError(
            f"a {cls.type_name} is a {kind} shape, but this is {other} fixture",
            field=f"{field}.type",
            value=spec["type"],
            expected=f"one of {', '.join(fits)}",
        )
    try:
        kwargs = {k: _read(k, spec[k], cls, planar) for k in (*required, *optional) if k in spec}
        return cls(**kwargs)
    except FixstiffError as err:
        if err.field is not None:
            err.field = f"{field}.{err.field}"  # locate the error in the file
        raise


def _shape_type(value: Any, field: str) -> tuple[type[Shape], tuple[str, ...], tuple[str, ...]]:
    key = str(value).strip().lower().replace("-", "_").replace(" ", "_")
    key = SHAPE_ALIASES.get(key, key)
    if key in _TYPES:
        return _TYPES[ShapeType(key)]
    close = difflib.get_close_matches(key, list(_TYPES), n=1)
    raise FixtureFileError(
        f"unknown shape type {value!r}",
        field=f"{field}.type",
        value=value,
        expected=f"one of {', '.join(_TYPES)}",
        hint=f"did you mean {close[0]!r}?" if close else None,
    )


def _check_keys(
    spec: Mapping[str, Any],
    required: tuple[str, ...],
    optional: tuple[str, ...],
    field: str,
    type_name: str,
) -> None:
    allowed = ("type", *required, *optional)
    for key in spec:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1)
            raise FixtureFileError(
                f"unknown key {key!r} for a {type_name}",
                field=f"{field}.{key}",
                value=key,
                expected=f"one of {', '.join(allowed)}",
                hint=f"did you mean {close[0]!r}?" if close else None,
            )
    for key in required:
        if key not in spec:
            raise FixtureFileError(
                f"a {type_name} needs {key!r}",
                field=field,
                value=dict(spec),
                expected=f"keys {', '.join(required)}",
            )


#: Vector keys and their lengths (None: one per polygon vertex).
_VECTORS: dict[str, dict[type[Shape], int]] = {
    "semi_axes": {Ellipsoid: 3, Ellipse: 2},
    "size": {Box: 3},
}


def _read(key: str, value: Any, cls: type[Shape], planar: bool) -> Any:
    """One spec value in SI: lengths, vectors of lengths, points, polygon vertices."""
    if key in ("radius", "height"):  # sizes: also the lower bound of PLAUSIBLE
        return parse_quantity(value, "length", field=key, size=True)
    if key in _VECTORS:
        return parse_vector(value, _VECTORS[key][cls], "length", field=key, size=True)
    if key == "center":
        n = 2 if planar and np.ndim(value) == 1 and len(value) == 2 else 3
        return parse_vector(value, n, "length", field=key)
    if key == "vertices":
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
            return value  # the shape names what a polygon needs
        return [parse_vector(v, 2, "length", field=f"vertices[{i}]") for i, v in enumerate(value)]
    if key == "edge_radii":
        if isinstance(value, (list, tuple)):
            return parse_vector(value, len(value), "length", field=key, allow_inf=True, size=True)
        return parse_quantity(value, "length", field=key, allow_inf=True, size=True)
    raise AssertionError(f"unhandled shape key {key!r}")  # _check_keys admits only these
