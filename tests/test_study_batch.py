"""Batched study samples (fixstiff.study.batch) against the same samples evaluated one by
one through `analyze` and `check` (fixstiff.study.evaluate.evaluate_sample).

The two differ only in the order of floating-point operations (points located in bulk,
the preload's null vector by a solve instead of an SVD, Hertz's eccentricity by a
vectorised Newton), so every number agrees to round-off: floats to REL relative (about
1e3 ulps, observed ~1e-13), classes and verdicts exactly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fixstiff.io.fixture_file import parse_fixture
from fixstiff.mechanics import statics
from fixstiff.study import run as study_run
from fixstiff.study import study
from fixstiff.study.batch import why_not
from fixstiff.study.sampling import sample_block

ROOT = Path(__file__).resolve().parents[1]
HOUSING = (ROOT / "fixtures" / "housing_7fixel.yaml").read_text(encoding="utf-8")
REL = 1e-9


def housing(study_section: str, requirements: str | None = None):
    head = HOUSING.split("study:")[0]
    if requirements is not None:
        head = head.split("requirements:")[0] + "requirements:\n" + requirements
    return parse_fixture(head + "study:\n" + study_section)


def one_by_one(job, start, stop):
    """The samples through the per-sample path (the job without its batch plan)."""
    from dataclasses import replace

    return study_run.run_chunk(replace(job, batch=None), start, stop)


def assert_same(a, b, measures):
    for m in measures:
        x, y = a.columns[m.name], b.columns[m.name]
        if m.kind == "float":
            both = np.isnan(x) & np.isnan(y)
            assert np.array_equal(np.isnan(x), np.isnan(y)), m.name
            assert np.allclose(x[~both], y[~both], rtol=REL, atol=0), m.name
        else:
            assert np.array_equal(x, y), m.name


def test_the_shipped_housing_study_is_batched_and_equals_one_by_one():
    doc = parse_fixture(HOUSING)
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    assert job.batch is not None and job.unbatched == ""
    a = study_run.run_chunk(job, 0, 48)
    b = one_by_one(job, 0, 48)
    assert np.array_equal(a.values, b.values)
    assert_same(a, b, job.measures)
    assert a.errors == b.errors == ("",) * 48


def test_failing_and_unstable_samples_agree_with_check():
    # wide scatter and tight limits: every verdict of every rule happens in the batch
    doc = housing(
        "  samples: 96\n  seed: 4\n  scatter:\n    point: 3 mm\n    tip_radius: 10 %\n"
        "    modulus: 10 %\n  preload: 20 %\n  loads: 20 %\n",
        "  stability: second-order-stable\n  min_scaled_eigenvalue: 0.02\n"
        "  max_deflection: {finishing: 1.2 um, probe: 0.45 um}\n"
        "  max_pressure_ratio: 0.8\n  hertz_valid: true\n",
    )
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    assert job.batch is not None
    a = study_run.run_chunk(job, 0, 96)
    b = one_by_one(job, 0, 96)
    assert_same(a, b, job.measures)
    for rule in ("min_scaled_eigenvalue", "max_deflection", "max_pressure_ratio"):
        got = a.columns[f"pass.{rule}"]
        assert got.any() and not got.all(), rule  # the limits cut through the samples
    # seven fixels that positively span are first-order stable: a class required exactly
    assert not a.columns["pass.stability"].any()


def test_hertz_validity_is_judged_as_check_judges_it():
    # 2 mm tips at 900 N: the contact semi-axis is ~0.09 of the tip radius, near the
    # 0.1 limit, and the tip-radius scatter moves it across
    text = HOUSING.replace("radius: 15 mm", "radius: 2 mm").replace(
        "preload: 60 N", "preload: 900 N"
    )
    doc = parse_fixture(
        text.split("study:")[0]
        + "study:\n  samples: 64\n  scatter: {tip_radius: {uniform: 40 %}}\n"
    )
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    a = study_run.run_chunk(job, 0, 64)
    assert_same(a, one_by_one(job, 0, 64), job.measures)
    valid = a.columns["pass.hertz_valid"]
    assert valid.any() and not valid.all()


def test_loads_that_lift_a_contact_off_are_not_held():
    # a heavy probe load: some variants hold it, some lose a contact (loads_held fails)
    text = HOUSING.replace("wrench: [0, 0, -2 N, 0, 0, 0]", "wrench: [0, 0, -38 N, 0, 0, 0]")
    doc = parse_fixture(
        text.split("study:")[0] + "study:\n  samples: 64\n  loads: {uniform: 40 %}\n"
    )
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    a = study_run.run_chunk(job, 0, 64)
    b = one_by_one(job, 0, 64)
    assert_same(a, b, job.measures)
    held = a.columns["pass.loads_held"]
    assert held.any() and not held.all()


def test_a_sample_the_batch_cannot_decide_is_evaluated_alone():
    # P3 moved by up to 40 mm over the 60 x 40 x 30 mm ellipsoid: some layouts lose
    # their equilibrium with positive forces, which analyze names (invalid samples)
    doc = housing("  samples: 32\n  seed: 2\n  fixels:\n    P3: {point: {uniform: 40 mm}}\n")
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    assert job.batch is not None
    a = study_run.run_chunk(job, 0, 32)
    b = one_by_one(job, 0, 32)
    assert_same(a, b, job.measures)
    assert a.errors == b.errors
    assert any(a.errors) and not all(a.errors)
    assert all(a.columns["class"][i] == "invalid" for i, e in enumerate(a.errors) if e)


def test_batched_study_does_not_depend_on_the_split(monkeypatch):
    doc = housing("  samples: 40\n  scatter: {point: 0.5 mm, modulus: 5 %}\n  loads: 10 %\n")
    whole = study(doc.fixture, doc.study, doc.requirements)
    monkeypatch.setattr(study_run, "BATCH_CHUNK", 7)
    split = study(doc.fixture, doc.study, doc.requirements)
    assert np.array_equal(whole.values, split.values)
    for name, col in whole.columns.items():
        assert np.array_equal(col, split.columns[name]), name
    assert np.array_equal(whole.values, sample_block(doc.study, 0, 40))


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        (
            (
                "tip: {radius: 15 mm}, material: steel-4140}",
                "tip: {radius: 15 mm}, material: steel-4140, friction: 0.3}",
            ),
            "friction",
        ),
        (("hertz_valid: true", "hertz_valid: true\n  no_lift_off: 1.5"), "judged per analysis"),
        (("name: P1, point:", "name: P1, tolerance: 10 um, point:"), "locating tolerances"),
    ],
)
def test_what_the_batch_does_not_cover_goes_sample_by_sample(change, reason):
    doc = parse_fixture(HOUSING.replace(*change, 1), base_dir=ROOT / "fixtures")
    assert reason in why_not(doc.fixture, doc.requirements, False, doc.study.variables)


# The 3-2-1 block of fixtures/block_321_clamp.yaml with its chamfer finger made a clamp of
# 500 N: locators on flat faces given by their normals (no part surface), the block's
# weight, two loads.  A point moves in its face's plane; l_c follows the contacts.
BLOCK = (ROOT / "fixtures" / "block_321_clamp.yaml").read_text(encoding="utf-8")
CLAMPED = (
    BLOCK.replace("preload: 500 N\n", "")
    .replace("{name: clamp, point:", "{name: clamp, role: clamp, force: 500 N, point:")
    .split("requirements:")[0]
)


def test_a_clamped_block_with_its_own_geometry_is_batched():
    doc = parse_fixture(
        CLAMPED + "requirements:\n  stability: stable\n  max_deflection: 1.3 um\n"
        "  max_pressure_ratio: 1.0\n  hertz_valid: true\n  max_clamping_displacement: 7.8 um\n"
        "study:\n  samples: 80\n  seed: 3\n"
        "  scatter: {point: 1 mm, tip_radius: 5 %, modulus: 5 %, force: 15 %}\n  loads: 20 %\n"
    )
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    assert job.batch is not None and job.batch.l_c_follows
    a = study_run.run_chunk(job, 0, 80)
    b = one_by_one(job, 0, 80)
    assert a.alone == 0
    assert_same(a, b, job.measures)
    for rule in ("max_deflection", "max_clamping_displacement"):
        got = a.columns[f"pass.{rule}"]
        assert got.any() and not got.all(), rule


def test_lift_off_factors_go_sample_by_sample():
    doc = parse_fixture(HOUSING)
    spec = doc.study.replace(lift_off_factors=True)
    job = study_run.make_job(doc.fixture, spec, doc.requirements)
    assert job.batch is None and "lift-off" in job.unbatched


def test_per_entry_statics_equal_the_solves_one_by_one():
    # three variants of the housing's contact model in one batch (scaled laws, tilted
    # gradients, each its own load): every entry's Newton path is its own, so each
    # equals the solve of that entry alone
    from dataclasses import replace

    from fixstiff import response
    from fixstiff.analysis import analyze, fixture_kernel

    doc = parse_fixture(HOUSING)
    an = analyze(doc.fixture)
    kern = fixture_kernel(doc.fixture, _cs(doc), an.scaling.l_c)
    one = response.preloaded_state(kern, an.preload.forces).model
    rng = np.random.default_rng(5)
    B = 3
    g = one.g[None] * (1 + 1e-3 * rng.normal(size=(B,) + one.g.shape))
    H = np.broadcast_to(one.H, (B,) + one.H.shape).copy()
    c = one.c[None] * rng.uniform(0.8, 1.2, size=(B, 1))
    delta0 = np.broadcast_to(one.delta0, (B, len(one.c))).copy()
    many = replace(one, g=g, H=H, c=c, p=np.broadcast_to(one.p, c.shape).copy(), delta0=delta0)
    F0 = c * delta0**1.5
    w = np.einsum("bk,bki->bi", F0, g) + rng.normal(size=(B, 6)) * np.r_[[5.0] * 3, [0.1] * 3]
    eq = statics.solve(many, w, strict=False)
    assert eq.ok.all()
    for b in range(B):
        alone_model = replace(one, g=g[b], H=H[b], c=c[b], p=one.p, delta0=delta0[b])
        alone = statics.solve(alone_model, w[b : b + 1])
        # to 1e-14 of the largest translation [m] and of the largest rotation [rad]: a
        # tiny component (1.6e-8 of 3.7e-4 here) carries the batch's and the single
        # solve's round-off relative to the others of its kind
        q = alone.state.q[0]
        scale = np.repeat([np.abs(q[:3]).max(), np.abs(q[3:]).max()], 3)
        assert np.all(np.abs(eq.state.q[b] - q) <= 1e-14 * scale)
        assert np.allclose(eq.state.forces[b], alone.state.forces[0], rtol=1e-13, atol=0)


def _cs(doc):
    from fixstiff.geometry import contacts

    return contacts.build(doc.fixture)


def test_the_report_says_how_the_samples_were_evaluated():
    import json

    from typer.testing import CliRunner

    from fixstiff.cli import app

    path = str(ROOT / "fixtures" / "housing_7fixel.yaml")
    r = CliRunner().invoke(app, ["study", path, "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["batched"] is True and out["unbatched_reason"] is None
    assert out["evaluated_alone"] == 0
    r = CliRunner().invoke(app, ["study", path, "-n", "3", "--lift-off-factors"])
    assert r.exit_code == 1, r.output  # 3 samples cannot bound P(fail) below 5 %
    assert "evaluated sample by sample: lift-off factors" in r.stdout


@pytest.mark.parametrize(
    ("scatter", "n"),
    [("{point: 0.3 mm, tip_radius: 3 %}", 8), ("{tip_radius: 5 %, modulus: 5 %}", 64)],
)
def test_a_mesh_part_is_batched_its_moved_points_located_one_by_one(scatter, n):
    mesh = (ROOT / "fixtures" / "housing_mesh.yaml").read_text(encoding="utf-8")
    text = mesh + f"study:\n  samples: {n}\n  scatter: {scatter}\n  preload: 10 %\n  loads: 15 %\n"
    doc = parse_fixture(text, base_dir=ROOT / "fixtures")
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    assert job.batch is not None
    a = study_run.run_chunk(job, 0, n)
    assert a.alone == 0
    assert_same(a, one_by_one(job, 0, n), job.measures)


def test_the_shipped_clamped_study_finds_the_builds_that_yield():
    import json

    from typer.testing import CliRunner

    from fixstiff.cli import app

    path = ROOT / "fixtures" / "block_clamped_study.yaml"
    r = CliRunner().invoke(app, ["study", str(path), "-n", "2048", "--json"])
    assert r.exit_code == 1, r.output  # over its max_failure_probability of 1 %
    out = json.loads(r.stdout)
    assert out["batched"] and out["evaluated_alone"] == 0
    fail = {f["rule"]: f for f in out["failures"]}
    # the nominal layout passes; ~9 % of the builds yield at the clamp (5,000 samples:
    # 8.6 %, Wilson 7.9-9.4 %)
    assert 0.06 < fail["max_pressure_ratio"]["probability"] < 0.12
    assert fail["max_deflection"]["failures"] == 0
    assert out["drivers"]["failure"][0]["variable"] == "clamp.force"
    doc = parse_fixture(path.read_text(encoding="utf-8"))
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    assert_same(study_run.run_chunk(job, 0, 32), one_by_one(job, 0, 32), job.measures)
