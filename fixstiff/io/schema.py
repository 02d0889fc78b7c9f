"""JSON Schema (draft 2020-12) of the fixture-file format, for editors and ``fixstiff schema``.

The schema is the single list of keys: :mod:`fixstiff.fixture_file` refuses any key that
is not a property here (:func:`section_keys`).  It checks structure and types; the
parser checks the rest (units, signs, vector lengths per ``planar``, unit normals).
"""

from __future__ import annotations

import copy
from functools import cache
from typing import Any

from fixstiff.io.optimize_schema import OPTIMIZE
from fixstiff.io.optimize_schema import SECTIONS as _OPTIMIZE_SECTIONS
from fixstiff.vocabulary import (
    SHAPE_ALIASES,
    STABILITY_REQUIREMENTS,
    Curvature,
    Distribution,
    Model,
    Role,
    Scatter,
    ShapeType,
    TipType,
)

SCHEMA_ID = "urn:fixstiff:fixture-file"

_QUANTITY = {"$ref": "#/$defs/quantity"}
_POINT = {"$ref": "#/$defs/point"}
_RADIUS = {"$ref": "#/$defs/radius"}


def _q(description: str) -> dict:
    return {**_QUANTITY, "description": description}


def _point(description: str) -> dict:
    return {**_POINT, "description": description}


def _list(items: dict, n: int | None, description: str) -> dict:
    out: dict[str, Any] = {"type": "array", "items": items, "description": description}
    if n is not None:
        out.update(minItems=n, maxItems=n)
    return out


_DEFS: dict[str, Any] = {
    "quantity": {
        "description": "A number in SI units, or a string with a unit: '5 mm', '73 GPa', "
        "'2 kN', 'inf'.",
        "anyOf": [{"type": "number"}, {"type": "string", "minLength": 1}],
    },
    "radius": {
        "description": "Signed radius of curvature [m]: > 0 convex, < 0 concave, .inf or "
        "'inf' flat; never 0.",
        "anyOf": [{"type": "number", "not": {"const": 0}}, {"type": "string", "minLength": 1}],
    },
    "point": {
        "description": "[x, y, z] (planar: [x, y]) in metres, or unit strings.",
        "type": "array",
        "items": _QUANTITY,
        "minItems": 2,
        "maxItems": 3,
    },
    "direction": {
        "description": "A 3-D unit vector [dx, dy, dz].",
        "type": "array",
        "items": _QUANTITY,
        "minItems": 3,
        "maxItems": 3,
    },
    "material": {
        "description": "A library material name (see `fixstiff materials`), 'rigid', or a "
        "mapping {E, nu, yield}.",
        "anyOf": [
            {"type": "string", "minLength": 1},
            {
                "type": "object",
                "additionalProperties": False,
                "required": ["E", "nu"],
                "properties": {
                    "E": _q("Young's modulus [Pa]; inf for a rigid body."),
                    "nu": _q("Poisson's ratio, -1 < nu <= 0.5."),
                    "yield": _q("Tensile yield strength [Pa] (optional)."),
                    "yield_strength": _q("Same as yield."),
                    "name": {"type": "string", "description": "Name shown in reports."},
                    "source": {"type": "string", "description": "Where the values come from."},
                },
            },
        ],
    },
    "shape": {
        "description": "An analytic part shape, axis-aligned in the body frame.  3-D: "
        "sphere (radius), ellipsoid (semi_axes [a, b, c]), box (size "
        "[lx, ly, lz]), cylinder (radius, height; axis z).  Planar: disk "
        "(radius), ellipse (semi_axes [a, b]), arc_polygon (vertices, "
        "edge_radii).  All take an optional center.",
        "type": "object",
        "required": ["type"],
        "additionalProperties": False,
        "properties": {
            "type": {
                "type": "string",
                "description": "Shape type.",
                "enum": [*ShapeType.values(), *SHAPE_ALIASES],
            },
            "radius": _q("Radius [m] (sphere, cylinder, disk)."),
            "semi_axes": _list(_QUANTITY, None, "Semi-axes [m] (ellipsoid: 3, ellipse: 2)."),
            "size": _list(_QUANTITY, 3, "Edge lengths [lx, ly, lz] [m] (box)."),
            "height": _q("Height along z [m] (cylinder)."),
            "vertices": _list(
                _list(_QUANTITY, 2, "[x, y]"),
                None,
                "Polygon vertices [[x, y], ...] [m], counter-clockwise.",
            ),
            "edge_radii": _list(
                _RADIUS,
                None,
                "Signed radius of each edge (vertex i to "
                "i+1): .inf straight, > 0 bulging out, < 0 concave.",
            ),
            "center": _point("Centre of the shape in the body frame [m]."),
        },
    },
    "stiffness": {
        "description": "Contact stiffness: model linear: kappa [N/m] (number or '2 N/um'); "
        "model power: {c, p} with F = c delta^p.",
        "anyOf": [
            {"type": "number", "exclusiveMinimum": 0},
            {"type": "string", "minLength": 1},
            {
                "type": "object",
                "additionalProperties": False,
                "required": ["c", "p"],
                "properties": {"c": _q("Coefficient c [N/m^p], > 0."), "p": _q("Exponent p >= 1.")},
            },
        ],
    },
}

