"""`fixstiff check`: every rule passing and failing, exit codes, reports (text,
JSON, JUnit, GitHub annotations), several files, globs and flags over the file's rules."""

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from fixstiff.analysis import analyze, hertz_size_ratio
from fixstiff.check import check_file, check_paths, expand_paths, parse_flag_rules
from fixstiff.cli import app
from fixstiff.errors import FixtureFileError
from fixstiff.io.fixture_file import parse_fixture
from fixstiff.render.check_formats import annotation, format_github, format_junit, format_text

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()

# Paper Example 8: square plate, four fingers; first-order stable, scaled K~ = diag(2, 2, ~4),
# max deflection ~0.42 um under the drilling torque, p0 / p_yield ~2.5, a / r ~0.03.
PLATE = """\
name: plate
planar: true
model: hertz
preload: 400 N
part:
  material: steel-1045
  points: [[50 mm, 50 mm], [-50 mm, 50 mm], [-50 mm, -50 mm], [50 mm, -50 mm]]
fixels:
  - {name: west, point: [-50 mm, -50 mm], normal: [1, 0], part_radius: .inf, tip: {radius: 5 mm}, material: steel-4140}
  - {name: east, point: [50 mm, 50 mm], normal: [-1, 0], part_radius: .inf, tip: {radius: 5 mm}, material: steel-4140}
  - {name: south, point: [-50 mm, -50 mm], normal: [0, 1], part_radius: .inf, tip: {radius: 5 mm}, material: steel-4140}
  - {name: north, point: [50 mm, 50 mm], normal: [0, -1], part_radius: .inf, tip: {radius: 5 mm}, material: steel-4140}
loads:
  - {name: drilling, wrench: [0, 0, 2 N*m]}
  - {name: push, wrench: [1 N, 0, 0]}
"""  # noqa: E501

# Paper Example 7: two antipodal fingers, unstable; no load cases.
TWO = """\
name: two fingers
planar: true
preload: 50 N
l_c: 30 mm
part:
  material: steel-4140
  shape: {type: ellipse, semi_axes: [30 mm, 40 mm]}
fixels:
  - {name: left, point: [-30 mm, 0], tip: {radius: 10 mm}, material: steel-4140}
  - {name: right, point: [30 mm, 0], tip: {radius: 10 mm}, material: steel-4140}
"""

# Paper Example 9: stable under Hertz below a critical preload of ~2.67 kN; under linear
# springs (same stiffness) below ~1.62 kN.
LENS = """\
name: lens
planar: true
model: hertz
preload: {preload}
l_c: 40 mm
part:
  material: steel-4140
  points: [[-30 mm, 0], [30 mm, 0], [0, 46 mm], [0, -46 mm]]
fixels:
  - {{name: F1, point: [-29.996393 mm, 0.600571 mm], normal: [0.99992786, -0.012011419], part_radius: 50 mm, tip: {{radius: 10 mm}}, material: steel-4140, stiffness: 4.668779e7}}
  - {{name: F2, point: [-29.996393 mm, -0.600571 mm], normal: [0.99992786, 0.012011419], part_radius: 50 mm, tip: {{radius: 10 mm}}, material: steel-4140, stiffness: 4.668779e7}}
  - {{name: F3, point: [29.996393 mm, 0.600571 mm], normal: [-0.99992786, -0.012011419], part_radius: 50 mm, tip: {{radius: 10 mm}}, material: steel-4140, stiffness: 4.668779e7}}
  - {{name: F4, point: [29.996393 mm, -0.600571 mm], normal: [-0.99992786, 0.012011419], part_radius: 50 mm, tip: {{radius: 10 mm}}, material: steel-4140, stiffness: 4.668779e7}}
"""  # noqa: E501

# Paper Example 5 (t = 0.99): the contact ellipse is as long as the part (Hertz invalid);
# rigid fingers on a material without a yield strength (pressure ratio unknown).
CURVED = """\
name: curved triangle
planar: true
preload: 27816 N
l_c: 10 mm
k_c: 9.16844e8 N/m
part:
  material: {name: aluminium (paper), E: 73 GPa, nu: 0.33}
  shape:
    type: arc_polygon
    vertices: [[0, 10 mm], [-8.660254 mm, -5 mm], [8.660254 mm, -5 mm]]
    edge_radii: [-30 mm, -30 mm, -30 mm]
fixels:
  - {name: A, point: [-3.2240458 mm, 1.8614066 mm], tip: {radius: 29.7 mm}, material: rigid}
  - {name: B, point: [0, -3.7228132 mm], tip: {radius: 29.7 mm}, material: rigid}
  - {name: C, point: [3.2240458 mm, 1.8614066 mm], tip: {radius: 29.7 mm}, material: rigid}
"""


