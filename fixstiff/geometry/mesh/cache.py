"""The cleaned-mesh cache: what :func:`~fixstiff.geometry.mesh.load_mesh` builds from a
mesh file, kept in one raw file so that the next run of the same file skips the reading,
merging, topology, orientation, shells, face data and search grids.

An entry is named by a hash over the file's content, the scale, the tolerances and
:data:`LOADER_VERSION` (bump it whenever what :func:`load_mesh` builds changes).  The
content hash and every checksum of an entry are XXH3-128 (:func:`checksum`, the
``xxhash`` package): 6-7 GB/s on the benchmark machine against SHA-256's 0.6-1.4 and
CRC-32's 0.9-3 (BENCHMARKS.md section 8), so hashing the mesh file and checking the
entry cost a fraction of reading them.

Layout (:func:`write_arrays`): a 48-byte prefix (:data:`MAGIC`, the header's length and
its checksum), a JSON header (version, key, warnings, shell notes and, per
array, dtype, shape, offset and checksum) and the arrays' raw bytes, each at a 64-byte
aligned offset.  :func:`read` memory-maps the file and makes every array a read-only view
of it: nothing is copied or unpickled.

"Never trusted": an entry is used only when it is whole and consistent -- the magic, the
header's checksum, the key, versions and the file's exact size; the checksum of every
array
(every byte a load uses is checked: a flipped bit, a truncated or overwritten file is
detected); and vectorised sanity checks of what the code indexes with (dtypes, shapes,
index ranges, finite coordinates, the cell grids' cell counts, sorted keys inside
the grid and point orders that are permutations,
:meth:`~fixstiff.geometry.mesh.proximity.CellGrid.check_state`, and the deflection
grid's finite box, its listed cells ascending inside the grid and every key among them,
:meth:`~fixstiff.mechanics.deflection.CoarseGrid.check_state`, so that even an entry
that passes the checksums by chance cannot make a query index outside its arrays).
Anything else -- another version, another key -- is rebuilt and rewritten.  The
grids are numpy arrays: a warm load imports no scipy, and no entry is in a layout of
scipy's (version 2 stored scipy's k-d tree nodes).  XXH3 guards against damage, not an
attacker: whoever can write the cache directory can also write a consistent entry of
another mesh (as with Python's own ``__pycache__``).  Entries are written atomically
(:func:`fixstiff.io.atomic.atomic_write`, without ``fsync``: pages lost in a crash fail
the checksums); a cache directory that cannot be written only logs a warning.

Directory: ``$FIXSTIFF_CACHE_DIR`` if set, else the user cache directory
(``$XDG_CACHE_HOME/fixstiff``, default ``~/.cache/fixstiff``; ``~/Library/Caches/fixstiff``
on macOS, ``%LOCALAPPDATA%\\fixstiff\\Cache`` on Windows), subdirectory ``meshes``.
:func:`disabled` (the commands' ``--no-cache``) bypasses it: nothing read or written.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import json
import logging
import math
import mmap
import os
import struct
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import xxhash

from fixstiff import tolerances as _tolerances
from fixstiff.geometry.mesh.arrays import in_range

log = logging.getLogger(__name__)

#: Version of what load_mesh builds and of the entry layout; part of every key and
#: stored in every entry (1: the ``.npz`` entries, without the trees; 2: scipy's k-d
#: trees; 3: numpy cell grids; 4: XXH3-128 content key and checksums, not SHA-256 and
#: CRC-32; 5: the vertices' coarse deflection grid, ``defl_grid_*``; 6: a binary STL's
#: vertices numbered in first-occurrence order, not in hash order; 7: the deflection
#: grid's occupied cells, ``defl_grid_cells``).
LOADER_VERSION = 7
#: Environment variable naming the cache directory.
ENV = "FIXSTIFF_CACHE_DIR"
#: Bytes read at a time when hashing a mesh file.
HASH_BLOCK = 1 << 22
#: Suffix of an entry's file name (after the key).
SUFFIX = ".fxmesh"
#: First bytes of every entry.
MAGIC = b"fixstiff-mesh\x00\x00\x00"
#: The prefix: magic, header length (uint64), header checksum (16 bytes), 8 bytes padding.
_PREFIX = struct.Struct("<16sQ16s8x")
#: Offsets of the arrays (and of the data after the header) are multiples of this.
ALIGN = 64
#: Largest header accepted (a damaged length must not allocate gigabytes).
MAX_HEADER = 1 << 24

_ENABLED: contextvars.ContextVar[bool] = contextvars.ContextVar("fixstiff_mesh_cache", default=True)


def enabled() -> bool:
    """The cache is used (not inside :func:`disabled`)."""
    return _ENABLED.get()


@contextlib.contextmanager
def disabled(off: bool = True) -> Iterator[None]:
    """Within the block, meshes are loaded without the cache (``off=False``: unchanged)."""
    token = _ENABLED.set(not off and _ENABLED.get())
    try:
        yield
    finally:
        _ENABLED.reset(token)


def user_cache_dir() -> Path:
    """fixstiff's user cache directory (without ``$FIXSTIFF_CACHE_DIR``)."""
    home = Path.home()
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or str(home / "AppData" / "Local")
        return Path(base) / "fixstiff" / "Cache"
    if sys.platform == "darwin":
        return home / "Library" / "Caches" / "fixstiff"
    xdg = os.environ.get("XDG_CACHE_HOME")
    # the XDG spec: a relative path is invalid and is ignored
    base = Path(xdg) if xdg and os.path.isabs(xdg) else home / ".cache"
    return base / "fixstiff"


