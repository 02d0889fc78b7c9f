"""STL files, binary and ASCII, read here in full (no trimesh, no fallback loader).

A binary STL is an 80-byte header, a uint32 face count ``N`` and ``N`` 50-byte records, so
its size is exactly ``84 + 50 N``; anything else is either an ASCII STL (text starting with
``solid``) or a damaged file, refused with what is wrong ("truncated STL: header says N
faces, the file holds M").  Some binary exporters (SolidWorks) also start the header with
``solid``: the exact size decides first.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from fixstiff.errors import MeshError
from fixstiff.geometry.mesh.arrays import INDEX, blocks, mix, take_rows

_RECORD = np.dtype([("normal", "<f4", (3,)), ("v", "<f4", (3, 3)), ("attr", "<u2")])
#: New vertices split off runs of one top-bit value (:func:`_split_runs`) up to which the
#: vertices after them are moved up by a pass over all corners per new vertex (more:
#: through a table of all vertices).
_FEW_NEW = 8
#: Bytes looked at to tell text from binary data.
_SNIFF = 4096
#: Bytes that do not occur in text (control characters other than white space).
_CONTROL = bytes(range(9)) + bytes(range(14, 32)) + b"\x7f"

_FLOAT = rb"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
_VERTEX = rb"vertex\s+" + rb"\s+".join([_FLOAT] * 3)
#: One ASCII facet; the normal is not read (it is recomputed from the winding), so any
#: token is accepted there (some exporters write ``nan`` for degenerate faces).
_FACET = re.compile(
    rb"facet\s+normal\s+\S+\s+\S+\s+\S+\s+outer\s+loop\s+"
    + rb"\s+".join([_VERTEX] * 3)
    + rb"\s+endloop\s+endfacet\b",
    re.IGNORECASE,
)
#: What may stand between facets: white space and ``solid name`` / ``endsolid name`` lines.
_GAP = re.compile(rb"(?:\s+|(?:end)?solid\b[^\n]*)*", re.IGNORECASE)


def read_stl(path: Path, field: str) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of a binary or ASCII STL, bit-identical corners merged.

    Parameters
    ----------
    path : Path
    field : str
        Fixture-file field named in errors.

    Returns
    -------
    vertices : (n, 3) float64 [file units]
    faces : (m, 3) int32

    Raises
    ------
    MeshError
        Truncated or over-long binary STL, malformed or truncated ASCII STL, a text file
        that is not an STL, no triangles, non-finite coordinates.
    """
    size = path.stat().st_size
    with path.open("rb") as fh:
        head = fh.read(max(84, _SNIFF))
    count = int(np.frombuffer(head, dtype="<u4", count=1, offset=80)[0]) if size >= 84 else -1
    if count >= 0 and size == 84 + 50 * count:
        if count == 0:
            raise MeshError(
                "STL holds no triangles (its header says 0 faces)",
                field=field,
                value=str(path),
                expected="a mesh with triangles",
            )
        return _read_binary(path, count, field)
    text = _is_text(head)
    if text and head.lstrip()[:5].lower() == b"solid":
        return _read_ascii(path.read_bytes(), path, field)
    if size < 84:
        raise MeshError(
            f"truncated STL: {size} bytes, shorter than the 84-byte binary STL header",
            field=field,
            value=str(path),
            expected="a complete STL file",
        )
    if text:
        raise MeshError(
            "not an STL file: it is text but does not start with 'solid' (another format "
            "saved as .stl?)",
            field=field,
            value=str(path),
            expected="a binary STL, or an ASCII STL starting with 'solid'",
        )
    if size < 84 + 50 * count:
        whole, extra = divmod(size - 84, 50)
        part = f" and {extra} bytes of another" if extra else ""
        raise MeshError(
            f"truncated STL: header says {count} faces, the file holds {whole}{part}",
            field=field,
            value=str(path),
            expected="a complete STL file",
        )
    raise MeshError(
        f"STL header says {count} faces ({84 + 50 * count} bytes), but the file has {size} "
        "bytes: not a valid binary STL",
        field=field,
        value=str(path),
        expected="a binary STL of 84 + 50 x (faces) bytes",
    )


def _is_text(data: bytes) -> bool:
    """True when ``data`` holds no control bytes other than white space (binary float
    records almost always do)."""
    return len(data) > 0 and len(data.translate(None, _CONTROL)) == len(data)


