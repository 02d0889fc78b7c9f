"""Friction (docs/equations.md "Friction"): Mindlin's tangential stiffness, the frictional
stiffness K + K_t, the linear frictional response, slip margins and the slip factor."""

from __future__ import annotations

import json
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from fixstiff import check, kernel
from fixstiff.analysis import analyze, fixture_kernel
from fixstiff.cli import app
from fixstiff.errors import ContactError, FixstiffError, FixtureError, FixtureFileError
from fixstiff.geometry import contacts
from fixstiff.io.fixture_file import load_fixture, parse_fixture, parse_requirements
from fixstiff.io.serialize import analysis_to_dict
from fixstiff.mechanics.materials import effective_modulus, get_material

ROOT = Path(__file__).resolve().parents[1]
MU, F_CLAMP, Q, PAD = 0.25, 2000.0, 300.0, 0.010

# A steel block held between two flat-faced jaws (pads on the x faces: J1 a locator, J2 a
# force-controlled clamp of 2 kN, the same friction and materials), and in z and about x
# by a frictionless top clamp on two bottom locators.  Without friction nothing holds it
# along y; the load pushes along y through the jaws' axis.  Gravity off.
VISE = """\
name: block in a vise
model: hertz
part:
  material: steel-1045
  shape: {type: box, size: [100 mm, 60 mm, 40 mm]}
fixels:
  - {name: J1, point: [50 mm, 0, 0], tip: {type: pad, radius: 10 mm}, material: steel-4140, friction: 0.25}
  - {name: J2, role: clamp, force: 2 kN, point: [-50 mm, 0, 0], tip: {type: pad, radius: 10 mm}, material: steel-4140, friction: 0.25}
  - {name: B1, point: [0, 20 mm, -20 mm], tip: {radius: 150 mm}, material: steel-4140}
  - {name: B2, point: [0, -20 mm, -20 mm], tip: {radius: 150 mm}, material: steel-4140}
  - {name: T, role: clamp, force: 1 kN, point: [0, 0, 20 mm], tip: {radius: 150 mm}, material: steel-4140}
loads:
  - {name: push, wrench: [0, 300 N, 0, 0, 0, 0]}
"""  # noqa: E501


def shear_modulus_by_hand(*names: str) -> float:
    """Johnson sec. 7.2: 1/G* = sum (2 - nu)/G, G = E / (2 (1 + nu))."""
    mats = [get_material(n, field="") for n in names]
    return 1.0 / sum((2.0 - m.nu) / (m.E / (2.0 * (1.0 + m.nu))) for m in mats)


def mindlin_force(delta_t, mu, P, G, a):
    """Mindlin's partial-slip law (Johnson sec. 7.2, the loading curve):
    ``Q = mu P (1 - (1 - 16 G* a delta_t / (3 mu P))^(3/2))``."""
    return mu * P * (1.0 - (1.0 - 16.0 * G * a * delta_t / (3.0 * mu * P)) ** 1.5)


def vise(text: str = VISE):
    return parse_fixture(textwrap.dedent(text)).fixture


# --------------------------------------------------------------------------- the hand result


def test_vise_slip_factor_is_the_hand_result():
    """Both jaws have the same k_t and the load passes through their axis, so each carries
    Q/2 with its normal force F: slip at s = mu F * 2 / Q."""
    an = analyze(vise())
    assert an.stability.cls == "neutral"  # frictionless, nothing holds y
    assert not an.loads  # no frictionless deflection ...
    (f,) = an.friction  # ... but friction holds the part
    assert f.slip_factor == pytest.approx(MU * F_CLAMP * 2 / Q, rel=1e-9)
    assert f.first_slip in ("J1", "J2")
    np.testing.assert_allclose(np.linalg.norm(f.tangential_forces[:2], axis=1), Q / 2, rtol=1e-9)
    np.testing.assert_allclose(f.normal_forces[:2], F_CLAMP, rtol=1e-9)
    np.testing.assert_allclose(f.slip_margin[:2], 1 - Q / (2 * MU * F_CLAMP), rtol=1e-9)
    assert np.all(np.isnan(f.slip_margin[2:]))  # frictionless contacts
    assert not f.slips
    k_t = 8.0 * shear_modulus_by_hand("steel-4140", "steel-1045") * PAD
    for c in an.contacts[:2]:
        assert c.tangential_stiffness == pytest.approx(k_t, rel=1e-12)
    assert all(c.tangential_stiffness is None for c in an.contacts[2:])
    # the twist: the jaws' two tangential springs in parallel along y
    assert f.twist[1] == pytest.approx(Q / (2 * k_t), rel=1e-9)
    assert any("friction holds it" in w for w in an.warnings)