def write(tmp_path: Path, name: str, body: str, requirements: str | None = None) -> Path:
    """A fixture file in tmp_path with an optional requirements section (YAML lines)."""
    text = body
    if requirements is not None:
        text += "requirements:\n" + "".join(f"  {ln}\n" for ln in requirements.splitlines())
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def key_line(path: Path, key: str) -> int:
    """1-based line of the first line that starts (after indentation) with ``key:``."""
    for i, ln in enumerate(path.read_text().splitlines(), start=1):
        if ln.strip().startswith(f"{key}:"):
            return i
    raise AssertionError(key)


def invoke(*args):
    return runner.invoke(app, ["check", *map(str, args)])


def verdicts(path: Path, flags=None) -> dict[str, bool]:
    rep = check_file(str(path), flags)
    assert rep.error is None, rep.error
    return {r.rule: r.passed for r in rep.results}


# ------------------------------------------------------------------------ each rule


@pytest.mark.parametrize(
    "body, rule, value, passed",
    [
        (PLATE, "stability", "stable", True),
        (PLATE, "stability", "first-order-stable", True),
        (PLATE, "stability", "second-order-stable", False),
        (TWO, "stability", "stable", False),
        (TWO, "stability", "unstable", True),
        (PLATE, "min_scaled_eigenvalue", "1.0", True),
        (PLATE, "min_scaled_eigenvalue", "3.0", False),
        (TWO, "min_scaled_eigenvalue", "0", False),
        (PLATE, "max_deflection", "1 um", True),
        (PLATE, "max_deflection", "100 nm", False),
        (PLATE, "max_pressure_ratio", "3", True),
        (PLATE, "max_pressure_ratio", "true", False),
        (PLATE, "hertz_valid", "true", True),
        (CURVED, "hertz_valid", "true", False),
        (CURVED, "hertz_valid", "false", True),
        (LENS.format(preload="2 kN"), "stable_over_preload", "[100 N, 2 kN]", True),
        (LENS.format(preload="2 kN"), "stable_over_preload", "[1 kN, 5 kN]", False),
        (LENS.format(preload="1 kN"), "model_independent", "[hertz, linear]", True),
        (LENS.format(preload="2 kN"), "model_independent", "[hertz, linear]", False),
    ],
)
def test_rule_passes_and_fails(tmp_path, body, rule, value, passed):
    p = write(tmp_path, "f.fixture.yaml", body, f"{rule}: {value}")
    assert verdicts(p) == {rule: passed}
    r = invoke(p)
    assert r.exit_code == (0 if passed else 1), r.output


def test_measured_values_and_messages(tmp_path):
    p = write(
        tmp_path,
        "plate.yaml",
        PLATE,
        "stability: stable\nmin_scaled_eigenvalue: 3\nmax_deflection: 100 nm\n"
        "max_pressure_ratio: 1.0\nhertz_valid: true",
    )
    rep = check_file(str(p))
    by = {r.rule: r for r in rep.results}
    an = analyze(parse_fixture(PLATE).fixture)
    assert by["min_scaled_eigenvalue"].measured == pytest.approx(an.stability.eigenvalues[0])
    assert by["max_deflection"].measured == pytest.approx(an.worst_load.max_point_deflection)
    assert by["max_deflection"].unit == "m" and "drilling" in by["max_deflection"].message
    assert by["max_pressure_ratio"].measured == pytest.approx(
        max(c.pressure_ratio for c in an.contacts)
    )
    assert by["hertz_valid"].measured == pytest.approx(
        max(hertz_size_ratio(c, an.scaling.l_c) for c in an.contacts)
    )
    assert [r.rule for r in rep.results] == [
        "stability",
        "min_scaled_eigenvalue",
        "max_deflection",
        "max_pressure_ratio",
        "hertz_valid",
    ]


def test_per_load_deflection(tmp_path):
    p = write(tmp_path, "plate.yaml", PLATE, "max_deflection:\n  drilling: 1 um\n  push: 1 nm")
    rep = check_file(str(p))
    assert {r.rule: r.passed for r in rep.results} == {
        "max_deflection.drilling": True,
        "max_deflection.push": False,
    }
    fails = {r.rule: r.line for r in rep.failures}
    assert fails == {"max_deflection.push": key_line(p, "push")}


