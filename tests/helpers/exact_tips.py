"""Independent reference for general fingertips: exact overlaps of an ellipsoidal tip
(rotated principal axes) with a plane, a ball, a spherical cavity, a cylinder and a groove,
and the elastic energy of eq. (5) from them.  Used by test_general_tips.py; nothing here
uses fixstiff's Hessian formulas (written in review, adapted)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from fixstiff.analysis import analyze
from fixstiff.geometry import contacts
from fixstiff.mechanics.materials import Material
from fixstiff.model import Fixel, Fixture, Part, Tip

from .exact_overlap import fd_hessian

RIGID = Material("rigid", np.inf, 0.3)
AL = Material("al", 70e9, 0.33, 276e6)


def eberly(x, a, far=False):
    """Distance from x to the closest (or, with far=True, the farthest) point of the
    axis-aligned ellipsoid or ellipse with semi-axes a (Eberly: y_i = a_i^2 x_i / (a_i^2 + t),
    the closest point at the root t > -min a^2, the farthest at the root t < -max a^2)."""
    a2 = a**2

    def g(t):
        return float(np.sum(a2 * x**2 / (a2 + t) ** 2) - 1.0)

    if not far:
        lo = 0.0 if g(0.0) > 0 else -a2.min() * (1 - 1e-15)
        t = brentq(
            g, lo, float(np.linalg.norm(a * np.abs(x))) + 1.0, xtol=1e-300, rtol=1e-15, maxiter=500
        )
    else:
        lo = -a2.max() - float(np.linalg.norm(a * np.abs(x))) - 10 * a2.max()
        while g(lo) > 0:
            lo *= 2
        eps = 1e-16 * a2.max()
        while g(-a2.max() - eps) < 0:  # g -> +inf as t -> -max a^2 from below
            eps *= 10
        t = brentq(g, lo, -a2.max() - eps, xtol=1e-300, rtol=1e-15, maxiter=500)
    y = a2 * x / (a2 + t)
    return float(np.linalg.norm(x - y))


class Ell:
    """tip ellipsoid: centre c, rotation Q (columns = axes), semi-axes a."""

    def __init__(self, c, Q, a):
        self.c, self.Q, self.a = np.asarray(c, float), np.asarray(Q, float), np.asarray(a, float)
        self.M = Q @ np.diag(a**2) @ Q.T

    def support_point(self, n):
        Mn = self.M @ n
        return self.c + Mn / np.sqrt(n @ Mn)

    def curvature_at_support(self, n):
        """principal radii and directions at the point with outward normal n."""
        x = self.support_point(n)
        Minv = np.linalg.inv(self.M)
        grad = 2 * Minv @ (x - self.c)
        nout = grad / np.linalg.norm(grad)
        assert np.allclose(nout, n / np.linalg.norm(n))
        P = np.eye(3) - np.outer(nout, nout)
        S = P @ (2 * Minv) @ P / np.linalg.norm(grad)
        w, v = np.linalg.eigh(S)
        order = np.argsort(-np.abs(w))[:2]
        return x, 1.0 / w[order], v[:, order].T


def overlap(kind, surf, tip_c, tip_M):
    """exact overlap of tip ellipsoid (centre tip_c, matrix tip_M, body frame) with surf."""
    w, Q = np.linalg.eigh(tip_M)
    a = np.sqrt(w)
    if kind == "plane":  # part = {x : N.(x - x0) >= 0}
        x0, N = surf
        return tip_c @ N + np.sqrt(N @ tip_M @ N) - N @ x0
    if kind == "sphere":  # convex ball, centre s radius R
        s, R = surf
        return R - eberly(Q.T @ (s - tip_c), a)
    if kind == "cavity":  # part outside ball centre s radius R
        s, R = surf
        return eberly(Q.T @ (s - tip_c), a, far=True) - R
    if kind in ("cyl", "groove"):
        s, u, R = surf
        U = np.linalg.svd(np.eye(3) - np.outer(u, u))[0][:, :2]
        M2 = U.T @ tip_M @ U
        w2, Q2 = np.linalg.eigh(M2)
        p = Q2.T @ (U.T @ (s - tip_c))
        if kind == "cyl":
            return R - eberly(p, np.sqrt(w2))
        return eberly(p, np.sqrt(w2), far=True) - R
    raise ValueError(kind)


def energy(q, tips, c, p):
    R = Rotation.from_rotvec(q[3:]).as_matrix()
    tot = 0.0
    for (kind, surf, tc, tM), ci, pi in zip(tips, c, p):
        lc = R.T @ (tc - q[:3])
        lM = R.T @ tM @ R
        d = overlap(kind, surf, lc, lM)
        if d > 0:
            tot += ci * d ** (pi + 1) / (pi + 1)
    return tot


def rot(seed):
    return Rotation.random(random_state=seed).as_matrix()


def build_contact(kind, x, N, R, axis=None):
    """part surface description + part radii/directions at x with inward normal N."""
    if kind == "plane":
        t = np.linalg.svd(np.eye(3) - np.outer(N, N))[0][:, :2].T
        return (x, N), [np.inf, np.inf], t
    if kind == "sphere":
        t = np.linalg.svd(np.eye(3) - np.outer(N, N))[0][:, :2].T
        return (x + R * N, R), [R, R], t
    if kind == "cavity":
        t = np.linalg.svd(np.eye(3) - np.outer(N, N))[0][:, :2].T
        return (x - R * N, R), [-R, -R], t
    u = axis - (axis @ N) * N
    u /= np.linalg.norm(u)
    circ = np.cross(N, u)
    if kind == "cyl":
        return (x + R * N, u, R), [R, np.inf], np.vstack([circ, u])
    if kind == "groove":
        return (x - R * N, u, R), [-R, np.inf], np.vstack([circ, u])


def run(kinds, tip_axes, Rpart, f_T, model="linear", seed=0, curvature="exact"):
    rng = np.random.default_rng(seed)
    # antipodal pair along direction N through point off the origin
    N = rng.normal(size=3)
    N /= np.linalg.norm(N)
    base = np.array([0.013, -0.007, 0.009])
    L = 0.05
    xs = [base - 0.5 * L * N, base + 0.5 * L * N]
    Ns = [N, -N]
    fixels, geo = [], []
    kappa = 2e7
    for i, (kind, x, n) in enumerate(zip(kinds, xs, Ns)):
        surf, pr, pdirs = build_contact(kind, x, n, Rpart[i], axis=rng.normal(size=3))
        Q = rot(seed * 10 + i)
        tip = Ell(np.zeros(3), Q, np.asarray(tip_axes[i]))
        # touching tip: support point in direction n sits at x
        y, tr, tdirs = tip.curvature_at_support(n)
        tip0 = Ell(x - (y - tip.c), Q, tip.a)
        fixels.append(
            Fixel(
                f"F{i}",
                x,
                Tip(tuple(tr), tdirs),
                RIGID,
                normal=n,
                part_radii=np.array(pr),
                part_directions=pdirs,
                stiffness=kappa if model == "linear" else None,
            )
        )
        geo.append((kind, surf, tip0))
    fx = Fixture(
        part=Part(material=AL), fixels=tuple(fixels), model=model, preload=f_T, curvature=curvature
    )
    an = analyze(fx)
    law = contacts.build(fx).law
    tips = []
    for (kind, surf, t0), c in zip(geo, an.contacts):
        tc = t0.c + c.overlap * c.normal  # pressed along the normal by delta
        assert abs(overlap(kind, surf, tc, t0.M) - c.overlap) < 1e-9 * c.overlap, (
            kind,
            overlap(kind, surf, tc, t0.M),
            c.overlap,
        )
        tips.append((kind, surf, tc, t0.M))
    dmin = min(c.overlap for c in an.contacts)
    steps = np.r_[np.full(3, 0.05 * dmin), np.full(3, 0.05 * dmin / L)]
    H = fd_hessian(lambda q: energy(q, tips, law.c, law.p), np.zeros(6), steps)
    K = an.K
    d = np.sqrt(np.abs(np.outer(np.diag(H), np.diag(H))))
    mask = d > 1e-8 * d.max()
    err = np.max(np.abs(K - H)[mask] / d[mask])
    err2 = np.abs(an.K2 - (H - an.K1)).max() / np.abs(an.K2).max()
    return err, err2, an