def test_vise_json_and_text_report():
    doc = analysis_to_dict(analyze(vise()))
    (load,) = doc["loads"]
    assert load["slip_factor"] == pytest.approx(MU * F_CLAMP * 2 / Q, rel=1e-9)
    assert load["slip_margin"][2:] == [None, None, None]
    assert load["friction"]["twist"][1] > 0
    assert load["twist"] is None  # the frictionless response does not exist
    assert doc["contacts"][0]["tangential_stiffness"] > 0
    assert doc["contacts"][2]["tangential_stiffness"] is None
    K, K_f = np.array(doc["K"]), np.array(doc["K_friction"])
    assert np.all(np.linalg.eigvalsh(K_f - K) > -1e-6 * np.abs(K_f).max())  # K_t >= 0


def test_vise_text_report(tmp_path):
    path = tmp_path / "vise.yaml"
    path.write_text(VISE)
    out = CliRunner().invoke(app, ["analyze", str(path)])
    assert out.exit_code == 0, out.stderr
    assert "With friction" in out.stdout and "3.33 x (J" in out.stdout


def test_a_load_that_makes_the_part_slip_is_warned_about_and_fails_the_rules():
    strong = VISE.replace("300 N", "1200 N")  # s = 2 mu F / Q = 0.833
    an = analyze(vise(strong))
    (f,) = an.friction
    assert f.slip_factor == pytest.approx(2 * MU * F_CLAMP / 1200.0, rel=1e-9)
    assert f.slips and np.all(f.slip_margin[:2] < 0)
    assert any("slip at 0.833 x the load" in w for w in an.warnings)
    results = check.evaluate(an, {"no_slip": 1.0, "min_slip_margin": 0.0})
    assert [(r.rule, r.passed) for r in results] == [
        ("min_slip_margin", False),
        ("no_slip", False),
    ]
    ok = check.evaluate(analyze(vise()), {"no_slip": 3.3, "min_slip_margin": 0.69})
    assert all(r.passed for r in ok)
    assert ok[0].measured == pytest.approx(0.7, rel=1e-9)
    strict = check.evaluate(analyze(vise()), {"no_slip": 3.4, "min_slip_margin": 0.71})
    assert not any(r.passed for r in strict)


def test_check_flags_and_requirement_readers(tmp_path):
    path = tmp_path / "vise.yaml"
    path.write_text(VISE)
    run = CliRunner().invoke(
        app, ["check", str(path), "--no-slip", "2", "--min-slip-margin", "0.5"]
    )
    assert run.exit_code == 0, run.stdout + run.stderr
    run = CliRunner().invoke(app, ["check", str(path), "--no-slip", "4"])
    assert run.exit_code == 1
    assert parse_requirements({"no_slip": True}) == {"no_slip": 1.0}
    for bad in ({"no_slip": 0.5}, {"min_slip_margin": 1.0}, {"min_slip_margin": -0.1}):
        with pytest.raises(FixtureFileError) as err:
            parse_requirements(bad)
        assert err.value.field == f"requirements.{next(iter(bad))}"


def test_friction_rules_without_friction_fail_with_a_reason():
    an = analyze(load_fixture(ROOT / "fixtures" / "block_on_pads.yaml").fixture)
    results = check.evaluate(an, {"no_slip": 1.0, "min_slip_margin": 0.1})
    assert not any(r.passed for r in results)
    assert all("no contact has friction" in r.message for r in results)


# ---------------------------------------------------------------------------- frictionless


@pytest.mark.parametrize("name", ["block_on_pads", "plate_321_clamps"])
def test_zero_friction_is_frictionless_bit_for_bit(name):
    fx = load_fixture(ROOT / "fixtures" / f"{name}.yaml").fixture
    plain = analysis_to_dict(analyze(fx))
    zero = fx.replace(fixels=tuple(replace(f, friction=0.0) for f in fx.fixels))
    assert analysis_to_dict(analyze(zero)) == plain
    assert plain["K_friction"] is None and all(ld["slip_factor"] is None for ld in plain["loads"])


# ------------------------------------------------------------------------- Mindlin's law


