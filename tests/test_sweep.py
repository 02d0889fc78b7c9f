"""Preload sweeps: critical preloads, model comparison, deflections and plots.

Closed forms from Lin, Burdick, Rimon 2004: Example 7 (continued) / Example 9 for the coin
snapping of four spherical fingers, Example 4 for a second-order stable triangle, Example 8
for the deflection of a square plate (Hertz Delta ~ F^(-1/3), linear constant).
"""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from fixstiff.analysis import analyze
from fixstiff.cli import app
from fixstiff.geometry import contacts
from fixstiff.sweep import (
    CriticalPreload,
    SweepResult,
    compare_models,
    critical_preloads,
    deflection_exponents,
    sweep,
)
from helpers import paper_examples
from helpers.paper_examples import square_plate, triangle

R_B, R_A, C = 0.05, 0.01, 0.02  # Example 9 lens: arcs r_B centred at (+-c, 0)


def four_finger(phi, f_T=100.0, model="hertz", stiffness=None, k_c=None, l_c=0.04):
    """Examples 7 (continued) and 9 with a 10 N push along y."""
    return paper_examples.four_finger(
        phi, R_B, R_A, C, f_T, model, stiffness, k_c, l_c, loads=[[0.0, 10.0, 0.0]]
    )


def coin_critical(phi, c_hertz):
    """K_yy ~ 1.5 * 2 sin^2 phi - delta 2 cos^2 phi / (r_A - delta + r_B) (Example 9 with
    f' = 3F / 2 delta) vanishes at delta* = 3 s^2 (r_A + r_B) / (2 c^2 + 3 s^2); the four
    equal forces give f_T* = 4 c delta*^1.5."""
    s2, c2 = np.sin(phi) ** 2, np.cos(phi) ** 2
    delta = 3 * s2 * (R_A + R_B) / (2 * c2 + 3 * s2)
    return 4 * c_hertz * delta**1.5


TRIANGLE = triangle(0.02, 0.005, 30.0)  # Example 4: second-order stable


# ------------------------------------------------------------------ consistency
@pytest.mark.parametrize("phi_deg", [1.0, 3.0])
def test_sweep_equals_analyze_at_every_level(phi_deg):
    fx = four_finger(np.radians(phi_deg))
    f = np.geomspace(50.0, 2e4, 9)
    res = sweep(fx, f)["hertz"]
    assert isinstance(res, SweepResult) and res.eigenvalues.shape == (9, 3)
    for i, fi in enumerate(f):
        an = analyze(fx.replace(preload=fi))
        assert res.eigenvalues[i] == pytest.approx(an.stability.eigenvalues, rel=1e-12, abs=1e-14)
        assert res.classes[i] == an.stability.cls
        if an.stability.stable:
            assert res.deflections["load1"][i] == pytest.approx(
                an.loads[0].max_point_deflection, rel=1e-12
            )
        else:
            assert np.isnan(res.deflections["load1"][i])


def test_sweep_equals_analyze_3d_with_gravity_and_fixed_kc():
    """7-fixel housing (3-D, located on an ellipsoid): forces affine in f_T with gravity."""
    from fixstiff.cli import example_path
    from fixstiff.io.fixture_file import load_fixture

    fx = load_fixture(example_path("housing_7fixel")).fixture
    fx = fx.replace(
        gravity=np.array([0.0, 0.0, -9.81]),
        part=fx.part.__class__(**{**fx.part.__dict__, "mass": 0.5}),
    )
    f = np.geomspace(30.0, 3e3, 5)
    for k_c in (None, 1e7):
        res = sweep(fx.replace(k_c=k_c), f)["hertz"]
        for i, fi in enumerate(f):
            an = analyze(fx.replace(preload=fi, k_c=k_c))
            assert np.allclose(
                res.eigenvalues[i],
                an.stability.eigenvalues,
                rtol=1e-11,
                atol=1e-14 * np.abs(an.stability.eigenvalues).max(),
            )
            for d in an.loads:
                assert res.deflections[d.name][i] == pytest.approx(
                    d.max_point_deflection, rel=1e-11
                )


def test_progress_and_sorting():
    calls = []
    res = sweep(TRIANGLE, [300.0, 10.0, 30.0], progress=lambda d, t: calls.append((d, t)))
    assert list(res["hertz"].preloads) == [10.0, 30.0, 300.0]
    assert calls[-1] == (3, 3)


