"""CAD parts (STEP, IGES): exact closest points, normals and principal curvatures on a B-rep.

:func:`load_step` reads a ``.step``/``.stp`` (or ``.iges``/``.igs``) file through
OpenCASCADE's Python bindings (the optional extra ``fixstiff[cad]``, package
``cadquery-ocp-novtk``; imported only here, inside the functions) and returns a
:class:`StepPart`, which places fixels like :class:`~fixstiff.geometry.shapes.Shape` and
:class:`~fixstiff.geometry.mesh.PartMesh` do (``locate``, ``characteristic_length``,
``sample_points``):

1. **Closest point.**  The exact distance from the point to every face whose bounding box
   can hold a closer point (``BRepExtrema_DistShapeShape`` against each trimmed face,
   nearest boxes first), refined by Newton steps on ``|S(u, v) - p|^2``.
2. **Edges and vertices.**  A closest point within ``edge_margin`` of an edge is refused
   unless the two faces meet smoothly there (same normal and same curvature matrix, to
   ``DEFAULT.cad_smooth``): seams of periodic faces and splits of one smooth surface are
   not edges to a contact.  The message names the faces that meet there (numbered from 1 in
   the order of ``TopExp::MapShapes``, as FreeCAD's ``Face12``).
3. **Geometry.**  Normal, principal curvatures and directions from the surface's first and
   second fundamental forms (``BRepLProp_SLProps``), at the face's (u, v).  OpenCASCADE
   gives them against ``D1U x D1V``; a face of a solid whose orientation is
   ``TopAbs_REVERSED`` has its material on the other side, so the inward normal is
   ``+-(D1U x D1V)`` by orientation and the curvatures change sign with it: radii come out
   positive where the part is convex, negative where concave, ``inf`` where flat
   (docs/equations.md, Errata: signs).
4. **Sample points** for the maximal deflection: edge divisions and the tessellation of
   every face that can bulge out (see :meth:`StepPart.sample_points`).

Units: the reader converts the file to millimetres (OpenCASCADE's default session unit),
reading the file's own length unit from its header (STEP ``LENGTH_UNIT``, the IGES global
section); :class:`StepPart` keeps the shape in millimetres, where OpenCASCADE's tolerances
(``Precision::Confusion`` = 1e-7) are meant to work, and converts at its interface: points
in and out in metres, radii in metres.  ``scale`` (file numbers to metres) overrides the
header for files whose header is wrong.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from fixstiff.errors import CadError, GeometryError, MissingDependencyError
from fixstiff.geometry.surface import SurfacePoint, tangent_basis
from fixstiff.tolerances import DEFAULT, Tolerances
from fixstiff.units import UNITS, format_length, format_point, unit_of_scale

log = logging.getLogger(__name__)

#: File suffixes read as STEP and as IGES.
STEP_SUFFIXES = (".step", ".stp")
IGES_SUFFIXES = (".iges", ".igs")
#: Unit names of STEP headers (``FileUnits``) and IGES global sections -> fixstiff unit.
_UNIT_NAMES = {
    "millimetre": "mm",
    "millimeter": "mm",
    "mm": "mm",
    "metre": "m",
    "meter": "m",
    "m": "m",
    "centimetre": "cm",
    "centimeter": "cm",
    "cm": "cm",
    "micrometre": "um",
    "micrometer": "um",
    "micron": "um",
    "um": "um",
    "inch": "in",
    "in": "in",
    "foot": "ft",
    "ft": "ft",
}
#: Newton steps that polish the closest point (each squares the error; 4 reach round-off).
_NEWTON_STEPS = 4
#: Sag of the edge divisions and face tessellations behind :meth:`StepPart.sample_points`,
#: over the part size l_c: a rotation omega's maximal point deflection is underestimated by
#: at most |omega| * 1e-3 l_c (~0.1 %).  1e-4 costs 5-10x the time on B-spline faces
#: (BRepMesh: 0.6 s -> 5 s for a NURBS sphere) for a digit nobody designs to.
_SAMPLE_DEFLECTION = 1e-3
#: OpenCASCADE's Precision::Confusion [mm]: coincident points, null derivatives.
_CONFUSION = 1e-7

_FACE_TYPES = {
    "GeomAbs_Plane": "plane",
    "GeomAbs_Cylinder": "cylinder",
    "GeomAbs_Cone": "cone",
    "GeomAbs_Sphere": "sphere",
    "GeomAbs_Torus": "torus",
    "GeomAbs_BezierSurface": "bezier",
    "GeomAbs_BSplineSurface": "bspline",
    "GeomAbs_SurfaceOfRevolution": "revolution",
    "GeomAbs_SurfaceOfExtrusion": "extrusion",
    "GeomAbs_OffsetSurface": "offset",
    "GeomAbs_OtherSurface": "other",
}


def _ocp(field: str | None = None):
    """Import OpenCASCADE (the ``cad`` extra) and silence its console messages (the
    library never prints); MissingDependencyError naming the extra when absent."""
    try:
        from OCP.Message import Message, Message_Gravity
    except ImportError as err:
        raise MissingDependencyError(
            "reading STEP or IGES parts needs OpenCASCADE (package cadquery-ocp-novtk), "
            "which is not installed",
            field=field,
            value=str(err),
            hint="install it with: pip install 'fixstiff[cad]'",
        ) from err
    for printer in Message.DefaultMessenger_s().Printers():
        printer.SetTraceLevel(Message_Gravity.Message_Fail)


@dataclass(frozen=True)
class FaceInfo:
    """One face of a B-rep part.

    Attributes
    ----------
    index : int
        1-based number (``TopExp::MapShapes`` order, as FreeCAD's ``Face<n>``).
    type : str
        ``plane``, ``cylinder``, ``cone``, ``sphere``, ``torus``, ``bspline``, ``bezier``,
        ``revolution``, ``extrusion``, ``offset`` or ``other``.
    """

    index: int
    type: str

    def __str__(self) -> str:
        return f"face {self.index} ({self.type})"


# --------------------------------------------------------------------------- loading


def load_step(
    path: str | Path,
    scale: float | None = None,
    *,
    field: str = "part.step",
    tol: Tolerances | None = None,
) -> StepPart:
    """Read a STEP (``.step``/``.stp``) or IGES (``.iges``/``.igs``) part.

    Parameters
    ----------
    path : str or Path
    scale : float, optional
        Factor from the file's numbers to metres, overriding the unit of its header
        (default: the header's unit).
    field : str
        Fixture-file field named in errors.
    tol : Tolerances, optional

    Returns
    -------
    StepPart

    Raises
    ------
    MissingDependencyError
        OpenCASCADE (``fixstiff[cad]``) is not installed.
    CadError
        Missing or unreadable file, no faces, a bad ``scale``.
    """
    path = Path(path)
    expected = "a STEP (.step, .stp) or IGES (.iges, .igs) file"
    suffix = path.suffix.lower()
    if suffix not in STEP_SUFFIXES + IGES_SUFFIXES:
        raise CadError(
            f"not a STEP or IGES file name: {path.name}",
            field=field,
            value=str(path),
            expected=expected,
        )
    if not path.is_file():
        raise CadError("CAD file not found", field=field, value=str(path), expected=expected)
    if scale is not None and not (math.isfinite(scale) and scale > 0):
        raise CadError(
            "scale must be a positive number",
            field=field.rsplit(".", 1)[0] + ".scale",
            value=scale,
            expected="a positive factor from the file's numbers to metres",
        )
    _ocp(field)
    from OCP.IFSelect import IFSelect_RetDone

    if suffix in STEP_SUFFIXES:
        from OCP.OCP.collections import Sequence_TCollection_AsciiString as Names
        from OCP.STEPControl import STEPControl_Reader

        reader = STEPControl_Reader()
        status = reader.ReadFile(str(path))
        names: list[str] = []
        if status == IFSelect_RetDone:
            lengths, angles, solid_angles = Names(), Names(), Names()
            reader.FileUnits(lengths, angles, solid_angles)
            names = [lengths.Value(i).ToCString() for i in range(1, lengths.Length() + 1)]
    else:
        from OCP.IGESControl import IGESControl_Reader

        reader = IGESControl_Reader()
        status = reader.ReadFile(str(path))
        names = (
            []
            if status != IFSelect_RetDone
            else [reader.IGESModel().GlobalSection().UnitName().ToCString()]
        )
    if status != IFSelect_RetDone:
        raise CadError(
            f"cannot read the CAD file ({status.name})",
            field=field,
            value=str(path),
            expected=expected,
        )
    reader.TransferRoots()
    shape = reader.OneShape()
    units = {_UNIT_NAMES.get(n.strip().lower()) for n in names}
    warnings: list[str] = []
    if len(units) > 1:
        warnings.append(f"the file mixes length units {sorted(names)}: read as millimetres")
    file_unit = units.pop() if len(units) == 1 else None
    if scale is not None:
        # internal numbers are millimetres converted from the file's unit
        file_mm = UNITS["length"][file_unit] * 1e3 if file_unit else 1.0
        to_m = scale / file_mm
        if file_unit is not None and not math.isclose(scale, UNITS["length"][file_unit]):
            warnings.append(
                f"part.scale {scale:g} overrides the file's unit ({names[0]}, "
                f"{UNITS['length'][file_unit]:g} m)"
            )
        unit = unit_of_scale(scale)
    else:
        if file_unit is None:
            warnings.append(
                f"the file's length unit {names or '(none)'} is not known: read as millimetres"
            )
        to_m, unit = 1e-3, file_unit or "mm"
    part = StepPart(shape, to_m=to_m, unit=unit, warnings=warnings, field=field, tol=tol)
    for text in part.warnings:  # callers show StepPart.warnings; log for library users
        log.info("%s: %s", path, text)
    return part


# --------------------------------------------------------------------------- the part


class StepPart:
    """A B-rep part that places fixels with the exact geometry of its faces.

    Parameters
    ----------
    shape : OCP TopoDS_Shape
        The part, in model units.
    to_m : float
        Model units to metres (1e-3: the shape is in millimetres).
    unit : str or None
        The length unit of the file (``mm``, ``in``, ...), for messages.
    warnings : list of str
    field : str
        Fixture-file field named in errors.
    tol : Tolerances, optional

    Attributes
    ----------
    faces : tuple of FaceInfo
        Every face, ``faces[i - 1]`` being face ``i``.
    characteristic_length : float [m]
        Half the bounding-box diagonal.
    closed : bool
        Whether every edge joins two faces (a closed shell).
    warnings : list of str
    """

    type_name: ClassVar[str] = "step"
    planar: ClassVar[bool] = False

    def __init__(
        self,
        shape: Any,
        *,
        to_m: float = 1e-3,
        unit: str | None = "mm",
        warnings: list[str] | None = None,
        field: str = "part.step",
        tol: Tolerances | None = None,
    ) -> None:
        _ocp(field)
        from OCP.Bnd import Bnd_Box
        from OCP.BRepAdaptor import BRepAdaptor_Surface
        from OCP.BRepBndLib import BRepBndLib
        from OCP.OCP.collections import (
            IndexedDataMap_TopoDS_Shape_List_TopoDS_Shape_TopTools_ShapeMapHasher as Ancestors,
        )
        from OCP.OCP.collections import IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as Map
        from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
        from OCP.TopExp import TopExp
        from OCP.TopoDS import TopoDS

        self.shape = shape
        self.to_m = float(to_m)
        self.unit = unit
        self.warnings = list(warnings or [])
        self.field = field
        self.tol = tol or DEFAULT
        face_map = Map()
        TopExp.MapShapes_s(shape, TopAbs_FACE, face_map)
        if face_map.Extent() == 0:
            raise CadError("the CAD file holds no faces", field=field, expected="a solid part")
        self._faces = [TopoDS.Face(face_map.FindKey(i)) for i in range(1, face_map.Extent() + 1)]
        self._face_map = face_map
        self._adaptors = [BRepAdaptor_Surface(f) for f in self._faces]
        self.faces = tuple(
            FaceInfo(i + 1, _FACE_TYPES.get(ad.GetType().name, "other"))
            for i, ad in enumerate(self._adaptors)
        )
        self._boxes = []
        for f in self._faces:
            box = Bnd_Box()
            BRepBndLib.AddOptimal_s(f, box, False, False)
            self._boxes.append(
                (np.array(box.CornerMin().Coord()), np.array(box.CornerMax().Coord()))
            )
        lo = np.min([b[0] for b in self._boxes], axis=0)
        hi = np.max([b[1] for b in self._boxes], axis=0)
        self._lc_model = 0.5 * float(np.linalg.norm(hi - lo))
        self.characteristic_length = self._lc_model * self.to_m
        self._edge_faces = Ancestors()
        TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, self._edge_faces)
        self._vertex_faces = Ancestors()
        TopExp.MapShapesAndAncestors_s(shape, TopAbs_VERTEX, TopAbs_FACE, self._vertex_faces)
        self._edges = self._edge_table()
        self.closed = all(kind != "open" for _, kind, _, _ in self._edges)
        self._inward_sign = self._orientation_sign()

    # ---------------------------------------------------------------- topology

    def _edge_table(self) -> list[tuple[Any, str, tuple[int, ...], tuple[np.ndarray, np.ndarray]]]:
        """(edge, kind, adjacent face indices (0-based), bounding box [model units]) of every
        edge that is not degenerated; kind ``seam`` (one face, twice), ``open`` (one face)
        or ``joint`` (two or more faces)."""
        from OCP.Bnd import Bnd_Box
        from OCP.BRep import BRep_Tool
        from OCP.BRepBndLib import BRepBndLib
        from OCP.TopoDS import TopoDS

        out = []
        for i in range(1, self._edge_faces.Extent() + 1):
            edge = TopoDS.Edge(self._edge_faces.FindKey(i))
            if BRep_Tool.Degenerated_s(edge):
                continue
            faces = sorted(
                {self._face_map.FindIndex(f) - 1 for f in self._edge_faces.FindFromIndex(i)}
            )
            if len(faces) == 1:
                kind = "seam" if BRep_Tool.IsClosed_s(edge, self._faces[faces[0]]) else "open"
            else:
                kind = "joint"
            box = Bnd_Box()
            BRepBndLib.Add_s(edge, box)
            out.append(
                (
                    edge,
                    kind,
                    tuple(faces),
                    (np.array(box.CornerMin().Coord()), np.array(box.CornerMax().Coord())),
                )
            )
        return out

    def _orientation_sign(self) -> float:
        """+1 when the face orientations make OpenCASCADE's outward normals point out of
        the part (a positive volume), -1 for an inverted solid."""
        if not self.closed:
            self.warnings.append(
                "the CAD part is not a closed solid: the inside is taken from the face "
                "orientations; contacts at its open edges are refused"
            )
            return 1.0
        from OCP.BRepGProp import BRepGProp
        from OCP.GProp import GProp_GProps

        props = GProp_GProps()
        BRepGProp.VolumeProperties_s(self.shape, props)
        self._volume_model = abs(float(props.Mass()))
        if props.Mass() < 0:
            self.warnings.append("the solid's faces were oriented inward: inverted")
            return -1.0
        return 1.0

    @property
    def volume(self) -> float | None:
        """V : float [m^3] -- enclosed volume of a closed part (None when open)."""
        if not self.closed:
            return None
        return self._volume_model * self.to_m**3

    # ---------------------------------------------------------------- formatting

    def _len(self, x_m: float) -> str:
        return format_length(x_m, self.unit)

    def _pt(self, p_m: np.ndarray) -> str:
        return format_point(p_m, self.unit)

    # ---------------------------------------------------------------- public API

    def locate(
        self,
        point: Any,
        *,
        field: str = "fixels[0].point",
        max_distance: float | None = None,
        edge_margin: float | None = None,
        face: int | None = None,
    ) -> SurfacePoint:
        """Project a point onto the part and return the exact local contact geometry.

        Parameters
        ----------
        point : (3,) float [m]
            A point in the body frame.
        field : str
            Path of the point in the fixture description, for error messages.
        max_distance : float [m], optional
            Largest accepted distance from the surface; default
            ``tol.on_surface * characteristic_length``.
        edge_margin : float [m], optional
            A closest point this close to an edge or vertex where the faces do not meet
            smoothly is refused; default ``tol.on_surface * characteristic_length``.
        face : int, optional
            Project onto this face (1-based) only.

        Returns
        -------
        SurfacePoint
            Closest point, inward unit normal, signed principal radii (largest curvature
            first) and directions, distance, ``source="step:<face type>"`` and ``fit`` =
            {face, face_type, uv}.

        Raises
        ------
        GeometryError
            Not a point, too far from the surface, at an edge, vertex or open boundary, or
            at a singular point of the face's parameterisation.
        """
        p = np.asarray(point, dtype=float).reshape(-1) if not isinstance(point, str) else None
        if p is None or p.shape != (3,) or not np.all(np.isfinite(p)):
            raise GeometryError(
                "not a point", field=field, value=point, expected="3 finite coordinates [m]"
            )
        lim = self.tol.on_surface * self.characteristic_length
        max_distance = lim if max_distance is None else float(max_distance)
        edge_margin = lim if edge_margin is None else float(edge_margin)
        pm = p / self.to_m
        if face is None:
            i, q, uv = self._closest(pm)
        else:
            i = self._face_index(face, field)
            q, uv = self._closest_on_face(i, pm)
        dist = float(np.linalg.norm(q - pm)) * self.to_m
        if dist > max_distance:
            raise GeometryError(
                f"point is {self._len(dist)} from the surface of the CAD part",
                field=field,
                value=point,
                expected=f"a point on the surface (within {self._len(max_distance)})",
                hint=f"the nearest surface point is {self._pt(q * self.to_m)} on {self.faces[i]}",
            )
        self._check_edges(q, i, edge_margin / self.to_m, field, point)
        normal, radii, dirs = self._geometry(i, uv, field, point)
        return SurfacePoint(
            point=q * self.to_m,
            normal=normal,
            radii=radii * self.to_m,
            directions=dirs,
            distance=dist,
            source=f"step:{self.faces[i].type}",
            fit={
                "face": i + 1,
                "face_type": self.faces[i].type,
                "uv": [float(uv[0]), float(uv[1])],
            },
        )

    def sample_points(self) -> np.ndarray:
        """Points (M, 3) [m] on the part for the maximal deflection.

        A point's displacement ``|v + omega x r|`` is convex in r, so its maximum over the
        part is at an extreme point of the part's convex hull.  On a B-rep those lie on
        edges or inside faces that are convex there -- never inside a plane, nor inside a
        cylinder, cone or sphere that is concave or flat.  So: every edge discretised with
        a sag of at most ``_SAMPLE_DEFLECTION`` part sizes, and the nodes of a
        tessellation with that deflection of every other face; a bulge between samples is
        missed by at most that sag."""
        return self._samples.copy()

    @cached_property
    def _samples(self) -> np.ndarray:
        from OCP.BRep import BRep_Tool
        from OCP.BRepAdaptor import BRepAdaptor_Curve
        from OCP.BRepMesh import BRepMesh_IncrementalMesh
        from OCP.GCPnts import GCPnts_QuasiUniformDeflection
        from OCP.TopExp import TopExp
        from OCP.TopLoc import TopLoc_Location

        sag = _SAMPLE_DEFLECTION * self._lc_model
        pts: list[tuple[float, float, float]] = []
        for edge, _, _, _ in self._edges:
            pts.append(BRep_Tool.Pnt_s(TopExp.FirstVertex_s(edge)).Coord())
            pts.append(BRep_Tool.Pnt_s(TopExp.LastVertex_s(edge)).Coord())
            division = GCPnts_QuasiUniformDeflection(BRepAdaptor_Curve(edge), sag)
            if division.IsDone():
                pts.extend(division.Value(k).Coord() for k in range(1, division.NbPoints() + 1))
        for i, f in enumerate(self._faces):
            if not self._may_bulge(i):
                continue
            BRepMesh_IncrementalMesh(f, sag, False, 0.1, False)
            loc = TopLoc_Location()
            tri = BRep_Tool.Triangulation_s(f, loc)
            if tri is not None:
                trsf = loc.Transformation()
                pts.extend(
                    tri.Node(k).Transformed(trsf).Coord() for k in range(1, tri.NbNodes() + 1)
                )
        return np.asarray(pts, dtype=float) * self.to_m

    def _may_bulge(self, i: int) -> bool:
        """Whether face ``i`` may hold an extreme point of the convex hull inside it: not a
        plane, nor a cylinder, cone or sphere (one curvature sign over the whole face)
        that is concave or flat at its centre."""
        kind = self.faces[i].type
        if kind == "plane":
            return False
        if kind not in ("cylinder", "cone", "sphere"):
            return True
        ad = self._adaptors[i]
        uv = np.array(
            [
                0.5 * (ad.FirstUParameter() + ad.LastUParameter()),
                0.5 * (ad.FirstVParameter() + ad.LastVParameter()),
            ]
        )
        try:
            _, radii, _ = self._geometry(i, uv, self.field, None)
        except GeometryError:
            return True
        return bool(np.any(radii > 0))

    # ---------------------------------------------------------------- closest point

    def _face_index(self, face: Any, field: str) -> int:
        n = len(self.faces)
        if isinstance(face, bool) or not isinstance(face, (int, np.integer)) or not 1 <= face <= n:
            raise GeometryError(
                f"no face {face!r}: the part has faces 1 to {n}",
                field=field,
                value=face,
                expected=f"a face number 1 to {n} (`fixstiff locate` names them)",
            )
        return int(face) - 1

    def _closest(self, pm: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
        """(face index, closest point [model units], its (u, v)) over all faces, visiting
        faces by the distance to their bounding boxes and stopping when no box is closer."""
        lower = [
            float(np.linalg.norm(np.maximum(0.0, np.maximum(lo - pm, pm - hi))))
            for lo, hi in self._boxes
        ]
        best: tuple[float, int, np.ndarray, np.ndarray] | None = None
        for i in np.argsort(lower, kind="stable"):
            if best is not None and lower[i] > best[0]:
                break
            q, uv = self._closest_on_face(int(i), pm)
            d = float(np.linalg.norm(q - pm))
            # strictly closer only: faces meeting at the closest point keep the first, and
            # the edge check below decides whether that point may carry a contact
            if best is None or d < best[0] * (1 - 1e-12):
                best = (d, int(i), q, uv)
        assert best is not None
        return best[1], best[2], best[3]

    def _closest_on_face(self, i: int, pm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Closest point [model units] of trimmed face ``i`` to ``pm`` and its (u, v)."""
        from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
        from OCP.BRepExtrema import BRepExtrema_DistShapeShape, BRepExtrema_IsInFace
        from OCP.gp import gp_Pnt

        vertex = BRepBuilderAPI_MakeVertex(gp_Pnt(*pm)).Vertex()
        ext = BRepExtrema_DistShapeShape(vertex, self._faces[i])
        if not ext.IsDone() or ext.NbSolution() == 0:
            raise GeometryError(
                f"OpenCASCADE found no closest point on {self.faces[i]}",
                field=self.field,
                value=pm.tolist(),
            )
        k = 1
        q = np.array(ext.PointOnShape2(k).Coord())
        if ext.SupportTypeShape2(k) == BRepExtrema_IsInFace:
            uv = np.array(ext.ParOnFaceS2(k))
            return self._newton(i, pm, q, uv)
        return q, self._uv_of(i, q)

    def _uv_of(self, i: int, q: np.ndarray) -> np.ndarray:
        """(u, v) of a point of face ``i`` (on its boundary)."""
        from OCP.BRep import BRep_Tool
        from OCP.gp import gp_Pnt
        from OCP.ShapeAnalysis import ShapeAnalysis_Surface

        sas = ShapeAnalysis_Surface(BRep_Tool.Surface_s(self._faces[i]))
        uv = sas.ValueOfUV(gp_Pnt(*q), _CONFUSION)
        return np.array([uv.X(), uv.Y()])

    def _newton(
        self, i: int, pm: np.ndarray, q: np.ndarray, uv: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Polish an interior closest point: Newton on grad |S(u, v) - p|^2 / 2 = 0; a step
        that leaves the face's parameter box or does not get closer is not taken."""
        from OCP.gp import gp_Pnt, gp_Vec

        ad = self._adaptors[i]
        box = (ad.FirstUParameter(), ad.LastUParameter(), ad.FirstVParameter(), ad.LastVParameter())
        best_d = float(np.linalg.norm(q - pm))
        for _ in range(_NEWTON_STEPS):
            pnt, du, dv, duu, dvv, duv = gp_Pnt(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec()
            ad.D2(float(uv[0]), float(uv[1]), pnt, du, dv, duu, dvv, duv)
            r = np.array(pnt.Coord()) - pm
            su, sv = np.array(du.Coord()), np.array(dv.Coord())
            suu, svv, suv = np.array(duu.Coord()), np.array(dvv.Coord()), np.array(duv.Coord())
            g = np.array([su @ r, sv @ r])
            h = np.array(
                [[su @ su + suu @ r, su @ sv + suv @ r], [su @ sv + suv @ r, sv @ sv + svv @ r]]
            )
            try:
                step = np.linalg.solve(h, -g)
            except np.linalg.LinAlgError:
                break
            new = uv + step
            if not (box[0] <= new[0] <= box[1] and box[2] <= new[1] <= box[3]):
                break
            pnt = ad.Value(float(new[0]), float(new[1]))
            qn = np.array(pnt.Coord())
            dn = float(np.linalg.norm(qn - pm))
            if dn > best_d:
                break
            uv, q, best_d = new, qn, dn
        return q, uv

    # ---------------------------------------------------------------- edges

    def _check_edges(self, q: np.ndarray, i: int, margin: float, field: str, point: Any) -> None:
        """Refuse a closest point within ``margin`` [model units] of an open edge or of an
        edge whose faces do not meet smoothly there."""
        from OCP.BRep import BRep_Tool
        from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
        from OCP.BRepExtrema import BRepExtrema_DistShapeShape
        from OCP.gp import gp_Pnt
        from OCP.TopExp import TopExp

        vertex = None
        for edge, kind, faces, (lo, hi) in self._edges:
            if kind == "seam" or np.any(q < lo - margin) or np.any(q > hi + margin):
                continue
            vertex = vertex or BRepBuilderAPI_MakeVertex(gp_Pnt(*q)).Vertex()
            ext = BRepExtrema_DistShapeShape(vertex, edge)
            if not ext.IsDone() or ext.Value() > margin:
                continue
            e = np.array(ext.PointOnShape2(1).Coord())
            if kind == "joint" and self._smooth_at(e, faces):
                continue
            d = self._len(float(ext.Value()) * self.to_m)
            ends = [TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge)]
            corner = [
                v
                for v in ends
                if np.linalg.norm(np.array(BRep_Tool.Pnt_s(v).Coord()) - q) <= margin
            ]
            around = sorted(
                {
                    self._face_map.FindIndex(f)
                    for v in corner
                    for f in self._vertex_faces.FindFromKey(v)
                }
            )
            if len(around) >= 3:  # a corner; a vertex on a seam or a split is still the edge
                at = np.array(BRep_Tool.Pnt_s(corner[0]).Coord()) * self.to_m
                names = [str(self.faces[k - 1]) for k in around]
                where = (
                    f"at a vertex {self._pt(at)} where {', '.join(names[:-1])} and {names[-1]} meet"
                )
            elif kind == "open":
                where = f"on an open edge of {self.faces[faces[0]]} (the part is not closed there)"
            else:
                where = f"on the edge between {' and '.join(str(self.faces[k]) for k in faces)}"
            raise GeometryError(
                f"point is {where} ({d} from it)",
                field=field,
                value=point,
                expected=f"a point at least {self._len(margin * self.to_m)} from any edge",
                hint="the normal or the curvature is not defined there; move the contact "
                "onto a smooth part of a face",
            )

    def _smooth_at(self, e: np.ndarray, faces: tuple[int, ...]) -> bool:
        """Whether the faces meeting at edge point ``e`` have one normal and one curvature
        matrix there (to ``tol.cad_smooth``)."""
        geoms = []
        for k in faces:
            try:
                n, radii, dirs = self._geometry(k, self._uv_of(k, e), self.field, None)
            except GeometryError:
                return False
            kappa = np.where(np.isinf(radii), 0.0, 1.0 / radii)
            geoms.append((n, (dirs.T * kappa) @ dirs))
        n0, l0 = geoms[0]
        scale = max(1.0 / self._lc_model, *(float(np.abs(l).max()) for _, l in geoms))
        return all(
            float(np.linalg.norm(n - n0)) <= self.tol.cad_smooth
            and float(np.abs(l - l0).max()) <= self.tol.cad_smooth * scale
            for n, l in geoms[1:]
        )

    # ---------------------------------------------------------------- geometry

    def _geometry(
        self, i: int, uv: np.ndarray, field: str, point: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Inward normal (3,), signed radii (2,) [model units] and directions (2, 3) of
        face ``i`` at ``uv`` from its fundamental forms."""
        from OCP.BRepLProp import BRepLProp_SLProps
        from OCP.gp import gp_Dir
        from OCP.TopAbs import TopAbs_REVERSED

        ad = self._adaptors[i]
        props = BRepLProp_SLProps(ad, float(uv[0]), float(uv[1]), 2, _CONFUSION * 1e-2)
        info = self.faces[i]
        if not props.IsNormalDefined():
            raise GeometryError(
                f"the normal of {info} is not defined at this point (a singular point "
                "of its parameterisation)",
                field=field,
                value=point,
                expected="a point on a regular part of the face",
            )
        # OpenCASCADE's normal is D1U x D1V: out of the material for a FORWARD face
        outward = 1.0 if self._faces[i].Orientation() != TopAbs_REVERSED else -1.0
        outward *= self._inward_sign
        n_surf = np.array(props.Normal().Coord())
        normal = -outward * n_surf
        if info.type == "plane":
            return normal, np.array([math.inf, math.inf]), tangent_basis(normal)
        if props.IsCurvatureDefined():
            kappa = np.array([props.MaxCurvature(), props.MinCurvature()])
            if props.IsUmbilic():
                dirs = tangent_basis(normal)
            else:
                d1, d2 = gp_Dir(), gp_Dir()
                props.CurvatureDirections(d1, d2)
                dirs = np.array([d1.Coord(), d2.Coord()])
        elif info.type == "sphere":  # a pole: D1U vanishes, the sphere is umbilic anyway
            kappa = np.full(2, -1.0 / ad.Sphere().Radius())  # convex against D1U x D1V
            dirs = tangent_basis(normal)
        else:
            raise GeometryError(
                f"the curvature of {info} is not defined at this point (a singular point "
                "of its parameterisation)",
                field=field,
                value=point,
                expected="a point on a regular part of the face",
            )
        # curvature against the inward normal: the sign flips with the normal
        kappa = -outward * kappa
        kappa = np.where(np.abs(kappa) * self._lc_model <= self.tol.cad_flat, 0.0, kappa)
        order = np.argsort(-np.abs(kappa), kind="stable")
        kappa, dirs = kappa[order], dirs[order]
        dirs = dirs - np.outer(dirs @ normal, normal)
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        if np.dot(np.cross(dirs[0], dirs[1]), normal) < 0.0:  # right-handed with the normal
            dirs[1] = -dirs[1]
        with np.errstate(divide="ignore"):
            radii = np.where(kappa == 0.0, math.inf, 1.0 / kappa)
        return normal, radii, dirs

    def __repr__(self) -> str:
        return f"StepPart({len(self.faces)} faces, unit={self.unit!r})"
