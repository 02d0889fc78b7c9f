"""The ``optimize:`` section of a fixture file: which fixels move where, and what to improve.

Read beside :func:`fixstiff.io.fixture_file.parse_fixture` (which accepts the section and
leaves it alone), with the same composer, source map and small readers, so its errors are
located like every other field's: ``part.yaml:31:7: optimize.fixels.L9: no fixel named
'L9'``.  The regions are built here on the part's surface
(:mod:`fixstiff.geometry.regions`); docs/fixture-format.md documents the keys.
"""

from __future__ import annotations

import difflib
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fixstiff.errors import FixstiffError, FixtureFileError, GeometryError
from fixstiff.geometry import regions as rg
from fixstiff.io.fixture_file import FixtureDocument, _compose, _Reader
from fixstiff.tolerances import DEFAULT
from fixstiff.units import format_length, parse_quantity
from fixstiff.vocabulary import Objective, RegionType

log = logging.getLogger(__name__)

#: Defaults of the search (scipy's differential evolution): generations, population per
#: variable, relative spread of the population's objective at which it stops.
DEFAULT_MAXITER = 40
DEFAULT_POPSIZE = 10
DEFAULT_TOL = 0.01
DEFAULT_SEED = 0
#: A face region's default angle: a flat face (a mesh's facets of one plane).
DEFAULT_FACE_ANGLE = "1 deg"
#: Grid points per axis that test whether a box meets the part's surface.
BOX_PROBES = 5
#: Fields of a fixel that fix its geometry by hand: a moved fixel must take the part's.
_GEOMETRY_KEYS = ("normal", "part_radii", "part_radius", "part_directions")


@dataclass(frozen=True)
class OptimizeSpec:
    """A parsed ``optimize:`` section.

    Attributes
    ----------
    objective : str
        A :class:`fixstiff.vocabulary.Objective`.
    regions : tuple of Region
        One per movable fixel, in fixel order.
    seed, maxiter, popsize : int
    tol : float
    warnings : tuple of str
        Candidate points that had to move far onto the part.
    """

    objective: str
    regions: tuple[rg.Region, ...]
    seed: int = DEFAULT_SEED
    maxiter: int = DEFAULT_MAXITER
    popsize: int = DEFAULT_POPSIZE
    tol: float = DEFAULT_TOL
    warnings: tuple[str, ...] = ()


def read_optimize(doc: FixtureDocument, text: str, base_dir: str | Path) -> OptimizeSpec:
    """Read the ``optimize:`` section of a parsed fixture file.

    Parameters
    ----------
    doc : FixtureDocument
        ``parse_fixture(text, ...)`` (or ``load_fixture``) of the same file.
    text : str
        The file's text.
    base_dir : str or Path
        The file's directory.

    Returns
    -------
    OptimizeSpec

    Raises
    ------
    FixtureFileError, GeometryError, UnitError
        Located in the file: no section, an unknown fixel, a region that is empty or does
        not meet the part, a bad value.
    """
    data, smap = _compose(text, doc.path)
    r = _Reader(smap, Path(base_dir))
    r.planar = doc.fixture.planar
    try:
        return _read(r, data, doc)
    except FixstiffError as err:
        if err.location is None:
            err.located(smap.location(err.field))
        raise


