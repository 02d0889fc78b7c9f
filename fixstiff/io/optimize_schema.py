"""JSON Schema of the ``optimize:`` section (``fixstiff optimize``), for :mod:`fixstiff.io.schema`.

Kept apart from the rest of the schema so the optimiser's keys live beside their reader
(:mod:`fixstiff.io.optimize_spec`); :mod:`fixstiff.io.schema` mounts them at
``properties.optimize`` and registers the sections, so the parser's unknown-key check
and ``fixstiff schema`` see them like every other section.
"""

from __future__ import annotations

from typing import Any

from fixstiff.vocabulary import Objective

# the same $refs as the rest of the schema (its $defs are shared)
_QUANTITY = {"$ref": "#/$defs/quantity"}
_POINT = {"$ref": "#/$defs/point"}

BOX: dict[str, Any] = {
    "description": "The part's surface inside an axis-aligned box of the body frame: a "
    "trial point in the box is moved onto the nearest surface point, and a layout whose "
    "point then leaves the box is infeasible.",
    "type": "object",
    "additionalProperties": False,
    "required": ["min", "max"],
    "properties": {
        "min": {**_POINT, "description": "Lowest corner [x, y(, z)] [m]."},
        "max": {**_POINT, "description": "Highest corner [x, y(, z)] [m]."},
    },
}

FACE: dict[str, Any] = {
    "description": "The face the fixel stands on: the surface connected to its point "
    "whose inward normal is within angle of the normal there.",
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "angle": {
            **_QUANTITY,
            "description": "Largest angle between the face's normal and the fixel's "
            "(default 1 deg: a flat face; larger for a curved one), 0 < angle < 90 deg.",
        },
    },
}

REGION: dict[str, Any] = {
    "description": "Where the fixel may move: exactly one of points, box and face.",
    "type": "object",
    "additionalProperties": False,
    "minProperties": 1,
    "maxProperties": 1,
    "properties": {
        "points": {
            "type": "array",
            "minItems": 1,
            "items": _POINT,
            "description": "Candidate points [m]; each is snapped onto the part.",
        },
        "box": BOX,
        "face": FACE,
    },
}

OPTIMIZE: dict[str, Any] = {
    "description": "Layout optimisation by `fixstiff optimize`: which fixels move where, "
    "and what to improve, subject to the requirements.",
    "type": "object",
    "additionalProperties": False,
    "required": ["fixels"],
    "properties": {
        "objective": {
            "type": "string",
            "enum": list(Objective.values()),
            "description": "min_scaled_eigenvalue (default: raise the smallest eigenvalue "
            "of the scaled K), max_deflection (lower the worst point deflection over the "
            "loads) or max_locating_error (lower the worst-case locating error).",
        },
        "fixels": {
            "type": "object",
            "minProperties": 1,
            "additionalProperties": REGION,
            "description": "Fixel name -> its region; fixels not named stay where they are.",
        },
        "seed": {"type": "integer", "minimum": 0, "description": "Random seed (default 0)."},
        "maxiter": {
            "type": "integer",
            "minimum": 1,
            "description": "Most generations of differential evolution (default 40).",
        },
        "popsize": {
            "type": "integer",
            "minimum": 2,
            "description": "Population per variable (default 10).",
        },
        "tol": {
            **_QUANTITY,
            "description": "Relative spread of the population's objective at which the "
            "search stops (scipy's tol, default 0.01).",
        },
    },
}

#: Section name -> the schema object whose properties are that section's keys.
SECTIONS = {"optimize": OPTIMIZE, "region": REGION, "region_box": BOX, "region_face": FACE}