def _read_binary(path: Path, count: int, field: str) -> tuple[np.ndarray, np.ndarray]:
    """Binary STL read straight into arrays (trimesh's reader is ~5x slower).

    STL repeats each shared vertex with identical floats, so corners are merged on their
    float32 bit patterns and only the unique vertices are converted to float64.  The
    vertices are numbered in the order their first corner appears in the file (as the
    ASCII, OBJ and OFF readers number them), so that every later pass over the faces
    reads the vertices nearly in order.  One sort finds the vertices: each corner's hash
    with its low bits replaced by the corner's index (``np.sort`` of plain integers is
    ~5x faster than an ``argsort``, and the index rides along; :func:`_merge_sorted`).
    Every corner is then compared with its vertex, so no hash collision can merge two
    corners: those that differ from it become vertices of their own
    (:func:`_split_runs`).
    """
    from fixstiff.geometry.mesh import arrays

    n = 3 * count
    corners = np.empty((n, 3), dtype=np.float32)
    packed = np.empty(n, dtype=np.uint64)
    index_bits = max(1, (n - 1).bit_length())
    low = np.uint64((1 << index_bits) - 1)
    per_block = arrays.BLOCK
    with path.open("rb") as fh:
        fh.seek(84)
        buf = bytearray(per_block * _RECORD.itemsize)
        for block in blocks(count):
            m = block.stop - block.start
            view = memoryview(buf)[: m * _RECORD.itemsize]
            if fh.readinto(view) != len(view):  # the file shrank while being read
                raise MeshError("STL file changed while being read", field=field, value=str(path))
            records = np.frombuffer(buf, dtype=_RECORD, count=m)
            rows = slice(3 * block.start, 3 * block.stop)
            c = corners[rows]
            # -0.0 -> 0.0; into the (m, 3, 3) view of the block: the records' field
            # cannot be reshaped to rows without a copy
            np.add(records["v"], np.float32(0.0), out=c.reshape(m, 3, 3))
            if not np.all(np.isfinite(c)):
                raise MeshError(
                    "mesh has non-finite vertex coordinates",
                    field=field,
                    value=str(path),
                    expected="finite coordinates",
                )
            p = packed[rows]
            np.bitwise_and(_corner_key(c), ~low, out=p)
            p |= np.arange(rows.start, rows.stop, dtype=np.uint64)
        del buf, records, view
    packed.sort()
    inverse, unique = _merge_sorted(corners, packed, index_bits)
    del packed, corners
    return unique.astype(float), inverse.reshape(-1, 3)


def _merge_sorted(
    corners: np.ndarray, packed: np.ndarray, index_bits: int
) -> tuple[np.ndarray, np.ndarray]:
    """Vertex of each corner (n,) int32 and the vertices (u, 3) float32, numbered in the
    order of their first corners, from the sorted ``packed`` keys (top hash bits, then
    the corner's index; consumed).

    A vertex is first a run of equal top bits: every copy of a corner has the same hash,
    so a run holds all of them, and its first key holds its first corner (the index is
    the key's low bits).  Marking those corners in a corner-sized mask numbers the runs
    in first-occurrence order by a running count, and takes the vertices out of the
    corners in order (no gather).  Two different corners alike in the top bits share a
    run (at 5M faces, 40 top bits: ~3 such pairs): every corner is compared with its
    run's first, bit for bit, and those that differ are split off
    (:func:`_split_runs`).
    """
    n = len(packed)
    new = np.empty(n, dtype=bool)
    new[0] = True
    shift = np.uint64(index_bits)
    for b in blocks(n - 1, 8):
        nxt = slice(b.start + 1, b.stop + 1)
        np.not_equal(packed[nxt] >> shift, packed[b] >> shift, out=new[nxt])
    np.bitwise_and(packed, np.uint64((1 << index_bits) - 1), out=packed)
    order = packed.view(np.int64)
    first = order[new]  # each run's first corner, runs in hash order
    is_first = np.zeros(n, dtype=bool)
    is_first[first] = True
    # one corner-sized buffer for three uses (each fresh one costs its page faults:
    # ~15 ms per 60 MB here): 1 + vertex number at the first corners (a running sum of
    # bytes: of bools it is ~2x slower), ...
    scratch = np.cumsum(is_first.view(np.uint8), dtype=INDEX)
    number = np.empty(len(first) + 1, dtype=INDEX)
    number[0] = -1
    number[1:] = scratch[first]  # 1 + each run's vertex, at 1 + the run's index
    number[1:] -= 1
    del first
    # ... 1 + the run of each sorted key, and the vertex of each corner
    np.cumsum(new.view(np.uint8), dtype=INDEX, out=scratch)
    del new
    vertex = number[scratch]
    del number
    inverse = scratch
    inverse[order] = vertex  # (order is a permutation: every entry written)
    del vertex, order
    unique = np.compress(is_first, corners, axis=0)  # in corner order: first occurrence
    bits = unique.view(np.uint32)
    wrong = []
    for b in blocks(n, 8):
        differ = take_rows(bits, inverse[b]) != corners[b].view(np.uint32)
        w = np.flatnonzero(differ[:, 0] | differ[:, 1] | differ[:, 2])
        if len(w):
            wrong.append(w + b.start)
    if not wrong:
        return inverse, unique
    return _split_runs(corners, inverse, is_first, np.concatenate(wrong))


