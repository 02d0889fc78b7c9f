import math

import numpy as np
import pytest

from fixstiff.errors import UnitError
from fixstiff.units import format_quantity, parse_quantity, parse_vector


@pytest.mark.parametrize(
    "text, dimension, expected",
    [
        ("5 mm", "length", 5e-3),
        ("5mm", "length", 5e-3),
        ("12 µm", "length", 12e-6),
        ("12 um", "length", 12e-6),
        ("1 in", "length", 0.0254),
        ("73 GPa", "pressure", 73e9),
        ("276 MPa", "pressure", 276e6),
        ("100 psi", "pressure", 689475.7293168),
        ("2 kN", "force", 2000.0),
        ("0.5 N*m", "torque", 0.5),
        ("0.5 N·m", "torque", 0.5),
        ("0.5 Nm", "torque", 0.5),
        ("500 N*mm", "torque", 0.5),
        ("2e6 N/m", "stiffness", 2e6),
        ("2 N/mm", "stiffness", 2e3),
        ("2 kN/mm", "stiffness", 2e6),
        ("9.81 m/s^2", "acceleration", 9.81),
        ("9.81 m/s²", "acceleration", 9.81),
        ("400 g", "mass", 0.4),
        ("2 kg", "mass", 2.0),
        ("3 deg", "angle", math.radians(3)),
        ("0.1 rad", "angle", 0.1),
        ("1.5e-3", "length", 1.5e-3),
        ("-2.5", "length", -2.5),
        (".5", "dimensionless", 0.5),
        ("0.3", "dimensionless", 0.3),
        ("73 gpa", "pressure", 73e9),
    ],
)
def test_strings(text, dimension, expected):
    assert parse_quantity(text, dimension, field="f") == pytest.approx(expected, rel=1e-12)


def test_numbers_are_si():
    assert parse_quantity(5, "length", field="f") == 5.0
    assert parse_quantity(0.005, "length", field="f") == 0.005
    assert parse_quantity(np.float32(2.0), "force", field="f") == 2.0
    assert parse_quantity(np.int64(3), "force", field="f") == 3.0


@pytest.mark.parametrize(
    "text, sign",
    [
        ("inf", 1),
        (".inf", 1),
        ("-inf", -1),
        ("+inf", 1),
        (".Inf", 1),
        ("infinity", 1),
        ("inf mm", 1),
    ],
)
def test_inf_only_when_allowed(text, sign):
    x = parse_quantity(text, "length", field="r", allow_inf=True)
    assert x == sign * math.inf
    with pytest.raises(UnitError) as err:
        parse_quantity(text, "length", field="r")
    assert err.value.field == "r"
    with pytest.raises(UnitError):
        parse_quantity(math.inf, "length", field="r")


def test_wrong_dimension_names_field_value_expected():
    with pytest.raises(UnitError) as err:
        parse_quantity("5 kg", "length", field="fixels[1].tip.radius")
    e = err.value
    assert e.field == "fixels[1].tip.radius"
    assert e.value == "5 kg"
    assert "length" in e.expected and "5 mm" in e.expected
    assert "mass" in str(e) and "fixels[1].tip.radius" in str(e)


@pytest.mark.parametrize(
    "bad",
    [
        "five mm",
        "5 furlongs",
        "",
        "mm",
        "5 mm mm",
        True,
        False,
        math.nan,
        "nan",
        None,
        [5],
        {"a": 1},
    ],
)
def test_garbage(bad):
    with pytest.raises(UnitError) as err:
        parse_quantity(bad, "length", field="x")
    assert err.value.field == "x"
    assert err.value.expected


def test_case_slip_does_not_change_dimension():
    with pytest.raises(UnitError):
        parse_quantity("5 Nm", "length", field="x")
    with pytest.raises(UnitError):
        parse_quantity("5 mn", "force", field="x")  # mN or MN: ambiguous


def test_unit_error_is_value_error():
    with pytest.raises(ValueError):
        parse_quantity("5 N", "length", field="x")


def test_unknown_dimension_is_a_programming_error():
    with pytest.raises(ValueError):
        parse_quantity("5", "colour", field="x")


def test_vector():
    v = parse_vector(["10 mm", 0, "-5 mm"], 3, "length", field="p")
    np.testing.assert_allclose(v, [0.01, 0.0, -0.005])
    v = parse_vector(np.array([1.0, 2.0]), 2, "force", field="p")
    np.testing.assert_allclose(v, [1.0, 2.0])
    v = parse_vector(["inf", "3 mm"], None, "length", field="r", allow_inf=True)
    assert v[0] == math.inf


def test_vector_errors_name_item():
    with pytest.raises(UnitError) as err:
        parse_vector(["1 mm", "2 kg", "3 mm"], 3, "length", field="fixels[0].point")
    assert err.value.field == "fixels[0].point[1]"
    with pytest.raises(UnitError) as err:
        parse_vector(["1 mm", "2 mm"], 3, "length", field="fixels[0].point")
    assert err.value.field == "fixels[0].point"
    with pytest.raises(UnitError):
        parse_vector("1 mm", 3, "length", field="p")
    with pytest.raises(UnitError):
        parse_vector([], None, "length", field="p")


@pytest.mark.parametrize(
    "x, unit, text",
    [
        (3210.0, "N", "3.21 kN"),
        (12.4e-6, "m", "12.4 µm"),
        (81.9e9, "Pa", "81.9 GPa"),
        (1.0, "N", "1.00 N"),
        (999.96, "N", "1.00 kN"),
        (-2.5e-3, "m", "-2.50 mm"),
        (2e6, "N/m", "2.00 MN/m"),
        (0.4, "kg", "400 g"),
        (0.0, "m", "0 m"),
        (math.inf, "m", "inf m"),
        (0.05, "rad", "0.0500 rad"),
    ],
)
def test_format(x, unit, text):
    assert format_quantity(x, unit) == text


def test_format_round_trips():
    for x in [1.234e-7, 5.5e-3, 42.0, 7.7e3]:
        text = format_quantity(x, "m", digits=6)
        assert parse_quantity(text, "length", field="f") == pytest.approx(x, rel=1e-5)