_TIP = {
    "description": "Fingertip geometry: {radius: r} for a sphere, {type: pad, radius: a} "
    "for a flat circular pad (a rigid flat punch: normal and tilting stiffness), "
    "{type: pad, size: [w, h], axis: [ax, ay, az]} for a flat rectangular pad (side w "
    "along axis), "
    "{type: cylinder, radius: R, length: L, axis: [ax, ay, az]} for a cylindrical rest "
    "or pin on a flat face or a parallel cylindrical face (a line contact; radius .inf: a "
    "V-block's flank on a shaft), or "
    "{radii: [r1, r2], directions: [[...], [...]]}.",
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "type": {
            "type": "string",
            "enum": list(TipType.values()),
            "description": "sphere (default: a curved tip, Hertz), pad (flat, circular "
            "or rectangular) or cylinder (a line contact).",
        },
        "radius": {
            **_RADIUS,
            "description": "Radius of a spherical tip [m] (.inf flat, negative a concave "
            "cup), of a flat pad (type: pad) or of a cylinder (type: cylinder).",
        },
        "length": {
            **_RADIUS,
            "description": "A cylinder's length in contact [m] (type: cylinder).",
        },
        "axis": {
            "$ref": "#/$defs/direction",
            "description": "A cylinder's axis (type: cylinder) or a rectangular pad's side "
            "w direction (type: pad with size) in the body frame (unit); it must lie in the "
            "face's tangent plane.",
        },
        "size": _list(
            _RADIUS,
            2,
            "A rectangular pad's sides [w, h] [m] (type: pad; w along axis).",
        ),
        "radii": _list(
            _RADIUS,
            2,
            "Signed principal radii of a non-spherical tip [m] "
            "(planar: [in-plane, across the slab]).",
        ),
        "directions": _list(
            {"$ref": "#/$defs/direction"},
            2,
            "Principal directions of radii (3-D only); default: the part's principal directions.",
        ),
    },
    "oneOf": [{"required": ["radius"]}, {"required": ["radii"]}, {"required": ["size"]}],
}

_POINT_SNAP = {
    "type": "object",
    "additionalProperties": False,
    "required": ["near"],
    "properties": {
        "near": _point("A point near the part [m]; the contact is the nearest surface point."),
        "face": {
            "type": "integer",
            "minimum": 0,
            "description": "Snap onto this face only: STEP face number (from 1, as "
            "`fixstiff locate` and FreeCAD's Face<n>), or mesh triangle index (from 0).",
        },
    },
}

