"""Fixtures of the paper's planar examples that several test modules build (Lin, Burdick,
Rimon 2004): Example 4's triangle grasp, the lens of Examples 7 (continued) and 9,
Example 8's square plate."""

import numpy as np

from helpers.builders import STEEL, planar, unit


def triangle(rho, r_A, f_T, **kw):
    """Example 4: an equilateral triangle of inradius rho [m] held by three fingers of
    radius r_A [m] at its edge midpoints (flat part, l_c = 2 rho), total preload f_T [N]."""
    angles = [90, 210, 330]
    return planar(
        [rho * unit(a) for a in angles],
        [-unit(a) for a in angles],
        np.inf,
        r_A,
        preload=f_T,
        l_c=2 * rho,
        **kw,
    )


def four_finger(phi, r_B, r_A, c, f_T, model="hertz", stiffness=None, k_c=None, l_c=0.04, loads=()):
    """Examples 7 (continued) and 9: a lens bounded by arcs of radius r_B centred at
    (+-c, 0); fingers at angle phi from the x axis on each arc."""
    s, co = np.sin(phi), np.cos(phi)
    pts, nrm = [], []
    for side in (1, -1):  # left arc centred at (+c, 0), right arc at (-c, 0)
        for sy in (1, -1):
            pts.append([side * (c - r_B * co), sy * r_B * s])
            nrm.append([side * co, -sy * s])
    return planar(
        pts,
        nrm,
        r_B,
        r_A,
        preload=f_T,
        model=model,
        stiffness=stiffness,
        k_c=k_c,
        l_c=l_c,
        part_material=STEEL,
        tip_material=STEEL,
        loads=loads,
    )


def square_plate(a, r_A, f_T, model="hertz", stiffness=None, tau=1.0):
    """Fig. 1: four spherical fingers on a square plate of edge 2a, normals +-x, +-y with
    lever arms a (K1 = f' diag(2, 2, 4a^2)); deflection points: the plate's vertices."""
    pts = [[-a, -a], [a, a], [-a, -a], [a, a]]
    nrm = [[1, 0], [-1, 0], [0, 1], [0, -1]]
    vertices = np.array([[a, a, 0], [-a, a, 0], [-a, -a, 0], [a, -a, 0]], float)
    return planar(
        pts,
        nrm,
        np.inf,
        r_A,
        preload=f_T,
        model=model,
        stiffness=stiffness,
        part_material=STEEL,
        tip_material=STEEL,
        loads=[[0, 0, tau]],
        points_of_part=vertices,
    )
