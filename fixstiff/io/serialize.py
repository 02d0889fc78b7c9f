"""One JSON serializer for every result: ``analyze --json``, ``sweep --json`` and
``check --format json``.

These objects are contracts that users' scripts rely on: keys are only ever added.  All
values are SI (m, N, Pa, rad); a non-finite number is ``null`` (documented: null means
infinite or not computed, e.g. the radius of a flat face); booleans stay booleans.
Only numpy is imported, so that ``--help`` stays fast.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def dumps(obj: Any) -> str:
    """The JSON text of a serialised object (indented, strict: no NaN), newline-terminated."""
    return json.dumps(obj, indent=2, allow_nan=False) + "\n"


def jsonable(value: Any) -> Any:
    """Any nesting of dicts, sequences, arrays, numbers and strings, JSON-safe."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return json_array(value)
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):  # counts, seeds, indices stay integers
        return int(value)
    if isinstance(value, (float, np.floating)):
        return json_number(value)
    return value


def json_number(x: Any) -> Any:
    """JSON-safe number: inf -> None (documented: null means infinite, e.g. a flat face)."""
    if x is None:
        return None
    x = float(x)
    return None if not math.isfinite(x) else x


def json_array(a: Any) -> Any:
    """JSON-safe nested lists of an array (non-finite -> None; booleans stay booleans)."""
    if a is None:
        return None
    a = np.asarray(a)
    if a.dtype == bool:
        return a.tolist()
    a = a.astype(float)
    if a.ndim == 0:
        return json_number(a)
    return [json_array(x) for x in a]


def contact_to_dict(c) -> dict[str, Any]:
    """One entry of ``contacts`` in the JSON report."""
    return {
        "name": c.name,
        "point": json_array(c.point),
        "normal": json_array(c.normal),
        "part_radii": json_array(c.part_radii),
        "tip_radii": json_array(c.tip_radii),
        "force": json_number(c.force),
        "gamma": json_number(c.gamma),
        "overlap": json_number(c.overlap),
        "stiffness": json_number(c.stiffness),
        "semi_axes": json_array(c.semi_axes),
        "axis_directions": json_array(c.axis_directions),
        "max_pressure": json_number(c.max_pressure),
        "yield_pressure": json_number(c.yield_pressure),
        "pressure_ratio": json_number(c.pressure_ratio),
        "chi": json_number(c.chi),
        "geometry_source": c.source,
        "role": c.role,
        "tip_type": c.tip_type,
        "tilt_stiffness": json_number(c.tilt_stiffness),
        "tilt_stiffnesses": json_array(c.tilt_stiffnesses),
        "tilt_axes": json_array(c.tilt_axes),
        "tangential_stiffness": json_number(c.tangential_stiffness),
        "fit": {
            k: (json_array(v) if isinstance(v, (int, float, np.ndarray, np.number)) else v)
            for k, v in c.fit.items()
        },
    }


def deflection_to_dict(d) -> dict[str, Any]:
    return {
        "name": d.name,
        "wrench": json_array(d.wrench),
        "twist": json_array(d.twist),
        "max_point_deflection": json_number(d.max_point_deflection),
        "max_point": json_array(d.max_point),
        "contact_forces": json_array(d.contact_forces),
        "contact_forces_linear": json_array(d.contact_forces_linear),
        "lifted_off": list(d.lifted_off),
        "lift_off_factor": json_number(d.lift_off_factor),
        "first_lift_off": d.first_lift_off,
        "pad_tilt_margin": json_array(d.pad_tilt_margin),
        "holds": d.holds,
        "nonlinear": {
            "twist": json_array(d.nonlinear_twist),
            "max_point_deflection": json_number(d.nonlinear_max_point_deflection),
            "max_point": json_array(d.nonlinear_max_point),
            "escaped": d.escaped,
        },
    }