_FIXEL = {
    "description": "One contact: a locator, clamp or fingertip.",
    "type": "object",
    "required": ["point", "tip"],
    "additionalProperties": False,
    "properties": {
        "name": {
            "type": "string",
            "minLength": 1,
            "description": "Unique name; default F1, F2, ... in order.",
        },
        "point": {
            "description": "Contact point on the part's surface, body frame [m]; or "
            "{near: [x, y, z], face: n}: the surface point nearest to near (on face n: a "
            "STEP face number from 1, a mesh triangle from 0), snapped when the file is read.",
            "anyOf": [_POINT, _POINT_SNAP],
        },
        "normal": _list(
            _QUANTITY,
            None,
            "Inward unit normal of the part ([nx, ny, nz]; "
            "planar [nx, ny]).  Needed without part.shape / part.mesh; "
            "otherwise overrides the located normal.",
        ),
        "part_radii": _list(
            _RADIUS,
            2,
            "3-D: signed principal radii of the part at the "
            "contact [m].  Needed without part.shape / part.mesh.",
        ),
        "part_directions": _list(
            {"$ref": "#/$defs/direction"},
            2,
            "3-D: principal directions of part_radii; needed when the two radii differ.",
        ),
        "part_radius": {
            **_RADIUS,
            "description": "Planar: the part's in-plane signed radius "
            "at the contact [m] (across the slab it is flat).",
        },
        "tip": _TIP,
        "material": {
            "$ref": "#/$defs/material",
            "description": "Fixel material; required with model hertz, default rigid otherwise.",
        },
        "stiffness": {"$ref": "#/$defs/stiffness"},
        "role": {
            "type": "string",
            "enum": list(Role.values()),
            "description": "locator (default: a fixed support) or clamp (presses the part "
            "onto the locators with its force).",
        },
        "force": _q("A clamp's force [N] (required for clamps, refused for locators)."),
        "support_stiffness": _q(
            "Structural stiffness of the locator or clamp body [N/m], in series with the "
            "contact (real locators 1e7-1e9 N/m)."
        ),
        "clamp_stiffness": _q(
            "A screw or toggle clamp's spring [N/m], in series with its contact and "
            "preloaded to force; without it a clamp is force-controlled (hydraulic, "
            "pneumatic).  Under model hertz a clamp's stiffness: means the same."
        ),
        "tolerance": _q(
            "A locator's position tolerance along its normal [m], |d| <= t (locating "
            "accuracy; default locating_tolerance).  Refused for clamps."
        ),
        "friction": _q(
            "Coefficient of friction mu >= 0 of the contact (default: the fixture's "
            "friction; absent: frictionless).  Adds Mindlin's tangential stiffness and "
            "the slip results (docs/equations.md, Friction)."
        ),
        "stiffness_t": _q(
            "Tangential stiffness [N/m] of a frictional contact; required for point "
            "contacts of the linear and power models (Hertz and pads: 8 G* a)."
        ),
    },
}

_PART = {
    "description": "The fixtured part (body B).",
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "material": {
            "$ref": "#/$defs/material",
            "description": "Part material; required with model hertz, default rigid otherwise.",
        },
        "shape": {"$ref": "#/$defs/shape"},
        "mesh": {
            "type": "string",
            "minLength": 1,
            "description": "Triangle mesh file (STL, OBJ, PLY, ...), relative to the "
            "fixture file's directory (3-D only).",
        },
        "step": {
            "type": "string",
            "minLength": 1,
            "description": "STEP part (.step, .stp; or IGES .iges, .igs) with exact "
            "normals and curvatures, relative to the fixture file's directory (3-D only); "
            "its header gives the unit.  Needs pip install 'fixstiff[cad]'.",
        },
        "scale": {
            **_QUANTITY,
            "description": "Mesh units to metres: 0.001 or '1 mm' for "
            "a file in millimetres (default 1).  With step: overrides the header's unit.",
        },
        "origin": _point("Body frame origin [m]: torques and rotations refer to it."),
        "mass": _q("Mass [kg]; with gravity adds gravity terms."),
        "center_of_mass": _point("Centre of mass [m]; default the origin."),
        "gravity": {
            **_POINT,
            "description": "Accepted here too; the canonical place is the "
            "top-level gravity.  Give it once.",
        },
        "points": _list(
            _POINT,
            None,
            "Points [m] over which the maximal deflection is "
            "taken; default: shape/mesh samples plus the contact points.",
        ),
    },
}

_LOAD = {
    "description": "A load case: a wrench on the part about its origin, or a force at a "
    "point (a cutting force at the tool tip) with an optional torque.",
    "type": "object",
    "oneOf": [{"required": ["wrench"]}, {"required": ["force"]}],
    "additionalProperties": False,
    "properties": {
        "name": {
            "type": "string",
            "minLength": 1,
            "description": "Unique name; default load1, load2, ...",
        },
        "wrench": _list(
            _QUANTITY,
            None,
            "[Fx, Fy, Fz, Tx, Ty, Tz] [N, N*m] about the origin; planar [Fx, Fy, Tz].",
        ),
        "force": _list(_QUANTITY, None, "[Fx, Fy, Fz] [N] (planar [Fx, Fy]), applied at 'at'."),
        "at": _point("Where the force acts, body frame [m] (default: the origin)."),
        "torque": {
            "description": "A torque [N*m] added to the force: [Tx, Ty, Tz] (planar: Tz).",
            "anyOf": [_QUANTITY, _list(_QUANTITY, 3, "[Tx, Ty, Tz] [N*m]")],
        },
    },
}

_STABILITY = list(STABILITY_REQUIREMENTS)
_MODELS = list(Model.values())

_FRACTION = {
    "type": "object",
    "additionalProperties": False,
    "required": ["fraction"],
    "properties": {"fraction": _q("Fraction of the base force, 0 < f < 1.")},
}

