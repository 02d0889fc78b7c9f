import math

import pytest

from fixstiff.errors import FixtureFileError, MaterialError, UnitError
from fixstiff.mechanics.materials import (
    LIBRARY,
    RIGID,
    Material,
    effective_modulus,
    get_material,
    list_materials,
    softer,
)


def test_library_values_and_sources():
    al = LIBRARY["aluminium-6061"]
    assert al.E == pytest.approx(68.9e9)
    assert al.nu == 0.33
    assert al.yield_strength == pytest.approx(276e6)
    for m in list_materials():
        assert m.source and len(m.source) > 10, m.name
        assert -1.0 < m.nu <= 0.5
        assert m.E > 0
    names = {m.name for m in list_materials()}
    for want in [
        "steel-1045",
        "steel-4140",
        "tool-steel-d2",
        "stainless-304",
        "aluminium-7075",
        "titanium-ti6al4v",
        "brass-c360",
        "cast-iron-grey",
        "polyurethane-90a",
        "rubber-nbr",
        "rigid",
    ]:
        assert want in names


def test_list_has_no_aliases():
    names = [m.name for m in list_materials()]
    assert len(names) == len(set(names))
    assert "aluminum-6061" not in names


@pytest.mark.parametrize(
    "spec", ["aluminum-6061", "Aluminium-6061", " ALUMINIUM_6061 ", "aluminium 6061"]
)
def test_names_case_and_aliases(spec):
    assert get_material(spec, field="part.material") is LIBRARY["aluminium-6061"]


def test_rigid():
    m = get_material("rigid", field="f")
    assert m.rigid and m is RIGID
    assert get_material({"E": "inf", "nu": 0.3}, field="f").rigid


def test_unknown_name_did_you_mean():
    with pytest.raises(MaterialError) as err:
        get_material("steel-1054", field="part.material")
    e = err.value
    assert e.field == "part.material"
    assert "steel-1045" in str(e)
    with pytest.raises(LookupError):
        get_material("unobtainium", field="part.material")


def test_mapping_with_units():
    m = get_material(
        {"E": "200 GPa", "nu": 0.3, "yield": "250 MPa", "name": "mysteel"}, field="part.material"
    )
    assert m.E == pytest.approx(200e9)
    assert m.yield_strength == pytest.approx(250e6)
    assert m.name == "mysteel"
    m = get_material({"E": 2e11, "nu": "0.3"}, field="f")
    assert m.yield_strength is None


@pytest.mark.parametrize(
    "spec, exc, field",
    [
        ({"E": "-5 GPa", "nu": 0.3}, MaterialError, "f.E"),
        ({"E": 0, "nu": 0.3}, MaterialError, "f.E"),
        ({"E": "200 GPa", "nu": 0.6}, MaterialError, "f.nu"),
        ({"E": "200 GPa", "nu": -1.0}, MaterialError, "f.nu"),
        ({"E": "200 GPa", "nu": 0.3, "yield": "-1 MPa"}, MaterialError, "f.yield"),
        ({"E": "200 kg", "nu": 0.3}, UnitError, "f.E"),
        ({"E": "200 GPa"}, FixtureFileError, "f"),
        ({"E": "200 GPa", "nu": 0.3, "Yield": "1 MPa"}, FixtureFileError, "f.Yield"),
        (42, FixtureFileError, "f"),
    ],
)
def test_bad_mappings(spec, exc, field):
    with pytest.raises(exc) as err:
        get_material(spec, field="f")
    assert err.value.field == field


def test_nu_half_allowed():
    assert get_material({"E": "5 MPa", "nu": 0.5}, field="f").nu == 0.5


def test_direct_construction_validates():
    with pytest.raises(MaterialError):
        Material("x", -1.0, 0.3)
    with pytest.raises(MaterialError):
        Material("x", math.nan, 0.3)


def test_effective_modulus():
    st = LIBRARY["steel-1045"]
    al = LIBRARY["aluminium-6061"]
    expected = 1.0 / ((1 - 0.29**2) / 205e9 + (1 - 0.33**2) / 68.9e9)
    assert effective_modulus(st, al) == pytest.approx(expected)
    assert effective_modulus(al, st) == pytest.approx(expected)
    assert effective_modulus(RIGID, al) == pytest.approx(68.9e9 / (1 - 0.33**2))
    # identical bodies: E* = E / (2 (1 - nu^2))
    assert effective_modulus(st, st) == pytest.approx(205e9 / (2 * (1 - 0.29**2)))
    with pytest.raises(MaterialError):
        effective_modulus(RIGID, RIGID)


def test_softer():
    st = LIBRARY["steel-4140"]
    al = LIBRARY["aluminium-6061"]
    assert softer(st, al) is al
    assert softer(al, st) is al
    assert softer(RIGID, al) is al
    assert softer(al, RIGID) is al
    # no yield strength ranks after one with a yield strength, before rigid
    ci = LIBRARY["cast-iron-grey"]
    assert softer(ci, st) is st
    assert softer(ci, RIGID) is ci
    pu, nbr = LIBRARY["polyurethane-90a"], LIBRARY["rubber-nbr"]
    assert softer(pu, nbr) is nbr
