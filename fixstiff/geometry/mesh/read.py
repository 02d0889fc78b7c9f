"""Mesh files to arrays: STL, OBJ and OFF are read here; PLY, GLB and glTF by trimesh.

Each path is one whose imports fixstiff declares (numpy, scipy, trimesh and what trimesh
itself requires): trimesh's STL/OBJ/OFF loaders are not used because on a damaged or
non-UTF-8 file they reach ``charset_normalizer`` (an optional trimesh dependency), and
because trimesh's OBJ loader accepts face index 0 (OBJ indices start at 1).  Other
formats are refused by name; tests/test_imports.py runs every reader, on good and on
damaged files, with undeclared modules made unimportable.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fixstiff.errors import MeshError
from fixstiff.geometry.mesh.arrays import INDEX

#: File suffixes and their readers ("trimesh": read by trimesh).
FORMATS = {
    ".stl": "stl",
    ".obj": "obj",
    ".off": "off",
    ".ply": "trimesh",
    ".glb": "trimesh",
    ".gltf": "trimesh",
}
EXPECTED = "a mesh file: " + ", ".join(s.lstrip(".").upper() for s in FORMATS)


def read_mesh_file(path: Path, field: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) float64 [file units] and faces (m, 3) int32 of a mesh file.

    Raises
    ------
    MeshError
        Missing, empty, unsupported, damaged file; no triangles; bad indices; non-finite
        coordinates.
    """
    if not path.is_file():
        raise MeshError("mesh file not found", field=field, value=str(path), expected=EXPECTED)
    if path.stat().st_size == 0:
        raise MeshError("mesh file is empty", field=field, value=str(path), expected=EXPECTED)
    kind = FORMATS.get(path.suffix.lower())
    if kind is None:
        raise MeshError(
            f"unsupported mesh format '{path.suffix}'",
            field=field,
            value=str(path),
            expected=EXPECTED,
            hint="export the part as STL (binary), OBJ or PLY",
        )
    if kind == "stl":
        from fixstiff.geometry.mesh.stl import read_stl

        vertices, faces = read_stl(path, field)
    elif kind == "obj":
        vertices, faces = _read_obj(path.read_bytes(), path, field)
    elif kind == "off":
        vertices, faces = _read_off(path.read_bytes(), path, field)
    else:
        vertices, faces = _read_trimesh(path, field)
    if len(faces) == 0:
        raise MeshError("file holds no triangles", field=field, value=str(path), expected=EXPECTED)
    if not np.all(np.isfinite(vertices)):
        raise MeshError(
            "mesh has non-finite vertex coordinates",
            field=field,
            value=str(path),
            expected="finite coordinates",
        )
    return vertices, faces


def _json_text(path: Path) -> bytes:
    """The JSON of a glTF file, or of a GLB file's first chunk (12-byte header, then
    chunks of uint32 length, uint32 type, data: glTF 2.0 specification, section 4.4)."""
    data = path.read_bytes()
    if path.suffix.lower() == ".gltf":
        return data
    if len(data) < 20 or data[:4] != b"glTF":
        return b""  # not a GLB: trimesh says so
    length = int.from_bytes(data[12:16], "little")
    return data[20 : 20 + length]


def _read_trimesh(path: Path, field: str) -> tuple[np.ndarray, np.ndarray]:
    if path.suffix.lower() in (".gltf", ".glb"):
        # trimesh decodes non-UTF-8 text through charset_normalizer (not a dependency);
        # glTF's JSON is UTF-8 by its specification
        try:
            _json_text(path).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise MeshError(
                f"glTF JSON is not UTF-8 text (byte {exc.start} of it)",
                field=field,
                value=str(path),
                expected="a glTF/GLB file (UTF-8 JSON)",
            ) from exc
    import trimesh  # ~0.3 s on top of scipy: only for the formats read by trimesh

    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise MeshError(
            f"cannot read mesh file: {exc}", field=field, value=str(path), expected=EXPECTED
        ) from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshError("file holds no triangles", field=field, value=str(path), expected=EXPECTED)
    vertices = np.asarray(loaded.vertices, dtype=float)
    faces = np.asarray(loaded.faces, dtype=np.int64)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(
            "mesh faces refer to vertices that do not exist",
            field=field,
            value=str(path),
            expected=EXPECTED,
        )
    return vertices, faces.astype(INDEX)


def _number(token: bytes, path: Path, field: str, line: int, what: str) -> float:
    try:
        return float(token)
    except ValueError:
        raise MeshError(
            f"line {line}: {what} '{token.decode('ascii', 'replace')}' is not a number",
            field=field,
            value=str(path),
            expected="numbers",
        ) from None


def _index(token: bytes, path: Path, field: str, line: int) -> int:
    try:
        return int(token.split(b"/", 1)[0])
    except ValueError:
        raise MeshError(
            f"line {line}: face vertex '{token.decode('ascii', 'replace')}' is not an index",
            field=field,
            value=str(path),
            expected="f i j k with vertex indices (1-based; negative counts back)",
        ) from None