def cache_dir() -> Path:
    """Where mesh entries go: ``$FIXSTIFF_CACHE_DIR/meshes`` or the user cache dir's."""
    env = os.environ.get(ENV)
    return (Path(env).expanduser() if env else user_cache_dir()) / "meshes"


def checksum(data) -> bytes:
    """XXH3-128 (16 bytes) of a bytes-like object: the entry's checksums."""
    return xxhash.xxh3_128_digest(data)


def file_digest(path: Path) -> str:
    """XXH3-128 (hex) of a file's content: hashed straight from a read-only mapping (no
    copy into a buffer: ~20 % faster than blocks read into one, 55 against 69 ms for a
    238 MB STL here), or, for an empty file (which cannot be mapped) or where mapping
    fails, read in blocks of :data:`HASH_BLOCK` into one reused buffer."""
    h = xxhash.xxh3_128()
    with open(path, "rb", buffering=0) as fh:
        try:
            with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as view:
                h.update(view)
                return h.hexdigest()
        except (ValueError, OSError):  # empty, or not mappable (a pipe, some filesystems)
            pass
        buf = bytearray(HASH_BLOCK)
        with memoryview(buf) as mv:
            while n := fh.readinto(mv):
                h.update(mv[:n])
    return h.hexdigest()


def entry_key(digest: str, scale: float, tol: _tolerances.Tolerances) -> str:
    """The name of an entry: the file's digest with everything else the result depends on,
    hashed by XXH3-128 (32 hex digits; ``hashlib``'s SHA-256 cost a warm run ~3 ms of
    import for a name)."""
    spec = {
        "loader": LOADER_VERSION,
        "file": digest,
        "scale": float(scale).hex(),
        "tol": [repr(v) for v in dataclasses.astuple(tol)],
    }
    return xxhash.xxh3_128_hexdigest(json.dumps(spec, sort_keys=True).encode())