def friction_to_dict(f) -> dict[str, Any]:
    """The frictional keys of one load (docs/equations.md "Friction"): all null when the
    load has no frictional response (a frictionless fixture, or K + K_t not positive
    definite)."""
    if f is None:
        return {"slip_margin": None, "slip_factor": None, "first_slip": None, "friction": None}
    return {
        "slip_margin": json_array(f.slip_margin),
        "slip_factor": json_number(f.slip_factor),
        "first_slip": f.first_slip,
        "friction": {
            "twist": json_array(f.twist),
            "max_point_deflection": json_number(f.max_point_deflection),
            "max_point": json_array(f.max_point),
            "tangential_forces": json_array(f.tangential_forces),
            "normal_forces": json_array(f.normal_forces),
            "after_slip": None
            if f.after_slip is None
            else {
                "holds": f.after_slip.holds,
                "reached": json_number(f.after_slip.reached),
                "slipped": list(f.slipped),
                "twist": json_array(f.after_slip.twist),
                "max_point_deflection": json_number(f.after_slip.max_point_deflection),
                "asymmetry": json_number(f.after_slip.asymmetry),
            },
        },
    }


def clamping_to_dict(c) -> dict[str, Any] | None:
    """The clamped state (None for a fixture without clamps)."""
    if c is None:
        return None
    return {
        "twist": json_array(c.twist),
        "max_point_displacement": json_number(c.max_point_displacement),
        "max_point": json_array(c.max_point),
        "lifted_off": list(c.lifted_off),
        "iterations": c.iterations,
        "residual": json_number(c.residual),
    }


def locating_to_dict(loc) -> dict[str, Any] | None:
    """Locating accuracy of the locators (docs/equations.md, "Locating accuracy"); the
    errors are null when the location is not deterministic or a tolerance is missing."""
    if loc is None:
        return None
    return {
        "deterministic": bool(loc.deterministic),
        "rank": loc.rank,
        "dof": int(loc.jacobian.shape[1]),
        "unconstrained": list(loc.unconstrained),
        "locators": list(loc.names),
        "tolerances": {n: json_number(t) for n, t in zip(loc.names, loc.tolerances)},
        "singular_values": json_array(loc.singular_values),
        "worst_twist": json_array(loc.worst_twist),
        "worst_point_error": json_number(loc.worst_point_error),
        "worst_point": json_array(loc.worst_point),
        "worst_exact": None if loc.worst_point_error is None else bool(loc.worst_exact),
        "rms_distribution": loc.distribution,
        "rms_point_error": json_number(loc.rms_point_error),
        "rms_point": json_array(loc.rms_point),
    }


def analysis_to_dict(an) -> dict[str, Any]:
    """The ``--json`` object of ``fixstiff analyze`` (a contract for users' scripts; SI units)."""
    st, sc, m = an.stability, an.scaling, an.margins
    worst = an.worst_load
    return {
        "name": an.fixture.name,
        "model": an.fixture.model,
        "planar": an.fixture.planar,
        "curvature": an.fixture.curvature,
        "dof": list(an.dof),
        "units": {
            "length": "m",
            "force": "N",
            "pressure": "Pa",
            "angle": "rad",
            "K": "N/m (translation), N (mixed), N*m/rad (rotation)",
        },
        "K": json_array(an.K),
        "K1": json_array(an.K1),
        "K2": json_array(an.K2),
        "K_gravity": json_array(an.K_gravity),
        "K_friction": json_array(an.K_friction),
        "preload": {
            "total": json_number(an.preload.total),
            "forces": json_array(an.preload.forces),
            "gamma": json_array(an.preload.gamma),
            "source": an.preload.source,
            "residual": json_number(an.preload.residual),
        },
        "contacts": [contact_to_dict(c) for c in an.contacts],
        "clamping": clamping_to_dict(an.clamping),
        "locating": locating_to_dict(an.locating),
        "scaled": {
            "k_c": json_number(sc.k_c),
            "l_c": json_number(sc.l_c),
            "delta_c": json_number(sc.delta_c),
            "eigenvalues": json_array(st.eigenvalues),
            "eigenvalues_K1": json_array(st.eigenvalues_K1),
            "K": json_array(an.K_scaled),
            "K1": json_array(an.K1_scaled),
            "K2": json_array(an.K2_scaled),
        },
        "stability": {
            "class": st.cls,
            "reason": st.reason,
            "stable": st.stable,
            "curvature_destabilised": st.curvature_destabilised,
            "near_marginal": st.near_marginal,
            "softest_mode": an.softest_mode,
            "zero_tolerance": json_number(st.zero_tol),
        },
        "margins": {
            "condition_15_lhs": json_number(m.first_order_lhs),
            "condition_15_rhs": json_number(m.first_order_rhs),
            "condition_15_ratio": json_number(m.condition_15),
            "condition_19_lhs": json_number(m.second_order_lhs),
            "condition_19_rhs": json_number(m.second_order_rhs),
            "condition_19_ratio": json_number(m.condition_19),
            "prop_7_2_lambda_min": json_number(m.null_curvature),
            "prop_7_2_threshold": json_number((sc.delta_c / sc.l_c) ** 2),
        },
        "loads": [
            {**d, **friction_to_dict(an.friction[j] if an.friction else None)}
            for j, d in enumerate(
                [deflection_to_dict(d) for d in an.loads]
                or [
                    # not computed (K not positive definite): every load case, with null values
                    {
                        "name": ld.name,
                        "wrench": json_array(ld.wrench),
                        "twist": None,
                        "max_point_deflection": None,
                        "max_point": None,
                        "contact_forces": None,
                        "contact_forces_linear": None,
                        "lifted_off": [],
                        "lift_off_factor": None,
                        "first_lift_off": None,
                        "pad_tilt_margin": None,
                        "holds": None,
                        "nonlinear": None,
                    }
                    for ld in an.fixture.loads
                ]
            )
        ],
        "worst_load": None if worst is None else worst.name,
        "max_point_deflection": None if worst is None else json_number(worst.max_point_deflection),
        "overhanging": list(an.overhanging),
        "warnings": list(an.warnings),
    }


