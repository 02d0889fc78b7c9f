"""Exact line-contact geometry, independent of fixstiff's overlap model: a rigid tip
cylinder (radius R_A; inf: a flat face) fixed in space along a, touching a part whose face
is a cylinder of signed radius R_B (inf: flat; < 0: a hole) straight along a at p, the part
moving with x -> R(omega) x + d (rotation vector, as the paper's exponential coordinates).

The overlap of the slice ``a . (x - p) = s`` (perpendicular to the tip's axis) is exact:

- a flat part face: the tip's support along the moved face normal n' minus the axis'
  height above the face, ``R_A sqrt(1 - (n' . a)^2) - n' . (c_A + s a - x')``
  (tests/helpers/plate.py's slices);
- a flat tip (a V-block's face through p with normal n): the part cylinder's section is
  an ellipse (semi-axes |R_B| / (a . a') along the axis' tilt and |R_B|) whose support
  along n is ``|R_B| sqrt(1 + (n . a')^2 / (a . a')^2)``: the overlap is that plus its
  centre's height ``n . (x_c - p - s a)``;
- two cylinders: ``R_A - min |x - c_A(s)|`` over the ellipse's boundary (Newton on the
  angle to round-off), for a convex face and a hole alike.

A line's energy is the Winkler average ``(1/L) int U(delta_0 + delta(s)) ds`` of the law's
energy U over 16 Gauss-Legendre slices, with the preset overlap delta_0 the contact's
reference overlap (the slices touch at q = 0).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def slice_overlap(q, s, p, N, a, R_A, R_B) -> float:
    """Exact overlap [m] of the slice at ``s`` along the line (module docstring); 0 at
    q = 0 for every s."""
    Rm = Rotation.from_rotvec(np.asarray(q[3:], float)).as_matrix()
    d = np.asarray(q[:3], float)
    n = -N
    ap = Rm @ a
    if np.isinf(R_B):
        c = p + R_A * n + s * a
        nn = Rm @ n
        return float(R_A * np.sqrt(1 - (nn @ a) ** 2) - nn @ (c - (Rm @ p + d)))
    x0 = Rm @ (p + R_B * N) + d  # the moved axis of the part's face
    alpha = a @ ap
    xc = x0 + (a @ (p + s * a - x0)) / alpha * ap  # where it crosses the slice
    if np.isinf(R_A):
        return float(n @ (xc - p - s * a) + abs(R_B) * np.sqrt(1 + (n @ ap) ** 2 / alpha**2))
    cA = p + R_A * n + s * a
    tilt = ap - alpha * a
    e = np.cross(a, n) if np.linalg.norm(tilt) < 1e-9 else tilt - (tilt @ a) * a
    e = e / np.linalg.norm(e)
    f = np.cross(a, e)
    A, B = abs(R_B) / alpha, abs(R_B)
    w = cA - xc
    th = np.arctan2((w @ f) / B, (w @ e) / A)
    for _ in range(60):
        x = xc + A * np.cos(th) * e + B * np.sin(th) * f
        dx = -A * np.sin(th) * e + B * np.cos(th) * f
        ddx = -A * np.cos(th) * e - B * np.sin(th) * f
        step = ((x - cA) @ dx) / (dx @ dx + (x - cA) @ ddx)
        th -= step
        if abs(step) < 1e-17:
            break
    x = xc + A * np.cos(th) * e + B * np.sin(th) * f
    return float(R_A - np.linalg.norm(x - cA))


def mean_overlap(q, p, N, a, R_A, R_B, L) -> float:
    """The Winkler-averaged overlap ``(1/L) int delta(s) ds`` [m] (16 Gauss-Legendre
    slices)."""
    s, w = np.polynomial.legendre.leggauss(16)
    return float(
        sum(wi / 2 * slice_overlap(q, 0.5 * L * si, p, N, a, R_A, R_B) for si, wi in zip(s, w))
    )


def line_energy(q, lines) -> float:
    """Elastic energy [J] of line contacts ``lines``: tuples (p, N, a, R_A, R_B, L, c,
    exponent, delta_0) with the law ``F = c delta^exponent``."""
    s, w = np.polynomial.legendre.leggauss(16)
    V = 0.0
    for p, N, a, R_A, R_B, L, c, e, d0 in lines:
        for si, wi in zip(s, w):
            delta = d0 + slice_overlap(q, 0.5 * L * si, p, N, a, R_A, R_B)
            V += wi / 2 * c * max(delta, 0.0) ** (e + 1) / (e + 1)
    return V