# ------------------------------------------------------------------ validation
_GRID = {"frame": ("f8", 1), "dims": ("i8", 1), "keys": ("i8", 1), "order": ("i4", 1)}
_BOUNDED = {
    "order": ("i4", 1),
    "splits": ("i8", 1),
    "rmax": ("f8", 1),
    "frames": ("f8", 2),
    "dims": ("i8", 2),
    "keys": ("i8", 1),
    "grid_order": ("i4", 1),
}
#: dtype kind and number of dimensions of each cached array.
_LAYOUT = {
    "vertices": ("f8", 2),
    "faces": ("i4", 2),
    "normals": ("f8", 2),
    "circum": ("f8", 1),
    "neighbour": ("i4", 2),
    "feat_vertices": ("i4", 2),
    "feat_kind": ("i1", 1),
    "feat_angle": ("f8", 1),
    "face_centres": ("f8", 2),
    "shell_label": ("i4", 1),
    "shell_closed": ("b1", 1),
    "shell_volume": ("f8", 1),
    "shell_n_faces": ("i8", 1),
    "shell_lo": ("f8", 2),
    "shell_hi": ("f8", 2),
    "shell_container": ("i8", 1),
    "shell_depth": ("i8", 1),
    "shell_overlaps": ("i8", 2),
    "shell_order": ("i4", 1),
    "shell_start": ("i8", 1),
    **{f"face_tree_{k}": v for k, v in _BOUNDED.items()},
    **{f"feat_tree_{k}": v for k, v in _BOUNDED.items()},
    **{f"vertex_grid_{k}": v for k, v in _GRID.items()},
    "defl_grid_box": ("f8", 1),
    "defl_grid_key": ("u4", 1),
    "defl_grid_cells": ("u4", 1),
}
#: The dtypes an entry may declare (any other is refused before a byte is viewed).
_DTYPES = {np.dtype(d).str for d, _ in _LAYOUT.values()}


class StaleEntry(Exception):
    """A cache entry that is not exactly what this loader would build (rebuilt)."""


def _check(cond: bool, what: str) -> None:
    if not cond:
        raise StaleEntry(what)


def _finite(a: np.ndarray) -> bool:
    """No NaN or infinity in ``a``: its sum is then finite, unless it overflows (an entry
    of such coordinates would be rebuilt, never wrongly used).  One pass, no temporary."""
    return bool(np.isfinite(np.add.reduce(a, axis=None)))


def validate(arrays: dict[str, np.ndarray]) -> None:
    """Raise :class:`StaleEntry` unless the arrays have the layout of
    :meth:`PartMesh.cache_state`: dtypes, consistent shapes, indices in range, finite
    coordinates, search grids of sorted keys over permutations of their points."""
    from fixstiff.geometry.mesh.proximity import BoundedTree, CellGrid
    from fixstiff.mechanics.deflection import CoarseGrid

    for name, (dtype, ndim) in _LAYOUT.items():
        _check(name in arrays, f"no {name}")
        a = arrays[name]
        _check(a.dtype == np.dtype(dtype) and a.ndim == ndim, f"{name}: {a.dtype} {a.shape}")
    extra = set(arrays) - set(_LAYOUT)
    _check(not extra, f"unknown arrays {sorted(extra)}")
    v, f = arrays["vertices"], arrays["faces"]
    n, m = len(v), len(f)
    k, s = len(arrays["feat_kind"]), len(arrays["shell_volume"])
    shapes = {
        "vertices": (n, 3),
        "faces": (m, 3),
        "normals": (m, 3),
        "circum": (m,),
        "neighbour": (m, 3),
        "face_centres": (m, 3),
        "feat_vertices": (k, 2),
        "feat_angle": (k,),
        "shell_label": (m,),
        "shell_closed": (s,),
        "shell_n_faces": (s,),
        "shell_lo": (s, 3),
        "shell_hi": (s, 3),
        "shell_container": (s,),
        "shell_depth": (s,),
        "shell_order": (m,),
        "shell_start": (s + 1,),
    }
    for name, shape in shapes.items():
        _check(arrays[name].shape == shape, f"{name}: shape {arrays[name].shape}, not {shape}")
    _check(n >= 3 and m >= 1 and s >= 1, "empty mesh")
    _check(arrays["shell_overlaps"].shape[1:] == (2,), "shell_overlaps: shape")
    ranges = {  # what indexes what: [lo, hi)
        "faces": (0, n),
        "feat_vertices": (0, n),
        "neighbour": (-1, m),
        "shell_order": (0, m),
        "feat_kind": (1, 4),
        "shell_label": (0, s),
        "shell_overlaps": (0, s),
        "shell_container": (-1, s),
        "shell_depth": (0, s),
    }
    for name, (lo, hi) in ranges.items():
        _check(in_range(arrays[name], lo, hi), f"{name}: index out of range")
    start = arrays["shell_start"]
    _check(start[0] == 0 and start[-1] == m and bool(np.all(np.diff(start) >= 0)), "starts")
    for name in ("vertices", "normals", "circum", "face_centres", "shell_lo", "shell_hi"):
        _check(_finite(arrays[name]), f"{name}: not finite")
    for prefix, count in (("face_tree_", m), ("feat_tree_", k)):
        tree = {name[len(prefix) :]: a for name, a in arrays.items() if name.startswith(prefix)}
        why = BoundedTree.check_state(tree, count)
        _check(not why, f"{prefix[:-1]}: {why}")
    grid = {name[12:]: a for name, a in arrays.items() if name.startswith("vertex_grid_")}
    why = CellGrid.check_state(grid, n)
    _check(not why, f"vertex_grid: {why}")
    defl = {name[10:]: a for name, a in arrays.items() if name.startswith("defl_grid_")}
    why = CoarseGrid.check_state(defl, n)
    _check(not why, f"defl_grid: {why}")