# --------------------------------------------------------------------------- sweep
#: ``units`` of the sweep's JSON (and of the NDJSON header).
SWEEP_UNITS = {
    "preloads": "N",
    "deflections": "m",
    "linear_stiffness": "N/m",
    "eigenvalues": "dimensionless (S^T K S, Section V-A)",
}


def level_arrays_to_dict(r) -> dict[str, Any]:
    """The per-level arrays of one SweepResult: preloads, eigenvalues, classes,
    deflections and held (what :mod:`fixstiff.io.sweep_stream` writes chunk by chunk)."""
    return {
        "preloads": json_array(r.preloads),
        "eigenvalues": json_array(r.eigenvalues),
        "classes": list(r.classes),
        "deflections": {k: json_array(v) for k, v in r.deflections.items()},
        "held": {k: json_array(v) for k, v in r.held.items()},
    }


def summary_to_dict(r) -> dict[str, Any]:
    """The keys of one model's sweep that are not one value per level (a SweepResult or
    a :class:`fixstiff.sweep.ModelSummary`)."""
    return {
        "model": r.model,
        "critical_preloads": [float(c.preload) for c in r.critical],
        "critical": [
            {
                "preload": c.preload,
                "before": c.before,
                "after": c.after,
                "mode": c.mode,
                "description": c.description,
            }
            for c in r.critical
        ],
        "dof": list(r.dof),
        "linear_stiffness": None if r.linear_stiffness is None else json_array(r.linear_stiffness),
        "linear_from": r.linear_from,
        "nominal_preload": None if r.nominal_preload is None else json_number(r.nominal_preload),
        "lift_off_onset": {k: json_number(v) for k, v in r.lift_off_onset.items()},
    }


def result_to_dict(r, levels: dict[str, Any] | None = None) -> dict[str, Any]:
    """JSON of one SweepResult (SI: N, m; eigenvalues dimensionless; NaN -> null).

    ``levels`` replaces :func:`level_arrays_to_dict` (the streaming writer passes
    placeholders for its spooled arrays, and ``r`` may then be a ModelSummary)."""
    lv = level_arrays_to_dict(r) if levels is None else levels
    s = summary_to_dict(r)
    return {
        "model": s["model"],
        "preloads": lv["preloads"],
        "eigenvalues": lv["eigenvalues"],
        "classes": lv["classes"],
        "critical_preloads": s["critical_preloads"],
        "critical": s["critical"],
        "deflections": lv["deflections"],
        "dof": s["dof"],
        "linear_stiffness": s["linear_stiffness"],
        "linear_from": s["linear_from"],
        "nominal_preload": s["nominal_preload"],
        "held": lv["held"],
        "lift_off_onset": s["lift_off_onset"],
    }


def comparison_summary_to_dict(c: dict) -> dict[str, Any]:
    """The whole-range keys of one model pair: models, intervals, deflection exponents."""
    return {
        "models": list(c["models"]),
        "intervals": c["intervals"],
        "deflection_exponents": {
            m: {k: json_number(v) for k, v in d.items()}
            for m, d in c["deflection_exponents"].items()
        },
    }


