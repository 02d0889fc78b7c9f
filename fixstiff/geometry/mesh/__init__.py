"""Part meshes: load a CAD mesh, place fixels on it, fit normals and principal curvatures.

The pipeline, one module per stage:

- :mod:`.read` and :mod:`.stl` -- mesh files to vertex and face arrays (STL, OBJ and OFF
  read here; PLY, GLB and glTF by trimesh);
- :mod:`.repair` -- merge coincident vertices (relative tolerance), drop degenerate and
  duplicate faces, consistent winding, normals out of the part;
- :mod:`.topology` and :mod:`.shells` -- manifold, open and non-manifold edges; shells
  and how they nest (cavities, doubly covered and overlapping shells);
- :mod:`.proximity` -- exact closest points, feature-edge search, winding numbers;
- :mod:`.fit` -- local height fits and Lepski's rule;
- :mod:`.part` -- :class:`PartMesh`, which locates fixels; :mod:`.load` --
  :func:`load_mesh`.

trimesh is imported only inside functions, and not at all for STL, OBJ and OFF files
unless :attr:`PartMesh.mesh` is used; importing :mod:`fixstiff` does not import this
package.

Memory: indices are int32, the STL is read in blocks, sorts run bucket by bucket and
per-face arrays are computed block by block, so that loading and locating on a 1M-face
STL peaks at ~3x the mesh's own arrays (float64 vertices + int64 faces; BENCHMARKS.md).
"""

from fixstiff.geometry.mesh.load import load_mesh
from fixstiff.geometry.mesh.part import PartMesh

__all__ = ["PartMesh", "load_mesh"]
