"""load_mesh: read a mesh file, scale it to metres, clean and orient it."""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np

from fixstiff import tolerances as _tolerances
from fixstiff.errors import MeshError
from fixstiff.geometry.mesh import repair
from fixstiff.geometry.mesh.arrays import INDEX, bounds, steady_heap
from fixstiff.geometry.mesh.part import PartMesh
from fixstiff.geometry.mesh.read import read_mesh_file
from fixstiff.geometry.mesh.topology import Topology

log = logging.getLogger(__name__)


def load_mesh(
    path: str | Path,
    scale: float = 1.0,
    *,
    field: str = "part.mesh",
    tol: _tolerances.Tolerances | None = None,
    cache: bool = True,
) -> PartMesh:
    """Read a part mesh, clean and orient it -- or take what an earlier run built from
    the same file content from the mesh cache (:mod:`.cache`).

    Vertices closer than ``tol.mesh_merge`` of the bounding-box diagonal are merged (STL
    stores three per triangle; CAD exports round shared corners differently), degenerate
    and duplicate faces dropped, the winding made consistent and the closed shells turned
    with their normals out of the part; shells inside or overlapping others are warned of.

    trimesh is not imported for STL, OBJ and OFF files (read here; closest points
    computed here) unless :attr:`PartMesh.mesh` is used.

    Parameters
    ----------
    path : str or Path
        STL (binary or ASCII), OBJ, OFF, PLY, GLB or glTF file.
    scale : float
        Factor from file units to metres (``0.001`` for a file in millimetres).
    field : str
        Fixture-file field named in errors.
    tol : Tolerances, optional
        ``mesh_merge`` and the :class:`PartMesh` thresholds; default ``DEFAULT``.
    cache : bool
        Use the mesh cache (unless :func:`.cache.disabled`); False: read the file.

    Returns
    -------
    PartMesh
        The cleaned mesh with its warnings.

    Raises
    ------
    MeshError
        Missing, empty, unsupported or damaged file (truncated STL, OBJ index 0, ...), only
        degenerate faces, a bad ``scale``, or a non-orientable surface.
    """
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
        raise MeshError(
            "mesh scale must be a positive number",
            field=field.rsplit(".", 1)[0] + ".scale",
            value=scale,
            expected="a positive factor to metres",
        )
    tol = tol or _tolerances.DEFAULT
    path = Path(path)

    def build() -> PartMesh:
        with steady_heap():  # (a warm load allocates little: the heap as it is)
            return _build(path, float(scale), field, tol)

    if not cache:
        return build()
    from fixstiff.geometry.mesh import cache as mesh_cache

    return mesh_cache.cached_load(path, float(scale), tol, field, build)


def _build(path: Path, scale: float, field: str, tol: _tolerances.Tolerances) -> PartMesh:
    """:func:`load_mesh` without the cache."""
    vertices, faces = read_mesh_file(path, field)
    with np.errstate(over="ignore", invalid="ignore"):  # checked just below
        vertices = vertices * float(scale)
        lo, hi = bounds(vertices)
        ext = hi - lo
        size = float(np.hypot(np.hypot(ext[0], ext[1]), ext[2]))  # no underflow in squares
    repair.check_size(size, scale, field)
    warnings: list[str] = []
    vertices, faces, merged = repair.merge_close(vertices, faces, tol.mesh_merge)
    if merged:
        warnings.append(
            f"merged {merged} vertices closer than {tol.mesh_merge:g} of the part size to "
            "another (corners the exporter rounded differently)"
        )
    faces = np.ascontiguousarray(faces, dtype=INDEX)
    data: dict[str, np.ndarray] | None
    faces, data = repair.drop_degenerate(vertices, faces, field, warnings)
    topo = Topology(faces)
    n_faces = len(faces)
    faces, topo = repair.drop_duplicates(faces, topo, warnings)
    six_v = data.pop("six_v") if len(faces) == n_faces else None  # still these faces?
    faces, topo, shells, flipped = repair.orient(vertices, faces, topo, field, warnings, six_v)
    del six_v
    used = np.zeros(len(vertices), dtype=bool)
    used[faces] = True
    if not used.all():  # unreferenced vertices would distort neighbourhoods
        # the renumbering keeps the vertex order, hence the edge order and the topology
        remap = (np.cumsum(used) - 1).astype(INDEX)
        vertices, faces = vertices[used], remap[faces]
    del used
    repair.check_units(vertices, scale, warnings)
    for text in warnings:  # callers show PartMesh.warnings; log for library users
        log.info("%s: %s", path, text)
    if len(faces) != n_faces or flipped:
        data = None  # PartMesh recomputes the face data
    # handed over in a dict that PartMesh empties, so that the topology (only needed to
    # build the edge tables) is freed before the search trees are built
    parts = {"topology": topo, "face_data": data, "shells": shells}
    del topo, data
    return PartMesh._from_arrays(vertices, faces, parts, warnings=warnings, field=field, tol=tol)
