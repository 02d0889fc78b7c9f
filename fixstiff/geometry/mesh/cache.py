"""The cleaned-mesh cache: what :func:`~fixstiff.geometry.mesh.load_mesh` builds from a
mesh file, kept in an ``.npz`` so that the next run of the same file skips the reading,
merging, topology, orientation, shells and face data (the k-d trees are rebuilt from
the cached arrays: no pickled object is ever loaded).

An entry is named by a SHA-256 over the file's content (read in blocks), the scale, the
tolerances and :data:`LOADER_VERSION` (bump it whenever what :func:`load_mesh` builds
changes).  An entry is used only when it is whole and consistent: zip CRC-32 of every
array (``numpy.load`` checks it on reading), the key and version stored inside, every
array's dtype and shape, index ranges and finite coordinates.  Anything else -- a
truncated file, a flipped bit, another version -- is rebuilt and rewritten, never
trusted.  Entries are written atomically (:func:`fixstiff.io.atomic.atomic_write`); a
cache directory that cannot be written only logs a warning.

Directory: ``$FIXSTIFF_CACHE_DIR`` if set, else the user cache directory
(``$XDG_CACHE_HOME/fixstiff``, default ``~/.cache/fixstiff``; ``~/Library/Caches/fixstiff``
on macOS, ``%LOCALAPPDATA%\\fixstiff\\Cache`` on Windows), subdirectory ``meshes``.
:func:`disabled` (the commands' ``--no-cache``) bypasses it: nothing read or written.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import hashlib
import json
import logging
import os
import sys
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from fixstiff import tolerances as _tolerances

log = logging.getLogger(__name__)

#: Version of what load_mesh builds; part of every key and stored in every entry.
LOADER_VERSION = 1
#: Environment variable naming the cache directory.
ENV = "FIXSTIFF_CACHE_DIR"
#: Bytes read at a time when hashing a mesh file.
HASH_BLOCK = 1 << 20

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


def file_digest(path: Path) -> str:
    """SHA-256 (hex) of a file's content, read in blocks of :data:`HASH_BLOCK`."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while block := fh.read(HASH_BLOCK):
            h.update(block)
    return h.hexdigest()


def entry_key(digest: str, scale: float, tol: _tolerances.Tolerances) -> str:
    """The name of an entry: the file's digest with everything else the result depends on."""
    spec = {
        "loader": LOADER_VERSION,
        "file": digest,
        "scale": float(scale).hex(),
        "tol": [repr(v) for v in dataclasses.astuple(tol)],
        "numpy": np.__version__.split(".")[0],  # the .npz format's writer
    }
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()


# ------------------------------------------------------------------ validation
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
}


class StaleEntry(Exception):
    """A cache entry that is not exactly what this loader would build (rebuilt)."""


def _check(cond: bool, what: str) -> None:
    if not cond:
        raise StaleEntry(what)


def _in(a: np.ndarray, lo: int, hi: int) -> bool:
    """Every value in [lo, hi) (vacuous for an empty array)."""
    return a.size == 0 or (int(a.min()) >= lo and int(a.max()) < hi)


def validate(arrays: dict[str, np.ndarray]) -> None:
    """Raise :class:`StaleEntry` unless the arrays have the layout of
    :meth:`PartMesh.cache_state`: dtypes, consistent shapes, indices in range, finite
    coordinates."""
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
    _check(_in(f, 0, n) and _in(arrays["feat_vertices"], 0, n), "vertex index out of range")
    _check(_in(arrays["neighbour"], -1, m) and _in(arrays["shell_order"], 0, m), "face index")
    _check(_in(arrays["feat_kind"], 1, 4), "feature kind")
    _check(_in(arrays["shell_label"], 0, s) and _in(arrays["shell_overlaps"], 0, s), "shell")
    _check(_in(arrays["shell_container"], -1, s) and _in(arrays["shell_depth"], 0, s), "nest")
    start = arrays["shell_start"]
    _check(start[0] == 0 and start[-1] == m and bool(np.all(np.diff(start) >= 0)), "starts")
    for name in ("vertices", "normals", "circum", "face_centres", "shell_lo", "shell_hi"):
        _check(bool(np.all(np.isfinite(arrays[name]))), f"{name}: not finite")


# ------------------------------------------------------------------ read and write
def read(path: Path, key: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The arrays and metadata of entry ``path``; :class:`StaleEntry` unless whole and
    valid for ``key``."""
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise StaleEntry(f"unreadable: {exc}") from None
    meta_raw = arrays.pop("meta", None)
    _check(meta_raw is not None and meta_raw.dtype.kind == "U" and meta_raw.ndim == 0, "no meta")
    try:
        meta = json.loads(str(meta_raw))
    except ValueError:
        raise StaleEntry("meta is not JSON") from None
    _check(isinstance(meta, dict), "meta is not an object")
    _check(meta.get("version") == LOADER_VERSION, f"version {meta.get('version')!r}")
    _check(meta.get("key") == key, "another key")
    for name in ("warnings", "shell_notes"):
        value = meta.get(name)
        _check(isinstance(value, list) and all(isinstance(x, str) for x in value), name)
    validate(arrays)
    return arrays, meta


def write(path: Path, key: str, mesh) -> None:
    """Store ``mesh`` (a PartMesh) as entry ``path`` for ``key``, atomically."""
    from fixstiff.io.atomic import atomic_write

    meta = {
        "version": LOADER_VERSION,
        "key": key,
        "warnings": list(mesh.warnings),
        "shell_notes": list(mesh._shells.notes),
    }
    arrays = mesh.cache_state()
    validate(arrays)  # what is written must read back
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path, "wb") as fh:
        np.savez(fh, meta=np.array(json.dumps(meta)), **arrays)


def cached_load(path: Path, scale: float, tol: _tolerances.Tolerances, field: str, build):
    """The PartMesh of mesh file ``path``: from its cache entry when valid, else
    ``build()`` (then stored).  With the cache :func:`disabled`, just ``build()``."""
    if not enabled() or not path.is_file():
        return build()  # a missing file: the loader names it
    from fixstiff.geometry.mesh.part import PartMesh

    key = entry_key(file_digest(path), scale, tol)
    entry = cache_dir() / f"{key}.npz"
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
    "StaleEntry",
    "cache_dir",
    "cached_load",
    "disabled",
    "enabled",
    "entry_key",
    "file_digest",
    "user_cache_dir",
]