def _split_runs(
    corners: np.ndarray, inverse: np.ndarray, is_first: np.ndarray, wrong: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The vertex of each corner and the vertices as :func:`_merge_sorted` returns
    them, from its ``inverse`` and ``is_first`` (the vertices' first corners; both
    updated) with the corners ``wrong`` (ascending), which differ from their runs' first
    corners, made vertices of their own, all still numbered by their first corners (the
    vertices after a new one move up).  Two wrong corners are the same vertex exactly
    when their bits are equal (equal corners have equal hashes, so they are in the same
    run): the few wrong corners are grouped by their rows, each group's first corner is
    a new vertex's."""
    _, head, group = np.unique(
        corners[wrong].view(np.uint32), axis=0, return_index=True, return_inverse=True
    )
    added = wrong[head]  # each new vertex's first corner (np.unique: the first in ``wrong``)
    by_corner = np.argsort(added)
    added = added[by_corner]
    new_number = np.empty(len(added), dtype=np.int64)
    new_number[by_corner] = np.arange(len(added))  # group -> rank among the new vertices
    # the old vertices before each new one: numbered by first occurrence, the corners
    # before corner c hold exactly vertices 0 .. max(inverse[:c]) (a wrong corner's run
    # began before it), so a running maximum over the segments between them
    segments = np.maximum.reduceat(inverse[: added[-1]], np.r_[0, added[:-1]])
    at = np.maximum.accumulate(segments).astype(np.int64) + 1
    del segments
    if len(added) <= _FEW_NEW:
        for a in at[::-1]:  # from the last: each bound is in the old numbers
            np.add(inverse, INDEX(1), out=inverse, where=inverse >= a)
    else:
        n_old = np.count_nonzero(is_first)
        moved = np.searchsorted(at, np.arange(n_old), side="right").astype(INDEX)
        inverse += moved[inverse]
        del moved
    inverse[wrong] = (at + np.arange(len(added)))[new_number[group.ravel()]].astype(INDEX)
    is_first[added] = True
    return inverse, np.compress(is_first, corners, axis=0)


def _corner_key(corners: np.ndarray) -> np.ndarray:
    """64-bit hash (n,) of float32 corners (n, 3) through their bit patterns: the
    splitmix64 finaliser of ``x | y << 32`` (the first 8 bytes of a row, read in place)
    xor ``z`` times the golden ratio's 64 bits -- one finaliser per corner.  Only the
    runs of :func:`_merge_sorted` depend on it (not the numbering), and any collision
    is caught there."""
    n = len(corners)
    c = np.ascontiguousarray(corners)
    xy = np.ndarray((n,), dtype="<u8", buffer=c, strides=(12,))
    z = c[:, 2].view(np.uint32).astype(np.uint64)
    z *= np.uint64(0x9E3779B97F4A7C15)
    z ^= xy
    return mix(z)


def _line(data: bytes, pos: int) -> int:
    return data.count(b"\n", 0, pos) + 1


def _read_ascii(data: bytes, path: Path, field: str) -> tuple[np.ndarray, np.ndarray]:
    """ASCII STL: ``solid``, facets of three vertices, ``endsolid`` (several solids may
    follow one another).  Every byte must belong to a facet or to the gaps between them,
    so a truncated or damaged file is refused at the line where it goes wrong."""
    coords: list[tuple[bytes, ...]] = []
    pos = 0
    for match in _FACET.finditer(data):
        if not _GAP.fullmatch(data, pos, match.start()):
            break
        coords.append(match.groups())
        pos = match.end()
    tail = _GAP.fullmatch(data, pos)
    if tail is None or not coords:
        gap = _GAP.match(data, pos)
        bad = gap.end() if gap is not None else pos
        line = _line(data, bad)
        if bad >= len(data) or not re.search(rb"endfacet", data[bad:], re.IGNORECASE):
            message = (
                f"truncated ASCII STL: the file ends inside facet {len(coords) + 1} "
                f"(begun at line {line})"
                if bad < len(data)
                else "ASCII STL holds no facet"
            )
        else:
            snippet = data[bad : bad + 40].split(b"\n", 1)[0].decode("ascii", "replace")
            message = f"malformed ASCII STL at line {line} (facet {len(coords) + 1}): '{snippet}'"
        raise MeshError(
            message,
            field=field,
            value=str(path),
            expected="facet normal ... outer loop, 3 x vertex x y z, endloop, endfacet",
        )
    if not re.search(rb"endsolid\b[^\n]*\s*$", data[pos:], re.IGNORECASE):
        raise MeshError(
            f"truncated ASCII STL: no 'endsolid' after facet {len(coords)} "
            f"(line {_line(data, pos)})",
            field=field,
            value=str(path),
            expected="an ASCII STL ending with 'endsolid'",
        )
    corners = np.array(coords, dtype="S").astype(np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(corners)):
        raise MeshError(
            "mesh has non-finite vertex coordinates",
            field=field,
            value=str(path),
            expected="finite coordinates",
        )
    from fixstiff.geometry.mesh.repair import merge_exact

    return merge_exact(corners, np.arange(len(corners), dtype=INDEX).reshape(-1, 3))
