"""Curvature on strip tessellations: a long cylindrical hole exported as long
strips, every fit vertex on the two rims.  The height polynomials were 13-17 % off there;
the faceted cylinder is now recognised from its face normals and fitted as a cylinder.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from fixstiff.geometry.mesh import PartMesh, fit, load_mesh

R_IN = 0.1947  # the hole radius of a real export [in]
INCH = 0.0254


def _strip_bore(tmp_path, sections=40, length=3.0):
    """A thick tube in inches whose bore (r = 0.1947 in) and outside (r = 0.6 in) are
    single strips end to end, as a binary STL (float32 corners, as CAD exports it)."""
    tube = trimesh.creation.annulus(r_min=R_IN, r_max=0.6, height=length, sections=sections)
    assert len(np.unique(np.round(tube.vertices[:, 2], 12))) == 2  # vertices on the rims only
    path = tmp_path / "bore.stl"
    tube.export(path)
    return path


def _points(radius, n=5, length=3.0):
    ang = np.linspace(0.1, 2 * np.pi - 0.3, n)
    z = np.linspace(-0.3, 0.35, n) * length
    return np.column_stack([radius * np.cos(ang), radius * np.sin(ang), z]) * INCH


def test_strip_bore_radius_and_directions(tmp_path):
    part = load_mesh(_strip_bore(tmp_path), scale=INCH)
    for r_true, sign in ((R_IN, -1), (0.6, 1)):  # the bore is concave, the outside convex
        for p in _points(r_true):
            sp = part.locate(p)
            assert sp.fit["primitive"] == "cylinder"
            # float32 corners: ~1e-7 relative; the height fits were 13 % off
            assert sp.radii[0] == pytest.approx(sign * r_true * INCH, rel=1e-5)
            assert np.isinf(sp.radii[1])
            np.testing.assert_allclose(abs(sp.directions[1] @ [0, 0, 1.0]), 1.0, atol=1e-6)
            radial = np.array([p[0], p[1], 0.0]) / np.hypot(p[0], p[1])
            np.testing.assert_allclose(sp.normal, sign * -radial, atol=1e-3)  # facet chord


def test_strip_bore_height_fit_alone_is_wrong(tmp_path, monkeypatch):
    """Without the cylinder (and cone) fit the same points are fitted >10 % off: the test
    above tests the detection, not an easy mesh."""
    monkeypatch.setattr(fit, "CYLINDER_AXIS", -1.0)
    monkeypatch.setattr(fit, "CONE_PLANE", -1.0)
    part = load_mesh(_strip_bore(tmp_path), scale=INCH)
    errors = [abs(abs(part.locate(p).radii[0]) / (R_IN * INCH) - 1) for p in _points(R_IN)]
    assert min(errors) > 0.1


def _grid_tube(r=0.02, length=0.06, sections=96):
    """An open tube of near-square facets: rings as far apart as the vertices around."""
    step = 2 * np.pi * r / sections
    th = np.arange(sections) * step / r
    z = np.linspace(-length / 2, length / 2, int(round(length / step)) + 1)
    v = np.column_stack([np.tile(r * np.cos(th), len(z)), np.tile(r * np.sin(th), len(z))])
    v = np.column_stack([v, np.repeat(z, sections)])
    a = (np.arange(len(z) - 1)[:, None] * sections + np.arange(sections)).ravel()
    b = a - a % sections + (a + 1) % sections
    faces = np.vstack([np.c_[a, b, b + sections], np.c_[a, b + sections, a + sections]])
    return v, faces, step


def test_noisy_cylinder_is_fitted_by_polynomials():
    """Vertex noise (1 % of the edge) breaks the circle (residual test): the height fits
    take over, within the accuracy of noisy-mesh fits (5 %, as for the noisy sphere)."""
    v, f, step = _grid_tube()
    exact = PartMesh(trimesh.Trimesh(v, f, process=False))
    rng = np.random.default_rng(5)
    noisy = PartMesh(trimesh.Trimesh(v + rng.normal(size=v.shape) * 0.01 * step, f))
    for ang in (0.3, 2.0, 4.1):
        p = [0.02 * np.cos(ang), 0.02 * np.sin(ang), 0.004]
        assert exact.locate(p).fit["primitive"] == "cylinder"
        sp = noisy.locate(p)
        assert "primitive" not in sp.fit
        assert sp.radii[0] == pytest.approx(0.02, rel=5e-2) and np.isinf(sp.radii[1])


def test_ellipsoid_is_not_a_cylinder():
    """Doubly curved faces are never taken for a cylinder (the shipped housing example's
    ellipsoid keeps its height fits, its JSON output unchanged)."""
    ico = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    part = PartMesh(trimesh.Trimesh(ico.vertices * [0.06, 0.04, 0.03], ico.faces))
    for d in np.random.default_rng(3).normal(size=(6, 3)):
        p = d / np.sqrt(np.sum(d**2 / np.array([0.06, 0.04, 0.03]) ** 2))
        assert "primitive" not in part.locate(p).fit


def _strip_frustum(r_bottom=0.03, r_top=0.012, length=0.04, sections=64):
    """A closed frustum (z = -length/2 .. length/2) whose side is one strip per section,
    capped by triangle fans: the conical seat of a tapered locator."""
    th = np.arange(sections) * 2 * np.pi / sections
    ring = np.column_stack([np.cos(th), np.sin(th)])
    bottom = np.column_stack([r_bottom * ring, np.full(sections, -length / 2)])
    top = np.column_stack([r_top * ring, np.full(sections, length / 2)])
    v = np.vstack([bottom, top, [[0, 0, -length / 2], [0, 0, length / 2]]])
    i = np.arange(sections)
    j = (i + 1) % sections
    side = np.vstack([np.c_[i, j, j + sections], np.c_[i, j + sections, i + sections]])
    centre = np.full(sections, 2 * sections)
    caps = np.vstack([np.c_[j, i, centre], np.c_[i + sections, j + sections, centre + 1]])
    return v, np.vstack([side, caps]), (r_top - r_bottom) / length


def test_strip_cone_radius_and_directions(tmp_path):
    """Convex (the frustum) and concave (its side seen from inside, as a countersink):
    the radius around the axis is rho / cos(half-angle) at the contact's height."""
    v, f, k = _strip_frustum()
    path = tmp_path / "frustum.stl"
    trimesh.Trimesh(v, f, process=False).export(path)
    part = load_mesh(path)
    assert part.warnings == [] and part.n_open_edges == 0
    side = f[: 2 * 64]
    inside = PartMesh(trimesh.Trimesh(v, side[:, ::-1], process=False))
    for sign, mesh in ((1, part), (-1, inside)):
        for ang, z in ((0.2, -0.012), (2.5, 0.0), (4.4, 0.013)):
            rho = 0.03 + k * (z + 0.02)
            p = [rho * np.cos(ang), rho * np.sin(ang), z]
            sp = mesh.locate(p)
            assert sp.fit["primitive"] == "cone"
            expected = (0.03 + k * (sp.point[2] + 0.02)) * np.sqrt(1 + k * k)
            assert sp.radii[0] == pytest.approx(sign * expected, rel=1e-6)  # float32 STL
            assert np.isinf(sp.radii[1])
            e_r = np.array([np.cos(ang), np.sin(ang), 0.0])
            generator = (np.array([0, 0, 1.0]) + k * e_r) / np.sqrt(1 + k * k)
            assert abs(sp.directions[1] @ generator) == pytest.approx(1.0, abs=1e-6)
            outward = (e_r - k * np.array([0, 0, 1.0])) / np.sqrt(1 + k * k)
            np.testing.assert_allclose(sp.normal, -sign * outward, atol=2e-3)  # facet chord
