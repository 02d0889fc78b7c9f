"""Write a fixture file with some fixels moved: the optimiser's best layout.

The new file is the original *text* with only the moved fixels' ``point:`` values
replaced (and relative part paths re-based when the new file lives elsewhere), so its
comments, anchors, order, units and every other section -- ``optimize:`` included --
stay as written.  The YAML is composed (never constructed) to find each value's span.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import yaml

from fixstiff.errors import FixtureFileError, Location

#: Significant digits of a written coordinate in millimetres: 1 nm or finer up to 1 m.
DIGITS = 10


def format_point(point: np.ndarray, planar: bool) -> str:
    """``[x mm, y mm, z mm]`` (planar ``[x mm, y mm]``) of a point [m], in flow style."""
    p = np.asarray(point, float)[: 2 if planar else 3] * 1e3
    return "[" + ", ".join(f"{v + 0.0:.{DIGITS}g} mm" for v in p) + "]"


def _item(node: yaml.Node, key: str) -> tuple[yaml.Node, yaml.Node] | None:
    """(key node, value node) of ``key`` in a mapping node (not through merge keys)."""
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            if isinstance(k, yaml.ScalarNode) and k.value == key:
                return k, v
    return None


def _entry(node: yaml.Node, key: str) -> yaml.Node | None:
    found = _item(node, key)
    return None if found is None else found[1]


def _count(node: yaml.Node, seen: dict[int, int]) -> None:
    seen[id(node)] = seen.get(id(node), 0) + 1
    if seen[id(node)] > 1:
        return
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            _count(k, seen)
            _count(v, seen)
    elif isinstance(node, yaml.SequenceNode):
        for v in node.value:
            _count(v, seen)


def _span(text: str, node: yaml.Node) -> tuple[int, int]:
    """Start and end of a node's text, without the whitespace (and comments' line ends)
    a block node's end mark runs over."""
    start, end = node.start_mark.index, node.end_mark.index
    while end > start and text[end - 1] in " \t\r\n":
        end -= 1
    return start, end


def rewrite(
    text: str,
    filename: str,
    points: Mapping[int, np.ndarray],
    *,
    planar: bool,
    source_dir: str | Path,
    target_dir: str | Path,
) -> str:
    """The fixture text with ``fixels[i].point`` replaced by ``points[i]`` [m].

    Parameters
    ----------
    text : str
        The original file's text.
    filename : str
        Its name, for messages.
    points : mapping of int -> (3,) float [m]
        Fixel index -> its new point.
    planar : bool
        Write 2-D points.
    source_dir, target_dir : path-like
        Directories of the original and the new file: a relative ``part.mesh`` or
        ``part.step`` is rewritten to stay the same file.

    Raises
    ------
    FixtureFileError
        A moved fixel's point is shared through a YAML alias or merge key (rewriting it
        would move other fixels too), located at the point.
    """
    root = yaml.compose(text, Loader=yaml.SafeLoader)
    assert root is not None  # parse_fixture read this text
    seen: dict[int, int] = {}
    _count(root, seen)
    fixels = _entry(root, "fixels")
    assert isinstance(fixels, yaml.SequenceNode)  # parse_fixture read this text
    edits: list[tuple[int, int, str]] = []
    for i, p in points.items():
        item = fixels.value[i]
        found = _item(item, "point")
        node = None if found is None else found[1]
        if (
            node is None
            or seen[id(item)] > 1
            or seen[id(node)] > 1
            or text[_span(text, node)[0]] in "&*"
        ):
            # at the fixel's own "point:" key (an alias's target is elsewhere)
            where = item if found is None else found[0]
            raise FixtureFileError(
                "this fixel's point comes through a YAML anchor, alias or merge key; "
                "the optimised point cannot be written without moving the others",
                field=f"fixels[{i}].point",
                expected="the point written out in the fixel itself",
            ).located(Location(filename, where.start_mark.line + 1, where.start_mark.column + 1))
        edits.append((*_span(text, node), format_point(p, planar)))
    edits += _part_paths(text, root, Path(source_dir), Path(target_dir))
    for start, end, new in sorted(edits, reverse=True):
        text = text[:start] + new + text[end:]
    return text


def _part_paths(
    text: str, root: yaml.Node, source: Path, target: Path
) -> list[tuple[int, int, str]]:
    part = _entry(root, "part")
    out = []
    for key in ("mesh", "step"):
        node = _entry(part, key) if part is not None else None
        if not isinstance(node, yaml.ScalarNode) or Path(node.value).is_absolute():
            continue
        if source.resolve() == target.resolve():
            continue
        new = os.path.relpath((source / node.value).resolve(), target.resolve())
        out.append((*_span(text, node), json.dumps(Path(new).as_posix())))
    return out
