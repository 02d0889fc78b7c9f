"""Shells of a part mesh (faces connected across manifold edges) and how they nest.

A solid part's boundary is a set of closed shells whose material count is 0 or 1
everywhere: an outer shell wound outward and cavities nested in it wound inward (into the
void).  Two defects break that and change an analysis silently, because a fixel point is
snapped to the nearest face whatever shell it is on (a second overlapping shell has moved
an answer by 30 %):

- a shell nested in another and wound as a solid (a second body inside the part, or a
  cavity wound the wrong way): the part is covered twice inside it;
- two shells that overlap (partly inside each other): the surface of each inside the
  other is no surface of the part.

Both are **warnings** at load, not errors: a multi-body CAD export often carries such
bodies, and contacts on the outer surface of the part are still right (the analysis
uses the surface only at the contacts; the maximal deflection over all vertices is
taken on the convex hull, which inner vertices do not change).  A contact whose closest
point lies *inside another shell* is an **error** naming both shells (see
:meth:`PartMesh.locate`): its normal and curvature would be those of a buried surface.
The load-time classification tests up to :data:`SAMPLES` vertices of each shell; the
contact test is exact at the contact point.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from fixstiff.geometry.mesh.arrays import INDEX, blocks, bounds, mm, take_rows, triple
from fixstiff.geometry.mesh.proximity import winding_numbers
from fixstiff.geometry.mesh.topology import Topology

#: Vertices of a shell tested against every other closed shell at load.
SAMPLES = 32
#: More closed shells than this are not tested against one another (the test is
#: quadratic in their number; a part has a few, a mesh of loose particles thousands).
MAX_NESTED = 2000
#: A winding number above this is inside, below 1 - INSIDE outside, between: on the surface.
INSIDE = 0.75


@dataclass(frozen=True)
class Shells:
    """Shells of a mesh.

    Attributes
    ----------
    label : (m,) int32
        Shell of each face.
    closed : (n,) bool
        No edge of the shell is open or non-manifold.
    volume : (n,) float [m^3]
        Signed volume of each shell (meaningful for closed shells).
    n_faces : (n,) int
    lo, hi : (n, 3) float [m]
        Bounding box of each shell.
    container : (n,) int
        Innermost closed shell that contains the shell (all its sampled vertices), -1 none.
    depth : (n,) int
        Number of closed shells that contain it.
    overlaps : tuple of (int, int)
        Closed shells partly inside each other.
    order, start : (m,) int32, (n + 1,) int
        Faces sorted by shell: shell ``s`` has faces ``order[start[s]:start[s + 1]]``.
    notes : tuple of str
        What was not checked, for the warnings.
    """

    label: np.ndarray
    closed: np.ndarray
    volume: np.ndarray
    n_faces: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    container: np.ndarray
    depth: np.ndarray
    overlaps: tuple[tuple[int, int], ...]
    order: np.ndarray
    start: np.ndarray
    notes: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        return len(self.closed)

    @classmethod
    def build(
        cls,
        vertices: np.ndarray,
        faces: np.ndarray,
        topo: Topology,
        six_v: np.ndarray | None = None,
    ) -> Shells:
        """Label the shells, measure them and find which closed shells nest or overlap.
        ``six_v``: the faces' :func:`.arrays.triple` if already computed (by
        :func:`.arrays.face_data`), else computed here."""
        m = len(faces)
        n, label = topo.shell_labels(m)
        closed = np.ones(n, dtype=bool)
        closed[label[topo.other_rows // 3]] = False
        if six_v is None:
            six_v = np.empty(m)
            for b in blocks(m):
                six_v[b] = triple(*(take_rows(vertices, faces[b, k]) for k in range(3)))
        volume = np.bincount(label, weights=six_v, minlength=n) / 6.0
        del six_v
        if n == 1:  # the common case: nothing to sort or nest
            lo, hi = (corner[None] for corner in bounds(vertices))
            order, start = np.arange(m, dtype=INDEX), np.array([0, m])
        else:
            order = np.argsort(label, kind="stable").astype(INDEX)
            start = np.searchsorted(label[order], np.arange(n + 1))
            low, high = np.empty((m, 3)), np.empty((m, 3))  # each face's box
            for b in blocks(m):
                corner = take_rows(vertices, faces[b])
                corner.min(axis=1, out=low[b])
                corner.max(axis=1, out=high[b])
            lo = np.minimum.reduceat(take_rows(low, order), start[:-1], axis=0)
            hi = np.maximum.reduceat(take_rows(high, order), start[:-1], axis=0)
            del low, high
        shells = cls(
            label=label,
            closed=closed,
            volume=volume,
            n_faces=np.diff(start),
            lo=lo,
            hi=hi,
            container=np.full(n, -1),
            depth=np.zeros(n, dtype=int),
            overlaps=(),
            order=order,
            start=start,
        )
        if closed.sum() > MAX_NESTED:
            note = (
                f"{int(closed.sum())} closed shells: whether they lie inside one another "
                "is not checked (each is turned outward on its own)"
            )
            return replace(shells, notes=(note,))
        return shells._nest(vertices, faces) if closed.sum() > 1 else shells

    #: The array fields, as :meth:`arrays` names them (``overlaps`` as a (j, 2) array).
    ARRAYS = (
        "label",
        "closed",
        "volume",
        "n_faces",
        "lo",
        "hi",
        "container",
        "depth",
        "overlaps",
        "order",
        "start",
    )

    def arrays(self) -> dict[str, np.ndarray]:
        """The shells as ``shell_<field>`` arrays (``notes`` are text, kept apart)."""
        out = {f"shell_{k}": np.asarray(getattr(self, k)) for k in self.ARRAYS}
        out["shell_overlaps"] = np.array(self.overlaps, dtype=np.int64).reshape(-1, 2)
        return out

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], notes: tuple[str, ...]) -> Shells:
        """Inverse of :meth:`arrays`."""
        kw: dict = {k: arrays[f"shell_{k}"] for k in cls.ARRAYS}
        kw["overlaps"] = tuple((int(a), int(b)) for a, b in kw["overlaps"])
        return cls(**kw, notes=tuple(notes))

    def faces_of(self, s: int | np.integer) -> np.ndarray:
        return self.order[self.start[s] : self.start[s + 1]]

    def _nest(self, vertices: np.ndarray, faces: np.ndarray) -> Shells:
        """Containment of closed shells in one another, from sampled vertices."""
        ids = np.flatnonzero(self.closed)
        container, depth = self.container.copy(), self.depth.copy()
        overlaps = []
        lo, hi = self.lo[ids].T.copy(), self.hi[ids].T.copy()  # (3, k): contiguous rows
        for i in ids:
            h, low = self.hi[i], self.lo[i]
            boxes = (lo[0] <= h[0]) & (lo[1] <= h[1]) & (lo[2] <= h[2])
            boxes &= (hi[0] >= low[0]) & (hi[1] >= low[1]) & (hi[2] >= low[2])
            others = ids[boxes & (ids != i)]
            if len(others) == 0:
                continue
            own = self.faces_of(i)
            pick = own[np.linspace(0, len(own) - 1, min(SAMPLES, len(own))).astype(int)]
            samples = vertices[faces[pick, 0]]
            for j in others:
                w = winding_numbers(samples, vertices, faces[self.faces_of(j)])
                w *= np.sign(self.volume[j])
                inside, outside = w > INSIDE, w < 1.0 - INSIDE
                if inside.all():
                    depth[i] += 1
                    if container[i] < 0 or abs(self.volume[j]) < abs(self.volume[container[i]]):
                        container[i] = j
                elif inside.any() or not outside.any():  # partly inside, or coincident
                    overlaps.append((int(min(i, j)), int(max(i, j))))
        return replace(
            self, container=container, depth=depth, overlaps=tuple(sorted(set(overlaps)))
        )

    def turn_out(self) -> np.ndarray | None:
        """(n,) bool: shells to flip so that the outermost closed shells have a positive
        volume, each nested shell flipped with its outermost container (its winding
        relative to it is the file's); None if none."""
        outer = self.closed & (self.depth == 0)
        turn = outer & (self.volume < 0)
        for s in np.flatnonzero(self.container >= 0):
            top = s
            while self.container[top] >= 0:
                top = self.container[top]
            turn[s] = turn[top]
        return turn if turn.any() else None

    def turned(self, turn: np.ndarray) -> Shells:
        return replace(self, volume=np.where(turn, -self.volume, self.volume))

    def covered(self, s: int) -> bool:
        """Shell ``s`` is nested and wound as a solid where a cavity must be wound inward
        (outermost positive, then alternating): the part is covered twice inside it."""
        if self.container[s] < 0:
            return False
        return bool((self.volume[s] > 0) != (self.depth[s] % 2 == 0))

    def describe(self, s: int) -> str:
        """``shell 2 (240 faces, around (x, y, z) mm)``."""
        centre = 0.5 * (self.lo[s] + self.hi[s])
        return f"shell {s} ({int(self.n_faces[s])} faces, around {mm(centre)} mm)"

    def warnings(self) -> list[str]:
        """One warning per covered shell and per overlapping pair."""
        out = list(self.notes)
        for s in range(self.n):
            if self.covered(s):
                out.append(
                    f"{self.describe(s)} lies inside {self.describe(int(self.container[s]))} "
                    "and is wound as a solid, not as a cavity: the part is covered twice "
                    "there (a second body inside the part?); contacts on it are refused"
                )
        for i, j in self.overlaps:
            out.append(
                f"{self.describe(i)} and {self.describe(j)} overlap: the surface of each "
                "inside the other is not the part's surface; contacts there are refused"
            )
        return out

    def enclosing(self, x: np.ndarray, s: int, vertices: np.ndarray, faces: np.ndarray) -> int:
        """A closed shell other than ``s`` that contains point ``x`` [m], or -1."""
        if self.n == 1:
            return -1
        boxes = np.all(self.lo <= x, axis=1) & np.all(self.hi >= x, axis=1)
        boxes[s] = False
        for j in np.flatnonzero(self.closed & boxes):
            w = winding_numbers(x[None], vertices, faces[self.faces_of(j)])[0]
            if w * np.sign(self.volume[j]) > 0.5:
                return int(j)
        return -1
