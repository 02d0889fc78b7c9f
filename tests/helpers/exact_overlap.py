"""Independent reference for the stiffness core: the exact elastic energy of eq. (5).

Sphere-tipped fingers touch an ellipsoid.  The exact overlap of finger i is
``r_A - dist(tip centre, ellipsoid surface)`` (docs/equations.md, Errata: signs),
evaluated with the ellipsoid moved by a rigid motion q = (d, theta) in exponential
coordinates; the energy's Hessian is taken by central differences.  Nothing here uses
fixstiff's Hessian formulas.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation


def ellipsoid_distance(x: np.ndarray, axes: np.ndarray) -> float:
    """Distance from an outside point x (3,) to the surface of the axis-aligned ellipsoid
    with semi-axes ``axes`` (Eberly: the closest point y_i = a_i^2 x_i / (a_i^2 + t))."""
    a2 = axes**2

    def g(t: float) -> float:
        return float(np.sum(a2 * x**2 / (a2 + t) ** 2) - 1.0)

    hi = float(np.linalg.norm(axes * np.abs(x)))
    t = brentq(g, 0.0, hi, xtol=1e-300, rtol=1e-15, maxiter=400)
    y = a2 * x / (a2 + t)
    return float(np.linalg.norm(x - y))


def ellipsoid_curvatures(axes: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normal (3,) and ascending principal curvatures (2,) [1/m] of the
    ellipsoid with semi-axes ``axes`` at surface point p: the shape operator
    T Hf T^T / |grad F| of F = sum x_i^2 / a_i^2 on the tangent plane."""
    inv2 = 1.0 / np.asarray(axes, dtype=float) ** 2
    grad = 2 * p * inv2
    n_out = grad / np.linalg.norm(grad)
    helper = np.array([1.0, 0, 0]) if abs(n_out[0]) < 0.9 else np.array([0, 1.0, 0])
    t1 = np.cross(helper, n_out)
    t1 /= np.linalg.norm(t1)
    t = np.vstack([t1, np.cross(n_out, t1)])
    shape = t @ np.diag(2 * inv2) @ t.T / np.linalg.norm(grad)
    return n_out, np.sort(np.linalg.eigvalsh(shape))


def ellipsoid_surface(axes: np.ndarray, direction: np.ndarray):
    """Point on the ellipsoid along ``direction`` from its centre, its inward normal, and
    its principal radii and directions (from the second fundamental form)."""
    u = direction / np.linalg.norm(direction)
    x = u / np.sqrt(np.sum(u**2 / axes**2))
    grad = x / axes**2
    n_out = grad / np.linalg.norm(grad)
    # shape operator of the level set phi = sum x_i^2/a_i^2: dN = P Hphi P / |grad phi|
    P = np.eye(3) - np.outer(n_out, n_out)
    S = P @ np.diag(2.0 / axes**2) @ P / np.linalg.norm(2.0 * grad)
    w, v = np.linalg.eigh(S)
    order = np.argsort(-np.abs(w))[:2]
    return x, -n_out, 1.0 / w[order], v[:, order].T


def energy(
    q: np.ndarray,
    centres: np.ndarray,
    r_A: np.ndarray,
    axes: np.ndarray,
    c: np.ndarray,
    p: np.ndarray,
) -> float:
    """Pi(q) of eq. (5) with F = c delta^p; the body moves by x -> R(theta) x + d."""
    R = Rotation.from_rotvec(q[3:]).as_matrix()
    total = 0.0
    for centre, r, ci, pi in zip(centres, r_A, c, p):
        local = R.T @ (centre - q[:3])
        delta = r - ellipsoid_distance(local, axes)
        if delta > 0:
            total += ci * delta ** (pi + 1) / (pi + 1)
    return total


def fd_hessian(fun, q0: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Central-difference Hessian with per-coordinate steps, Richardson-extrapolated."""

    def once(h: np.ndarray) -> np.ndarray:
        n = q0.size
        H = np.zeros((n, n))
        f0 = fun(q0)
        for i in range(n):
            ei = np.zeros(n)
            ei[i] = h[i]
            H[i, i] = (fun(q0 + ei) - 2 * f0 + fun(q0 - ei)) / h[i] ** 2
            for j in range(i + 1, n):
                ej = np.zeros(n)
                ej[j] = h[j]
                H[i, j] = H[j, i] = (
                    fun(q0 + ei + ej) - fun(q0 + ei - ej) - fun(q0 - ei + ej) + fun(q0 - ei - ej)
                ) / (4 * h[i] * h[j])
        return H

    return (4 * once(steps / 2) - once(steps)) / 3
