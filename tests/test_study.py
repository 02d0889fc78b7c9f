"""`fixstiff study`: tolerance studies -- sampling, variants, measures against closed forms
and against `analyze` of the variant, statistics, the study: section, the CLI, streamed
sample files and interrupts.  (Dask: tests/test_study_dask.py; Parquet:
tests/test_study_parquet.py.)"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from fixstiff.analysis import analyze
from fixstiff.cli import app
from fixstiff.errors import FixtureFileError
from fixstiff.io.fixture_file import load_fixture, parse_fixture
from fixstiff.io.sample_file import sample_writer
from fixstiff.study import run as study_run
from fixstiff.study import study, summarize
from fixstiff.study.sampling import (
    TRUNCATION,
    sample_block,
    sample_values,
    transform,
    uniforms,
    variant,
)
from fixstiff.study.spec import Spread, StudySpec, Variable
from fixstiff.study.stats import spearman, wilson
from helpers.study import PLATE, plate_study

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()

# Three fingers on a steel sphere of radius 40 mm (3-D, located on the analytic shape),
# with the four-finger layout's twin on the equator: point scatter moves them on the sphere.
SPHERE = """\
name: ball
preload: 30 N
part:
  material: steel-4140
  shape: {type: sphere, radius: 40 mm}
fixels:
  - {name: A, point: [40 mm, 0, 0], tip: {radius: 10 mm}, material: steel-4140}
  - {name: B, point: [-20 mm, 34.641016 mm, 0], tip: {radius: 10 mm}, material: steel-4140}
  - {name: C, point: [-20 mm, -34.641016 mm, 0], tip: {radius: 10 mm}, material: steel-4140}
  - {name: D, point: [0, 0, 40 mm], tip: {radius: 10 mm}, material: steel-4140}
  - {name: E, point: [0, 0, -40 mm], tip: {radius: 10 mm}, material: steel-4140}