def sphere_contact(force: float, mu: float = 0.3):
    """The vise with crowned jaws (steel spheres, R 150 mm) on an aluminium block, the
    clamp at ``force``: J1's contact."""
    text = (
        VISE.replace("tip: {type: pad, radius: 10 mm}", "tip: {radius: 150 mm}")
        .replace("material: steel-1045", "material: aluminium-6061")
        .replace("force: 2 kN", f"force: {force}")
        .replace("friction: 0.25", f"friction: {mu}")
    )
    return analyze(vise(text)).contacts[0]


def test_hertz_k_t_is_8_G_a_with_the_hertz_radius():
    """Sphere on flat: a = (3 P R / (4 E*))^(1/3) (Johnson sec. 4.2)."""
    P, R = 500.0, 0.150
    c = sphere_contact(P)
    steel, alu = (get_material(n, field="") for n in ("steel-4140", "aluminium-6061"))
    a = (3 * P * R / (4 * effective_modulus(steel, alu))) ** (1 / 3)
    G = shear_modulus_by_hand("steel-4140", "aluminium-6061")
    assert c.tangential_stiffness == pytest.approx(8 * G * a, rel=1e-9)


def test_k_t_is_the_slope_of_mindlins_law_at_zero_and_its_partial_slip_tangent():
    """Central differences of the published law (Richardson-free: h = 1e-5 of the slip
    displacement, truncation ~1e-10, round-off ~1e-11)."""
    mu, P = 0.3, 500.0
    c = sphere_contact(P, mu)
    G = shear_modulus_by_hand("steel-4140", "aluminium-6061")
    a = float(np.sqrt(np.prod(c.semi_axes)))
    k_t = c.tangential_stiffness
    d_slip = 3 * mu * P / (16 * G * a)  # full sliding displacement
    h = 1e-5 * d_slip
    slope0 = (mindlin_force(h, mu, P, G, a) - mindlin_force(-h, mu, P, G, a)) / (2 * h)
    assert slope0 == pytest.approx(k_t, rel=1e-8)
    for frac in (0.1, 0.4, 0.8):
        d = frac * d_slip
        Qd = mindlin_force(d, mu, P, G, a)
        slope = (mindlin_force(d + h, mu, P, G, a) - mindlin_force(d - h, mu, P, G, a)) / (2 * h)
        assert slope == pytest.approx(k_t * (1 - Qd / (mu * P)) ** (1 / 3), rel=1e-8)


def test_linear_model_takes_stiffness_t_and_needs_it():
    text = """\
    model: linear
    part: {shape: {type: box, size: [100 mm, 60 mm, 40 mm]}}
    friction: 0.2
    fixels:
      - {name: A, point: [50 mm, 0, 0], tip: {radius: 5 mm}, stiffness: 1e8, stiffness_t: 3e7}
      - {name: B, role: clamp, force: 100, point: [-50 mm, 0, 0], tip: {radius: 5 mm}, stiffness: 1e8}
    """  # noqa: E501
    fx = vise(text)
    assert [f.friction for f in fx.fixels] == [0.2, 0.2]  # the fixture's default
    with pytest.raises(ContactError) as err:
        contacts.build(fx)
    assert err.value.field == "fixels[1].stiffness_t"
    cs = contacts.build(fx.replace(fixels=(fx.fixels[0], replace(fx.fixels[1], stiffness_t=2e7))))
    np.testing.assert_array_equal(cs.tangential_fixed, [3e7, 2e7])


def test_frictional_stiffness_by_hand_and_in_the_plane():
    """K_t = sum k_t W_t W_t^T with W_t = [t, p x t]; planar: the one tangent ez x N."""
    fx = load_fixture(ROOT / "fixtures" / "example7_two_fingers.yaml").fixture
    fx = fx.replace(fixels=tuple(replace(f, friction=0.4) for f in fx.fixels))
    cs = contacts.build(fx)
    kern = fixture_kernel(fx, cs, 0.05)
    F = np.full((1, cs.k), 10.0)
    K_t, k_t = kernel.friction_stiffness(kern, F)
    by_hand = np.zeros((3, 3))
    for i in range(cs.k):
        t = np.cross([0.0, 0.0, 1.0], cs.N[i])
        w = np.r_[t[:2], np.cross(cs.p[i], t)[2]]
        by_hand += k_t[0, i] * np.outer(w, w)
    np.testing.assert_allclose(K_t[0], by_hand, rtol=1e-14, atol=1e-14 * np.abs(by_hand).max())
    assert np.all(k_t > 0)
    assert np.all(kernel.tangential_stiffness(kern, np.zeros((1, cs.k))) == 0)  # not pressed