# ------------------------------------------------------------------ read and write
def _aligned(n: int) -> int:
    return -(-n // ALIGN) * ALIGN


def _header_of(raw: bytes) -> dict[str, Any]:
    try:
        meta = json.loads(raw.decode("utf-8"))
    except ValueError:
        raise StaleEntry("header is not JSON") from None
    _check(isinstance(meta, dict), "header is not an object")
    return meta


def read(path: Path, key: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The arrays (read-only views of the memory-mapped file) and metadata of entry
    ``path``; :class:`StaleEntry` unless whole and valid for ``key``."""
    try:
        with open(path, "rb") as fh:
            prefix = fh.read(_PREFIX.size)
            _check(len(prefix) == _PREFIX.size, "shorter than its prefix")
            magic, length, crc = _PREFIX.unpack(prefix)
            _check(magic == MAGIC, "not a mesh cache entry")
            _check(length <= MAX_HEADER, "header length")
            raw = fh.read(length)
            _check(len(raw) == length and checksum(raw) == crc, "header damaged")
            meta = _header_of(raw)
            size = os.fstat(fh.fileno()).st_size
            _check(meta.get("version") == LOADER_VERSION, f"version {meta.get('version')!r}")
            _check(meta.get("key") == key, "another key")
            for name in ("warnings", "shell_notes"):
                value = meta.get(name)
                _check(isinstance(value, list) and all(isinstance(x, str) for x in value), name)
            table, data_len = meta.get("arrays"), meta.get("data")
            if not (isinstance(table, dict) and isinstance(data_len, int)):
                raise StaleEntry("array table")
            base = _aligned(_PREFIX.size + length)
            _check(size == base + data_len, f"{size} bytes, not {base + data_len}")
            view = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
    except OSError as exc:
        raise StaleEntry(f"unreadable: {exc}") from None
    arrays = {}
    for name, spec in table.items():
        arrays[name] = _array(view, base, data_len, name, spec)
    validate(arrays)
    return arrays, meta


def _array(view: mmap.mmap, base: int, data_len: int, name: str, spec: Any) -> np.ndarray:
    """Array ``name`` of the table: a read-only view of the mapped file, once its place
    is inside the data and its checksum (hex) matches."""
    _check(isinstance(spec, list) and len(spec) == 4, f"{name}: table entry")
    dtype, shape, offset, crc = spec
    _check(dtype in _DTYPES, f"{name}: dtype {dtype!r}")
    _check(
        isinstance(shape, list) and all(isinstance(x, int) and x >= 0 for x in shape),
        f"{name}: shape",
    )
    _check(isinstance(offset, int) and offset >= 0 and offset % ALIGN == 0, f"{name}: offset")
    dt = np.dtype(dtype)
    count = math.prod(shape)  # Python ints: a damaged shape cannot wrap around
    nbytes = count * dt.itemsize
    _check(offset + nbytes <= data_len, f"{name}: beyond the end")
    with memoryview(view) as whole, whole[base + offset : base + offset + nbytes] as part:
        _check(checksum(part).hex() == crc, f"{name}: checksum does not match (damaged)")
    if count == 0:
        a = np.empty(shape, dtype=dt)
        a.flags.writeable = False
        return a
    return np.frombuffer(view, dtype=dt, count=count, offset=base + offset).reshape(shape)


def write_arrays(path: Path, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """Write an entry of ``meta`` (without the array table, added here) and ``arrays``
    atomically, in the layout :func:`read` takes."""
    from fixstiff.io.atomic import atomic_write

    table, parts, offset = {}, [], 0
    for name, a in arrays.items():
        a = np.ascontiguousarray(a)
        raw_bytes = a.reshape(-1).view(np.uint8)
        table[name] = [a.dtype.str, list(a.shape), offset, checksum(raw_bytes.data).hex()]
        parts.append((offset, raw_bytes))
        offset = _aligned(offset + a.nbytes)
    raw = json.dumps({**meta, "arrays": table, "data": offset}).encode("utf-8")
    base = _aligned(_PREFIX.size + len(raw))
    path.parent.mkdir(parents=True, exist_ok=True)
    # no fsync (~1 s per GB): after a crash, a renamed entry with lost pages fails its
    # checksums or its size and is rebuilt
    with atomic_write(path, "wb", sync=False) as fh:
        fh.write(_PREFIX.pack(MAGIC, len(raw), checksum(raw)))
        fh.write(raw)
        for at, a in parts:
            fh.write(b"\0" * (base + at - fh.tell()))
            fh.write(a.data)
        fh.write(b"\0" * (base + offset - fh.tell()))


def write(path: Path, key: str, mesh) -> None:
    """Store ``mesh`` (a PartMesh) as entry ``path`` for ``key``, atomically."""
    meta = {
        "version": LOADER_VERSION,
        "key": key,
        "warnings": list(mesh.warnings),
        "shell_notes": list(mesh._shells.notes),
    }
    arrays = mesh.cache_state()
    validate(arrays)  # what is written must read back
    write_arrays(path, meta, arrays)


def entry_path(key: str) -> Path:
    """The file of entry ``key`` in :func:`cache_dir`."""
    return cache_dir() / f"{key}{SUFFIX}"


def cached_load(path: Path, scale: float, tol: _tolerances.Tolerances, field: str, build):
    """The PartMesh of mesh file ``path``: from its cache entry when valid, else
    ``build()`` (then stored).  With the cache :func:`disabled`, just ``build()``."""
    if not enabled() or not path.is_file():
        return build()  # a missing file: the loader names it
    from fixstiff.geometry.mesh.part import PartMesh

    key = entry_key(file_digest(path), scale, tol)
    entry = entry_path(key)
    if entry.exists():
        try:
            arrays, meta = read(entry, key)
        except StaleEntry as why:
            log.info("%s: mesh cache entry %s rebuilt (%s)", path, entry.name, why)
        else:
            log.debug("%s: mesh from cache entry %s", path, entry)
            return PartMesh.from_cache_state(
                arrays, tuple(meta["shell_notes"]), warnings=meta["warnings"], tol=tol, field=field
            )
    mesh = build()
    try:
        write(entry, key, mesh)
    except (OSError, StaleEntry) as exc:
        log.warning("%s: mesh cache entry not written to %s: %s", path, entry.parent, exc)
    return mesh


__all__ = [
    "ENV",
    "LOADER_VERSION",
    "MAGIC",
    "SUFFIX",
    "StaleEntry",
    "cache_dir",
    "cached_load",
    "checksum",
    "disabled",
    "enabled",
    "entry_key",
    "entry_path",
    "file_digest",
    "read",
    "user_cache_dir",
    "write_arrays",
]
