"""Array helpers shared by the mesh modules: index type, block-wise loops, a 64-bit hash,
row products, connected components, the heap while a mesh is built.

Memory: indices are int32 and large per-face arrays are computed block by block, so that
no stage of a cold load rises much above the :class:`PartMesh` it returns (which holds
~4.8x the mesh's own vertices and faces; the load peaks at ~5.1x: BENCHMARKS.md 8b).
"""

from __future__ import annotations

import contextlib
import functools
import os
import threading
from collections.abc import Iterator

import numpy as np

#: Faces (or face-edge rows) per block when large per-face arrays are computed block by
#: block: the temporaries of a block stay small (~1 MB) instead of several copies of the
#: whole mesh.  Read at call time (tests shrink it to exercise the block boundaries).
BLOCK = 1 << 15
#: Vertex and face indices are stored as int32 (half the bytes of int64).
INDEX = np.int32


#: glibc's ``mallopt`` parameters (malloc.h) and the values :func:`steady_heap` sets: no
#: trimming of the heap's top while a mesh is built; afterwards what glibc's own dynamic
#: thresholds settle at once a 32 MiB block has been freed (mmap threshold 32 MiB, its
#: maximum on 64-bit, trim threshold twice that).
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_HEAP_BUILD_TRIM, _HEAP_MMAP, _HEAP_TRIM = 1 << 30, 32 << 20, 64 << 20
#: Environment variable that turns :func:`steady_heap` on ("1") or off ("0").  Unset, it
#: is off: a library does not change its host process's allocator; the ``fixstiff``
#: command, which owns its process, sets it to "1" unless the user gave it.
HEAP_ENV = "FIXSTIFF_STEADY_HEAP"
#: The user's own glibc allocator settings: when any is given, they are left alone.
_USER_MALLOC_ENV = (
    "GLIBC_TUNABLES",
    "MALLOC_TRIM_THRESHOLD_",
    "MALLOC_MMAP_THRESHOLD_",
    "MALLOC_TOP_PAD_",
    "MALLOC_MMAP_MAX_",
)
_heap_lock = threading.Lock()
_heap_depth = 0


@contextlib.contextmanager
def steady_heap() -> Iterator[None]:
    """Keep freed memory in the process's heap while a mesh is built (glibc only, and only
    where ``$FIXSTIFF_STEADY_HEAP`` is "1" -- the ``fixstiff`` command's default -- and
    the user has set no glibc allocator variable; else a no-op).

    The block-wise passes free and allocate the same ~1-10 MB of temporaries per block.
    glibc returns the top of its heap to the system whenever more than its trim
    threshold is free there (128 KiB, or twice its adaptive mmap threshold), so every
    block faults the same pages in again: at 5M faces ~160,000 page faults and 1.0-1.4 s
    of system time, a quarter of the load (BENCHMARKS.md 8b).  With trimming off during
    the build (and blocks up to 32 MiB from the heap) the pages are reused; when the
    outermost of nested or concurrent builds (threads) leaves, the free memory is given
    back (``malloc_trim``) and the thresholds set where glibc's own adaptation ends up --
    but fixed from then on (glibc cannot report or restore its adaptive state), which is
    why a library leaves this to a process that opts in.  Allocation policy only: no
    result depends on it.
    """
    global _heap_depth
    libc = _glibc() if _heap_wanted() else None
    if libc is None:
        yield
        return
    with _heap_lock:
        _heap_depth += 1
        if _heap_depth == 1:
            libc.mallopt(_M_MMAP_THRESHOLD, _HEAP_MMAP)
            libc.mallopt(_M_TRIM_THRESHOLD, _HEAP_BUILD_TRIM)
    try:
        yield
    finally:
        with _heap_lock:
            _heap_depth -= 1
            if _heap_depth == 0:
                libc.mallopt(_M_TRIM_THRESHOLD, _HEAP_TRIM)
                libc.malloc_trim(0)