def test_deflection_without_loads_or_unstable_fails_clearly(tmp_path):
    p = write(tmp_path, "two.yaml", TWO, "max_deflection: 1 mm")
    (r,) = check_file(str(p)).results
    assert not r.passed and r.measured is None and "no load cases" in r.message
    q = write(
        tmp_path,
        "two_loads.yaml",
        TWO + "loads:\n  - {name: push, wrench: [1 N, 0, 0]}\n",
        "max_deflection: 1 mm",
    )
    (r,) = check_file(str(q)).results
    assert not r.passed and "unstable" in r.message


def test_pressure_ratio_unknown_yield_fails_clearly(tmp_path):
    p = write(tmp_path, "c.yaml", CURVED, "max_pressure_ratio: 1.0")
    (r,) = check_file(str(p)).results
    assert not r.passed and r.measured is None
    assert "cannot be checked" in r.message and "yield strength" in r.message


def test_hertz_valid_shares_the_analysis_criterion():
    an = analyze(parse_fixture(CURVED).fixture)
    bad = [c.name for c in an.contacts if hertz_size_ratio(c, an.scaling.l_c) > 0.1]
    warned = [w.split(":")[0] for w in an.warnings if "Hertz assumptions" in w]
    assert bad == warned == ["A", "B", "C"]


def test_critical_preload_message(tmp_path):
    p = write(
        tmp_path, "lens.yaml", LENS.format(preload="2 kN"), "stable_over_preload: [1 kN, 5 kN]"
    )
    (r,) = check_file(str(p)).results
    assert not r.passed and len(r.measured) == 1
    assert r.measured[0] == pytest.approx(2670, rel=0.01)
    assert "2.67 kN" in r.message and "unstable" in r.message


def test_preload_sweep_that_cannot_run_is_bad_input(tmp_path):
    """A rule that cannot be evaluated is bad input (exit 2), not a failed requirement."""
    heavy = PLATE.replace("  points:", "  mass: 10 kg\n  points:").replace(
        "preload: 400 N", "preload: 400 N\ngravity: [0, -9.81]"
    )
    p = write(tmp_path, "heavy.yaml", heavy, "stable_over_preload: [1 N, 1 kN]")
    rep = check_file(str(p))
    assert rep.status == "error"
    assert "stable_over_preload: cannot sweep" in rep.error and "pull" in rep.error


def test_model_without_stiffness_is_bad_input(tmp_path):
    """As a flag, like in the file (where the parser refuses it): exit 2, named."""
    p = write(tmp_path, "plate.yaml", PLATE)
    rep = check_file(str(p), {"model_independent": ["hertz", "linear"]})
    assert rep.status == "error"
    assert "model_independent: model linear cannot be analysed" in rep.error
    assert "stiffness" in rep.error
    r = invoke(p, "--model-independent", "hertz,linear")
    assert r.exit_code == 2 and "stiffness" in r.stderr


def test_model_independent_flag(tmp_path):
    p = write(tmp_path, "lens.yaml", LENS.format(preload="2 kN"))
    r = invoke(p, "--model-independent", "hertz, linear", "--format", "json")
    (res,) = json.loads(r.stdout)["files"][0]["results"]
    assert res["rule"] == "model_independent" and not res["passed"]
    assert res["source"] == "flag" and r.exit_code == 1


def test_model_verdicts_differ(tmp_path):
    p = write(
        tmp_path, "lens.yaml", LENS.format(preload="2 kN"), "model_independent: [hertz, linear]"
    )
    (r,) = check_file(str(p)).results
    assert r.measured == {"hertz": "first-order-stable", "linear": "unstable"}
    assert "differ" in r.message


# ------------------------------------------------------------------------ exit codes


def test_exit_0_all_pass(tmp_path):
    p = write(tmp_path, "plate.yaml", PLATE, "stability: stable\nmax_deflection: 1 um")
    r = invoke(p)
    assert r.exit_code == 0, r.output
    assert "all requirements met" in r.stdout and "\x1b[" not in r.stdout
    for needle in ("stability", "first-order-stable", "max_deflection", "<= 1.00 µm", "pass"):
        assert needle in r.stdout


