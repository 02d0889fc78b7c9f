"""Fixture files: read the YAML format of ``docs/fixture-format.md`` into a :class:`Fixture`.

The parser composes the YAML into PyYAML nodes first, so every field path
(``fixels[2].tip.radius``) has a line and column; a :class:`SourceMap` keeps them.  Every
:class:`~fixstiff.errors.FixstiffError` raised while reading a file -- by this module or by
:mod:`fixstiff.units`, :mod:`fixstiff.materials`, :mod:`fixstiff.shapes` and
:mod:`fixstiff.mesh`, which know the field but not the file -- leaves :func:`parse_fixture`
located: ``part.yaml:12:5: fixels[2].tip.radius: must be nonzero``.

Everything is converted to SI.  Planar fixtures give 2-D points, normals, origins and
gravity; they are stored 3-D with z = 0 (wrenches stay ``[Fx, Fy, Tz]``).
"""

from __future__ import annotations

import difflib
import logging
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from fixstiff.errors import FixstiffError, FixtureFileError, Location, MeshError
from fixstiff.io import schema
from fixstiff.mechanics.materials import RIGID, get_material
from fixstiff.model import Fixel, Fixture, Load, Part, Tip
from fixstiff.tolerances import DEFAULT
from fixstiff.units import (
    PLAUSIBLE,
    format_length,
    format_point,
    has_unit,
    parse_quantity,
    parse_vector,
    plausible_text,
    unit_of_scale,
)
from fixstiff.vocabulary import STABILITY_REQUIREMENTS, Curvature, Model, Role, TipType

if TYPE_CHECKING:
    from fixstiff.study.spec import StudySpec

log = logging.getLogger(__name__)

#: Values of ``requirements.stability``: ``stable`` accepts either stable class.
#: Keys :func:`load_fixture` accepts in ``overrides`` (CLI flags).
OVERRIDE_KEYS = ("model", "preload", "forces", "k_c", "l_c", "curvature")
COMMAND_LINE = "<command line>"

_PATH_TOKEN = re.compile(r"\[\d+\]|\.?[^.\[]+")

#: Bounds on a fixture file.  A real fixture is a few kB and reuses an anchored
#: tip or material a few dozen times; a 700-byte "billion laughs" document has 80 aliases
#: that expand to 10^9 nodes.  Aliases are counted, and the nodes they repeat summed, while
#: the YAML is composed -- before anything walks the expanded tree -- so such a file is
#: refused in milliseconds, at the alias that crosses the bound.
MAX_FILE_BYTES = 16 * 2**20
MAX_ALIASES = 10_000
MAX_ALIAS_NODES = 100_000


# ----------------------------------------------------------------------------- source map


class SourceMap:
    """Line and column of every field of a fixture file.

    Parameters
    ----------
    file : str
        File name shown in messages.
    values : dict of str -> (int, int)
        Field path -> 1-based (line, column) of its value.
    keys : dict of str -> (int, int)
        Field path -> 1-based (line, column) of its key (mapping entries only).
    """

    def __init__(
        self,
        file: str,
        values: dict[str, tuple[int, int]] | None = None,
        keys: dict[str, tuple[int, int]] | None = None,
    ) -> None:
        self.file = file
        self.values = dict(values or {})
        self.keys = dict(keys or {})
        self.overridden: set[str] = set()

    def location(self, field_path: str | None) -> Location:
        """Location of a field's value, or of the longest known prefix of its path.

        ``"fixels[2].point[1]"`` falls back to ``fixels[2].point``, then ``fixels[2]``, ...;
        ``""`` (or an unknown top-level field) gives the file alone.  A field replaced by
        an override (CLI flag) is located at ``<command line>``.
        """
        return self._find(self.values, field_path)

    def key_location(self, field_path: str | None) -> Location:
        """Location of a mapping entry's key (falls back like :meth:`location`)."""
        return self._find({**self.values, **self.keys}, field_path)

    def _find(self, table: dict[str, tuple[int, int]], field_path: str | None) -> Location:
        tokens = _PATH_TOKEN.findall(field_path or "")
        for n in range(len(tokens), 0, -1):
            path = "".join(tokens[:n]).lstrip(".")
            if path in self.overridden:
                return Location(COMMAND_LINE)
            hit = table.get(path)
            if hit is not None:
                return Location(self.file, *hit)
        return Location(self.file)

    def override(self, field_path: str) -> None:
        """Mark a top-level field as given on the command line instead of in the file."""
        for table in (self.values, self.keys):
            for path in [p for p in table if _PATH_TOKEN.findall(p)[0] == field_path]:
                del table[path]
        self.overridden.add(field_path)

    def __contains__(self, field_path: str) -> bool:
        return field_path in self.values


@dataclass(frozen=True)
class FixtureDocument:
    """A parsed fixture file.

    Attributes
    ----------
    fixture : Fixture
        The in-memory fixture, SI units.
    requirements : dict
        The ``requirements:`` section of ``fixstiff check``, SI values, only the
        keys given: ``stability`` (str), ``min_scaled_eigenvalue`` (float),
        ``max_deflection`` (float [m] or dict load name -> float [m]),
        ``max_pressure_ratio`` (float), ``hertz_valid`` (bool), ``stable_over_preload``
        ((2,) float [N]), ``model_independent`` (list of model names).
    path : str
        The file name (``"<string>"`` for text).
    source_map : SourceMap
    warnings : list of str
    length_unit : str or None
        Length unit of the part's file (a STEP header's, a mesh's ``part.scale``; ``m``
        for a mesh without scale), for messages in the fixture's own units; None without
        a part file.
    inputs : tuple of str
        Files the fixture reads besides itself (the mesh), which no output may overwrite.
    study : StudySpec or None
        The ``study:`` section of ``fixstiff study`` (:mod:`fixstiff.io.study_spec`).
    """

    fixture: Fixture
    requirements: dict
    path: str
    source_map: SourceMap
    warnings: list[str] = field(default_factory=list)
    length_unit: str | None = None
    inputs: tuple[str, ...] = ()
    study: StudySpec | None = None

    def location(self, field_path: str | None) -> Location:
        """Shortcut for ``source_map.location(field_path)``."""
        return self.source_map.location(field_path)


def _mark(mark: yaml.Mark) -> tuple[int, int]:
    return mark.line + 1, mark.column + 1


def _walk(node: yaml.Node, path: str, smap: SourceMap) -> None:
    """Record the location of every field below ``node``; refuse duplicate keys."""
    smap.values.setdefault(path, _mark(node.start_mark))
    if isinstance(node, yaml.MappingNode):
        seen: set[str] = set()
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                raise FixtureFileError(
                    "a key must be a plain name", field=path or None, expected="name: value"
                ).located(Location(smap.file, *_mark(key_node.start_mark)))
            key = str(key_node.value)
            child = f"{path}.{key}" if path else key
            if key in seen:
                raise FixtureFileError(
                    f"duplicate key {key!r}",
                    field=child,
                    value=key,
                    hint="each key may appear once in a mapping",
                ).located(Location(smap.file, *_mark(key_node.start_mark)))
            seen.add(key)
            smap.keys[child] = _mark(key_node.start_mark)
            _walk(value_node, child, smap)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _walk(item, f"{path}[{i}]", smap)


def _node_count(node: yaml.Node, memo: dict[int, int]) -> int:
    """Nodes in the tree below ``node`` with every alias expanded (memoised per node, so
    the cost is the number of distinct nodes)."""
    n = memo.get(id(node))
    if n is None:
        if isinstance(node, yaml.SequenceNode):
            children = node.value
        elif isinstance(node, yaml.MappingNode):
            children = [x for pair in node.value for x in pair]
        else:
            children = []
        n = memo[id(node)] = 1 + sum(_node_count(c, memo) for c in children)
    return n