# --------------------------------------------------------------------------- eq. (24)


@pytest.mark.parametrize("name", ["block_on_pads", "plate_321_clamps"])
def test_eq24_friction_never_softens(name):
    """K_t >= 0, so (K + K_t)^-1 <= K^-1: per wrench the compliance w.dq never grows, and
    over the unit ball the largest frictional twist stays below the frictionless worst case
    1 / lambda_min(K) (eq. 24), here in the scaled coordinates of Section V-A."""
    fx = load_fixture(ROOT / "fixtures" / f"{name}.yaml").fixture
    fx = fx.replace(fixels=tuple(replace(f, friction=0.3) for f in fx.fixels))
    an = analyze(fx)
    assert an.stability.stable and len(an.friction) == len(fx.loads)
    s = np.r_[np.ones(3), np.full(3, 1.0 / an.scaling.l_c)]  # twist = S y, wrench = S^-1 w~
    K, K_f = (M * s[:, None] * s[None, :] for M in (an.K, an.K_friction))
    rng = np.random.default_rng(12)
    w = rng.normal(size=(500, 6))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    dq, dq_f = np.linalg.solve(K, w.T).T, np.linalg.solve(K_f, w.T).T
    energy, energy_f = np.sum(w * dq, axis=1), np.sum(w * dq_f, axis=1)
    assert np.all(energy_f <= energy * (1 + 1e-12))
    worst = 1.0 / np.linalg.eigvalsh(K)[0]
    assert np.max(np.linalg.norm(dq_f, axis=1)) <= worst * (1 + 1e-12)
    assert np.min(energy - energy_f) >= 0 and np.max(energy - energy_f) > 0  # friction acts


# ------------------------------------------------------------------------------ YAML errors


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("friction: 0.25}\n  - {name: J2", "friction: -0.25}\n  - {name: J2", "fixels[0].friction"),
        (
            "material: steel-4140, friction: 0.25}\n  - {name: B1",
            "material: steel-4140, friction: lots}\n  - {name: B1",
            "fixels[1].friction",
        ),  # noqa: E501
        (
            "tip: {radius: 150 mm}, material: steel-4140}\n  - {name: B2",
            "tip: {radius: 150 mm}, material: steel-4140, stiffness_t: 1e7}\n  - {name: B2",
            "fixels[2].stiffness_t",
        ),  # noqa: E501
        ("model: hertz\n", "model: hertz\nfriction: -1\n", "friction"),
    ],
)
def test_yaml_errors_are_located(old, new, field):
    assert old in VISE
    with pytest.raises(FixstiffError) as err:
        parse_fixture(VISE.replace(old, new, 1))
    assert err.value.field == field
    assert err.value.location.line is not None


def test_model_refuses_bad_friction():
    fx = vise()
    with pytest.raises(FixtureError) as err:
        fx.replace(fixels=(replace(fx.fixels[0], friction=float("nan")),) + fx.fixels[1:])
    assert err.value.field == "fixels[0].friction"


def test_json_keys_of_a_frictionless_example_are_null():
    run = CliRunner().invoke(
        app, ["analyze", str(ROOT / "fixtures" / "block_on_pads.yaml"), "--json"]
    )
    doc = json.loads(run.stdout)
    assert doc["K_friction"] is None
    assert {ld["slip_factor"] for ld in doc["loads"]} == {None}


# ------------------------------------------------------------------------ clamp sweep


def test_clamp_sweep_finds_the_clamp_force_below_which_the_part_slips(tmp_path):
    """The vise slips while 2 mu (s F) < Q: the minimum clamp scale is Q / (2 mu F) = 0.3,
    refined to the sweep's 1e-9."""
    from fixstiff.clamp_sweep import clamp_sweep

    r = clamp_sweep(vise(), np.linspace(0.1, 2.0, 8))
    assert r.min_slip_scale["push"] == pytest.approx(Q / (2 * MU * F_CLAMP), rel=2e-9)
    np.testing.assert_array_equal(r.no_slip["push"], r.scales > Q / (2 * MU * F_CLAMP))
    assert r.min_scale["push"] is None  # frictionless, nothing holds it along y
    path = tmp_path / "vise.yaml"
    path.write_text(VISE)
    run = CliRunner().invoke(app, ["sweep", str(path), "--clamp-scale", "0.1:2:8", "--json"])
    assert run.exit_code == 0, run.output
    out = json.loads(run.stdout)
    assert out["min_clamp_scale_slip"]["push"] == pytest.approx(0.3, rel=2e-9)
    text = CliRunner().invoke(app, ["sweep", str(path), "--clamp-scale", "0.1:2:8"])
    assert "no slip from x0.3 of the clamp forces (total 900 N)" in text.stdout