def _read(r: _Reader, data: Any, doc: FixtureDocument) -> OptimizeSpec:
    raw = data.get("optimize") if isinstance(data, Mapping) else None
    if raw is None:
        raise FixtureFileError(
            "the file has no optimize: section",
            field="optimize",
            expected="optimize: {fixels: {NAME: {box: ...} | {face: ...} | {points: [...]}}}",
        )
    spec = r.mapping(raw, "optimize", "optimize")
    objective = r.choice(
        spec.get("objective", Objective.MIN_SCALED_EIGENVALUE),
        "optimize.objective",
        Objective.values(),
    )
    _check_objective(objective, doc)
    fixels = spec.get("fixels")
    if not isinstance(fixels, Mapping) or not fixels:
        raise FixtureFileError(
            "optimize.fixels must map fixel names to their regions",
            field="optimize.fixels",
            value=fixels,
            expected="{L1: {box: {min: [...], max: [...]}}, ...}",
        )
    names = [fx.name for fx in doc.fixture.fixels]
    regions, notes = [], []
    for name, value in fixels.items():
        field = f"optimize.fixels.{name}"
        if not isinstance(name, str) or name not in names:
            close = difflib.get_close_matches(str(name), names, n=1)
            raise FixtureFileError(
                f"no fixel named {name!r}",
                field=field,
                value=name,
                expected=f"one of the fixels' names: {', '.join(names)}",
                hint=f"did you mean {close[0]!r}?" if close else None,
            ).located(r.smap.key_location(field))
        region, note = _region(r, value, field, names.index(name), data, doc)
        regions.append(region)
        notes += note
    regions.sort(key=lambda g: g.index)
    return OptimizeSpec(
        objective,
        tuple(regions),
        seed=_integer(spec, "seed", DEFAULT_SEED, 0),
        maxiter=_integer(spec, "maxiter", DEFAULT_MAXITER, 1),
        popsize=_integer(spec, "popsize", DEFAULT_POPSIZE, 2),
        tol=DEFAULT_TOL
        if spec.get("tol") is None
        else r.positive(spec["tol"], "dimensionless", "optimize.tol"),
        warnings=tuple(notes),
    )


def _check_objective(objective: str, doc: FixtureDocument) -> None:
    fx = doc.fixture
    if objective == Objective.MAX_DEFLECTION and not fx.loads:
        raise FixtureFileError(
            "the objective max_deflection needs load cases, and the file has none",
            field="optimize.objective",
            value=objective,
            expected="loads: [...] in the file, or another objective",
        )
    if objective == Objective.MAX_LOCATING_ERROR:
        missing = [f.name for f in fx.fixels if not f.is_clamp and f.tolerance is None]
        if missing:
            raise FixtureFileError(
                "the objective max_locating_error needs every locator's tolerance; "
                f"{', '.join(missing)} {'has' if len(missing) == 1 else 'have'} none",
                field="optimize.objective",
                value=objective,
                expected="locating_tolerance: (or each locator's tolerance:) in the file",
            )


def _integer(spec: Mapping, key: str, default: int, least: int) -> int:
    value = spec.get(key)
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise FixtureFileError(
            f"must be an integer >= {least}, got {value!r}",
            field=f"optimize.{key}",
            value=value,
            expected=f"an integer >= {least}",
        )
    return value


def _region(
    r: _Reader, value: Any, field: str, i: int, data: Mapping, doc: FixtureDocument
) -> tuple[rg.Region, list[str]]:
    fixture = doc.fixture
    locator = fixture.part.surface
    fx = fixture.fixels[i]
    if locator is None:
        raise GeometryError(
            f"fixel {fx.name} cannot move: the part has no shape, mesh or STEP file to place it on",
            field=field,
            expected="part.shape, part.mesh or part.step",
        )
    own = data["fixels"][i] if isinstance(data.get("fixels"), list) else {}
    given = [k for k in _GEOMETRY_KEYS if isinstance(own, Mapping) and own.get(k) is not None]
    if given:
        raise FixtureFileError(
            f"fixel {fx.name} gives its own {', '.join(given)}: a moved fixel takes the "
            "part's geometry at its new point",
            field=field,
            expected=f"no {' / '.join(given)} on fixels[{i}], or leave {fx.name} in place",
        ).located(r.smap.key_location(field))
    spec = r.mapping({} if value is None else value, field, "region")
    kinds = [k for k in RegionType.values() if k in spec]
    if len(kinds) != 1:
        raise FixtureFileError(
            f"a region is one of {RegionType.choices()}; got {len(kinds) or 'none'}",
            field=field,
            value=dict(spec),
            expected="exactly one of points: [...], box: {min, max}, face: {angle}",
        )
    kind = kinds[0]
    common: dict[str, Any] = {"fixel": fx.name, "index": i, "field": f"{field}.{kind}"}
    if kind == RegionType.POINTS:
        pts = r.points(spec["points"], f"{field}.points")
        snapped, moved = rg.snap_candidates(locator, pts, f"{field}.points")
        far = DEFAULT.on_surface * float(locator.characteristic_length)
        notes = [
            f"{field}.points[{j}]: {format_length(d, doc.length_unit)} from the part; the "
            "nearest surface point is used"
            for j, d in enumerate(moved)
            if d > far
        ]
        n = len(snapped)
        return (
            rg.PointsRegion(
                **common,
                lower=np.zeros(1),
                upper=np.array([n - 1.0]),
                integral=np.ones(1, bool),
                points=snapped,
            ),
            notes,
        )
    if kind == RegionType.BOX:
        return _box(r, spec["box"], f"{field}.box", common, locator, fixture.planar), []
    return _face(r, spec["face"], f"{field}.face", common, locator, fx, fixture.planar), []