@pytest.mark.parametrize("bad", [[], [0.0, 10.0], [-1.0], [np.nan]])
def test_bad_preloads_are_refused(bad):
    with pytest.raises(ValueError, match="preload"):
        sweep(TRIANGLE, bad)


# ------------------------------------------------------------------ coin snapping
@pytest.mark.parametrize("phi_deg", [1.0, 2.0, 4.0])
def test_coin_snapping_critical_preload_closed_form(phi_deg):
    """Example 7 (continued): stable at low preload, unstable in y above f_T*."""
    phi = np.radians(phi_deg)
    fx = four_finger(phi)
    c_hertz = contacts.build(fx).law.c[0]
    expected = coin_critical(phi, c_hertz)
    res = sweep(fx, np.geomspace(expected / 30, expected * 30, 60))["hertz"]
    assert len(res.critical) == 1
    cp = res.critical[0]
    assert isinstance(cp, CriticalPreload)
    assert cp.preload == pytest.approx(expected, rel=1e-6)
    assert (cp.before, cp.after) == ("first-order-stable", "unstable")
    assert cp.mode == "translation along y"
    assert cp.description.startswith("stable below ")
    assert cp.description.endswith("curvature destabilises translation along y")
    # critical_preloads gives the same root from its own grid
    (cp2,) = critical_preloads(fx, expected / 10, expected * 10, n=37)
    assert cp2.preload == pytest.approx(expected, rel=1e-6)
    # and analyze agrees on both sides
    assert analyze(fx.replace(preload=expected * (1 - 1e-4))).stability.stable
    assert analyze(fx.replace(preload=expected * (1 + 1e-4))).stability.cls == "unstable"


def test_second_order_stable_triangle_stays_stable():
    """Example 4: K~1 = diag(1, 1, 0) for any preload, K~2 stabilises the rotation."""
    res = sweep(TRIANGLE, np.geomspace(0.1, 1e5, 300))["hertz"]
    assert set(res.classes) == {"second-order-stable"}
    assert res.critical == ()
    assert critical_preloads(TRIANGLE, 0.1, 1e5) == ()
    assert np.all(res.eigenvalues[:, 0] > 0)


# ------------------------------------------------------------------ model comparison
def test_example9_hertz_linear_disagreement_is_flagged():
    """Example 9: at equal overlap the Hertz grasp is stable over a wider range (m = 2/3 vs
    1 in eq. 18).  With the secant spring kappa = F/delta at a nominal preload, linear K_yy
    ~ kappa s^2 - F c^2 / (r_A - F/kappa + r_B) vanishes at F* = kappa s^2 (r_A + r_B) /
    (c^2 + s^2) per finger; Hertz at coin_critical.  Between the two the verdicts differ."""
    phi = np.radians(2.0)
    fx = four_finger(phi)
    cs = contacts.build(fx)
    nominal = 2000.0
    F = nominal / 4
    delta = cs.law.finv(F)[0]
    kappa = F / delta
    s2, c2 = np.sin(phi) ** 2, np.cos(phi) ** 2
    f_lin = 4 * kappa * s2 * (R_A + R_B) / (c2 + s2)
    f_hz = coin_critical(phi, cs.law.c[0])
    assert f_lin < f_hz
    f = np.geomspace(f_lin / 5, f_hz * 5, 80)
    res = sweep(fx, f, models="hertz,linear", nominal_preload=nominal)
    lin = res["linear"]
    assert lin.linear_from == "secant" and lin.nominal_preload == nominal
    assert lin.linear_stiffness == pytest.approx(np.full(4, kappa), rel=1e-12)
    assert lin.critical[0].preload == pytest.approx(f_lin, rel=1e-6)
    (cmp,) = compare_models(res)
    assert cmp["models"] == ("hertz", "linear")
    (iv,) = cmp["intervals"]
    assert iv["start"] == pytest.approx(f_lin, rel=1e-6)
    assert iv["stop"] == pytest.approx(f_hz, rel=1e-6)
    assert iv["verdicts"] == {"hertz": "first-order-stable", "linear": "unstable"}
    inside = (f > f_lin) & (f < f_hz)
    assert np.array_equal(cmp["disagree"], inside)
    # the derived spring matches analyze with the same kappa in the fixels
    an = analyze(four_finger(phi, f_T=f[10], model="linear", stiffness=kappa))
    assert lin.eigenvalues[10] == pytest.approx(an.stability.eigenvalues, rel=1e-12)


