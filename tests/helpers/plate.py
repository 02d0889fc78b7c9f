"""A machined plate (5 x 2.5 x 1.375 in, aluminium 6061) on locators and clamps, and an
independent exact reference for it.

The reference knows nothing of fixstiff's overlap model: each fixel is a steel sphere of
radius r whose centre is fixed in space, each face of the plate a plane that moves with
the part (x -> R(theta) x + d, R from the rotation vector, as the paper's exponential
coordinates).  The exact overlap is ``r - distance(centre, moved plane)``; contact forces
follow Hertz for a sphere on a flat, ``F = 4/3 E* sqrt(r) u^1.5``, in series with a
support compliance (inverted by a root solve); force-controlled clamps contribute
``F delta(q)``; gravity the exact ``-m g . x_cm(q)``.

A cylindrical rest (radius R, length L, axis a) is a rigid cylinder whose axis is fixed in
space R outside the face: each slice at s along the axis overlaps the moved plane by the
exact ``R sqrt(1 - (n' . a)^2) - n' . (c + s a - x')`` and carries Palmgren's law per
unit length (a Winkler line: the whole line's law ``F = c delta^p`` shared over L, edge
loading ignored); its energy is ``(1/L) int c delta(s)^(p+1) / (p+1) ds`` (Gauss-Legendre,
16 nodes: exact at zero tilt, where delta(s) is uniform).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from fixstiff.geometry.shapes import Box
from fixstiff.mechanics.materials import get_material
from fixstiff.model import Fixel, Fixture, Load, Part, Tip
from helpers.exact_overlap import fd_hessian

IN = 0.0254
SIZE = np.array([5.0, 2.5, 1.375]) * IN
HALF = SIZE / 2
R_TIP = 0.006
STEEL = get_material("steel-4140", field="t")
ALU = get_material("aluminium-6061", field="t")
MASS = 2.7e3 * float(np.prod(SIZE))
G = np.array([0.0, 0.0, -9.81])


def _on(face: str, u: float, v: float) -> tuple[np.ndarray, np.ndarray]:
    """Point and inward normal on a face (``-z``, ``+y``, ...) at in-face coordinates."""
    axis = "xyz".index(face[1])
    sign = 1.0 if face[0] == "+" else -1.0
    others = [i for i in range(3) if i != axis]
    p = np.zeros(3)
    p[axis] = sign * HALF[axis]
    p[others[0]], p[others[1]] = u, v
    n = np.zeros(3)
    n[axis] = -sign
    return p, n


#: 3-2-1 locators: three under the plate, two on the back face (-y), one on the end (-x).
LOCATORS_321 = [
    ("L1", "-z", -0.045, -0.020),
    ("L2", "-z", 0.045, -0.018),
    ("L3", "-z", 0.005, 0.022),
    ("L4", "-y", -0.040, -0.004),
    ("L5", "-y", 0.042, -0.003),
    ("L6", "-x", 0.002, -0.002),
]
#: Clamps: onto the top, the front face and the far end.
CLAMPS_3 = [
    ("C1", "+z", 0.010, 0.004, 800.0),
    ("C2", "+y", 0.004, 0.002, 500.0),
    ("C3", "+x", -0.003, 0.001, 300.0),
]


def fixels(
    locators, clamps, *, support=None, clamp_springs=None, pads=None, cylinders=None
) -> tuple[Fixel, ...]:
    """Fixels on the plate; ``support`` / ``clamp_springs`` map names to stiffness [N/m],
    ``pads`` names to a flat pad radius [m] or a rectangular pad's ((w, h) [m], axis (3,)),
    ``cylinders`` names to a cylindrical rest's
    (radius [m], length [m], axis (3,)) (else a sphere of R_TIP)."""
    support = support or {}
    clamp_springs = clamp_springs or {}
    pads = pads or {}
    cylinders = cylinders or {}
    out = []
    for name, face, u, v in locators:
        p, _ = _on(face, u, v)
        pad = pads.get(name)
        tip = Tip(radius=R_TIP)
        if pad is not None:
            tip = Tip.pad(pad) if np.isscalar(pad) else Tip.rectangular_pad(*pad)
        if name in cylinders:
            tip = Tip.cylinder(*cylinders[name])
        out.append(Fixel(name, p, tip, STEEL, support_stiffness=support.get(name)))
    for name, face, u, v, force in clamps:
        p, _ = _on(face, u, v)
        out.append(
            Fixel(
                name,
                p,
                Tip(radius=R_TIP),
                STEEL,
                role="clamp",
                force=force,
                support_stiffness=support.get(name),
                clamp_stiffness=clamp_springs.get(name),
            )
        )
    return tuple(out)


def fixture(fx: tuple[Fixel, ...], loads=(), gravity: bool = True, material=ALU) -> Fixture:
    part = Part(material=material, shape=Box(SIZE), mass=MASS if gravity else None)
    return Fixture(
        part=part, fixels=fx, gravity=G if gravity else None, loads=tuple(loads), name="plate"
    )


def cutting_load(name: str, force, at) -> Load:
    return Load.at_point(name, np.asarray(force, float), np.asarray(at, float))


# ------------------------------------------------------------------ exact reference
class Reference:
    """The exact potential of a plate fixture (module docstring)."""

    def __init__(self, fx: Fixture, w_load: np.ndarray | None = None):
        part = fx.part.material
        self.E = 1.0 / ((1 - STEEL.nu**2) / STEEL.E + (1 - part.nu**2) / part.E)
        self.c = 4.0 / 3.0 * self.E * np.sqrt(R_TIP)
        self.items = []
        self.pads = {}
        self.lines = {}
        for i, f in enumerate(fx.fixels):
            p = np.asarray(f.point, float)
            axis = int(np.argmax(np.abs(p) / HALF))
            n_out = np.zeros(3)
            n_out[axis] = np.sign(p[axis])
            a = f.tip.pad_radius
            flat = f.tip.kind == "pad"
            # a sphere's centre lies R_TIP outside the face; a pad's overlap is taken at
            # its own centre, on the face
            centre = p + (0.0 if flat else R_TIP) * n_out
            if f.tip.cylinder_radius is not None:
                R, L = f.tip.cylinder_radius, f.tip.cylinder_length
                # Palmgren, delta [mm] = 3.84e-5 F^0.9 / L[mm]^0.8, as F = c delta^p in SI
                c_line = ((1e3 * L) ** 0.8 / 3.84e-8) ** (1 / 0.9)
                self.lines[i] = (R, L, f.tip.cylinder_axis, c_line, 1 / 0.9)
                centre = p + R * n_out
            if a is not None:
                tangents = np.eye(3)[[j for j in range(3) if j != axis]]
                self.pads[i] = (2 * a * self.E, np.full(2, 4 / 3 * self.E * a**3), tangents)
            elif flat:  # a rectangle: the punch's stiffnesses about its own two axes
                from fixstiff.mechanics.punch import rectangular_pad

                k_n, k_t, _ = rectangular_pad(*f.tip.pad_size, self.E)
                t1 = f.tip.pad_axis
                self.pads[i] = (k_n, k_t, np.array([t1, np.cross(n_out, t1)]))
            s = sum(1.0 / k for k in (f.support_stiffness, f.clamp_stiffness) if k)
            # every clamp holds its force while the part seats; see seat()
            kind = "force" if f.is_clamp else "elastic"
            self.items.append((centre, p, n_out, s, kind, f.force or 0.0, 0.0))
        self.springs = [i for i, f in enumerate(fx.fixels) if f.is_clamp and not f.force_controlled]
        self.mass = fx.part.mass if fx.gravity is not None else 0.0
        self.w_load = np.zeros(6) if w_load is None else np.asarray(w_load, float)

    def seat(self, q0: np.ndarray) -> np.ndarray:
        """Seat the part with every clamp at its force, then preset each spring clamp so
        that it carries that force at the seated pose and follows its spring from there;
        returns the seated pose."""
        q = self.equilibrium(q0, 0.0)
        for i in self.springs:
            centre, p, n_out, s, _, F, _ = self.items[i]
            target = (F / self.c) ** (2 / 3) + s * F
            self.items[i] = (centre, p, n_out, s, "elastic", F, target - self.overlap(q, i))
        return q

    def overlap(self, q: np.ndarray, i: int) -> float:
        centre, p, n_out, _, _, _, preset = self.items[i]
        R = Rotation.from_rotvec(q[3:]).as_matrix()
        n = R @ n_out
        reach = 0.0 if i in self.pads else R_TIP
        return preset + reach - n @ (centre - (R @ p + q[:3]))

    def slices(self, q: np.ndarray, i: int) -> tuple[np.ndarray, np.ndarray]:
        """(overlaps (16,) [m], Gauss-Legendre weights (16,) summing to 1) along line i."""
        centre, p, n_out, _, _, _, _ = self.items[i]
        R, L, axis, _, _ = self.lines[i]
        s, w = np.polynomial.legendre.leggauss(16)
        Rm = Rotation.from_rotvec(q[3:]).as_matrix()
        n, x = Rm @ n_out, Rm @ p + q[:3]
        across = R * np.sqrt(1.0 - (n @ axis) ** 2)
        cuts = centre[None, :] + (0.5 * L * s)[:, None] * axis[None, :]
        return across - (cuts - x[None, :]) @ n, w / 2

    def series(self, a: float, s: float) -> tuple[float, float]:
        """(u, F) of the series law at approach a."""
        if a <= 0:
            return 0.0, 0.0
        if s == 0:
            return a, self.c * a**1.5
        u = brentq(lambda u: u + s * self.c * u**1.5 - a, 0.0, a, xtol=1e-30, rtol=1e-15)
        return u, self.c * u**1.5

    def force(self, q: np.ndarray, i: int) -> float:
        _, _, _, s, kind, F, _ = self.items[i]
        if i in self.pads:
            return max(self.pads[i][0] * self.overlap(q, i), 0.0)
        if i in self.lines:
            d, w = self.slices(q, i)
            _, _, _, c, p = self.lines[i]
            return float(w @ (c * np.maximum(d, 0.0) ** p))
        return F if kind == "force" else self.series(self.overlap(q, i), s)[1]

    def potential(self, q: np.ndarray, scale: float = 1.0) -> float:
        V = 0.0
        for i, (_, _, _, s, kind, F, _) in enumerate(self.items):
            if i in self.lines:  # a Winkler line of Palmgren's law
                d, w = self.slices(q, i)
                _, _, _, c, p = self.lines[i]
                V += float(w @ (c * np.maximum(d, 0.0) ** (p + 1) / (p + 1)))
                continue
            a = self.overlap(q, i)
            if i in self.pads:  # a flat punch: normal and tilting springs while in contact
                k_n, k_t, tangents = self.pads[i]
                if a > 0:
                    V += 0.5 * k_n * a**2 + 0.5 * float(k_t @ (tangents @ q[3:]) ** 2)
                continue
            if kind == "force":
                V += F * a
            else:
                u, f = self.series(a, s)
                V += self.c * u**2.5 / 2.5 + 0.5 * s * f**2
        V -= self.mass * G @ q[:3]  # the centre of mass is the origin
        return V - scale * self.w_load @ q

    def gradient(self, q: np.ndarray, scale: float = 1.0) -> np.ndarray:
        """Fourth-order central differences of the potential (steps 1e-9 m, 2e-8 rad:
        below the smallest overlap of stiff pads, ~1e-7 m, so no step crosses a contact's
        lift-off; round-off ~1e-9 N)."""
        steps = np.r_[np.full(3, 1e-9), np.full(3, 2e-8)]
        g = np.empty(6)
        V = self.potential
        for k in range(6):
            e = np.zeros(6)
            e[k] = steps[k]
            near = V(q + e, scale) - V(q - e, scale)
            far = V(q + 2 * e, scale) - V(q - 2 * e, scale)
            g[k] = (8 * near - far) / (12 * steps[k])
        return g

    def equilibrium(self, q0: np.ndarray, scale: float = 1.0) -> np.ndarray:
        """The stationary point of the potential near q0 (scipy's hybrid root finder on
        its gradient, torques over 0.05 m)."""
        from scipy.optimize import root

        weights = np.r_[np.ones(3), np.full(3, 1 / 0.05)] / 1e3
        sol = root(
            lambda q: self.gradient(q, scale) * weights,
            q0,
            method="hybr",
            options={"xtol": 1e-14},
        )
        return sol.x


def assert_matches_reference(an, fx: Fixture, steps: np.ndarray, k_tol: float) -> None:
    """The clamped pose q* and the reactions to 1e-6 (of |q*|, rotations scaled by 5 cm, and
    of the largest force) and K to ``k_tol`` per entry of sqrt(|K_ii K_jj|), against the
    exact reference's equilibrium and its finite-difference Hessian with ``steps``."""
    ref = Reference(fx)
    q = an.clamping.twist
    q_ref = ref.seat(q)
    scale = np.r_[np.ones(3), np.full(3, 0.05)]
    np.testing.assert_allclose(q * scale, q_ref * scale, atol=1e-6 * np.abs(q * scale).max())
    F = np.array([c.force for c in an.contacts])
    F_ref = np.array([ref.force(q_ref, i) for i in range(len(F))])
    np.testing.assert_allclose(F, F_ref, atol=1e-6 * F.max())
    H = fd_hessian(ref.potential, q_ref, steps)
    d = np.sqrt(np.abs(np.diag(H)))
    err = np.abs(an.K - H) / np.outer(d, d)
    assert err.max() < k_tol, err.max()
