"""Sweep plot that speaks: yield onset and physical stiffness from the sweep,
against direct analyses; the marks on the figure; plus the small CLI fixes (help width,
per-load contact forces, progress off when not a terminal)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from fixstiff.analysis import analyze
from fixstiff.cli import app
from fixstiff.io.fixture_file import load_fixture
from fixstiff.render.sweep_plot import level_physics, sweep_figure, yield_onsets
from fixstiff.sweep import sweep

EXAMPLES = Path(__file__).resolve().parents[1] / "fixstiff" / "examples"
runner = CliRunner()


@pytest.fixture(scope="module")
def block():
    fx = load_fixture(EXAMPLES / "block_321_clamp.yaml").fixture  # with gravity
    f = np.geomspace(50.0, 5000.0, 30)
    return fx, f, sweep(fx, f)["hertz"]


def test_physics_matches_direct_analyses(block):
    fx, f, res = block
    ph = level_physics(fx, res)
    for j in (0, 13, 29):
        an = analyze(dataclasses.replace(fx, preload=float(f[j])))
        np.testing.assert_allclose(ph.forces[j], [c.force for c in an.contacts], rtol=1e-10)
        k = an.scaling.k_c * an.stability.eigenvalues[0]
        assert ph.stiffness[j] == pytest.approx(k, rel=1e-10)
        ratios = [c.pressure_ratio for c in an.contacts]
        np.testing.assert_allclose(ph.pressure_ratio[j], ratios, rtol=1e-10)


def test_yield_onset_is_where_the_first_contact_reaches_first_yield(block):
    fx, f, res = block
    onsets = yield_onsets(level_physics(fx, res), f)
    assert [name for _, name in onsets][:2] == ["L6", "clamp"]
    for preload, name in onsets[:2]:
        an = analyze(dataclasses.replace(fx, preload=preload))
        ratio = {c.name: c.pressure_ratio for c in an.contacts}[name]
        assert ratio == pytest.approx(1.0, abs=1e-9)
    first = onsets[0][0]
    below = analyze(dataclasses.replace(fx, preload=0.999 * first))
    assert max(c.pressure_ratio for c in below.contacts) < 1.0


def test_figure_marks_nominal_yield_limits_and_stiffness(block):
    fx, f, res = block
    doc = load_fixture(EXAMPLES / "block_321_clamp.yaml")
    fig = sweep_figure(
        {"hertz": res},
        physics={"hertz": level_physics(fx, res)},
        nominal=fx.preload,
        requirements=doc.requirements,
    )
    top, bottom, twin = fig.axes
    texts = [t.get_text() for t in top.texts]  # annotations are texts too
    assert any(t.startswith(" nominal 500 N") for t in texts)
    assert any("yield onset L6 740 N" in t for t in texts)
    assert "required min λ1" in texts
    assert any(t.startswith("limit") for t in (x.get_text() for x in bottom.texts))
    assert "N/µm" in twin.get_ylabel()
    y = twin.get_lines()[0].get_ydata()
    np.testing.assert_allclose(y, level_physics(fx, res).stiffness * 1e-6, rtol=1e-12)
    assert top.get_xscale() == "log"  # the range spans 100x


def test_help_keeps_option_names_at_80_columns():
    for cmd in ("check", "sweep", "analyze"):
        r = runner.invoke(app, [cmd, "--help"], env={"COLUMNS": "80"}, terminal_width=80)
        assert r.exit_code == 0
        assert "…" not in r.stdout and max(map(len, r.stdout.splitlines())) <= 80
    out = runner.invoke(app, ["check", "--help"], env={"COLUMNS": "80"}).stdout
    assert "--min-scaled-eigenvalue" in out and "--stable-over-preload" in out


def test_text_report_has_contact_forces_under_each_load():
    out = runner.invoke(app, ["analyze", str(EXAMPLES / "block_321_clamp.yaml")]).stdout
    section = out[out.index("Contact forces under each load") :]
    an = analyze(load_fixture(EXAMPLES / "block_321_clamp.yaml").fixture)
    from fixstiff.units import format_quantity as q

    for i, c in enumerate(an.contacts):
        row = next(ln for ln in section.splitlines() if ln.startswith(f"| {c.name} "))
        cells = [x.strip() for x in row.strip("|").split("|")]
        assert cells == [c.name, q(c.force, "N")] + [q(d.contact_forces[i], "N") for d in an.loads]


def test_no_progress_output_when_not_a_terminal():
    args = ["sweep", str(EXAMPLES / "housing_7fixel.yaml"), "--preload", "10 N:400 N:20", "-q"]
    r = runner.invoke(app, args)
    assert r.exit_code == 0 and r.stderr == ""


def test_physics_of_measured_forces_scales_them():
    """A file with measured forces is swept by scaling them (as the sweep does)."""
    fx = load_fixture(EXAMPLES / "housing_7fixel.yaml").fixture
    F = np.array([c.force for c in analyze(fx).contacts])
    measured = dataclasses.replace(fx, preload=None, forces=F)
    f = np.geomspace(10.0, 500.0, 12)
    res = sweep(measured, f)["hertz"]
    ph = level_physics(measured, res)
    an = analyze(dataclasses.replace(measured, forces=F * (f[5] / F.sum())))
    np.testing.assert_allclose(ph.forces[5], [c.force for c in an.contacts], rtol=1e-10)
    assert ph.stiffness[5] == pytest.approx(an.scaling.k_c * an.stability.eigenvalues[0], rel=1e-10)
