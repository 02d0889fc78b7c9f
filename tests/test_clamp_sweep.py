"""Clamp-force sweeps (fixstiff.clamp_sweep) against analyze at the same clamp forces."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from fixstiff import analyze, load_fixture
from fixstiff.clamp_sweep import clamp_sweep
from fixstiff.cli import app

ROUGHING = Path(__file__).parent.parent / "fixtures" / "plate_321_roughing.yaml"


@pytest.fixture(scope="module")
def fixture():
    return load_fixture(ROUGHING).fixture


@pytest.fixture(scope="module")
def result(fixture):
    return clamp_sweep(fixture, np.linspace(0.3, 2.5, 12))


def scaled(fx, s: float):
    return fx.replace(
        fixels=tuple(replace(f, force=f.force * s) if f.is_clamp else f for f in fx.fixels)
    )


@pytest.mark.parametrize("i", [0, 5, 11])
def test_each_level_is_analyze_at_those_clamp_forces(fixture, result, i):
    """Eigenvalues to 1e-8 relative of the largest, the clamping displacement and the
    linear deflections to 1e-7, the held verdicts exactly.  (The batched and the single
    Newton solves start differently and both stop at an out-of-balance wrench of 1e-12 of
    the forces; a nearly unloaded Hertz contact is nearly unstiff, which turns that into
    ~1e-9 in K and ~4e-8 in the displacement at the lowest clamp force.)"""
    an = analyze(scaled(fixture, result.scales[i]))
    lam = an.stability.eigenvalues
    np.testing.assert_allclose(result.eigenvalues[i], lam, rtol=0, atol=1e-8 * lam.max())
    assert result.classes[i] == an.stability.cls
    assert result.clamping_displacement[i] == pytest.approx(
        an.clamping.max_point_displacement, rel=1e-7
    )
    for d in an.loads:
        assert result.deflections[d.name][i] == pytest.approx(d.max_point_deflection, rel=1e-7)
        assert bool(result.held[d.name][i]) == d.holds


def test_min_clamp_scale_is_where_the_load_starts_to_hold(fixture, result):
    s = result.min_scale["roughing"]
    assert s is not None and result.scales[0] < s < result.scales[-1]
    above = analyze(scaled(fixture, s * (1 + 1e-6))).loads[1]
    below = analyze(scaled(fixture, s * (1 - 1e-6))).loads[1]
    assert above.holds and not below.holds
    assert below.lift_off_factor == pytest.approx(1.0, abs=1e-4)


def test_yield_onset_is_where_the_peak_pressure_reaches_first_yield(fixture, result):
    s = result.yield_onset
    assert s is not None
    an = analyze(scaled(fixture, s))
    assert max(c.pressure_ratio for c in an.contacts) == pytest.approx(1.0, abs=1e-8)


def test_cli_clamp_scale_json_csv_and_refusals(tmp_path):
    runner = CliRunner()
    r = runner.invoke(app, ["sweep", str(ROUGHING), "--clamp-scale", "0.3:2.5:6", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert len(out["scales"]) == 6 and set(out["held"]) == {"face-milling", "roughing"}
    assert out["min_clamp_scale"]["roughing"] == pytest.approx(1.529, abs=1e-3)
    csv = tmp_path / "c.csv"
    r = runner.invoke(
        app, ["sweep", str(ROUGHING), "--clamp-scale", "0.3:2.5:6", "--csv", str(csv)]
    )
    assert r.exit_code == 0 and "held from x1.529" in r.stdout
    rows = csv.read_text().splitlines()
    assert len(rows) == 7 and rows[0].startswith("scale,clamp_force_N,class,lambda_1")
    bad = runner.invoke(
        app, ["sweep", str(ROUGHING), "--clamp-scale", "0.3:2.5:6", "--plot", "x.png"]
    )
    assert bad.exit_code == 2 and "--plot" in bad.stderr
    paper = str(ROUGHING.parent / "example9_four_fingers.yaml")
    none = runner.invoke(app, ["sweep", paper, "--clamp-scale", "0.5:2:4"])
    assert none.exit_code == 2 and "needs clamps" in none.stderr
    r = runner.invoke(app, ["sweep", str(ROUGHING), "--clamp-scale", "2:1:4"])
    assert r.exit_code == 2 and "START < STOP" in r.stderr