"""


def doc_of(text: str, tmp_path: Path | None = None):
    if tmp_path is None:
        return parse_fixture(text)
    p = tmp_path / "f.yaml"
    p.write_text(text, encoding="utf-8")
    return load_fixture(p)


def spec_of(*variables, samples=50, seed=3):
    return StudySpec(tuple(variables), samples, seed)


# ----------------------------------------------------------------------- sampling


def test_a_sample_depends_only_on_seed_and_index():
    v = Variable("x", "tip_radius", Spread("normal", 0.05), 0)
    a = spec_of(v, Variable("y", "point", Spread("uniform", 1e-3), 0), seed=11)
    assert np.array_equal(sample_values(a, 7), sample_values(a, 7))
    assert not np.array_equal(sample_values(a, 7), sample_values(a, 8))
    assert not np.array_equal(sample_values(a, 7), sample_values(a.replace(seed=12), 7))


def test_a_block_of_samples_is_the_samples_one_by_one():
    v = Variable("x", "tip_radius", Spread("normal", 0.05), 0)
    a = spec_of(v, Variable("y", "point", Spread("uniform", 1e-3), 0), seed=11)
    block = sample_block(a, 5, 45)
    assert np.array_equal(block, np.array([sample_values(a, i) for i in range(5, 45)]))
    assert np.array_equal(block[10:20], sample_block(a, 15, 25))  # any split of the run


def test_uniforms_are_uniform_and_uncorrelated():
    from scipy import stats

    u = uniforms(3, 0, 20_000, 4)
    assert 0.0 <= u.min() and u.max() < 1.0
    for j in range(4):  # Kolmogorov-Smirnov against U(0, 1); p < 1e-4 would be a defect
        assert stats.kstest(u[:, j], "uniform").pvalue > 1e-4
    # neighbouring samples and variables: |r| of independent columns ~ N(0, 1/sqrt(n))
    c = np.corrcoef(np.hstack([u[:-1], u[1:]]).T)
    off = c[~np.eye(8, dtype=bool)]
    assert np.abs(off).max() < 5 / math.sqrt(len(u))


def test_normal_draws_are_truncated_and_uniform_draws_bounded():
    from scipy import stats

    n = 40_000
    u = uniforms(0, 0, n, 2)
    x = transform(Spread("normal", 2.0), u[:, 0])
    assert np.abs(x).max() <= TRUNCATION * 2.0
    # the truncated normal's standard deviation: sigma sqrt(1 - 2 c phi(c) / (2 Phi(c) - 1))
    c = TRUNCATION
    phi = math.exp(-c * c / 2) / math.sqrt(2 * math.pi)
    Phi2 = math.erf(c / math.sqrt(2))
    expected = 2.0 * math.sqrt(1 - 2 * c * phi / Phi2)
    # 40k draws: relative standard error of the std ~ 1/sqrt(2n) = 0.35 %; 4 of them
    assert x.std() == pytest.approx(expected, rel=0.014)
    assert abs(x.mean()) < 4 * 2.0 / math.sqrt(n)
    # the whole distribution: KS against the exact truncated normal's CDF
    assert stats.kstest(x / 2.0, stats.truncnorm(-c, c).cdf).pvalue > 1e-4
    # the inverse CDF maps the extreme uniforms to the truncation points
    ends = transform(Spread("normal", 2.0), np.array([0.0, 1.0]))
    assert ends == pytest.approx([-2.0 * c, 2.0 * c], rel=1e-12)
    w = transform(Spread("uniform", 0.3), u[:, 1])
    assert -0.3 <= w.min() and w.max() <= 0.3
    assert w.std() == pytest.approx(0.3 / math.sqrt(3), rel=0.014)


def test_point_scatter_moves_the_contact_on_the_sphere():
    doc = doc_of(SPHERE)
    fx = doc.fixture
    frames = study_run.tangent_frames(fx)
    vs = (Variable("A.point.u", "point", Spread("normal", 1e-3), 0, 0),
          Variable("A.point.v", "point", Spread("normal", 1e-3), 0, 1))  # fmt: skip
    u, v = 2e-3, -1.5e-3
    moved = variant(fx, frames, vs, np.array([u, v]))
    p = moved.fixels[0].point
    # a sphere's closest point is the radial projection of the tangent-plane offset
    q = fx.fixels[0].point + u * frames[0, 0] + v * frames[0, 1]
    assert np.linalg.norm(p) == pytest.approx(0.04, rel=1e-12)
    assert np.allclose(p, 0.04 * q / np.linalg.norm(q), rtol=0, atol=1e-15)
    assert np.allclose(frames[0] @ [1.0, 0, 0], 0.0, atol=1e-15)  # tangents at (R, 0, 0)
    assert all(np.array_equal(a.point, b.point) for a, b in zip(moved.fixels[1:], fx.fixels[1:]))


def test_relative_variables_scale_the_nominal_values():
    doc = doc_of(SPHERE)
    fx = doc.fixture
    vs = (
        Variable("A.tip_radius", "tip_radius", Spread("normal", 0.05), 0),
        Variable("B.modulus", "modulus", Spread("normal", 0.05), 1),
        Variable("preload", "preload", Spread("normal", 0.05)),
    )
    out = variant(fx, study_run.tangent_frames(fx), vs, np.array([1.1, 0.9, 1.2]))
    assert out.fixels[0].tip.radii == pytest.approx((0.011, 0.011), rel=1e-15)
    assert out.fixels[1].material.E == pytest.approx(0.9 * fx.fixels[1].material.E, rel=1e-15)
    assert out.preload == pytest.approx(36.0, rel=1e-15)
    assert out.fixels[2] is fx.fixels[2]


# --------------------------------------------------------- measures and statistics


def test_load_scatter_scales_the_deflection_exactly():
    doc = doc_of(plate_study("samples: 60\nseed: 5\nloads: {uniform: 30 %}"))
    res = study(doc.fixture, doc.study, doc.requirements)
    nominal = analyze(doc.fixture).loads[0].max_point_deflection
    s = res.values[:, 0]
    d = res.columns["deflection.drilling"]
    # K^-1 (s w) = s K^-1 w: linear in the load, to round-off
    assert np.allclose(d, s * nominal, rtol=1e-12, atol=0)
    # the closed form of Example 8 at the nominal load (f' from the analysis)
    fp = analyze(doc.fixture).contacts[0].stiffness
    assert nominal == pytest.approx(math.sqrt(2) / (4 * 0.05) * 2.0 / fp, rel=2e-3)
    # the limit fails exactly the samples whose scaled deflection exceeds it
    fails = int(np.count_nonzero(s * nominal > 0.45e-6))
    assert 0 < fails < 60
    summary = summarize(res)
    f = {x.rule: x for x in summary.failures}
    assert f["max_deflection"].failures == fails == f["passed"].failures
    assert (f["passed"].low, f["passed"].high) == pytest.approx(wilson(fails, 60), abs=0)
    # the order statistics of the deflection are those of the load factor
    dist = {x.name: x for x in summary.distributions}["deflection.drilling"]
    q = np.quantile(s, [0.01, 0.05, 0.5, 0.95, 0.99], method="inverted_cdf") * nominal
    assert np.allclose(dist.quantiles, q, rtol=1e-12, atol=0)
    (top, *_) = summary.drivers["deflection.drilling"]
    assert top.variable == "load.drilling" and top.rho == pytest.approx(1.0, abs=1e-12)


def test_a_sample_is_the_analysis_of_its_variant(tmp_path):
    doc = doc_of(
        plate_study(
            "samples: 6\nseed: 2\npreload: 10 %\n"
            "scatter: {point: 0.2 mm, tip_radius: 5 %, modulus: 3 %}"
        )
    )
    res = study(doc.fixture, doc.study, doc.requirements)
    frames = study_run.tangent_frames(doc.fixture)
    for i in (0, 5):
        x = sample_values(doc.study, i)
        assert np.array_equal(res.values[i], x)
        an = analyze(variant(doc.fixture, frames, doc.study.variables, x))
        assert res.columns["min_scaled_eigenvalue"][i] == an.stability.eigenvalues[0]
        assert res.columns["deflection.drilling"][i] == an.loads[0].max_point_deflection
        assert res.columns["class"][i] == an.stability.cls


def test_lift_off_factors_are_searched_on_request():
    doc = doc_of(plate_study("samples: 3\nscatter: {point: 0.2 mm}"))
    fast = study(doc.fixture, doc.study, doc.requirements)
    assert "lift_off_factor.drilling" not in fast.columns
    slow = study(doc.fixture, doc.study.replace(lift_off_factors=True), doc.requirements)
    frames = study_run.tangent_frames(doc.fixture)
    x = sample_values(doc.study, 2)
    an = analyze(variant(doc.fixture, frames, doc.study.variables, x))
    factor = an.loads[0].lift_off_factor
    assert slow.columns["lift_off_factor.drilling"][2] == (np.inf if factor is None else factor)
    # the measures the search does not touch are the same
    assert np.array_equal(fast.columns["deflection.drilling"], slow.columns["deflection.drilling"])
    rules = {**doc.requirements, "no_lift_off": 1.5}
    assert "lift_off_factor.drilling" in study(doc.fixture, doc.study, rules).columns


def test_the_split_into_chunks_does_not_change_a_sample(monkeypatch):
    doc = doc_of(plate_study("samples: 10\nscatter: {point: 0.3 mm}\nloads: 10 %"))
    a = study(doc.fixture, doc.study, doc.requirements)
    monkeypatch.setattr(study_run, "CHUNK", 3)
    b = study(doc.fixture, doc.study, doc.requirements)
    assert np.array_equal(a.values, b.values)
    for name, col in a.columns.items():
        assert np.array_equal(col, b.columns[name]), name


def test_invalid_samples_are_kept_and_fail():
    # the pole finger D scattered by up to 35 mm on a 40 mm ball: the grasp loses its
    # equilibrium with positive forces in some samples (an error of the analysis)
    doc = doc_of(SPHERE + "study:\n  samples: 8\n  fixels:\n    D: {point: {uniform: 35 mm}}\n")
    res = study(doc.fixture, doc.study, {"stability": "stable"})
    summary = summarize(res)
    bad = [i for i, _ in res.errors]
    assert bad and summary.n_invalid == len(bad)
    assert all(res.columns["class"][i] == "invalid" for i in bad)
    assert not any(res.columns["passed"][i] for i in bad)
    assert all(math.isnan(res.columns["min_scaled_eigenvalue"][i]) for i in bad)
    assert summary.classes["invalid"] == len(bad)
    assert summary.invalid_messages


def test_wilson_and_spearman_against_closed_forms():
    from statistics import NormalDist

    z = NormalDist().inv_cdf(0.975)
    assert wilson(0, 10) == pytest.approx((0.0, z * z / (10 + z * z)), abs=1e-15)
    lo, hi = wilson(5, 10)
    assert (lo + hi) / 2 == pytest.approx(0.5, abs=1e-15)
    assert wilson(0, 0) == (0.0, 1.0)
    scipy_stats = pytest.importorskip("scipy.stats")
    rng = np.random.default_rng(4)
    x, y = rng.normal(size=200), rng.normal(size=200)
    y = x + 0.5 * y
    y[:10] = y[10]  # ties
    assert spearman(x, y) == pytest.approx(scipy_stats.spearmanr(x, y).statistic, abs=1e-12)
    assert math.isnan(spearman(np.ones(5), x[:5]))


# --------------------------------------------------------------- the study: section


@pytest.mark.parametrize(
    ("section", "field", "words"),
    [
        ("fixels: {nobody: {point: 1 mm}}", "study.fixels.nobody", "no fixel named"),
        ("fixels: {west: {force: 5 %}}", "study.fixels.west.force", "is a locator"),
        ("scatter: {tip_radius: 30 %}", "study.scatter.tip_radius", "zero or negative"),
        ("scatter: {modulus: {uniform: 100 %}}", "study.scatter.modulus.uniform", "negative"),
        ("scatter: {point: -1 mm}", "study.scatter.point", ">= 0"),
        ("scatter: {pont: 1 mm}", "study.scatter.pont", "unknown key"),
        ("scatter: {point: {gauss: 1 mm}}", "study.scatter.point.gauss", "unknown key"),
        ("samples: 0\nscatter: {point: 1 mm}", "study.samples", "integer"),
        ("samples: 2.5\nscatter: {point: 1 mm}", "study.samples", "integer"),
        ("loads: {milling: 10 %}", "study.loads.milling", "no load case"),
        ("max_failure_probability: 2\npreload: 5 %", "study.max_failure_probability", "below 1"),
        ("samples: 10", "study", "scatters nothing"),
        ("scatter: {point: 0}", "study", "scatters nothing"),
    ],
)
def test_bad_study_sections_are_located(tmp_path, section, field, words):
    p = tmp_path / "bad.yaml"
    p.write_text(plate_study(section), encoding="utf-8")
    with pytest.raises(FixtureFileError) as err:
        load_fixture(p)
    assert err.value.field == field
    assert words in str(err.value)
    assert err.value.location is not None and err.value.location.line is not None
    assert err.value.location.line > PLATE.count("\n")  # in the study section


def test_preload_scatter_needs_a_preload():
    text = (ROOT / "fixtures" / "plate_321_clamps.yaml").read_text()
    base = ROOT / "fixtures"
    with pytest.raises(FixtureFileError, match="no total preload"):
        parse_fixture(text + "study:\n  preload: 5 %\n", base_dir=base)
    doc = parse_fixture(text + "study:\n  scatter: {force: 10 %}\n", base_dir=base)
    # force scatter reaches the clamps only
    names = [v.name for v in doc.study.variables]
    clamps = [fx.name for fx in doc.fixture.fixels if fx.is_clamp]
    assert names == [f"{c}.force" for c in clamps]


def test_study_section_defaults_and_overrides():
    doc = doc_of(
        plate_study(
            "scatter: {point: 0.1 mm, tip_radius: {uniform: 2 %}}\n"
            "fixels: {east: {point: 0, modulus: 1 %}}"
        )
    )
    spec = doc.study
    assert (spec.samples, spec.seed, spec.max_failure_probability) == (1000, 0, None)
    by = {v.name: v for v in spec.variables}
    assert "east.point.u" not in by and "east.modulus" in by
    assert by["west.point.u"].spread == Spread("normal", 1e-4)
    assert by["north.tip_radius"].spread == Spread("uniform", 0.02)
    assert "west.point.v" not in by  # planar: one tangent direction


def test_schema_accepts_the_study_section():
    jsonschema = pytest.importorskip("jsonschema")
    import yaml

    from fixstiff.io.schema import fixture_schema

    data = yaml.safe_load(
        plate_study("samples: 10\nscatter: {point: 0.1 mm}\nloads: {drilling: {uniform: 5 %}}")
    )
    jsonschema.validate(data, fixture_schema())


# ---------------------------------------------------------------------- the CLI


def write(tmp_path, text, name="study.yaml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_cli_report_json_csv_and_plot(tmp_path):
    p = write(tmp_path, plate_study("samples: 12\nseed: 1\nscatter: {point: 0.2 mm}\nloads: 20 %"))
    out, png = tmp_path / "s.csv", tmp_path / "s.png"
    r = runner.invoke(app, ["study", str(p), "-o", str(out), "--plot", str(png)])
    assert r.exit_code == 0, r.output
    assert "failure probability" in r.output and "P(fail)" in r.output
    assert "drivers" in r.output and "deflection.drilling" in r.output
    # one row per quantity and spread, naming the fixels it applies to
    assert "| point (tangent plane) | west, east, south, north | normal (sigma 200 µm)" in r.output
    assert "| load                  | drilling                 | normal (sigma 20 %)" in r.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.DictReader(out.open()))
    assert [int(r["sample"]) for r in rows] == list(range(12))
    assert float(rows[3]["load.drilling"]) == sample_values(load_fixture(p).study, 3)[-1]
    j = runner.invoke(app, ["study", str(p), "--json", "-n", "5", "--seed", "9"])
    assert j.exit_code == 0, j.output
    obj = json.loads(j.output)
    assert (obj["samples"], obj["seed"], obj["interrupted"]) == (5, 9, False)
    assert {m["name"] for m in obj["measures"]} >= {"min_scaled_eigenvalue", "deflection.drilling"}
    assert obj["failures"][-1]["rule"] == "passed" and obj["verdict"]["passed"] is None


def test_cli_exit_code_follows_max_failure_probability(tmp_path):
    # every sample fails 0.45 um under 50-90 % more torque; none fails under 10 % less
    hot = write(
        tmp_path,
        plate_study("samples: 4\nloads: {uniform: 5 %}\nmax_failure_probability: 1 %").replace(
            "2 N*m", "3 N*m"
        ),
    )
    r = runner.invoke(app, ["study", str(hot), "-q"])
    assert r.exit_code == 1 and r.output.startswith("FAIL: P(fail) = 100.000%")
    cold = write(
        tmp_path,
        plate_study("samples: 4\nloads: {uniform: 5 %}").replace("2 N*m", "1 N*m"),
        "cold.yaml",
    )
    assert runner.invoke(app, ["study", str(cold), "-q"]).exit_code == 0
    # n = 4 with no failure: the Wilson upper bound is 49 %, above a 10 % limit
    r = runner.invoke(app, ["study", str(cold), "-q", "--max-failure-probability", "10 %"])
    assert r.exit_code == 1
    r = runner.invoke(app, ["study", str(cold), "-q", "--max-failure-probability", "60 %"])
    assert r.exit_code == 0


def test_cli_bad_input_exits_2(tmp_path):
    plain = write(tmp_path, PLATE, "plain.yaml")
    r = runner.invoke(app, ["study", str(plain)])
    assert r.exit_code == 2 and "has no study: section" in r.output
    p = write(tmp_path, plate_study("scatter: {point: 0.1 mm}"))
    for args, words in [
        (["-o", str(tmp_path / "s.txt")], "unknown sample file type"),
        (["--plot", str(tmp_path / "s.gif")], "plot format"),
        (["-o", str(p)], "is an input"),
        (["--max-failure-probability", "150 %"], "probability"),
    ]:
        r = runner.invoke(app, ["study", str(p), "-n", "2", *args])
        assert r.exit_code == 2, (args, r.output)
        assert words in r.output, (args, r.output)
        assert "Traceback" not in r.output


def test_interrupt_keeps_the_samples_done_in_a_valid_file(tmp_path, monkeypatch):
    monkeypatch.setattr(study_run, "CHUNK", 2)
    doc = doc_of(plate_study("samples: 10\nscatter: {point: 0.2 mm}"))
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    out = tmp_path / "s.csv"

    def progress(done, total):
        if done >= 4:
            raise KeyboardInterrupt

    with sample_writer(out, doc.study.variables, job.measures) as sink:
        res = study_run.execute(job, progress=progress, sink=sink)
    assert res.interrupted and res.n == 4
    rows = list(csv.DictReader(out.open()))
    assert [int(r["sample"]) for r in rows] == [0, 1, 2, 3]
    assert all(r["class"] for r in rows)


def test_a_failed_run_leaves_no_sample_file(tmp_path):
    doc = doc_of(plate_study("samples: 4\nscatter: {point: 0.2 mm}"))
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    out = tmp_path / "s.csv"
    with pytest.raises(RuntimeError), sample_writer(out, doc.study.variables, job.measures) as sink:
        study_run.execute(job, sink=sink)
        raise RuntimeError("disk full")
    assert not out.exists() and not list(tmp_path.iterdir())


def test_workers_without_dask_is_a_clear_error(tmp_path, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_dask(name, *a, **k):
        if name.startswith("dask") or name.startswith("distributed"):
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_dask)
    p = write(tmp_path, plate_study("samples: 2\nscatter: {point: 0.1 mm}"))
    r = runner.invoke(app, ["study", str(p), "--workers", "2"])
    assert r.exit_code == 2 and "fixstiff[dask]" in r.output


def test_shipped_study_example_runs():
    p = ROOT / "fixtures" / "housing_7fixel.yaml"
    doc = load_fixture(p)
    assert doc.study is not None and doc.study.samples >= 100
    res = study(doc.fixture, replace(doc.study, samples=3), doc.requirements)
    assert res.n == 3 and not res.errors


def test_sigterm_ends_the_study_with_the_samples_done(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    p = write(tmp_path, plate_study("samples: 100000\nscatter: {point: 0.2 mm}"))
    out = tmp_path / "s.csv"
    cmd = [sys.executable, "-c", "from fixstiff.cli import main; main()"]
    proc = subprocess.Popen(
        [*cmd, "study", str(p), "-o", str(out), "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while True:  # until the temporary sample file holds two chunks
        tmp = [x for x in tmp_path.iterdir() if x.name.startswith(".s.csv.")]
        if tmp and tmp[0].read_text().count("\n") > 2 * study_run.CHUNK:
            break
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, stderr
    report = json.loads(stdout)
    assert report["interrupted"] and 0 < report["samples"] < 100000
    rows = list(csv.DictReader(out.open()))
    assert [int(r["sample"]) for r in rows] == list(range(report["samples"]))
    assert sorted(x.name for x in tmp_path.iterdir()) == ["s.csv", "study.yaml"]


def test_tip_size_scatter_scales_every_kind_of_tip():
    from fixstiff.model import Tip
    from fixstiff.study.sampling import _tip

    assert _tip(Tip.sphere(0.01), 1.1).radii == pytest.approx((0.011, 0.011), rel=1e-15)
    assert _tip(Tip.pad(0.008), 0.9).pad_radius == pytest.approx(0.0072, rel=1e-15)
    rect = Tip(pad_size=(0.02, 0.012), pad_axis=np.array([1.0, 0, 0]))
    assert _tip(rect, 1.1).pad_size == pytest.approx((0.022, 0.0132), rel=1e-15)
    line = Tip.cylinder(0.004, 0.02, [1.0, 0, 0])
    scaled = _tip(line, 1.1)
    assert scaled.cylinder_radius == pytest.approx(0.0044, rel=1e-15)
    assert scaled.cylinder_length == 0.02
