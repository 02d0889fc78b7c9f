"""Snap a point onto a part: the contact point nearest to where a designer points.

Used by ``point: {near: [...], face: n}`` in fixture files and by ``fixstiff locate``:
the returned point is on the surface, so the contact is then located there exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from fixstiff.errors import GeometryError
from fixstiff.geometry.surface import SurfacePoint


@dataclass(frozen=True)
class Snap:
    """A point snapped onto a part.

    Attributes
    ----------
    surface : SurfacePoint
        The part's geometry at the snapped point (``surface.point`` [m];
        ``surface.distance`` [m] is how far it is from ``near``).
    face : int or None
        The face it lies on: a STEP face number (from 1), a mesh triangle (from 0); None
        on an analytic shape.
    face_type : str
        ``plane``, ``cylinder``, ... (STEP), ``triangle`` (mesh) or the shape's type.
    """

    surface: SurfacePoint
    face: int | None
    face_type: str

    @property
    def where(self) -> str:
        """``face 7 (cylinder)``, ``triangle 1204`` or ``the ellipsoid``."""
        if self.face is None:
            return f"the {self.face_type}"
        if self.face_type == "triangle":
            return f"triangle {self.face}"
        return f"face {self.face} ({self.face_type})"


def snap(locator: Any, near: np.ndarray, *, face: int | None = None, field: str) -> Snap:
    """The closest point of a part to ``near`` (on face ``face`` if given), however far.

    Parameters
    ----------
    locator : StepPart, PartMesh or Shape
        The part (``fixture.part.mesh`` or ``fixture.part.shape``).
    near : (3,) float [m]
    face : int, optional
        STEP part: face number (from 1); mesh: triangle index (from 0, as in ``fit.face``).
        Not for analytic shapes.
    field : str
        Field named in errors.

    Returns
    -------
    Snap

    Raises
    ------
    GeometryError
        A face on an analytic shape or out of range, or the snapped point lies on an edge
        or a corner (the contact would be refused there).
    """
    from fixstiff.geometry.mesh import PartMesh
    from fixstiff.geometry.step import StepPart

    near = np.asarray(near, dtype=float)
    if isinstance(locator, StepPart):
        sp = locator.locate(near, field=field, max_distance=math.inf, face=face)
        return Snap(sp, sp.fit["face"], sp.fit["face_type"])
    if isinstance(locator, PartMesh):
        if face is None:
            sp = locator.locate(near, field=field, max_distance=math.inf)
            return Snap(sp, int(sp.fit["face"]), "triangle")
        n = locator.n_faces
        if isinstance(face, bool) or not isinstance(face, (int, np.integer)) or not 0 <= face < n:
            raise GeometryError(
                f"no triangle {face!r}: the mesh has triangles 0 to {n - 1}",
                field=f"{field}.face",
                value=face,
                expected=f"a triangle index 0 to {n - 1} (`fixstiff locate` names them)",
            )
        import trimesh

        tri = np.asarray(locator.mesh.triangles[int(face)], dtype=float)
        q = trimesh.triangles.closest_point(tri[None], near[None])[0]
        sp = locator.locate(q, field=field)
        return Snap(replace(sp, distance=float(np.linalg.norm(near - q))), int(face), "triangle")
    if face is not None:
        raise GeometryError(
            "face applies to STEP and mesh parts; an analytic shape has no face numbers",
            field=f"{field}.face",
            value=face,
            expected="near: [x, y, z] alone",
        )
    sp = locator.locate(near, field=field, max_distance=math.inf)
    return Snap(sp, None, locator.type_name)