def test_exit_1_and_the_failure_named(tmp_path):
    p = write(tmp_path, "plate.yaml", PLATE, "stability: stable\nmax_deflection: 100 nm")
    r = invoke(p)
    assert r.exit_code == 1
    line = key_line(p, "max_deflection")
    assert f"FAIL {p}:{line}: max_deflection:" in r.stdout


@pytest.mark.parametrize(
    "text",
    [
        "part: [unclosed\n",  # malformed YAML
        PLATE + "requirements:\n  max_deflectoin: 1 mm\n",  # unknown rule
        PLATE + "requirements:\n  max_deflection: {milling: 1 mm}\n",  # unknown load
    ],
)
def test_exit_2_bad_file_others_still_checked(tmp_path, text):
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    good = write(tmp_path, "good.yaml", PLATE, "stability: stable")
    failing = write(tmp_path, "failing.yaml", TWO, "stability: stable")
    r = invoke(bad, good, failing)
    assert r.exit_code == 2
    # the message once (stderr); the table on stdout marks the file ERROR
    assert (r.stdout + r.stderr).count(f"{bad}:") == 1 and r.stderr.startswith("fixstiff: error: ")
    assert "| ERROR" in r.stdout and f"ERROR {bad}:" not in r.stdout
    assert f"FAIL {failing}:" in r.stdout
    assert str(good) in r.stdout and "1 file with bad input" in r.stdout


def test_exit_2_missing_file_and_bad_flags(tmp_path):
    assert invoke(tmp_path / "nope.yaml").exit_code == 2
    p = write(tmp_path, "plate.yaml", PLATE)
    for flags in (
        ["--max-deflection", "3 kg"],
        ["--stability", "wobbly"],
        ["--stable-over-preload", "10 N"],
        ["--format", "xml"],
        ["--model-independent", "hertz,springs"],
        ["--max-deflection", "1 mm", "--max-deflection", "push=1 mm"],
    ):
        r = invoke(p, *flags)
        assert r.exit_code == 2, (flags, r.output)
    r = invoke(p, "--max-deflection", "3 kg")
    assert "--max-deflection" in r.output and "<command line>" in r.output


def test_flag_naming_a_missing_load_is_bad_input_for_that_file(tmp_path):
    plate = write(tmp_path, "plate.yaml", PLATE)
    lens = write(tmp_path, "lens.yaml", LENS.format(preload="1 kN"))
    rep = check_paths([str(plate), str(lens)], {"max_deflection": {"push": "1 mm"}})
    assert [f.status for f in rep.files] == ["pass", "error"]
    assert "push" in rep.files[1].error and rep.exit_code == 2


# ----------------------------------------------------------- several files, globs, flags


def test_several_files_one_failing(tmp_path):
    a = write(tmp_path, "a.fixture.yaml", PLATE, "stability: stable")
    b = write(tmp_path, "b.fixture.yaml", TWO, "stability: stable")
    c = write(tmp_path, "c.fixture.yaml", LENS.format(preload="1 kN"), "stability: stable")
    rep = check_paths([str(a), str(b), str(c)])
    assert [f.status for f in rep.files] == ["pass", "fail", "pass"]
    assert rep.exit_code == 1
    r = invoke(a, b, c)
    assert r.exit_code == 1
    assert "3 files, 3 requirements: 2 passed, 1 failed" in r.stdout


def test_globs_are_expanded(tmp_path):
    write(tmp_path, "a.fixture.yaml", PLATE, "stability: stable")
    (tmp_path / "sub").mkdir()
    write(tmp_path / "sub", "b.fixture.yaml", TWO, "stability: unstable")
    names = expand_paths([str(tmp_path / "**" / "*.fixture.yaml")])
    assert [Path(n).name for n in names] == ["a.fixture.yaml", "b.fixture.yaml"]
    assert expand_paths([str(tmp_path / "*.nothing")]) == [str(tmp_path / "*.nothing")]
    r = invoke(str(tmp_path / "**" / "*.fixture.yaml"), str(tmp_path / "a.fixture.yaml"))
    assert r.exit_code == 0 and "2 files" in r.stdout  # no duplicates
    assert invoke(str(tmp_path / "*.nothing")).exit_code == 2