class _BoundedLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing alias cycles, alias expansions beyond
    :data:`MAX_ALIASES` / :data:`MAX_ALIAS_NODES` and numbers a float cannot hold -- each
    with the file, line and column of the offending text."""

    def __init__(self, text: str, filename: str) -> None:
        super().__init__(text)
        self.filename = filename
        self._open: set[str] = set()  # anchors whose node is being composed
        self._sizes: dict[int, int] = {}
        self._aliases = 0
        self._repeated = 0

    def _refuse(self, message: str, mark: Any, **kw: Any) -> FixstiffError:
        where = Location(self.filename) if mark is None else Location(self.filename, *_mark(mark))
        return FixtureFileError(message, **kw).located(where)

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            node = self.anchors.get(event.anchor)
            if node is not None:  # an undefined alias: PyYAML's own message
                self._count_alias(event, node)
        return super().compose_node(parent, index)

    def _count_alias(self, event: yaml.AliasEvent, node: yaml.Node) -> None:
        if event.anchor in self._open:
            raise self._refuse(
                f"the alias *{event.anchor} is inside the node it names: an alias refers to "
                "itself (a cycle)",
                event.start_mark,
                expected="aliases of finished nodes only",
            )
        self._aliases += 1
        self._repeated += _node_count(node, self._sizes)
        if self._aliases > MAX_ALIASES or self._repeated > MAX_ALIAS_NODES:
            raise self._refuse(
                f"the YAML aliases expand too far (more than {MAX_ALIASES} aliases or "
                f"{MAX_ALIAS_NODES} repeated nodes): an alias bomb, not a fixture",
                event.start_mark,
                value=self._repeated,
                expected="anchors and aliases that repeat a tip or a material, not nested "
                "expansions",
            )

    # types-PyYAML types ``anchor`` as a dict; PyYAML passes the anchor's name or None
    def compose_sequence_node(self, anchor: Any) -> Any:
        return self._composing(anchor, super().compose_sequence_node)

    def compose_mapping_node(self, anchor: Any) -> Any:
        return self._composing(anchor, super().compose_mapping_node)

    def _composing(self, anchor: str | None, compose: Any) -> Any:
        if anchor is None:
            return compose(anchor)
        self._open.add(anchor)
        try:
            return compose(anchor)
        finally:
            self._open.discard(anchor)

    def construct_number(self, node: yaml.ScalarNode) -> Any:
        """A number PyYAML cannot hold -- ``1.0e+400`` (it would read inf: a flat radius)
        or a 5000-digit integer (beyond Python's int-from-text limit) -- stays text, so the
        quantity reader refuses it at its key."""
        try:
            x = (
                self.construct_yaml_float(node)
                if node.tag.endswith(":float")
                else self.construct_yaml_int(node)
            )
        except ValueError:
            return node.value
        if isinstance(x, float) and math.isinf(x) and "inf" not in node.value.lower():
            return node.value
        return x


_BoundedLoader.add_constructor("tag:yaml.org,2002:float", _BoundedLoader.construct_number)
_BoundedLoader.add_constructor("tag:yaml.org,2002:int", _BoundedLoader.construct_number)


def _compose(text: str, filename: str) -> tuple[Any, SourceMap]:
    """YAML text -> (plain Python data, source map)."""
    smap = SourceMap(filename)
    if len(text) > MAX_FILE_BYTES:
        raise FixtureFileError(
            f"the fixture file is {len(text)} characters long: too large for a fixture",
            value=len(text),
            expected=f"at most {MAX_FILE_BYTES // 2**20} MiB (meshes go in mesh files)",
        ).located(Location(filename))
    loader = None
    try:
        loader = _BoundedLoader(text, filename)
        node = loader.get_single_node()
        if node is None:
            raise FixtureFileError(
                "the fixture file is empty", expected="a mapping with part: and fixels:"
            ).located(Location(filename))
        _walk(node, "", smap)
        data = loader.construct_document(node)
        if data is None:
            raise FixtureFileError(
                "the fixture file holds no fixture (the document is null)",
                expected="a mapping with part: and fixels:",
            ).located(Location(filename))
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        loc = Location(filename, *_mark(mark)) if mark else Location(filename)
        what = " ".join(str(s) for s in (err.context, err.problem) if s)
        raise FixtureFileError(
            f"malformed YAML: {what}",
            expected="valid YAML",
            hint="check the indentation and the brackets",
        ).located(loc) from None
    except yaml.reader.ReaderError as err:
        line = text.count("\n", 0, err.position) + 1
        col = err.position - (text.rfind("\n", 0, err.position) + 1) + 1
        raise FixtureFileError(
            f"malformed YAML: unacceptable character #x{err.character:04x}",
            expected="printable UTF-8 text",
        ).located(Location(filename, line, col)) from None
    except yaml.YAMLError as err:
        raise FixtureFileError(f"malformed YAML: {err}", expected="valid YAML").located(
            Location(filename)
        ) from None
    except RecursionError:
        raise FixtureFileError(
            "the YAML nests too deeply or an alias refers to itself",
            expected="a fixture description of ordinary depth",
        ).located(Location(filename)) from None
    finally:
        if loader is not None:
            loader.dispose()
    smap.values.pop("", None)  # the document itself: the file, no line
    return data, smap


# ------------------------------------------------------------------------ small readers


def _type_name(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    return {
        dict: "a mapping",
        list: "a list",
        str: "a string",
        bool: "true/false",
        int: "a number",
        float: "a number",
    }.get(type(value), type(value).__name__)


def _wrong_type(value: Any, field: str, expected: str) -> FixtureFileError:
    return FixtureFileError(
        f"expected {expected}, got {_type_name(value)} {value!r}",
        field=field,
        value=value,
        expected=expected,
    )


class _Reader:
    """State of one parse: the source map (for unknown keys), mode and warnings."""

    def __init__(self, smap: SourceMap, base_dir: Path) -> None:
        self.smap = smap
        self.base_dir = base_dir
        self.planar = False
        self.warnings: list[str] = []
        self.length_unit: str | None = None
        self.inputs: list[str] = []

    @property
    def n(self) -> int:
        """Length of points and normals in the file: 2 (planar) or 3."""
        return 2 if self.planar else 3

    # -- structure ------------------------------------------------------------------
    def mapping(self, value: Any, field: str, section: str) -> dict:
        """A mapping whose keys are those of ``section`` in :mod:`fixstiff.schema`."""
        if not isinstance(value, Mapping):
            raise _wrong_type(value, field or "(document)", "a mapping of keys")
        allowed = schema.section_keys(section)
        for key in value:
            if key not in allowed:
                self._unknown_key(key, allowed, f"{field}.{key}" if field else str(key))
        return dict(value)

    def _unknown_key(self, key: Any, allowed: frozenset[str], path: str) -> None:
        close = difflib.get_close_matches(str(key), sorted(allowed), n=1, cutoff=0.6)
        hint = f"did you mean {close[0]!r}?" if close else None
        err = FixtureFileError(
            f"unknown key {key!r}",
            field=path,
            value=key,
            expected=f"one of {', '.join(sorted(allowed))}",
            hint=hint,
        )
        raise err.located(self.smap.key_location(path))

    @staticmethod
    def require(mapping: dict, key: str, field: str, expected: str) -> Any:
        if key not in mapping or mapping[key] is None:
            where = f"{field}.{key}" if field else key
            raise FixtureFileError(f"missing field {key!r}", field=where, expected=expected)
        return mapping[key]

    @staticmethod
    def sequence(value: Any, field: str, expected: str) -> list:
        if not isinstance(value, list):
            raise _wrong_type(value, field, expected)
        return value

    @staticmethod
    def string(value: Any, field: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise _wrong_type(value, field, "a non-empty string")
        return value.strip()

    @staticmethod
    def boolean(value: Any, field: str) -> bool:
        if not isinstance(value, bool):
            raise _wrong_type(value, field, "true or false")
        return value

    @staticmethod
    def choice(value: Any, field: str, options: tuple[str, ...]) -> str:
        if not isinstance(value, str):
            raise _wrong_type(value, field, " | ".join(options))
        key = value.strip().lower()
        if key not in options:
            close = difflib.get_close_matches(key, options, n=1)
            raise FixtureFileError(
                f"unknown value {value!r}",
                field=field,
                value=value,
                expected=" | ".join(options),
                hint=f"did you mean {close[0]!r}?" if close else None,
            )
        return key

    # -- quantities -----------------------------------------------------------------
    @staticmethod
    def positive(
        value: Any,
        dimension: str,
        field: str,
        *,
        allow_zero: bool = False,
        kind: str | None = None,
    ) -> float:
        """A finite quantity > 0 (or >= 0) in the plausible range of a size of its kind."""
        x = parse_quantity(value, dimension, field=field, size=True, kind=kind)
        if x < 0 or (x == 0 and not allow_zero):
            raise FixtureFileError(
                f"must be {'>=' if allow_zero else '>'} 0, got {value!r}",
                field=field,
                value=value,
                expected=f"a {'non-negative' if allow_zero else 'positive'} {dimension}",
            )
        return x

    @staticmethod
    def radius(value: Any, field: str) -> float:
        """A signed radius: nonzero, ``inf`` allowed (flat)."""
        r = parse_quantity(value, "length", field=field, allow_inf=True, size=True)
        if r == 0:
            raise FixtureFileError(
                "must be nonzero, got 0",
                field=field,
                value=value,
                expected="a radius: > 0 convex, < 0 concave, .inf flat",
            )
        return r

    def radii(self, value: Any, field: str) -> np.ndarray:
        v = parse_vector(value, 2, "length", field=field, allow_inf=True, size=True)
        for i in range(2):
            self.radius(v[i], f"{field}[{i}]")
        return v

    def point(self, value: Any, field: str) -> np.ndarray:
        """A point of the file's dimension, returned 3-D (z = 0 when planar)."""
        return _to3(parse_vector(value, self.n, "length", field=field))

    def points(self, value: Any, field: str) -> np.ndarray:
        items = self.sequence(
            value, field, f"a list of [{'x, y' if self.planar else 'x, y, z'}] points"
        )
        if not items:
            raise FixtureFileError("needs at least one point", field=field, value=value)
        return np.array([self.point(p, f"{field}[{i}]") for i, p in enumerate(items)])

    def unit_vector(self, value: Any, field: str, n: int | None = None) -> np.ndarray:
        """A unit vector (checked to ``DEFAULT.unit_normal``, then normalised), 3-D."""
        v = parse_vector(value, n or self.n, "dimensionless", field=field)
        length = float(np.linalg.norm(v))
        if abs(length - 1.0) > DEFAULT.unit_normal:
            raise FixtureFileError(
                f"must be a unit vector, but its length is {length:.6g}",
                field=field,
                value=value,
                expected=f"|v| = 1 within {DEFAULT.unit_normal:g}",
                hint="divide it by its length" if length > 0 else None,
            )
        return _to3(v / length)


def _to3(v: np.ndarray) -> np.ndarray:
    return np.append(v, 0.0) if v.shape == (2,) else v


# ------------------------------------------------------------------------- the sections


def _read_model(r: _Reader, data: dict) -> tuple[str, bool, str]:
    model = r.choice(data.get("model", "hertz"), "model", Model.values())
    planar = r.boolean(data.get("planar", False), "planar")
    curvature = r.choice(data.get("curvature", "exact"), "curvature", Curvature.values())
    return model, planar, curvature


def _read_preload(r: _Reader, value: Any, k: int) -> tuple[float | None, np.ndarray | None]:
    """``preload``: f_T, or ``{forces: [...]}`` in fixel order."""
    if value is None:
        return None, None
    if isinstance(value, Mapping):
        spec = r.mapping(value, "preload", "preload")
        raw = r.require(spec, "forces", "preload", "forces: [F1, F2, ...] in fixel order")
        forces = parse_vector(raw, None, "force", field="preload.forces", size=True)
        if len(forces) != k:
            raise FixtureFileError(
                f"{len(forces)} forces for {k} fixels",
                field="preload.forces",
                value=raw,
                expected=f"one force per fixel ({k}), in order",
            )
        for i, f in enumerate(forces):
            if not f > 0:
                raise FixtureFileError(
                    f"must be > 0, got {raw[i]!r}",
                    field=f"preload.forces[{i}]",
                    value=raw[i],
                    expected="a pushing contact force > 0",
                )
        return None, forces
    return r.positive(value, "force", "preload"), None


def _read_gravity(r: _Reader, data: dict, part: dict) -> np.ndarray | None:
    """``gravity`` (canonical, top level) or ``part.gravity`` (accepted)."""
    if "gravity" in data and "gravity" in part:
        raise FixtureFileError(
            "gravity is given twice",
            field="part.gravity",
            hint="keep the top-level gravity: and remove part.gravity",
        )
    key = "gravity" if "gravity" in data else "part.gravity"
    raw = data.get("gravity", part.get("gravity"))
    if raw is None:
        return None
    return _to3(parse_vector(raw, r.n, "acceleration", field=key))


def _read_part(r: _Reader, value: Any, needs_material: bool) -> tuple[Part, dict]:
    spec = r.mapping(
        r.require({"part": value}, "part", "", "part: {material, shape}"), "part", "part"
    )
    if needs_material:
        material = get_material(
            r.require(spec, "material", "part", "a material name or {E, nu}"), field="part.material"
        )
    else:
        material = get_material(spec.get("material", RIGID), field="part.material")
    given = [k for k in ("shape", "mesh", "step") if k in spec]
    if len(given) > 1:
        raise FixtureFileError(
            f"give one of part.shape, part.mesh and part.step, not {' and '.join(given)}",
            field=f"part.{given[-1]}",
        )
    if "scale" in spec and not {"mesh", "step"} & set(given):
        raise FixtureFileError(
            "part.scale applies to a mesh or a STEP file only",
            field="part.scale",
            hint="add part.mesh or part.step, or remove scale",
        )
    shape = None
    if spec.get("shape") is not None:
        from fixstiff.io.shape_spec import shape_from_spec

        shape = shape_from_spec(spec["shape"], planar=r.planar, field="part.shape")
    mesh = _read_mesh(r, spec) if spec.get("mesh") is not None else None
    if spec.get("step") is not None:  # a B-rep locates contacts like an analytic shape
        shape = _read_step(r, spec)
    mass = None if spec.get("mass") is None else r.positive(spec["mass"], "mass", "part.mass")
    _check_units(r, mesh if mesh is not None else shape, mass, spec)
    part = Part(
        material=material,
        shape=shape,
        mesh=mesh,
        origin=np.zeros(3)
        if spec.get("origin") is None
        else r.point(spec["origin"], "part.origin"),
        mass=mass,
        center_of_mass=None
        if spec.get("center_of_mass") is None
        else r.point(spec["center_of_mass"], "part.center_of_mass"),
        points=None if spec.get("points") is None else r.points(spec["points"], "part.points"),
    )
    return part, spec


def _part_path(r: _Reader, spec: dict, key: str, what: str) -> Path:
    """The part file of ``part.<key>`` (relative to the fixture file's directory)."""
    if r.planar:
        raise FixtureFileError(
            f"a {what} needs a 3-D fixture (planar: false)",
            field=f"part.{key}",
            hint="describe a planar part with part.shape",
        )
    name = r.string(spec[key], f"part.{key}")
    path = Path(name).expanduser()
    return path if path.is_absolute() else r.base_dir / path


def _read_scale(r: _Reader, spec: dict) -> float | None:
    """``part.scale``: a factor to metres (0.001) or a length (``1 mm``, ``1 in``)."""
    if spec.get("scale") is None:
        return None
    raw = spec["scale"]
    dim = "length" if isinstance(raw, str) and has_unit(raw) else "dimensionless"
    return r.positive(raw, dim, "part.scale", kind=None if dim == "length" else "scale")


def _read_step(r: _Reader, spec: dict) -> Any:
    """``part.step``: a STEP (or IGES) part, in the unit of its header unless ``scale``."""
    path = _part_path(r, spec, "step", "STEP part")
    from fixstiff.geometry.step import load_step

    part = load_step(path, _read_scale(r, spec), field="part.step")
    r.warnings.extend(f"part.step: {w}" for w in part.warnings)
    return part


def _from_file(spec: Any) -> bool:
    """The part section names a mesh or STEP file (else the part is an analytic shape)."""
    return isinstance(spec, Mapping) and any(spec.get(k) is not None for k in ("mesh", "step"))


def _check_units(r: _Reader, locator: Any, mass: float | None, spec: dict) -> None:
    """Warn when a part file's size, or its density with ``part.mass``, is implausible for
    the unit it was read in (a file in inches read as millimetres)."""
    if not _from_file(spec):
        return  # an analytic shape: no file, no unit (nor the mesh modules' import)
    unit = _part_unit(r, locator, spec)
    if spec.get("step") is not None:  # a STEP part (part.step and part.mesh exclude)
        volume, own, key = locator.volume, [], "part.step"
    else:
        from fixstiff.geometry.mesh import PartMesh

        if not isinstance(locator, PartMesh):
            return
        watertight = locator.n_open_edges == 0 and locator.n_nonmanifold_edges == 0
        volume = float(abs(locator.mesh.volume)) if watertight and mass is not None else None
        own = [w for w in locator.warnings if w.startswith("mesh size")]
        key = "part.mesh"
    from fixstiff.geometry.sanity import unit_warnings

    # a mesh reader's own size check may already have spoken
    diagonal = None if own else 2.0 * locator.characteristic_length
    found = unit_warnings(diagonal, volume, mass, unit=unit, key="part.scale")
    r.warnings.extend(f"{key}: {w}" for w in found)


def _part_unit(r: _Reader, locator: Any, spec: Any) -> str | None:
    """Length unit of the part's file, for messages: a STEP file's header unit, a mesh's
    ``scale`` (metres without one); None (millimetres) for analytic shapes."""
    if not _from_file(spec):
        return getattr(locator, "unit", None)
    from fixstiff.geometry.mesh import PartMesh

    if isinstance(locator, PartMesh):
        scale = _read_scale(r, spec)
        return "m" if scale is None else unit_of_scale(scale)
    return getattr(locator, "unit", None)


def _read_mesh(r: _Reader, spec: dict) -> Any:
    path = _part_path(r, spec, "mesh", "mesh")
    if not path.is_file():
        raise MeshError(
            f"mesh file not found: {path}",
            field="part.mesh",
            value=spec["mesh"],
            expected="a mesh file (STL, OBJ, PLY, ...) relative to the fixture file's directory",
        )
    scale = _read_scale(r, spec)
    from fixstiff.geometry.mesh import load_mesh

    r.inputs.append(str(path))
    mesh = load_mesh(path, 1.0 if scale is None else scale, field="part.mesh")
    # messages about the mesh in the file's own unit (a scale that names one), else mm
    mesh.unit = None if scale is None else unit_of_scale(scale)
    size = float(mesh.characteristic_length)
    if not PLAUSIBLE["length"].smallest <= size <= PLAUSIBLE["length"].largest:
        raise FixtureFileError(
            f"the mesh scaled by part.scale = {1.0 if scale is None else scale:g} has a "
            f"characteristic length of {size:.3g} m, outside the plausible range of a part",
            field="part.scale" if "scale" in spec else "part.mesh",
            value=spec.get("scale", 1.0),
            expected=plausible_text("length", size=True),
            hint="part.scale converts the mesh's units to metres: 0.001 for millimetres",
        )
    r.warnings.extend(f"part.mesh: {w}" for w in getattr(mesh, "warnings", ()) or ())
    return mesh


def _read_tip(r: _Reader, value: Any, field: str) -> Tip:
    spec = r.mapping(value, field, "tip")
    kind = r.choice(spec.get("type", TipType.SPHERE), f"{field}.type", TipType.values())
    if kind == TipType.PAD:
        return _read_pad(r, spec, field)
    if kind == TipType.CYLINDER:
        return _read_cylinder(r, spec, field)
    for key in ("length", "axis", "size"):
        if key in spec:
            raise FixtureFileError(
                f"only a cylinder has a {key}",
                field=f"{field}.{key}",
                value=spec[key],
                expected="{type: cylinder, radius: R, length: L, axis: [ax, ay, az]}",
            )
    if "radius" in spec and "radii" in spec:
        raise FixtureFileError("give tip.radius or tip.radii, not both", field=f"{field}.radii")
    if "radius" in spec:
        if "directions" in spec:
            raise FixtureFileError(
                "directions go with tip.radii",
                field=f"{field}.directions",
                hint="a spherical tip has no principal directions",
            )
        return Tip.sphere(r.radius(spec["radius"], f"{field}.radius"))
    radii = r.radii(
        r.require(spec, "radii", field, "radius: r, or radii: [r1, r2]"), f"{field}.radii"
    )
    directions = None
    if spec.get("directions") is not None:
        if r.planar:
            raise FixtureFileError(
                "tip.directions are 3-D only",
                field=f"{field}.directions",
                hint="planar tips take radii [in-plane, across the slab]",
            )
        directions = _directions(r, spec["directions"], f"{field}.directions", None)
    elif not r.planar and radii[0] != radii[1]:
        r.warnings.append(
            f"{field}: radii differ but no directions given; they are aligned "
            "with the part's principal directions"
        )
    return Tip((float(radii[0]), float(radii[1])), directions)


def _read_pad(r: _Reader, spec: dict, field: str) -> Tip:
    """``{type: pad, radius}`` (a circular flat punch, docs/equations.md "Flat pads") or
    ``{type: pad, size: [w, h], axis}`` (a rectangle with side w along axis, "Rectangular
    pads"); the axis is checked against the face's tangent plane once the face is known."""
    pad = "{type: pad, radius: a} or {type: pad, size: [w, h], axis: [ax, ay, az]}"
    for key in ("radii", "directions", "length"):
        if key in spec:
            raise FixtureFileError(
                f"a flat pad has no {key}", field=f"{field}.{key}", value=spec[key], expected=pad
            )
    _only_3d(r, field, TipType.PAD, "flat pads are 3-D contacts (they carry tilting moments)")
    if "size" not in spec:
        if "axis" in spec:
            raise FixtureFileError(
                "a circular pad has no axis",
                field=f"{field}.axis",
                value=spec["axis"],
                expected="size: [w, h] with the axis for a rectangular pad",
            )
        a = r.positive(
            r.require(spec, "radius", field, "radius: the pad's radius, e.g. 10 mm"),
            "length",
            f"{field}.radius",
        )
        return Tip.pad(a)
    if "radius" in spec:
        raise FixtureFileError(
            "give a pad's radius (circular) or its size (rectangular), not both",
            field=f"{field}.size",
            value=spec["size"],
            expected=pad,
        )
    items = spec["size"]
    if not isinstance(items, list) or len(items) != 2:
        raise FixtureFileError(
            "a rectangular pad's size is two lengths",
            field=f"{field}.size",
            value=items,
            expected="[w, h]: the pad's sides, e.g. [20 mm, 10 mm]",
        )
    w, h = (r.positive(v, "length", f"{field}.size[{j}]") for j, v in enumerate(items))
    axis = r.unit_vector(
        r.require(spec, "axis", field, "axis: [ax, ay, az], the side w's direction"),
        f"{field}.axis",
        3,
    )
    return Tip.rectangular_pad((w, h), axis)


def _only_3d(r: _Reader, field: str, tip: TipType, message: str) -> None:
    """Refuse a tip that carries moments in a planar fixture."""
    if r.planar:
        raise FixtureFileError(
            message,
            field=f"{field}.type",
            value=tip.value,
            expected="a sphere tip in a planar fixture",
        )


def _read_cylinder(r: _Reader, spec: dict, field: str) -> Tip:
    """``{type: cylinder, radius, length, axis}``: a cylindrical rest lying on the face (a
    line contact, docs/equations.md "Line contacts"); the axis is checked against the
    face's tangent plane once the face is known (:func:`fixstiff.geometry.contacts.build`)."""
    for key in ("radii", "directions", "size"):
        if key in spec:
            raise FixtureFileError(
                f"a cylinder has no {key}",
                field=f"{field}.{key}",
                value=spec[key],
                expected="{type: cylinder, radius: R, length: L, axis: [ax, ay, az]}",
            )
    _only_3d(
        r,
        field,
        TipType.CYLINDER,
        "cylindrical rests are 3-D contacts (they carry a tilting moment)",
    )
    raw = r.require(spec, "radius", field, "radius: the cylinder's radius, e.g. 10 mm")
    # .inf: a flat face along a line on a cylindrical part (a V-block's face)
    radius = parse_quantity(raw, "length", field=f"{field}.radius", allow_inf=True, size=True)
    if not radius > 0:
        raise FixtureFileError(
            f"must be > 0, got {raw!r}",
            field=f"{field}.radius",
            value=raw,
            expected="the cylinder's radius (.inf: a V-block's flat face)",
        )
    length = r.positive(
        r.require(spec, "length", field, "length: the cylinder's length in contact"),
        "length",
        f"{field}.length",
    )
    axis = r.unit_vector(
        r.require(spec, "axis", field, "axis: [ax, ay, az], in the face's tangent plane"),
        f"{field}.axis",
        3,
    )
    return Tip.cylinder(radius, length, axis)


def _directions(r: _Reader, value: Any, field: str, normal: np.ndarray | None) -> np.ndarray:
    """Two 3-D unit directions, orthogonal to each other (and to ``normal`` if known)."""
    items = r.sequence(value, field, "two directions [[dx, dy, dz], [dx, dy, dz]]")
    if len(items) != 2:
        raise FixtureFileError(
            f"expected 2 directions, got {len(items)}",
            field=field,
            value=value,
            expected="[[dx, dy, dz], [dx, dy, dz]]",
        )
    d = np.array([r.unit_vector(items[i], f"{field}[{i}]", 3) for i in range(2)])
    checks = [(d[0] @ d[1], "to each other")]
    if normal is not None:
        checks += [(d[i] @ normal, f"direction {i} to the normal") for i in range(2)]
    for dot, what in checks:
        if abs(dot) > DEFAULT.unit_normal:
            raise FixtureFileError(
                f"directions must be orthogonal {what} (dot product {dot:.3g})",
                field=field,
                value=value,
                expected="two orthogonal unit tangents",
            )
    return d


def _read_fixel(r: _Reader, value: Any, i: int, ctx: dict) -> Fixel:
    field = f"fixels[{i}]"
    spec = r.mapping(value, field, "fixel")
    name = r.string(spec["name"], f"{field}.name") if spec.get("name") is not None else f"F{i + 1}"
    raw_point = r.require(spec, "point", field, "the contact point [x, y(, z)]")
    if isinstance(raw_point, Mapping):
        point = _snap_point(r, raw_point, f"{field}.point", ctx)
    else:
        point = r.point(raw_point, f"{field}.point")
    explicit = not ctx["located"]
    _mode_keys(r, spec, field)
    normal = None
    if spec.get("normal") is not None or explicit:
        normal = r.unit_vector(
            r.require(
                spec,
                "normal",
                field,
                "the part's inward unit normal (needed without part.shape / part.mesh)",
            ),
            f"{field}.normal",
        )
    radii_key = "part_radius" if r.planar else "part_radii"
    part_radii = None
    if spec.get(radii_key) is not None or explicit:
        raw = r.require(
            spec,
            radii_key,
            field,
            "the part's signed radii at the contact (needed without part.shape / part.mesh)",
        )
        part_radii = (
            np.array([r.radius(raw, f"{field}.part_radius"), math.inf])
            if r.planar
            else r.radii(raw, f"{field}.part_radii")
        )
    directions = None
    if spec.get("part_directions") is not None:
        directions = _directions(r, spec["part_directions"], f"{field}.part_directions", normal)
    elif part_radii is not None and not r.planar and part_radii[0] != part_radii[1]:
        raise FixtureFileError(
            "part_directions are needed when the two part radii differ",
            field=f"{field}.part_directions",
            expected="[[dx, dy, dz], [dx, dy, dz]] along part_radii",
        )
    tip = _read_tip(
        r, r.require(spec, "tip", field, "{radius: r} or {radii: [r1, r2]}"), f"{field}.tip"
    )
    if ctx["needs_material"]:
        material = get_material(
            r.require(spec, "material", field, "a material name, rigid or {E, nu}"),
            field=f"{field}.material",
        )
    else:
        material = get_material(spec.get("material", RIGID), field=f"{field}.material")
    role = r.choice(spec.get("role", Role.LOCATOR), f"{field}.role", Role.values())
    clamp = role == Role.CLAMP
    raw_stiffness = spec.get("stiffness")
    clamp_stiffness = _optional_positive(r, spec, "clamp_stiffness", "stiffness", field)
    if clamp and raw_stiffness is not None and ctx["models"] == (Model.HERTZ,):
        # a Hertz clamp has no contact spring of its own: stiffness: is its clamp spring
        if clamp_stiffness is not None:
            raise FixtureFileError(
                "stiffness and clamp_stiffness both give the clamp's spring",
                field=f"{field}.stiffness",
                value=raw_stiffness,
                expected="one of them",
            )
        clamp_stiffness = r.positive(raw_stiffness, "stiffness", f"{field}.stiffness")
        raw_stiffness = None
    elif clamp and raw_stiffness is not None and clamp_stiffness is None:
        # with a linear or power model in use, stiffness: is the contact law, not a spring
        r.warnings.append(
            f"{field}.stiffness: read as the contact law of model "
            f"{'/'.join(m for m in ctx['models'] if m != Model.HERTZ)}; the clamp is "
            "force-controlled under Hertz (give clamp_stiffness: for a screw clamp's spring)"
        )
    stiffness = _read_stiffness(r, raw_stiffness, f"{field}.stiffness", ctx["models"])
    force = _optional_positive(r, spec, "force", "force", field)
    if clamp and force is None:
        raise FixtureFileError(
            "a clamp needs its force",
            field=f"{field}.force",
            expected="force: the clamp force, e.g. 800 N",
        )
    if not clamp and force is not None:
        raise FixtureFileError(
            "a locator's force follows from the clamps, gravity and loads; it is not given",
            field=f"{field}.force",
            value=spec["force"],
            expected="role: clamp for a fixel with a given force",
        )
    if not clamp and clamp_stiffness is not None:
        raise FixtureFileError(
            "only a clamp has a clamp spring",
            field=f"{field}.clamp_stiffness",
            value=spec["clamp_stiffness"],
            expected="support_stiffness for a locator's body",
        )
    tolerance = None
    if spec.get("tolerance") is not None:
        if clamp:
            raise FixtureFileError(
                "a clamp does not locate the part: only a locator has a locating tolerance",
                field=f"{field}.tolerance",
                value=spec["tolerance"],
                expected="tolerance: on locators (role: locator)",
            )
        tolerance = r.positive(spec["tolerance"], "length", f"{field}.tolerance", allow_zero=True)
    friction = None
    if spec.get("friction") is not None:
        friction = r.positive(
            spec["friction"], "dimensionless", f"{field}.friction", allow_zero=True
        )
    stiffness_t = _optional_positive(r, spec, "stiffness_t", "stiffness", field)
    if stiffness_t is not None and friction is None and ctx["friction"] is None:
        raise FixtureFileError(
            "stiffness_t is a frictional contact's tangential stiffness: the contact has "
            "no friction",
            field=f"{field}.stiffness_t",
            value=spec["stiffness_t"],
            expected="friction: mu on the fixel (or the fixture's friction:) with it",
        )
    return Fixel(
        name=name,
        point=point,
        tip=tip,
        material=material,
        normal=normal,
        part_radii=part_radii,
        part_directions=directions,
        stiffness=stiffness,
        role=role,
        force=force,
        support_stiffness=_optional_positive(r, spec, "support_stiffness", "stiffness", field),
        clamp_stiffness=clamp_stiffness,
        tolerance=tolerance,
        friction=ctx["friction"] if friction is None else friction,
        stiffness_t=stiffness_t,
    )


def _optional_positive(
    r: _Reader, spec: dict, key: str, dimension: str, field: str
) -> float | None:
    """An optional quantity > 0 at ``field.key`` (None when absent or null)."""
    if spec.get(key) is None:
        return None
    return r.positive(spec[key], dimension, f"{field}.{key}")


def _snap_point(r: _Reader, value: Mapping, field: str, ctx: dict) -> np.ndarray:
    """``point: {near: [x, y, z], face: n}``: the part's surface point nearest to ``near``
    (on face ``n`` if given), snapped while the file is read (logged; a warning when
    ``near`` is farther from the part than a plain point may be)."""
    spec = r.mapping(value, field, "point_snap")
    near = r.point(
        r.require(spec, "near", field, "near: [x, y, z], a point near the part"), f"{field}.near"
    )
    if ctx["locator"] is None:
        raise FixtureFileError(
            "point: {near: ...} snaps onto the part's shape, mesh or STEP file, and this "
            "part has none",
            field=f"{field}.near",
            value=dict(value),
            expected="a point [x, y, z], or part.shape / part.mesh / part.step",
        )
    from fixstiff.geometry.snap import snap

    face = spec.get("face")
    found = snap(ctx["locator"], near, face=face, field=field)
    q, unit, moved = found.surface.point, ctx["unit"], found.surface.distance
    note = (
        f"{field}: snapped to {format_point(q, unit)} on {found.where}, "
        f"{format_length(moved, unit)} from near"
    )
    log.info("%s", note)
    if moved > DEFAULT.on_surface * ctx["locator"].characteristic_length:
        # farther than a plain point may be: the designer should see where it went
        r.warnings.append(note)
    return np.array(q, dtype=float)


def _mode_keys(r: _Reader, spec: dict, field: str) -> None:
    """Refuse the 3-D-only keys in a planar fixture and the planar-only ones in 3-D."""
    wrong = ("part_radii", "part_directions") if r.planar else ("part_radius",)
    for key in wrong:
        if key in spec:
            use = "part_radius (one number)" if r.planar else "part_radii: [r1, r2]"
            mode = "a planar" if r.planar else "a 3-D"
            raise FixtureFileError(
                f"{key} is not used in {mode} fixture",
                field=f"{field}.{key}",
                value=spec[key],
                expected=use,
            )


def _read_stiffness(
    r: _Reader, value: Any, field: str, models: tuple[str, ...]
) -> float | tuple[float, float] | None:
    """Linear: kappa [N/m]; power: ``{c, p}``. Checked against every model in use."""
    needs = [m for m in models if m != "hertz"]
    if value is None:
        if needs:
            want = "kappa in N/m" if needs[0] == "linear" else "{c: ..., p: ...}"
            raise FixtureFileError(
                f"missing field 'stiffness' (model {needs[0]})", field=field, expected=want
            )
        return None
    if isinstance(value, Mapping):
        spec = r.mapping(value, field, "power_stiffness")
        c = r.positive(
            r.require(spec, "c", field, "c: coefficient in N/m^p"),
            "dimensionless",
            f"{field}.c",
            kind="power_coefficient",
        )
        p = parse_quantity(
            r.require(spec, "p", field, "p: exponent >= 1"),
            "dimensionless",
            field=f"{field}.p",
            kind="exponent",
        )
        if not p >= 1:
            raise FixtureFileError(
                f"must be >= 1, got {spec['p']!r}",
                field=f"{field}.p",
                value=spec["p"],
                expected="an exponent p >= 1",
            )
        out: float | tuple[float, float] = (c, p)
    else:
        out = r.positive(value, "stiffness", field)
    for m in needs:
        if (m == "linear") != (not isinstance(out, tuple)):
            want = "a spring stiffness kappa in N/m" if m == "linear" else "{c: ..., p: ...}"
            raise FixtureFileError(
                f"model {m} takes {want}", field=field, value=value, expected=want
            )
    return out


def _read_loads(r: _Reader, value: Any, origin: np.ndarray) -> tuple[Load, ...]:
    if value is None:
        return ()
    items = r.sequence(value, "loads", "a list of {name, wrench} or {name, force, at}")
    n = 3 if r.planar else 6
    dims = ("force", "force", "torque") if r.planar else ("force",) * 3 + ("torque",) * 3
    loads = []
    for i, item in enumerate(items):
        field = f"loads[{i}]"
        spec = r.mapping(item, field, "load")
        name = (
            r.string(spec["name"], f"{field}.name")
            if spec.get("name") is not None
            else f"load{i + 1}"
        )
        if "force" in spec or "at" in spec or "torque" in spec:
            loads.append(_point_load(r, spec, field, name, origin))
            continue
        raw = r.require(
            spec, "wrench", field, "[Fx, Fy, Tz]" if r.planar else "[Fx, Fy, Fz, Tx, Ty, Tz]"
        )
        if not isinstance(raw, list) or len(raw) != n:
            parse_vector(raw, n, "force", field=f"{field}.wrench")  # raises: shape is wrong
        wrench = np.array(
            [
                parse_quantity(x, d, field=f"{field}.wrench[{j}]")
                for j, (x, d) in enumerate(zip(raw, dims))
            ]
        )
        loads.append(Load(name, wrench))
    _unique([ld.name for ld in loads], "loads", "load")
    return tuple(loads)


def _point_load(r: _Reader, spec: dict, field: str, name: str, origin: np.ndarray) -> Load:
    """``{force: [..], at: [..], torque: ..}``: a force at a point, e.g. at the tool tip."""
    if "wrench" in spec:
        raise FixtureFileError(
            "a load is either a wrench about the origin or a force at a point, not both",
            field=f"{field}.wrench",
            value=spec["wrench"],
            expected="wrench: [...] alone, or force: [...] with at: [...] (and torque:)",
        )
    n = 2 if r.planar else 3
    raw = r.require(spec, "force", field, "force: [Fx, Fy(, Fz)] with at: [x, y(, z)]")
    force = _to3(parse_vector(raw, n, "force", field=f"{field}.force"))
    at = origin if spec.get("at") is None else r.point(spec["at"], f"{field}.at")
    torque = np.zeros(3)
    if spec.get("torque") is not None:
        if r.planar:
            torque[2] = parse_quantity(spec["torque"], "torque", field=f"{field}.torque")
        else:
            torque = parse_vector(spec["torque"], 3, "torque", field=f"{field}.torque")
    load = Load.at_point(name, force, at, torque, origin)
    if r.planar:
        return Load(name, load.wrench[[0, 1, 5]])
    return load


def _unique(names: list[str], field: str, what: str) -> None:
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in seen:
            raise FixtureFileError(
                f"duplicate {what} name {name!r} (also {field}[{seen[name]}])",
                field=f"{field}[{i}].name",
                value=name,
                expected=f"a unique name per {what}",
            )
        seen[name] = i


# -------------------------------------------------------------------------- requirements


def parse_requirements(
    value: Any,
    *,
    load_names: list[str] | tuple[str, ...] | None = None,
    field: str = "requirements",
    source_map: SourceMap | None = None,
) -> dict:
    """Read the ``requirements:`` section of ``fixstiff check``.

    Parameters
    ----------
    value : mapping
        The raw section (values may be unit strings).
    load_names : sequence of str, optional
        Names of the fixture's load cases; per-load ``max_deflection`` keys must be
        among them.
    field : str
        Path of the section, for error messages.
    source_map : SourceMap, optional
        Used to locate unknown keys; default: they are reported at ``<command line>``
        (the rules given as flags).

    Returns
    -------
    dict
        Only the keys given, SI values: ``stability`` str, ``min_scaled_eigenvalue``
        float, ``max_deflection`` float [m] or dict load -> float [m],
        ``max_pressure_ratio`` float, ``hertz_valid`` bool, ``stable_over_preload``
        (2,) float [N], ``model_independent`` list of str, ``deterministic_location``
        bool, ``max_locating_error`` float [m], ``min_slip_margin`` float, ``no_slip``
        float.
    """
    r = _Reader(source_map or SourceMap(COMMAND_LINE), Path.cwd())
    spec = r.mapping(value, field, "requirements")
    out: dict[str, Any] = {}
    for key, raw in spec.items():
        if raw is None:  # optional fields may be written as null: rule not given
            continue
        out[key] = _REQUIREMENT_READERS[key](r, raw, f"{field}.{key}", load_names)
    return out


def _req_stability(r: _Reader, raw: Any, field: str, _loads: Any) -> str:
    return r.choice(raw, field, STABILITY_REQUIREMENTS)


def _req_min_eig(r: _Reader, raw: Any, field: str, _loads: Any) -> float:
    return r.positive(raw, "dimensionless", field, allow_zero=True)


def _req_deflection(r: _Reader, raw: Any, field: str, loads: Any) -> float | dict:
    if not isinstance(raw, Mapping):
        return r.positive(raw, "length", field)
    if not raw:
        raise FixtureFileError(
            "needs at least one load name", field=field, expected="{load name: limit}"
        )
    out = {}
    for name, limit in raw.items():
        if loads is not None and name not in loads:
            close = difflib.get_close_matches(str(name), list(loads), n=1)
            err = FixtureFileError(
                f"no load case named {name!r}",
                field=f"{field}.{name}",
                value=name,
                expected=f"one of {', '.join(loads) or '(none)'}",
                hint=f"did you mean {close[0]!r}?" if close else None,
            )
            raise err.located(r.smap.key_location(f"{field}.{name}"))
        out[str(name)] = r.positive(limit, "length", f"{field}.{name}")
    return out


def _req_pressure(r: _Reader, raw: Any, field: str, _loads: Any) -> float:
    if raw is True:
        return 1.0
    return r.positive(raw, "dimensionless", field)


def _req_hertz(r: _Reader, raw: Any, field: str, _loads: Any) -> bool:
    return r.boolean(raw, field)


def _req_preload_range(r: _Reader, raw: Any, field: str, _loads: Any) -> np.ndarray:
    f = parse_vector(raw, 2, "force", field=field, size=True)
    if not 0 < f[0] < f[1]:
        raise FixtureFileError(
            f"expected 0 < f_min < f_max, got {raw!r}",
            field=field,
            value=raw,
            expected="[f_min, f_max] with 0 < f_min < f_max",
        )
    return f


def _req_models(r: _Reader, raw: Any, field: str, _loads: Any) -> list[str]:
    items = r.sequence(raw, field, f"a list of models ({Model.choices()})")
    models = [r.choice(m, f"{field}[{i}]", Model.values()) for i, m in enumerate(items)]
    if not models or len(set(models)) != len(models):
        raise FixtureFileError(
            "expected distinct model names",
            field=field,
            value=raw,
            expected=f"e.g. [hertz, linear]; models: {', '.join(Model.values())}",
        )
    return models


def _req_contact_force(r: _Reader, raw: Any, field: str, _loads: Any) -> float | dict:
    if not isinstance(raw, Mapping):
        return r.positive(raw, "force", field)
    spec = r.mapping(raw, field, "min_contact_force")
    f = r.positive(
        r.require(spec, "fraction", field, "{fraction: 0.1}"), "dimensionless", f"{field}.fraction"
    )
    if not f < 1.0:
        raise FixtureFileError(
            f"must be < 1, got {spec['fraction']!r}",
            field=f"{field}.fraction",
            value=spec["fraction"],
            expected="a fraction 0 < f < 1 of the clamped force",
        )
    return {"fraction": f}


def _req_clamping(r: _Reader, raw: Any, field: str, _loads: Any) -> float:
    return r.positive(raw, "length", field)


def _safety_factor(
    r: _Reader, raw: Any, field: str, example: str, most: float = math.inf, why: str = ""
) -> float:
    """A factor >= 1 (``true`` meaning 1) on every load, at most ``most``."""
    factor = 1.0 if raw is True else r.positive(raw, "dimensionless", field)
    if not 1.0 <= factor <= most:
        bound = ">= 1" if math.isinf(most) else f"between 1 and {most:g}"
        raise FixtureFileError(
            f"a safety factor must be {bound}, got {raw!r}",
            field=field,
            value=raw,
            expected=f"a factor >= 1 on every load, e.g. {example} (true: 1){why}",
        )
    return factor


def _req_lift_off(r: _Reader, raw: Any, field: str, _loads: Any) -> float:
    from fixstiff.response import MAX_LOAD_FACTOR

    why = f"; lift-off is searched up to {MAX_LOAD_FACTOR:g} x"
    return _safety_factor(r, raw, field, "1.5", MAX_LOAD_FACTOR, why)


def _req_slip_margin(r: _Reader, raw: Any, field: str, _loads: Any) -> float:
    m = r.positive(raw, "dimensionless", field, allow_zero=True)
    if not m < 1.0:
        raise FixtureFileError(
            f"a slip margin is below 1, got {raw!r}",
            field=field,
            value=raw,
            expected="a margin 0 <= m < 1 of 1 - |f_t| / (mu f_n), e.g. 0.3",
        )
    return m


def _req_no_slip(r: _Reader, raw: Any, field: str, _loads: Any) -> float:
    return _safety_factor(r, raw, field, "2")


def _req_deterministic(r: _Reader, raw: Any, field: str, _loads: Any) -> bool:
    return r.boolean(raw, field)


def _req_locating_error(r: _Reader, raw: Any, field: str, _loads: Any) -> float:
    return r.positive(raw, "length", field)


_REQUIREMENT_READERS = {
    "stability": _req_stability,
    "min_scaled_eigenvalue": _req_min_eig,
    "max_deflection": _req_deflection,
    "max_pressure_ratio": _req_pressure,
    "hertz_valid": _req_hertz,
    "stable_over_preload": _req_preload_range,
    "model_independent": _req_models,
    "min_contact_force": _req_contact_force,
    "max_clamping_displacement": _req_clamping,
    "no_lift_off": _req_lift_off,
    "min_slip_margin": _req_slip_margin,
    "no_slip": _req_no_slip,
    "deterministic_location": _req_deterministic,
    "max_locating_error": _req_locating_error,
}


# ------------------------------------------------------------------------------- top level


def _apply_overrides(data: dict, overrides: Mapping[str, Any] | None, smap: SourceMap) -> dict:
    if not overrides:
        return data
    data = dict(data)
    for key, value in overrides.items():
        if key not in OVERRIDE_KEYS:
            raise FixtureFileError(
                f"unknown override {key!r}",
                field=key,
                value=value,
                expected=f"one of {', '.join(OVERRIDE_KEYS)}",
            ).located(Location(COMMAND_LINE))
        if value is None:
            continue
        if key == "forces":
            data["preload"] = {"forces": list(np.atleast_1d(value).tolist())}
            smap.override("preload")
        else:
            data[key] = value
            smap.override(key)
    return data


def _used_models(r: _Reader, data: dict, model: str) -> tuple[str, ...]:
    """The fixture's model plus those of ``requirements.model_independent``."""
    req = data.get("requirements")
    extra: list[str] = []
    if isinstance(req, Mapping) and req.get("model_independent") is not None:
        extra = _req_models(r, req["model_independent"], "requirements.model_independent", None)
    return tuple(dict.fromkeys([model, *extra]))


def _build(data: Any, r: _Reader, name: str) -> tuple[Fixture, dict, StudySpec | None]:
    data = r.mapping(data, "", "fixture")
    model, r.planar, curvature = _read_model(r, data)
    models = _used_models(r, data, model)
    part_spec = data.get("part")
    part, part_raw = _read_part(r, part_spec, "hertz" in models)
    located = part.shape is not None or part.mesh is not None
    locator = part.surface
    r.length_unit = _part_unit(r, locator, part_raw)
    ctx = {
        "located": located,
        "needs_material": "hertz" in models,
        "models": models,
        "locator": locator,
        "unit": r.length_unit,
        "friction": None
        if data.get("friction") is None
        else r.positive(data["friction"], "dimensionless", "friction", allow_zero=True),
    }
    fixels_raw = r.sequence(
        r.require(data, "fixels", "", "a list of fixels"), "fixels", "a list of fixels"
    )
    fixels = tuple(_read_fixel(r, fx, i, ctx) for i, fx in enumerate(fixels_raw))
    fixels = _default_tolerance(r, data, fixels)
    _unique([fx.name for fx in fixels], "fixels", "fixel")
    gravity = _read_gravity(r, data, part_raw)
    _check_counts(r, fixels, part, gravity)
    preload, forces = _read_preload(r, data.get("preload"), len(fixels))
    loads = _read_loads(r, data.get("loads"), np.asarray(part.origin, float))
    requirements = (
        {}
        if data.get("requirements") is None
        else parse_requirements(
            data["requirements"], load_names=[ld.name for ld in loads], source_map=r.smap
        )
    )
    fixture = Fixture(
        part=part,
        fixels=fixels,
        model=model,
        planar=r.planar,
        preload=preload,
        forces=forces,
        gravity=gravity,
        loads=loads,
        name=r.string(data["name"], "name") if data.get("name") is not None else name,
        k_c=None if data.get("k_c") is None else r.positive(data["k_c"], "stiffness", "k_c"),
        l_c=None if data.get("l_c") is None else r.positive(data["l_c"], "length", "l_c"),
        curvature=curvature,
    )
    study = None
    if data.get("study") is not None:
        from fixstiff.io.study_spec import parse_study

        study = parse_study(r, data["study"], fixture)
    return fixture, requirements, study


def _default_tolerance(r: _Reader, data: dict, fixels: tuple[Fixel, ...]) -> tuple[Fixel, ...]:
    """``locating_tolerance:`` for every locator without its own ``tolerance:``."""
    if data.get("locating_tolerance") is None:
        return fixels
    t = r.positive(data["locating_tolerance"], "length", "locating_tolerance", allow_zero=True)
    return tuple(
        replace(fx, tolerance=t) if not fx.is_clamp and fx.tolerance is None else fx
        for fx in fixels
    )


def _check_counts(
    r: _Reader, fixels: tuple[Fixel, ...], part: Part, gravity: np.ndarray | None
) -> None:
    if gravity is not None and part.mass is None:
        raise FixtureFileError(
            "gravity needs the part's mass", field="part.mass", expected="part.mass in kg"
        )
    if gravity is None and part.mass is not None:
        r.warnings.append("part.mass is given without gravity: no gravity terms are added")
    least = 1 if gravity is not None and np.any(gravity) else 2
    if len(fixels) < least:
        raise FixtureFileError(
            f"{len(fixels)} fixel(s) cannot hold the part in equilibrium",
            field="fixels",
            expected=f"at least {least} fixels"
            + ("" if least == 1 else " (one contact force cannot balance)"),
        )


def parse_fixture(
    text: str,
    *,
    filename: str = "<string>",
    base_dir: str | Path | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> FixtureDocument:
    """Parse fixture-file text.

    Parameters
    ----------
    text : str
        The YAML text.
    filename : str
        Name used in error messages (and the default fixture name, its stem).
    base_dir : str or Path, optional
        Directory that relative mesh paths refer to (default: the current directory).
    overrides : mapping, optional
        Values that replace the file's (CLI flags): ``model``, ``preload``, ``forces``,
        ``k_c``, ``l_c``, ``curvature``; numbers are SI, strings may carry units.

    Returns
    -------
    FixtureDocument

    Raises
    ------
    FixstiffError
        :class:`~fixstiff.errors.FixtureFileError` (or a more specific subclass:
        ``UnitError``, ``MaterialError``, ``GeometryError``, ``MeshError``), always with a
        location in the file.
    """
    data, smap = _compose(text, filename)
    r = _Reader(smap, Path(base_dir) if base_dir is not None else Path.cwd())
    stem = "" if filename.startswith("<") else Path(filename).stem
    try:
        data = _apply_overrides(data, overrides, smap) if isinstance(data, dict) else data
        fixture, requirements, study = _build(data, r, stem)
    except FixstiffError as err:
        if err.location is None:
            err.located(smap.location(err.field))
        raise
    return FixtureDocument(
        fixture, requirements, filename, smap, r.warnings, r.length_unit, tuple(r.inputs), study
    )


def load_fixture(
    path: str | Path, *, overrides: Mapping[str, Any] | None = None
) -> FixtureDocument:
    """Read a fixture file.

    Parameters
    ----------
    path : str or Path
        The YAML file; relative mesh paths refer to its directory.
    overrides : mapping, optional
        As for :func:`parse_fixture`.

    Returns
    -------
    FixtureDocument
    """
    p = Path(path)
    try:
        with open(p, "rb") as fh:  # bounded: /dev/zero or a 10 GB file must not be read
            raw = fh.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise FixtureFileError(
            f"no such fixture file: {p}", value=str(p), expected="a YAML fixture file"
        ).located(Location(str(p))) from None
    except OSError as err:
        raise FixtureFileError(
            f"cannot read the fixture file: {err.strerror or err}", value=str(p)
        ).located(Location(str(p))) from None
    if len(raw) > MAX_FILE_BYTES:
        raise FixtureFileError(
            "the fixture file is too large for a fixture",
            value=str(p),
            expected=f"at most {MAX_FILE_BYTES // 2**20} MiB (meshes go in mesh files)",
        ).located(Location(str(p)))
    return parse_fixture(
        _decode(raw, str(path)), filename=str(path), base_dir=p.parent, overrides=overrides
    )


def _decode(raw: bytes, filename: str) -> str:
    """UTF-8 text of a fixture file; a byte that is not UTF-8 is named at its line:column."""
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        start = raw.rfind(b"\n", 0, err.start) + 1
        line = raw.count(b"\n", 0, err.start) + 1
        column = len(raw[start : err.start].decode("utf-8", errors="replace")) + 1
        raise FixtureFileError(
            f"byte 0x{raw[err.start]:02x} is not UTF-8 text ({err.reason})",
            value=raw[err.start : err.end],
            expected="a UTF-8 text file",
            hint="save the file as UTF-8 (a Latin-1 or Windows-1252 editor wrote this byte)",
        ).located(Location(filename, line, column)) from None
