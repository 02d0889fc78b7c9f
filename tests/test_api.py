"""The in-memory API: tolerances reach every stage, the model raises the model's errors,
the part's surface is one protocol."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fixstiff import analyze, load_fixture
from fixstiff.errors import FixtureError, FixtureFileError, GeometryError
from fixstiff.geometry.surface import Surface
from fixstiff.tolerances import DEFAULT

FIXTURES = Path(__file__).parent.parent / "fixtures"


def _housing():
    return load_fixture(FIXTURES / "housing_7fixel.yaml").fixture


def test_on_surface_tolerance_reaches_the_contacts():
    """A fixel 0.5 % of the part size off the surface is refused by default (0.1 %) and
    accepted when analyze is given a looser tolerance."""
    fx = _housing()
    surface = fx.part.surface
    p = np.asarray(fx.fixels[0].point, float)
    sp = surface.locate(p)
    off = p - 0.005 * surface.characteristic_length * sp.normal  # outward, 0.5 % of l
    fixels = (replace(fx.fixels[0], point=off),) + fx.fixels[1:]
    moved = fx.replace(fixels=fixels)
    with pytest.raises(GeometryError, match="from the surface"):
        analyze(moved)
    an = analyze(moved, tol=replace(DEFAULT, on_surface=1e-2))
    assert an.contacts[0].point == pytest.approx(sp.point, abs=1e-12)


def test_eccentricity_tolerance_reaches_hertz():
    fx = _housing()
    coarse = analyze(fx, tol=replace(DEFAULT, eccentricity_xtol=1e-3))
    fine = analyze(fx)
    assert not np.array_equal(coarse.K, fine.K)
    np.testing.assert_allclose(coarse.K, fine.K, rtol=1e-2, atol=1e-2 * np.abs(fine.K).max())


def test_in_memory_fixture_raises_a_model_error_not_a_file_error():
    fx = _housing()
    with pytest.raises(FixtureError) as info:
        fx.replace(model="elastic")
    assert not isinstance(info.value, FixtureFileError)
    assert info.value.field == "model" and "hertz" in info.value.expected


def test_shapes_and_meshes_are_surfaces():
    shape = _housing().part.surface
    mesh = load_fixture(FIXTURES / "housing_mesh.yaml").fixture.part.surface
    assert isinstance(shape, Surface) and isinstance(mesh, Surface)