def test_tangent_spring_has_the_hertz_stiffness_at_nominal():
    fx = four_finger(np.radians(3.0))
    res = sweep(
        fx,
        [50.0, 400.0, 3000.0],
        models=["hertz", "linear"],
        linear_from="tangent",
        nominal_preload=400.0,
    )
    assert res["linear"].linear_from == "tangent"
    # same f' at the nominal preload, so the same K~1 and the same k_c there
    hz = analyze(fx.replace(preload=400.0))
    assert res["linear"].linear_stiffness == pytest.approx(
        [c.stiffness for c in hz.contacts], rel=1e-12
    )
    assert res["linear"].eigenvalues_K1[1] == pytest.approx(
        res["hertz"].eigenvalues_K1[1], rel=1e-12
    )


def test_models_all_and_user_stiffness():
    fx = four_finger(np.radians(3.0), stiffness=5e7)
    res = sweep(fx, [100.0, 200.0], models="all")
    assert list(res) == ["hertz", "linear"]  # no {c, p}: no power model
    assert res["linear"].linear_from == "user"
    assert res["linear"].linear_stiffness == pytest.approx(np.full(4, 5e7))
    with pytest.raises(ValueError, match="power"):
        sweep(fx, [100.0], models="power")
    with pytest.raises(ValueError, match="unknown contact model"):
        sweep(fx, [100.0], models="hertz,springs")


# ------------------------------------------------------------------ Example 8 deflection
def test_example8_hertz_deflection_falls_as_cube_root_linear_constant():
    a, r_A, tau, kappa = 0.05, 0.005, 2.0, 5e7
    f = np.geomspace(100.0, 1e4, 41)
    res = sweep(square_plate(a, r_A, 100.0, stiffness=kappa, tau=tau), f, models="hertz,linear")
    hz, ln = res["hertz"].deflections["load1"], res["linear"].deflections["load1"]
    # exact: sqrt(2) a tau / (4 a^2 f' + f_T (r_A - delta + a)) (eq. 11 with r_B = inf)
    cs = contacts.build(square_plate(a, r_A, 100.0))
    delta = cs.law.finv(np.outer(f / 4, np.ones(4)))[:, 0]
    fp = cs.law.df(np.outer(delta, np.ones(4)))[:, 0]
    exact = np.sqrt(2) * a * tau / (4 * a**2 * fp + f * (r_A - delta + a))
    assert hz == pytest.approx(exact, rel=1e-12)
    # Delta ~ F^(-1/3) once K2 is negligible (Prop. 5.2): within delta / a
    scaled = hz * f ** (1 / 3)
    assert np.ptp(scaled) / scaled.mean() < 5 * delta.max() / a
    # linear: f' = kappa, so only K2 = f_T (r_A - delta + a) moves it (0.1 % here)
    d_lin = f / 4 / kappa
    assert ln == pytest.approx(
        np.sqrt(2) * a * tau / (4 * a**2 * kappa + f * (r_A - d_lin + a)), rel=1e-12
    )
    assert np.ptp(ln) / ln.mean() < 1.2 * f.max() * (r_A + a) / (4 * a**2 * kappa)
    (cmp,) = compare_models(res)
    assert cmp["intervals"] == []
    ex = cmp["deflection_exponents"]
    assert ex["hertz"]["load1"] == pytest.approx(-1 / 3, abs=2e-3)
    assert abs(ex["linear"]["load1"]) < 1e-3
    ratio = cmp["deflection_ratio"]["load1"]
    assert ratio == pytest.approx(hz / ln, rel=1e-14)
    assert deflection_exponents(res["hertz"]) == ex["hertz"]


# ------------------------------------------------------------------ plots
def test_plot_figure_axes_and_files(tmp_path):
    from fixstiff.render.sweep_plot import save_sweep_plot, sweep_figure

    phi = np.radians(2.0)
    fx = four_finger(phi)
    f = np.geomspace(300.0, 1e5, 50)
    res = sweep(fx, f, models="hertz,linear", nominal_preload=2000.0)
    fig = sweep_figure(res, log=True)
    top, bottom = fig.axes[:2]
    assert top.get_xscale() == "log" and bottom.get_xscale() == "log"
    assert "[N]" in bottom.get_xlabel() and "preload" in bottom.get_xlabel()
    assert "scaled eigenvalue" in top.get_ylabel()
    assert "deflection" in bottom.get_ylabel() and "[µm]" in bottom.get_ylabel()
    labels = [ln.get_label() for ln in top.get_lines()]
    assert sum(lb.startswith("hertz") for lb in labels) == 3
    assert sum(lb.startswith("linear") for lb in labels) == 3
    crit = [t.get_text() for t in top.texts]
    assert len(crit) == 2 and all("kN" in t for t in crit)
    assert any(ln.get_label() == "hertz load1" for ln in bottom.get_lines())
    assert len(top.patches) >= 2  # stable / unstable bands
    for ext in ("png", "svg"):
        out = tmp_path / f"sweep.{ext}"
        save_sweep_plot(res, out, log=True)
        assert out.stat().st_size > 1000
    assert (tmp_path / "sweep.svg").read_text()[:200].lstrip().startswith("<?xml")