def _read_obj(data: bytes, path: Path, field: str) -> tuple[np.ndarray, np.ndarray]:
    """Wavefront OBJ: ``v x y z`` and ``f i j k ...`` (``i``, ``i/t``, ``i/t/n``, ``i//n``;
    1-based, negative from the last vertex so far); polygons are split into triangle
    fans; every other statement (normals, texture coordinates, groups, materials, lines)
    is ignored."""
    coords: list[tuple[float, float, float]] = []
    triangles: list[tuple[int, int, int]] = []
    for number, raw in enumerate(data.splitlines(), start=1):
        line = raw.split(b"#", 1)[0].split()
        if not line:
            continue
        if line[0] == b"v":
            if len(line) < 4:
                raise MeshError(
                    f"line {number}: a vertex needs x y z",
                    field=field,
                    value=str(path),
                    expected="v x y z",
                )
            x, y, z = (_number(t, path, field, number, "vertex coordinate") for t in line[1:4])
            coords.append((x, y, z))
        elif line[0] == b"f":
            ids = []
            for token in line[1:]:
                i = _index(token, path, field, number)
                if i == 0:
                    raise MeshError(
                        f"line {number}: face index 0 (OBJ indices start at 1)",
                        field=field,
                        value=str(path),
                        expected="1-based vertex indices (or negative, counting back)",
                    )
                k = i - 1 if i > 0 else len(coords) + i
                if k < 0:
                    raise MeshError(
                        f"line {number}: face index {i} counts back past the first vertex",
                        field=field,
                        value=str(path),
                        expected=f"-1 to -{len(coords)} here",
                    )
                ids.append(k)
            if len(ids) < 3:
                raise MeshError(
                    f"line {number}: a face needs at least 3 vertices",
                    field=field,
                    value=str(path),
                    expected="f i j k",
                )
            triangles.extend((ids[0], ids[j], ids[j + 1]) for j in range(1, len(ids) - 1))
    vertices = np.array(coords, dtype=float).reshape(-1, 3)
    faces = np.array(triangles, dtype=np.int64).reshape(-1, 3)
    if len(faces) and faces.max() >= len(vertices):
        raise MeshError(
            f"face index {int(faces.max()) + 1} but the file has {len(vertices)} vertices",
            field=field,
            value=str(path),
            expected=f"indices 1 to {len(vertices)}",
        )
    return vertices, faces.astype(INDEX)


def _read_off(data: bytes, path: Path, field: str) -> tuple[np.ndarray, np.ndarray]:
    """Object File Format: ``OFF`` (or ``COFF``, ``NOFF``, ...), ``nv nf ne``, ``nv``
    vertex lines (x y z first), ``nf`` face lines ``n i1 ... in`` (0-based; colours after
    the indices are ignored).  Polygons are split into triangle fans."""
    lines = [
        (k, ln.split())
        for k, raw in enumerate(data.splitlines(), start=1)
        if (ln := raw.split(b"#", 1)[0]).strip()
    ]
    expected = "OFF, nv nf ne, nv lines x y z, nf lines n i1 ... in"
    if not lines or not lines[0][1][0].upper().endswith(b"OFF"):
        raise MeshError(
            "not an OFF file: it does not start with 'OFF'",
            field=field,
            value=str(path),
            expected=expected,
        )
    head = lines[0][1][1:] or (lines[1][1] if len(lines) > 1 else [])
    body = lines[1:] if lines[0][1][1:] else lines[2:]
    counts = [_number(t, path, field, lines[0][0], "count") for t in head[:2]]
    if len(counts) < 2 or any(c < 0 or c != int(c) for c in counts):
        raise MeshError(
            "OFF header needs the vertex and face counts",
            field=field,
            value=str(path),
            expected=expected,
        )
    nv, nf = int(counts[0]), int(counts[1])
    if len(body) < nv + nf:
        raise MeshError(
            f"truncated OFF: header says {nv} vertices and {nf} faces, the file holds "
            f"{len(body)} lines after it",
            field=field,
            value=str(path),
            expected=expected,
        )
    coords = []
    for number, tokens in body[:nv]:
        if len(tokens) < 3:
            raise MeshError(f"line {number}: a vertex needs x y z", field=field, value=str(path))
        coords.append([_number(t, path, field, number, "vertex coordinate") for t in tokens[:3]])
    triangles: list[tuple[int, int, int]] = []
    for number, tokens in body[nv : nv + nf]:
        n = int(_number(tokens[0], path, field, number, "vertex count"))
        if n < 3 or len(tokens) < n + 1:
            raise MeshError(
                f"line {number}: a face needs a count n >= 3 and n vertex indices",
                field=field,
                value=str(path),
                expected=expected,
            )
        ids = [_index(t, path, field, number) for t in tokens[1 : n + 1]]
        if min(ids) < 0 or max(ids) >= nv:
            raise MeshError(
                f"line {number}: face index out of range",
                field=field,
                value=str(path),
                expected=f"0-based indices 0 to {nv - 1}",
            )
        triangles.extend((ids[0], ids[j], ids[j + 1]) for j in range(1, n - 1))
    vertices = np.array(coords, dtype=float).reshape(-1, 3)
    return vertices, np.array(triangles, dtype=INDEX).reshape(-1, 3)