def _heap_wanted() -> bool:
    """Whether :func:`steady_heap` may change the allocator: opted in, and the user has
    not tuned glibc's allocator themselves."""
    if os.environ.get(HEAP_ENV) != "1":
        return False
    return not any(name in os.environ for name in _USER_MALLOC_ENV)


@functools.cache
def _glibc():  # -> ctypes.CDLL | None
    """The process's C library if it is glibc (``mallopt``, ``malloc_trim``), else None."""
    try:
        if not os.confstr("CS_GNU_LIBC_VERSION"):
            return None
    except (AttributeError, ValueError, OSError):  # not Unix, or no such name: not glibc
        return None
    import ctypes  # (only here: ~2 ms, for mesh loads)

    try:
        libc = ctypes.CDLL(None)
        libc.mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
        libc.malloc_trim.argtypes = (ctypes.c_size_t,)
    except (OSError, AttributeError):
        return None
    return libc


def take_rows(a: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """``a[ids]`` for a 2-D ``a``: the same rows, ~3x faster than fancy indexing (numpy
    copies whole rows in ``take`` but element by element in ``a[ids]``)."""
    return np.take(a, ids, axis=0)


def bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Corners (3,), (3,) of the bounding box of ``points`` (n, 3): ``points.min(axis=0)``
    and ``.max(axis=0)`` column by column, ~8x faster (a reduction over axis 0 of a
    C-ordered (n, 3) array steps through rows of three)."""
    lo = np.array([points[:, k].min() for k in range(points.shape[1])])
    hi = np.array([points[:, k].max() for k in range(points.shape[1])])
    return lo, hi


def blocks(n: int, factor: int = 1) -> Iterator[slice]:
    """Slices covering range(n) in blocks of ``factor * BLOCK``."""
    size = factor * BLOCK
    for start in range(0, n, size):
        yield slice(start, min(start + size, n))


def in_range(a: np.ndarray, lo: int, hi: int) -> bool:
    """Every value of the integer array ``a`` in [lo, hi) (vacuous when empty).  One pass:
    ``a - lo`` seen as unsigned is below ``hi - lo`` exactly when ``lo <= a < hi`` (values
    below ``lo`` wrap to huge ones); for ``lo == 0`` without a temporary."""
    if a.size == 0:
        return True
    if lo != 0:
        return int(a.min()) >= lo and int(a.max()) < hi
    unsigned = a.view(np.dtype(f"u{a.dtype.itemsize}"))
    return hi > 0 and int(unsigned.max()) < hi


def sort_keys(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``key`` (k,) int64 >= 0 sorted, and the positions (k,) that sort it, ties in
    ascending position (what ``np.argsort(key, kind="stable")`` gives; int32 unless k
    exceeds 2^31).  ``key`` is consumed (sorted in place, or replaced).

    One ``np.sort`` of the keys with their positions in the low bits, ~5x faster than an
    argsort (numpy's sort of plain integers is vectorised, its argsort is not), when both
    fit in 63 bits; the stable argsort otherwise.  The positions go in and come out
    block by block (no key-sized temporary besides the result).
    """
    bits = (len(key) - 1).bit_length() if len(key) > 1 else 0
    if len(key) == 0 or int(key.max()).bit_length() + bits > 63:
        order = np.argsort(key, kind="stable")
        return key[order], order
    key <<= bits
    for b in blocks(len(key), 8):
        key[b] |= np.arange(b.start, b.stop, dtype=np.int64)
    key.sort()
    mask = (1 << bits) - 1
    position = np.empty(len(key), dtype=INDEX if len(key) <= 1 << 31 else np.int64)
    for b in blocks(len(key), 8):
        np.bitwise_and(key[b], mask, out=position[b])
    key >>= bits
    return key, position


def components(n: int, a: np.ndarray, b: np.ndarray) -> tuple[int, np.ndarray]:
    """Connected components of the undirected graph on nodes ``range(n)`` with edges
    ``a[i]``-``b[i]``: (count, (n,) int32 label of each node), the components numbered in
    the order of their lowest nodes -- the labels of scipy's ``connected_components``
    (which numbers a component when its traversal reaches its first unlabelled node).

    Hooking and pointer jumping in numpy (Shiloach and Vishkin's scheme, without its
    stagnation rule): every node points to a node of its component no higher than
    itself; in each round the edges whose ends lie in different trees hook the higher
    root under the lowest of them (it stays a forest, as every pointer goes down), the
    pointers are then followed until each reaches its root, and the edges inside one
    tree are dropped.  The roots left are the lowest nodes of the
    components.  A mesh's faces in file order take a few rounds (one for the benchmark's
    spheres), shuffled ones ~8 at 1M faces.
    """
    label = np.arange(n, dtype=INDEX)
    first = True  # every node its own root: the labels of the ends are the ends
    while True:
        if first:
            apart = a != b
        else:  # (block by block: the ends' labels would be two edge-sized temporaries)
            apart = np.empty(len(a), dtype=bool)
            for blk in blocks(len(a), 8):
                np.not_equal(label[a[blk]], label[b[blk]], out=apart[blk])
        if not apart.any():
            break
        if not apart.all():
            a, b = a[apart], b[apart]
        del apart
        for blk in blocks(len(a), 8):
            # a block's hooks see the labels the blocks before it lowered: an end may no
            # longer be a root then, and its tree loses it to the lower one -- its edge to
            # the tree is still apart, so a later round joins them (each round lowers at
            # least one root, so the rounds end)
            la, lb = (a[blk], b[blk]) if first else (label[a[blk]], label[b[blk]])
            np.minimum.at(label, np.maximum(la, lb), np.minimum(la, lb))
        first = False
        while True:  # pointer jumping (a pass over all nodes: cheaper than a shrinking set)
            up = label[label]
            if np.array_equal(up, label):
                break
            label = up
        del up
    root = label == np.arange(n, dtype=INDEX)
    count = int(np.count_nonzero(root))
    number = np.cumsum(root, dtype=INDEX)
    number -= 1
    return count, number[label]


def mix(x: np.ndarray) -> np.ndarray:
    """splitmix64 finaliser: a well-spread 64-bit hash of uint64 keys."""
    x = x ^ (x >> np.uint64(30))
    x = x * np.uint64(0xBF58476D1CE4E5B9)
    x = x ^ (x >> np.uint64(27))
    x = x * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


#: Offset from face-edge row ``3f + k`` to row ``3f + (k + shift) % 3``, by shift and k.
_ROW_SHIFT = np.array([[(k + s) % 3 - k for k in range(3)] for s in range(3)], dtype=INDEX)


def row_vertex(flat: np.ndarray, rows: np.ndarray, shift: int) -> np.ndarray:
    """Vertex ``shift`` corners after the start of face-edge rows ``rows`` (0: the
    edge's start, 1: its end, 2: the face's third vertex); ``flat`` = faces.ravel()."""
    if shift == 0:
        return flat[rows]
    k = rows % 3
    return flat[rows + _ROW_SHIFT[shift][k]]


def face_data(
    vertices: np.ndarray, faces: np.ndarray, volumes: bool = False
) -> dict[str, np.ndarray]:
    """Per face (m faces): ``cross`` (m, 3) [m^2] = e0 x e1 (twice the area, along the
    outward normal), ``longest_sq`` (m,) [m^2] and ``circum`` (m,) [m], the farthest
    vertex from the centroid (:func:`centroids`; not kept: the face tree holds them),
    and with ``volumes`` ``six_v`` (m,) [m^3] = v0 . (v1 x v2), six times the signed
    volume of the tetrahedron on the face and the origin (:meth:`.Shells.build`; read
    here with the corners, which cost more than the arithmetic).  Computed block by
    block (the temporaries would otherwise be ~12 face arrays)."""
    m = len(faces)
    out = {"cross": np.empty((m, 3)), "longest_sq": np.empty(m), "circum": np.empty(m)}
    if volumes:
        out["six_v"] = np.empty(m)
    for b in blocks(m):
        f = faces[b]
        v0, v1, v2 = (take_rows(vertices, f[:, k]) for k in range(3))
        e0, e1, e2 = v1 - v0, v2 - v1, v0 - v2
        # pairwise maxima: np.maximum.reduce of a list would stack the three first
        out["longest_sq"][b] = _max3(*(dot_rows(e, e) for e in (e0, e1, e2)))
        centroid = (v0 + v1 + v2) / 3.0
        circum_sq = _max3(*(dot_rows(d, d) for d in (v0 - centroid, v1 - centroid, v2 - centroid)))
        cross_rows(e0, e1, out=out["cross"][b])
        out["circum"][b] = np.sqrt(circum_sq)
        if volumes:
            out["six_v"][b] = triple(v0, v1, v2)
    return out


def triple(v0: np.ndarray, v1: np.ndarray, v2: np.ndarray) -> np.ndarray:
    """v0 . (v1 x v2) (k,) of rows (k, 3): six times the signed volume of the
    tetrahedron (origin, v0, v1, v2)."""
    return dot_rows(v0, cross_rows(v1, v2))


def dot_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot products (k,) of rows (k, 3): ``(a0 b0 + a2 b2) + a1 b1``, the bits of
    ``np.einsum("ij,ij->i", a, b)`` as numpy sums rows of three here (its two-lane
    loop; tests/test_mesh_pipeline.py checks the equality), ~2.5x faster on a block of
    32,768 rows, and the same on every machine whatever einsum's SIMD dispatch."""
    p = a * b
    out = p[:, 0] + p[:, 2]
    out += p[:, 1]
    return out


def cross_rows(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``np.cross(a, b)`` of rows (k, 3), to the bit (the same products and differences,
    ``a1 b2 - a2 b1`` etc.), column by column into ``out``: 5-9x faster than
    ``np.cross`` on a block of 32,768 rows (and than ``linalg.cross``'s gathers, made
    for small stacks)."""
    if out is None:
        out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.multiply(a[:, 1], b[:, 2], out=out[:, 0])
    out[:, 0] -= a[:, 2] * b[:, 1]
    np.multiply(a[:, 2], b[:, 0], out=out[:, 1])
    out[:, 1] -= a[:, 0] * b[:, 2]
    np.multiply(a[:, 0], b[:, 1], out=out[:, 2])
    out[:, 2] -= a[:, 1] * b[:, 0]
    return out


def _max3(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    np.maximum(a, b, out=a)
    return np.maximum(a, c, out=a)


def centroids(vertices: np.ndarray, faces: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """Centroids (k, 3) [m] of faces ``ids``, block by block."""
    out = np.empty((len(ids), 3))
    for b in blocks(len(ids)):
        f = take_rows(faces, ids[b])
        v0, v1, v2 = (take_rows(vertices, f[:, k]) for k in range(3))
        out[b] = (v0 + v1 + v2) / 3.0
    return out


def mm(x: np.ndarray) -> str:
    """A point [m] as ``(x, y, z)`` in mm, for messages."""
    return "(" + ", ".join(f"{v * 1e3:.4g}" for v in x) + ")"


def unique_ids(ids: np.ndarray) -> np.ndarray:
    """The sorted distinct values of an integer array (what ``np.unique`` returns).

    ``np.unique`` (numpy 2.x) asks ``np.ma.is_masked`` of its argument, importing numpy.ma
    (~12 ms of every mesh run's start-up) for arrays that are never masked.
    """
    a = np.sort(ids, axis=None)
    if len(a) < 2:
        return a
    keep = np.empty(len(a), dtype=bool)
    keep[0] = True
    np.not_equal(a[1:], a[:-1], out=keep[1:])
    return a[keep]