def _box(r: _Reader, value: Any, field: str, common: dict, locator: Any, planar: bool) -> rg.Region:
    spec = r.mapping(value, field, "region_box")
    n = r.n
    lo = r.point(r.require(spec, "min", field, "the box's lowest corner"), f"{field}.min")[:n]
    hi = r.point(r.require(spec, "max", field, "the box's highest corner"), f"{field}.max")[:n]
    if not np.all(lo < hi):
        raise FixtureFileError(
            "a box's min must be below its max in every coordinate",
            field=field,
            value={"min": lo.tolist(), "max": hi.tolist()},
            expected="min: [x0, y0, z0] and max: [x1, y1, z1] with x0 < x1, y0 < y1, z0 < z1",
        )
    length = float(locator.characteristic_length)
    slack = DEFAULT.on_surface * length
    if not rg.box_meets_surface(locator, lo, hi, slack, BOX_PROBES):
        raise GeometryError(
            "the box does not meet the part's surface",
            field=field,
            value={"min": lo.tolist(), "max": hi.tolist()},
            expected="a box around the part of the surface the fixel may stand on",
            hint="`fixstiff locate` gives the surface point nearest a point",
        )
    return rg.BoxRegion(
        **common,
        lower=lo,
        upper=hi,
        integral=np.zeros(n, bool),
        locator=locator,
        planar=planar,
        slack=slack,
        length=length,
    )


def _face(
    r: _Reader, value: Any, field: str, common: dict, locator: Any, fx: Any, planar: bool
) -> rg.Region:
    from fixstiff.geometry.mesh import PartMesh

    spec = r.mapping({} if value is None else value, field, "region_face")
    angle = parse_quantity(spec.get("angle", DEFAULT_FACE_ANGLE), "angle", field=f"{field}.angle")
    if not 0 < angle < math.pi / 2:
        raise FixtureFileError(
            f"a face's angle must lie between 0 and 90 deg, got {spec.get('angle')!r}",
            field=f"{field}.angle",
            value=spec.get("angle"),
            expected="e.g. 1 deg for a flat face, 20 deg for a curved one",
        )
    sp = locator.locate(fx.point, field=f"fixels[{common['index']}].point")
    normal = np.asarray(sp.normal, float)
    point = np.asarray(sp.point, float)
    region: rg.Region
    if isinstance(locator, PartMesh):
        tri, t, lo, hi = rg.mesh_face(locator, point, normal, angle)
        region = rg.MeshFaceRegion(
            **common,
            lower=lo,
            upper=hi,
            integral=np.zeros(2, bool),
            triangles=tri,
            origin=point,
            tangents=t,
        )
    else:
        t, lo, hi = rg.surface_face(locator, point, normal, angle, planar)
        region = rg.SurfaceFaceRegion(
            **common,
            lower=lo,
            upper=hi,
            integral=np.zeros(len(t), bool),
            locator=locator,
            origin=point,
            normal=normal,
            tangents=t,
            angle=angle,
        )
    rg.check_nonempty(region)
    log.info("%s: face of %s spans %s", field, fx.name, (region.upper - region.lower).tolist())
    return region