def test_flags_override_and_add_to_the_file(tmp_path):
    p = write(tmp_path, "plate.yaml", PLATE, "stability: stable\nmax_deflection: 100 nm")
    assert invoke(p).exit_code == 1
    r = invoke(p, "--max-deflection", "1 um")
    assert r.exit_code == 0, r.output
    rep = check_file(str(p), {"max_deflection": "1 um", "min_scaled_eigenvalue": "3"})
    by = {r.rule: r for r in rep.results}
    assert by["max_deflection"].passed and by["max_deflection"].from_flag
    assert not by["stability"].from_flag and by["stability"].line == key_line(p, "stability")
    assert not by["min_scaled_eigenvalue"].passed and by["min_scaled_eigenvalue"].line == 1
    r = invoke(
        p,
        "--max-deflection",
        "drilling=1 um",
        "--max-deflection",
        "push=1 nm",
        "--format",
        "github",
    )
    assert r.exit_code == 1
    assert f"::error file={p},line=1,title=fixstiff check%3A max_deflection.push::" in r.stdout


@pytest.mark.parametrize(
    "flags, rules",
    [
        (["--stability", "stable"], {"stability": True}),
        (["--min-scaled-eigenvalue", "3"], {"min_scaled_eigenvalue": False}),
        (["--max-pressure-ratio", "true"], {"max_pressure_ratio": False}),
        (["--max-pressure-ratio", "3"], {"max_pressure_ratio": True}),
        (["--hertz-valid"], {"hertz_valid": True}),
        (["--stable-over-preload", "10 N:1 kN"], {"stable_over_preload": True}),
    ],
)
def test_every_rule_as_a_flag(tmp_path, flags, rules):
    p = write(tmp_path, "plate.yaml", PLATE)
    r = invoke(p, *flags, "--format", "json")
    out = json.loads(r.stdout)
    got = {x["rule"]: x["passed"] for x in out["files"][0]["results"]}
    assert got == rules
    assert all(x["source"] == "flag" and x["line"] == 1 for x in out["files"][0]["results"])
    assert r.exit_code == (0 if all(rules.values()) else 1)


def test_parse_flag_rules_names_the_flag():
    assert parse_flag_rules({"stable_over_preload": ["10 N", "2 kN"], "stability": None})[
        "stable_over_preload"
    ].tolist() == [10.0, 2000.0]
    with pytest.raises(FixtureFileError) as exc:
        parse_flag_rules({"max_deflection": {"milling": "1 mm"}}, load_names=["drilling"])
    assert exc.value.field.startswith("--max-deflection")


def test_no_requirements_warns_and_passes_unless_strict(tmp_path):
    p = write(tmp_path, "plate.yaml", PLATE)
    r = invoke(p)
    assert r.exit_code == 0 and "no requirements" in r.stdout
    r = invoke(p, "--format", "github")
    assert f"::warning file={p},line=1," in r.stdout
    r = invoke(p, "--strict", "--format", "github")
    assert r.exit_code == 1
    assert f"::error file={p},line=1,title=fixstiff check%3A no requirements::" in r.stdout


# ---------------------------------------------------------------------------- reports


def test_junit_counts(tmp_path):
    a = write(
        tmp_path, "a.yaml", PLATE, "stability: stable\nmax_deflection: 100 nm\nhertz_valid: true"
    )
    b = write(tmp_path, "b.yaml", TWO, "stability: stable")
    c = write(tmp_path, "c.yaml", PLATE)
    bad = tmp_path / "bad.yaml"
    bad.write_text("fixels: [\n")
    out = tmp_path / "report.xml"
    r = invoke(a, b, c, bad, "--format", "junit", "-o", out)
    assert r.exit_code == 2
    assert "requirements" in r.stdout  # the table still on stdout
    root = ET.parse(out).getroot()
    assert root.tag == "testsuites"
    assert (root.get("tests"), root.get("failures"), root.get("errors"), root.get("skipped")) == (
        "6",
        "2",
        "1",
        "1",
    )
    suites = {s.get("name"): s for s in root.iter("testsuite")}
    assert set(suites) == {str(a), str(b), str(c), str(bad)}
    sa = suites[str(a)]
    assert (sa.get("tests"), sa.get("failures")) == ("3", "1")
    failed = [tc for tc in sa.iter("testcase") if tc.find("failure") is not None]
    assert [tc.get("name") for tc in failed] == ["max_deflection"]
    assert failed[0].get("line") == str(key_line(a, "max_deflection"))
    body = failed[0].find("failure").text
    assert "measured: 422 nm" in body and "limit: <= 100 nm" in body
    assert "422 nm" in failed[0].find("failure").get("message")
    assert suites[str(bad)].find("testcase/error") is not None