def comparison_to_dict(c: dict, levels: dict[str, Any] | None = None) -> dict[str, Any]:
    """One entry of ``comparison``; ``levels`` as in :func:`result_to_dict` (keys
    ``disagree`` and ``deflection_ratio``)."""
    lv = levels or {
        "disagree": json_array(c["disagree"]),
        "deflection_ratio": {k: json_array(v) for k, v in c["deflection_ratio"].items()},
    }
    s = comparison_summary_to_dict(c)
    return {
        "models": s["models"],
        "intervals": s["intervals"],
        "disagree": lv["disagree"],
        "deflection_ratio": lv["deflection_ratio"],
        "deflection_exponents": s["deflection_exponents"],
    }


def sweep_to_dict(
    results: dict, comparison: list, path: str, levels: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The ``--json`` object: the first model's keys at the top level (``model`` names
    it), and with several models ``models: {name: {...}}`` and ``comparison``.

    ``levels``: per-level arrays given apart, ``{"models": {name: {...}}, "comparison":
    [{...}, ...]}`` (see :func:`result_to_dict`); default each result's own."""
    lm = (levels or {}).get("models", {})
    lc = (levels or {}).get("comparison", [None] * len(comparison))
    name, first = next(iter(results.items()))
    out = {"file": path, **result_to_dict(first, lm.get(name)), "units": dict(SWEEP_UNITS)}
    if len(results) > 1:
        out["models"] = {m: result_to_dict(r, lm.get(m)) for m, r in results.items()}
        out["comparison"] = [comparison_to_dict(c, v) for c, v in zip(comparison, lc)]
    return out


def clamp_sweep_to_dict(r) -> dict[str, Any]:
    """The ``sweep --clamp-scale --json`` object (SI; NaN -> null)."""
    return {
        "scales": json_array(r.scales),
        "clamp_force": json_array(r.clamp_force),
        "classes": list(r.classes),
        "eigenvalues": json_array(r.eigenvalues),
        "eigenvalues_K1": json_array(r.eigenvalues_K1),
        "softest_stiffness": json_array(r.softest_stiffness),
        "clamping_displacement": json_array(r.clamping_displacement),
        "max_pressure_ratio": json_array(r.max_pressure_ratio),
        "deflections": {k: json_array(v) for k, v in r.deflections.items()},
        "held": {k: json_array(v) for k, v in r.held.items()},
        "min_clamp_scale": {k: json_number(v) for k, v in r.min_scale.items()},
        "no_slip": {k: json_array(v) for k, v in r.no_slip.items()},
        "min_clamp_scale_slip": {k: json_number(v) for k, v in r.min_slip_scale.items()},
        "yield_onset_scale": json_number(r.yield_onset),
        "critical": [
            {
                "clamp_force": c.preload,
                "scale": c.preload / float(r.clamp_force[0] / r.scales[0]),
                "before": c.before,
                "after": c.after,
                "mode": c.mode,
                "description": c.description,
            }
            for c in r.critical
        ],
        "dof": list(r.dof),
        "units": {
            "clamp_force": "N",
            "softest_stiffness": "N/m",
            "clamping_displacement": "m",
            "deflections": "m",
            "eigenvalues": "dimensionless (S^T K S, Section V-A)",
        },
    }


# --------------------------------------------------------------------------- check
def rule_result_to_dict(r) -> dict[str, Any]:
    """One requirement's outcome (SI values; null: not measured, or infinite)."""
    return {
        "rule": r.rule,
        "passed": r.passed,
        "measured": jsonable(r.measured),
        "limit": jsonable(r.limit),
        "unit": r.unit,
        "message": r.message,
        "line": r.line,
        "source": "flag" if r.from_flag else "file",
    }


def file_report_to_dict(f) -> dict[str, Any]:
    """All requirements of one fixture file."""
    return {
        "file": f.path,
        "status": f.status,
        "results": [rule_result_to_dict(r) for r in f.results],
        "error": f.error,
        "error_line": f.error_line if f.error is not None else None,
        "warnings": list(f.warnings),
    }


def check_report_to_dict(report) -> dict[str, Any]:
    """The ``check --format json`` object."""
    return {
        "files": [file_report_to_dict(f) for f in report.files],
        "summary": report.counts(),
        "exit_code": report.exit_code,
    }
