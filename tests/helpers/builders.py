"""Small constructors of in-memory fixtures for the tests (explicit contact geometry)."""

from __future__ import annotations

import numpy as np

from fixstiff.mechanics.materials import Material
from fixstiff.model import Fixel, Fixture, Load, Part, Tip

RIGID = Material("rigid", np.inf, 0.3)
ALUMINIUM = Material("aluminium", 73e9, 0.33, 276e6)  # Example 5's part
STEEL = Material("steel", 210e9, 0.3, 350e6)


def planar(
    points,
    normals,
    r_B,
    r_A,
    *,
    model="hertz",
    preload=10.0,
    stiffness=None,
    part_material=ALUMINIUM,
    tip_material=RIGID,
    loads=(),
    points_of_part=None,
    **kwargs,
) -> Fixture:
    """Planar fixture with explicit contacts: 2-D points and inward normals, in-plane part
    radii r_B and spherical tips r_A (scalars or one per contact)."""
    pts = np.asarray(points, float)
    nrm = np.asarray(normals, float)
    k = len(pts)
    r_B = np.broadcast_to(np.asarray(r_B, float), (k,))
    r_A = np.broadcast_to(np.asarray(r_A, float), (k,))
    stiff = [None] * k if stiffness is None else list(np.broadcast_to(stiffness, (k,)))
    fixels = tuple(
        Fixel(
            name=f"F{i + 1}",
            point=np.r_[pts[i], 0.0],
            tip=Tip.sphere(r_A[i]),
            material=tip_material,
            normal=np.r_[nrm[i], 0.0],
            part_radii=np.array([r_B[i], np.inf]),
            stiffness=None if stiff[i] is None else float(stiff[i]),
        )
        for i in range(k)
    )
    part = Part(material=part_material, points=points_of_part)
    loads = tuple(Load(f"load{i + 1}", np.asarray(w, float)) for i, w in enumerate(loads))
    return Fixture(
        part=part, fixels=fixels, model=model, planar=True, preload=preload, loads=loads, **kwargs
    )


def spatial(
    points,
    normals,
    part_radii,
    part_directions,
    r_A,
    *,
    model="hertz",
    preload=10.0,
    stiffness=None,
    part_material=ALUMINIUM,
    tip_material=RIGID,
    loads=(),
    origin=(0.0, 0.0, 0.0),
    **kwargs,
) -> Fixture:
    """3-D fixture with explicit contact geometry."""
    pts = np.asarray(points, float)
    k = len(pts)
    r_A = np.broadcast_to(np.asarray(r_A, float), (k,))
    stiff = [None] * k if stiffness is None else list(np.broadcast_to(stiffness, (k,)))
    fixels = tuple(
        Fixel(
            name=f"F{i + 1}",
            point=pts[i],
            tip=Tip.sphere(r_A[i]),
            material=tip_material,
            normal=np.asarray(normals[i], float),
            part_radii=np.asarray(part_radii[i], float),
            part_directions=np.asarray(part_directions[i], float),
            stiffness=None if stiff[i] is None else float(stiff[i]),
        )
        for i in range(k)
    )
    part = Part(material=part_material, origin=np.asarray(origin, float))
    loads = tuple(Load(f"load{i + 1}", np.asarray(w, float)) for i, w in enumerate(loads))
    return Fixture(
        part=part, fixels=fixels, model=model, planar=False, preload=preload, loads=loads, **kwargs
    )


def slab_as_3d(fx: Fixture) -> Fixture:
    """The same contacts as a 3-D fixture (the slab's vertical direction flat)."""
    fixels = tuple(
        Fixel(
            name=f.name,
            point=f.point,
            tip=f.tip,
            material=f.material,
            normal=f.normal,
            part_radii=f.part_radii,
            part_directions=np.vstack([np.cross([0, 0, 1.0], f.normal), [0, 0, 1.0]]),
            stiffness=f.stiffness,
        )
        for f in fx.fixels
    )
    return fx.replace(fixels=fixels, planar=False)


def unit(angle_deg: float) -> np.ndarray:
    a = np.radians(angle_deg)
    return np.array([np.cos(a), np.sin(a)])
