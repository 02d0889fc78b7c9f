"""Meshes whose cleaned arrays are pinned bit for bit (tests/test_mesh_pipeline.py).

``tests/golden/mesh_pipeline.npz`` holds :meth:`PartMesh.cache_state` (every array the
mesh cache stores: vertices, faces in order, normals, neighbours, feature edges, shells,
the face, edge and vertex grids) and the warnings of each mesh below, as the load
pipeline of commit cafc542 built them (before the cold pipeline was rewritten for
issue 18), with the STL readers' vertices renumbered in first-occurrence order
(``LOADER_VERSION`` 6, branch ``meshcold2``: vertices, faces, feature edges and the
vertex-indexed grids permuted, nothing else; the torture meshes' merged vertices
represented by their first corner's copy, 1e-23 m from the former).  Regenerate
only after an intended change of what ``load_mesh`` builds (and bump
``cache.LOADER_VERSION`` then): ``python tests/helpers/mesh_zoo.py``.
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "tests" / "golden" / "mesh_pipeline.npz"
#: Shipped meshes and their scales to metres.
SHIPPED = {
    "housing": ("fixstiff/examples/housing.stl", 0.001),
    "plate": ("fixstiff/examples/plate.stl", 0.001),
}


def _icosphere(subdivisions: int, radius: float, centre) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return np.asarray(s.vertices) + np.asarray(centre), np.asarray(s.faces)


def torture_corners(seed: int = 18) -> np.ndarray:
    """Corners (m, 3, 3) [mm] of a part with every defect the loader repairs: an outer
    sphere with 10 % of its faces flipped and zeros written as -1e-20 on some faces
    (vertex merge), a cavity wound inward, a second body (a box) wound inside out but
    for one side, an open flat patch, duplicate faces, degenerate faces (a repeated
    corner, three collinear corners); faces shuffled."""
    import trimesh

    rng = np.random.default_rng(seed)
    parts = []
    v, f = _icosphere(3, 50.0, (0.0, 0.0, 0.0))
    outer = v[f]
    flip = rng.random(len(f)) < 0.1
    outer[flip] = outer[flip, ::-1]
    seam = (outer == 0.0) & (rng.random(outer.shape) < 0.5)
    outer[seam] = -1e-20  # a zero written as -1e-20 on some faces: merged (1e-22 apart)
    parts.append(outer)
    v, f = _icosphere(2, 20.0, (5.0, -3.0, 2.0))
    parts.append(v[f][:, ::-1])  # a cavity wound into the void
    box = trimesh.creation.box(extents=(20.0, 12.0, 8.0))
    corners = (np.asarray(box.vertices) + (90.0, 0.0, 0.0))[np.asarray(box.faces)]
    corners = corners[:, ::-1]  # inside out
    corners[4:6] = corners[4:6, ::-1]  # and one side wound the other way
    parts.append(corners)
    gx, gy = np.meshgrid(np.linspace(0, 30, 7), np.linspace(0, 20, 5), indexing="ij")
    grid = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, 70.0)]) + (0.0, -10.0, 0.0)
    quads = []
    for i in range(6):
        for j in range(4):
            a, b, c, d = i * 5 + j, (i + 1) * 5 + j, (i + 1) * 5 + j + 1, i * 5 + j + 1
            quads += [(a, b, c), (a, c, d)]
    parts.append(grid[np.array(quads)])
    parts.append(outer[rng.choice(len(outer), 6, replace=False)])  # duplicates
    p = outer[0]
    parts.append(np.array([[p[0], p[0], p[1]], [p[0], 0.5 * (p[0] + p[1]), p[1]]]))
    out = np.concatenate(parts)
    return out[rng.permutation(len(out))]


def write_stl(path: Path, corners: np.ndarray) -> None:
    """Binary STL of corners (m, 3, 3) (float32, normals zero)."""
    tri = np.asarray(corners).astype("<f4")
    header = b"fixstiff mesh zoo".ljust(80, b" ") + struct.pack("<I", len(tri))
    records = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    records["v"] = tri
    path.write_bytes(header + records.tobytes())


def write_obj(path: Path, corners: np.ndarray) -> None:
    """OBJ with a vertex per corner (so every merge is the loader's)."""
    flat = np.asarray(corners, dtype=float).reshape(-1, 3)
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in flat.tolist()]
    lines += [f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}" for i in range(len(corners))]
    path.write_text("\n".join(lines) + "\n")


def write_ascii_stl(path: Path, corners: np.ndarray) -> None:
    lines = ["solid zoo"]
    for tri in np.asarray(corners, dtype=np.float32).astype(float).tolist():
        lines += ["facet normal 0 0 0", "outer loop"]
        lines += [f"vertex {x!r} {y!r} {z!r}" for x, y, z in tri]
        lines += ["endloop", "endfacet"]
    path.write_text("\n".join(lines + ["endsolid zoo"]) + "\n")


def zoo(tmp: Path) -> dict[str, tuple[Path, float]]:
    """Every pinned mesh: name -> (file, scale to metres)."""
    out = {name: (ROOT / rel, scale) for name, (rel, scale) in SHIPPED.items()}
    corners = torture_corners()
    for name, writer in (
        ("torture.stl", write_stl),
        ("torture_ascii.stl", write_ascii_stl),
        ("torture.obj", write_obj),
    ):
        writer(tmp / name, corners)
        out[name] = (tmp / name, 0.001)
    return out


def built(path: Path, scale: float) -> dict[str, np.ndarray]:
    """What ``load_mesh(cache=False)`` builds, as arrays (the warnings as one string)."""
    from fixstiff.geometry.mesh import load_mesh

    mesh = load_mesh(path, scale, cache=False)
    state = dict(mesh.cache_state())
    state["warnings"] = np.array("\n".join(mesh.warnings + list(mesh._shells.notes)))
    return state


def main() -> None:
    import tempfile

    arrays = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (path, scale) in zoo(Path(tmp)).items():
            for key, value in built(path, scale).items():
                arrays[f"{name}/{key}"] = value
    np.savez_compressed(REFERENCE, **arrays)
    sys.stdout.write(f"{REFERENCE}: {len(arrays)} arrays\n")


if __name__ == "__main__":
    main()