_REQUIREMENTS = {
    "description": "Design rules checked by `fixstiff check`.",
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "stability": {
            "type": "string",
            "enum": _STABILITY,
            "description": "Required stability class; 'stable' accepts either stable class.",
        },
        "min_scaled_eigenvalue": _q(
            "Smallest admissible eigenvalue of the scaled "
            "stiffness matrix (stability margin), >= 0."
        ),
        "max_deflection": {
            "description": "Largest admissible point deflection [m]: one limit for every "
            "load case, or a mapping load name -> limit.",
            "anyOf": [
                _QUANTITY,
                {"type": "object", "minProperties": 1, "additionalProperties": _QUANTITY},
            ],
        },
        "max_pressure_ratio": {
            "description": "Largest admissible p0 / (pressure at first yield of the softer "
            "body); true means 1.0.",
            "anyOf": [_QUANTITY, {"const": True}],
        },
        "hertz_valid": {
            "type": "boolean",
            "description": "Require every contact to be small against the radii and the part size.",
        },
        "stable_over_preload": _list(
            _QUANTITY, 2, "[f_min, f_max] [N]: no critical preload in this range."
        ),
        "model_independent": {
            "type": "array",
            "minItems": 1,
            "uniqueItems": True,
            "items": {"type": "string", "enum": _MODELS},
            "description": "Same stability verdict under all these models.",
        },
        "min_contact_force": {
            "description": "Margin against lift-off: every locator keeps at least this force "
            "under every load [N], or {fraction: f} of its force in the clamped (or preloaded) "
            "state.",
            "anyOf": [_QUANTITY, _FRACTION],
        },
        "max_clamping_displacement": _q(
            "Largest admissible point displacement of the part caused by clamping [m] (a "
            "locating error)."
        ),
        "no_lift_off": {
            "description": "Safety factor against lift-off: no contact lifts off below this "
            "multiple of every load (>= 1); true means 1.",
            "anyOf": [_QUANTITY, {"const": True}],
        },
        "min_slip_margin": _q(
            "Every frictional contact keeps a slip margin 1 - |f_t| / (mu f_n) of at least "
            "this (0 <= m < 1) under every load (docs/equations.md, Friction)."
        ),
        "no_slip": {
            "description": "Safety factor against slip: no frictional contact slips below "
            "this multiple of every load (>= 1); true means 1.",
            "anyOf": [_QUANTITY, {"const": True}],
        },
        "deterministic_location": {
            "type": "boolean",
            "description": "Require the locators to fix every DOF (locating Jacobian of "
            "full rank, Asada and By).",
        },
        "max_locating_error": _q(
            "Largest admissible worst-case point error of the part [m] from the locators' "
            "tolerances."
        ),
    },
}

_SPREAD_ONE = {
    "type": "object",
    "additionalProperties": False,
    "minProperties": 1,
    "maxProperties": 1,
    "properties": {
        str(d): _q(
            f"{d} scatter: " + ("standard deviation" if d == Distribution.NORMAL else "half-width")
        )
        for d in Distribution
    },
}
_SPREAD = {
    "description": "A scatter: a quantity (normal, its standard deviation) or "
    "{normal: sigma} / {uniform: half-width}.  Points take lengths; the rest is relative "
    "('5 %' or 0.05).",
    "anyOf": [_QUANTITY, _SPREAD_ONE],
}
_SCATTER = {
    "description": "Scatter of one fixel (or, under scatter:, of every fixel; force: of "
    "every clamp).",
    "type": "object",
    "additionalProperties": False,
    "properties": {
        str(Scatter.POINT): {
            **_SPREAD,
            "description": "Point scatter [m] along each tangent direction at the nominal contact.",
        },
        str(Scatter.TIP_RADIUS): {**_SPREAD, "description": "Relative tip radius scatter."},
        str(Scatter.MODULUS): {
            **_SPREAD,
            "description": "Relative scatter of the fixel material's Young's modulus.",
        },
        str(Scatter.FORCE): {
            **_SPREAD,
            "description": "Relative clamp force scatter (clamps only).",
        },
    },
}
_STUDY_FIXELS = {
    "description": "Per-fixel scatter by fixel name, over the scatter: defaults (0: none).",
    "type": "object",
    "additionalProperties": _SCATTER,
}
_STUDY = {
    "description": "A tolerance (Monte Carlo) study for `fixstiff study`.",
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "samples": {
            "type": "integer",
            "minimum": 1,
            "description": "Number of samples (default 1000).",
        },
        "seed": {"type": "integer", "minimum": 0, "description": "Random seed (default 0)."},
        "max_failure_probability": _q(
            "The study fails when the upper end of the 95 % interval of the probability "
            "of failing the requirements exceeds this."
        ),
        "lift_off_factors": {
            "type": "boolean",
            "description": "Search every sample's lift-off factor per load (slower; "
            "always with requirements.no_lift_off).",
        },
        "scatter": _SCATTER,
        "fixels": _STUDY_FIXELS,
        str(Scatter.PRELOAD): {
            **_SPREAD,
            "description": "Relative scatter of the total preload f_T.",
        },
        "loads": {
            "description": "Relative scatter of every load case's magnitude, or a mapping "
            "load name -> spread.",
            "anyOf": [_QUANTITY, _SPREAD_ONE, {"type": "object", "additionalProperties": _SPREAD}],
        },
    },
}