def test_junit_all_passing(tmp_path):
    a = write(tmp_path, "a.yaml", PLATE, "stability: stable\nmax_deflection: 1 um")
    root = ET.fromstring(format_junit(check_paths([str(a)])))
    assert (root.get("tests"), root.get("failures"), root.get("errors")) == ("2", "0", "0")


def test_github_annotations_point_at_the_rule_key(tmp_path):
    a = write(
        tmp_path,
        "a.yaml",
        PLATE,
        "stability: stable\nmin_scaled_eigenvalue: 3\n"
        "max_deflection:\n  drilling: 100 nm\n  push: 1 mm",
    )
    b = write(tmp_path, "b.yaml", TWO, "stability: stable")
    bad = tmp_path / "bad.yaml"
    bad.write_text(PLATE + "requirements:\n  stability: wobbly\n")
    r = invoke(a, b, bad, "--format", "github")
    assert r.exit_code == 2
    errors = [ln for ln in r.stdout.splitlines() if ln.startswith("::error")]
    locs = {
        (ln.split("file=")[1].split(",")[0], int(ln.split("line=")[1].split(",")[0]))
        for ln in errors
    }
    assert locs == {
        (str(a), key_line(a, "min_scaled_eigenvalue")),
        (str(a), key_line(a, "drilling")),
        (str(b), key_line(b, "stability")),
        (str(bad), key_line(bad, "stability")),
    }
    titles = [ln.split("title=")[1].split("::")[0] for ln in errors]
    assert "fixstiff check%3A max_deflection.drilling" in titles
    assert "fixstiff check%3A bad input" in titles
    drilling = next(ln for ln in errors if "drilling" in ln.split("::")[1])
    assert "measured 422 nm" in drilling


def test_annotation_escaping():
    line = annotation("error", "a,b:c.yaml", 3, "t: x", "50% over\nlimit")
    assert line == "::error file=a%2Cb%3Ac.yaml,line=3,title=t%3A x::50%25 over%0Alimit"


def test_json_report(tmp_path):
    a = write(
        tmp_path, "a.yaml", PLATE, "max_deflection: 100 nm\nstable_over_preload: [10 N, 1 kN]"
    )
    out = tmp_path / "r.json"
    r = invoke(a, "--format", "json", "--output", out)
    assert r.exit_code == 1
    data = json.loads(out.read_text())
    assert data["exit_code"] == 1 and data["summary"]["failed"] == 1
    (f,) = data["files"]
    assert f["file"] == str(a) and f["status"] == "fail"
    res = {x["rule"]: x for x in f["results"]}
    assert res["max_deflection"]["limit"] == pytest.approx(1e-7)
    assert res["max_deflection"]["measured"] == pytest.approx(4.22e-7, rel=0.01)
    assert res["max_deflection"]["line"] == key_line(a, "max_deflection")
    assert res["stable_over_preload"]["measured"] == []
    assert res["stable_over_preload"]["limit"] == [10.0, 1000.0]


def test_text_report_colour_and_plain(tmp_path):
    a = write(tmp_path, "a.yaml", TWO, "stability: stable")
    rep = check_paths([str(a)])
    plain = format_text(rep)
    assert "\x1b[" not in plain and "+--" in plain and "FAIL" in plain
    assert "\x1b[" in format_text(rep, color=True)
    assert format_github(rep).endswith("1 file, 1 requirements: 0 passed, 1 failed\n")


def test_shipped_example_with_requirements(tmp_path):
    src = ROOT / "fixstiff" / "examples" / "example7_two_fingers.yaml"
    p = tmp_path / "ex7.fixture.yaml"
    shutil.copy(src, p)
    with open(p, "a", encoding="utf-8") as fh:
        fh.write("requirements:\n  stability: unstable\n  hertz_valid: true\n")
    r = invoke(p)
    assert r.exit_code == 0, r.output


def test_pre_commit_hook_definition():
    hooks = yaml.safe_load((ROOT / ".pre-commit-hooks.yaml").read_text())
    (hook,) = [h for h in hooks if h["id"] == "fixstiff-check"]
    assert hook["entry"] == "fixstiff check" and hook["language"] == "python"
    assert hook["pass_filenames"] is True
    import re

    assert re.search(hook["files"], "fixtures/vise.fixture.yaml")
    assert re.search(hook["files"], "a/b.fixture.yml")
    assert not re.search(hook["files"], "config.yaml")