# ------------------------------------------------------------------ CLI
runner = CliRunner()


EXAMPLE9 = ["sweep", "--example", "example9_four_fingers"]


def test_cli_json_single_and_several(tmp_path):
    r = runner.invoke(app, [*EXAMPLE9, "--preload", "100 N:10 kN:40", "--log", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert {"preloads", "eigenvalues", "classes", "critical_preloads"} <= set(out)
    assert len(out["preloads"]) == 40 and len(out["eigenvalues"][0]) == 3
    assert len(out["critical_preloads"]) == 1
    assert isinstance(out["critical_preloads"][0], float)
    r = runner.invoke(
        app,
        [*EXAMPLE9, "--preload", "100 N:10 kN:40", "--log", "--model", "hertz,linear", "--json"],
    )
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert set(out["models"]) == {"hertz", "linear"}
    for m in out["models"].values():
        assert {"preloads", "eigenvalues", "classes", "critical_preloads"} <= set(m)
    assert out["comparison"][0]["intervals"]


def test_cli_report_csv_and_plot(tmp_path):
    csv, png = tmp_path / "s.csv", tmp_path / "s.png"
    argv = [*EXAMPLE9, "--preload", "100:10000:30", "--log", "--model", "all"]
    r = runner.invoke(app, [*argv, "--csv", str(csv), "--plot", str(png)])
    assert r.exit_code == 0, r.output
    head = r.stdout.splitlines()[:6]
    assert any("verdict changes" in line for line in head), head
    assert "stable below" in r.stdout and "differ" in r.stdout
    lines = csv.read_text().splitlines()
    cols = lines[0].split(",")
    assert cols[:3] == ["model", "preload_N", "class"]
    assert "lambda_1" in cols and "deflection_side-push_m" in cols
    assert len(lines) == 1 + 2 * 30
    assert png.stat().st_size > 1000


def test_cli_quiet_and_no_flip():
    r = runner.invoke(
        app, ["sweep", "--example", "example4_triangle", "--preload", "1 N:1 kN:20", "-q"]
    )
    assert r.exit_code == 0, r.output
    assert "second-order-stable" in r.stdout and "no critical preload" in r.stdout


@pytest.mark.parametrize(
    "spec",
    ["100:10", "100 N:5 kN:1", "5 kN:100 N:10", "0:100:5", "1 m:2 m:5", "a:b:c", "100:200:2.5"],
)
def test_cli_bad_range_exit_2(spec):
    r = runner.invoke(app, ["sweep", "--example", "example4_triangle", "--preload", spec])
    assert r.exit_code == 2
    assert "--preload" in r.stderr


def test_cli_bad_model_exit_2():
    r = runner.invoke(
        app,
        ["sweep", "--example", "example4_triangle", "--preload", "1:10:3", "--model", "springs"],
    )
    assert r.exit_code == 2 and "springs" in r.stderr


def test_lift_off_onset_is_where_the_first_order_forces_stay_positive():
    """Below the onset a contact's first-order force under the load is negative (analyze's
    contact_forces_linear), above it all are positive; refined to CRITICAL_RTOL."""
    from pathlib import Path

    from fixstiff import load_fixture

    fx = load_fixture(Path(__file__).parent.parent / "fixtures" / "housing_7fixel.yaml").fixture
    r = sweep(fx, np.geomspace(1.0, 200.0, 40))["hertz"]
    onset = r.lift_off_onset["finishing"]
    assert onset is not None and 1.0 < onset < 200.0
    above = analyze(fx.replace(preload=onset * (1 + 1e-8))).loads[0]
    below = analyze(fx.replace(preload=onset * (1 - 1e-8))).loads[0]
    assert above.contact_forces_linear.min() > 0 > below.contact_forces_linear.min()
    assert r.held["finishing"][-1] and not r.held["finishing"][0]