_PRELOAD = {
    "description": "Total preload f_T [N] (> 0), or measured contact forces in fixel order.",
    "anyOf": [
        _QUANTITY,
        {
            "type": "object",
            "additionalProperties": False,
            "required": ["forces"],
            "properties": {"forces": _list(_QUANTITY, None, "One force [N] > 0 per fixel.")},
        },
    ],
}

_FIXTURE = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": SCHEMA_ID,
    "title": "fixstiff fixture file",
    "description": "A fixture or grasp for `fixstiff analyze` and `fixstiff check`.  Numbers "
    "are SI; strings with units are accepted for quantities.",
    "type": "object",
    "required": ["part", "fixels"],
    "additionalProperties": False,
    "properties": {
        "name": {"type": "string", "description": "Fixture name; default the file's stem."},
        "planar": {
            "type": "boolean",
            "description": "true: planar slab analysis with DOF "
            "(x, y, theta); points, normals and gravity are 2-D.",
        },
        "model": {
            "type": "string",
            "enum": _MODELS,
            "description": "Contact model (default hertz).",
        },
        "curvature": {
            "type": "string",
            "enum": list(Curvature.values()),
            "description": "exact (default): the paper's deformed curvature; "
            "undeformed: Howard and Kumar's approximation.",
        },
        "preload": _PRELOAD,
        "gravity": {
            **_POINT,
            "description": "Gravity vector [m/s^2], e.g. [0, 0, -9.81] "
            "(planar [gx, gy]); needs part.mass.  Canonical place.",
        },
        "k_c": _q("Characteristic contact stiffness [N/m] for scaling (default mean f')."),
        "l_c": _q("Characteristic length [m] for scaling (default from the part)."),
        "locating_tolerance": _q(
            "Default position tolerance [m] of every locator without its own tolerance."
        ),
        "friction": _q(
            "Default coefficient of friction of every fixel without its own friction "
            "(absent: frictionless)."
        ),
        "part": _PART,
        "fixels": {
            "type": "array",
            "minItems": 1,
            "items": _FIXEL,
            "description": "The contacts, in order.",
        },
        "loads": {"type": "array", "items": _LOAD, "description": "Load cases."},
        "requirements": _REQUIREMENTS,
        "study": _STUDY,
        "optimize": OPTIMIZE,
    },
    "$defs": _DEFS,
}

#: Section name -> the schema object whose properties are that section's keys.
_SECTIONS = {
    "fixture": _FIXTURE,
    "part": _PART,
    "fixel": _FIXEL,
    "tip": _TIP,
    "load": _LOAD,
    "requirements": _REQUIREMENTS,
    "preload": _PRELOAD["anyOf"][1],
    "point_snap": _POINT_SNAP,
    "power_stiffness": _DEFS["stiffness"]["anyOf"][2],
    "min_contact_force": _FRACTION,
    "study": _STUDY,
    "scatter": _SCATTER,
    "spread": _SPREAD_ONE,
    **_OPTIMIZE_SECTIONS,
}


def fixture_schema() -> dict:
    """The JSON Schema (draft 2020-12) of a fixture file.

    Returns
    -------
    dict
        A fresh copy; ``json.dumps`` it for editors.
    """
    return copy.deepcopy(_FIXTURE)


@cache
def section_keys(section: str) -> frozenset[str]:
    """The keys allowed in one section of a fixture file.

    Parameters
    ----------
    section : str
        ``fixture`` (top level), ``part``, ``fixel``, ``tip``, ``load``,
        ``requirements``, ``preload`` (the ``{forces}`` form), ``power_stiffness`` or
        ``point_snap`` (a fixel's ``point: {near, face}``).

    Returns
    -------
    frozenset of str
    """
    return frozenset(_SECTIONS[section]["properties"])