def test_frictionless_clamp_sweep_has_no_slip_results():
    from fixstiff.clamp_sweep import clamp_sweep

    fx = load_fixture(ROOT / "fixtures" / "plate_321_roughing.yaml").fixture
    r = clamp_sweep(fx, [0.5, 1.0])
    assert r.no_slip == {} and r.min_slip_scale == {}


def test_the_vise_file_is_valid_under_the_schema():
    import jsonschema
    import yaml

    from fixstiff.io.schema import fixture_schema

    jsonschema.validate(yaml.safe_load(VISE), fixture_schema())
    bad = yaml.safe_load(VISE)
    bad["fixels"][0]["fricton"] = 0.2
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, fixture_schema())


def test_slip_factor_is_the_root_of_the_slip_condition_with_changing_normal_forces():
    """block_on_pads with friction 0.2: the normal forces change under the loads
    (dF_n != 0), so the root of |s f_t| = mu (F + s dF_n) is not mu F / |f_t|.  At the
    reported factor the first contact is exactly at the limit, every other one inside it;
    just below it none slips."""
    fx = load_fixture(ROOT / "fixtures" / "block_on_pads.yaml").fixture
    fx = fx.replace(fixels=tuple(replace(f, friction=0.2) for f in fx.fixels))
    an = analyze(fx)
    F = np.array([c.force for c in an.contacts])
    names = [c.name for c in an.contacts]
    for f in an.friction:
        ft = np.linalg.norm(f.tangential_forces, axis=1)
        dF = f.normal_forces - F
        assert np.max(np.abs(dF) / F) > 1e-2  # the normal forces do change

        def room(s, dF=dF, ft=ft):
            return 0.2 * (F + s * dF) - s * ft  # >= 0: no slip at s x the load

        s = f.slip_factor
        i = names.index(f.first_slip)
        assert room(s)[i] == pytest.approx(0.0, abs=1e-9 * 0.2 * F[i])
        assert np.all(room(s * (1 - 1e-9)) > 0)
        np.testing.assert_allclose(f.slip_margin, 1 - ft / (0.2 * f.normal_forces), rtol=1e-12)


def test_after_slip_both_jaws_slide_and_the_vise_lets_go():
    """Q = 1200 N > 2 mu F: both jaws reach mu F together at 2 mu F / Q; sliding, nothing
    else holds y, so the part slides away there."""
    an = analyze(vise(VISE.replace("300 N, 0, 0, 0, 0]", "1200 N, 0, 0, 0, 0]")))
    (f,) = an.friction
    p = f.after_slip
    assert p is not None and not p.holds
    assert p.reached == pytest.approx(MU * F_CLAMP * 2 / 1200.0, rel=1e-9)
    assert set(f.slipped) == {"J1", "J2"}
    assert any("slides away" in w for w in an.warnings)


def test_after_slip_one_jaw_slides_and_the_fixture_still_holds():
    """Jaws of mu 0.1 and 0.5 under Q = 800 N: J1 slips first, at Q = 2 (0.1 F) = 400 N
    (0.5 x the load), then slides carrying 0.1 F; J2 and the curvature terms hold the part
    the rest of the way (its moment about J2 turns it), with a larger deflection than the
    no-slip answer."""
    text = VISE.replace("300 N, 0, 0, 0, 0]", "800 N, 0, 0, 0, 0]")
    text = text.replace(
        "material: steel-4140, friction: 0.25}", "material: steel-4140, friction: 0.1}", 1
    )
    text = text.replace("friction: 0.25}", "friction: 0.5}", 1)
    an = analyze(vise(text))
    (f,) = an.friction
    assert f.slip_factor == pytest.approx(400.0 / 800.0, rel=1e-9) and f.first_slip == "J1"
    p = f.after_slip
    assert p is not None and p.holds and f.slipped == ("J1",)
    assert p.max_point_deflection > f.max_point_deflection
    assert any("still holds" in w for w in an.warnings)
    out = analysis_to_dict(an)["loads"][0]["friction"]["after_slip"]
    assert out["holds"] is True and out["slipped"] == ["J1"]
    assert 0 < out["asymmetry"] < 1  # a sliding contact makes the stiffness non-symmetric
