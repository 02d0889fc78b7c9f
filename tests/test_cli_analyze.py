"""`fixstiff analyze` end to end: report, --json contract, exit codes, located errors."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fixstiff.cli import app

EXAMPLES = Path(__file__).resolve().parents[1] / "fixstiff" / "examples"
runner = CliRunner()


def invoke(*args, env=None):
    return runner.invoke(app, list(args), env=env)


def test_report_has_units_and_verdict():
    r = invoke("analyze", str(EXAMPLES / "block_321_clamp.yaml"))
    assert r.exit_code == 0, r.output
    out = r.stdout
    for needle in (
        "first-order-stable",
        "Contacts",
        " N ",
        "µm",
        "MN/m",
        "MPa",
        "Stiffness matrix",
        "N·m/rad",
        "Scaled eigenvalues",
        "k_c =",
        "l_c =",
        "face-milling",
        "drilling (worst)",
        "Softest motion",
    ):
        assert needle in out, needle
    assert "\x1b[" not in out  # not a terminal: plain text
    assert "+--" in out  # ASCII tables


def test_quiet_and_verbose():
    q = invoke("analyze", str(EXAMPLES / "example8_square_plate.yaml"), "-q")
    assert q.exit_code == 0 and q.stdout.count("\n") == 1
    assert "first-order-stable" in q.stdout and "422 nm" in q.stdout
    v = invoke("analyze", "--example", "example5_curved_triangle", "-v")
    assert v.exit_code == 0
    assert "Condition (15)" in v.stdout and "chi" in v.stdout and "K2 (curvature)" in v.stdout


def test_json_contract():
    r = invoke("analyze", str(EXAMPLES / "housing_7fixel.yaml"), "--json")
    assert r.exit_code == 0
    d = json.loads(r.stdout)  # one JSON object and nothing else
    assert d["dof"] == ["x", "y", "z", "rx", "ry", "rz"]
    for key in ("K", "K1", "K2"):
        assert len(d[key]) == 6 and len(d[key][0]) == 6
    c = d["contacts"][0]
    for key in (
        "name",
        "point",
        "normal",
        "part_radii",
        "force",
        "overlap",
        "stiffness",
        "semi_axes",
        "max_pressure",
    ):
        assert key in c
    assert set(d["scaled"]) >= {"k_c", "l_c", "eigenvalues"}
    assert d["stability"]["class"] == "first-order-stable"
    assert [ld["name"] for ld in d["loads"]] == ["finishing", "probe"]
    assert set(d["loads"][0]) >= {"name", "twist", "max_point_deflection"}
    assert isinstance(d["warnings"], list)


def test_json_planar_and_flat_radii_are_null():
    d = json.loads(invoke("analyze", "--example", "example8_square_plate", "--json").stdout)
    assert d["dof"] == ["x", "y", "theta"]
    assert d["contacts"][0]["part_radii"] == [None, None]  # flat: infinite radius


def test_overrides_model_and_preload_with_units():
    d = json.loads(
        invoke(
            "analyze",
            "--example",
            "example9_four_fingers",
            "--model",
            "linear",
            "--preload",
            "2 kN",
            "--json",
        ).stdout
    )
    assert d["model"] == "linear" and d["stability"]["class"] == "unstable"
    assert d["preload"]["total"] == pytest.approx(2000.0)


def test_no_color_env_and_examples_listing():
    r = invoke("analyze", "--example", "example4_triangle", env={"NO_COLOR": "1"})
    assert r.exit_code == 0 and "\x1b[" not in r.stdout
    listing = invoke("examples")
    assert listing.exit_code == 0 and "example9_four_fingers" in listing.stdout


def test_materials_and_schema_commands():
    m = invoke("materials")
    assert m.exit_code == 0 and "aluminium-6061" in m.stdout and "GPa" in m.stdout
    s = json.loads(invoke("schema").stdout)
    assert s["type"] == "object" and "fixels" in s["properties"]


@pytest.mark.parametrize(
    "text, needle",
    [
        ("part: [1, 2\n", "t.yaml:"),  # malformed YAML
        ("planar: true\nfixelz: []\n", "did you mean"),  # unknown key
        (
            "planar: true\npreload: -5\npart: {material: steel-1045}\nfixels:\n"
            "  - {point: [0, 0], normal: [1, 0], part_radius: .inf, tip: {radius: 5 mm},"
            " material: rigid}\n"
            "  - {point: [1, 0], normal: [-1, 0], part_radius: .inf, tip: {radius: 5 mm},"
            " material: rigid}\n",
            "t.yaml:2:10: preload",
        ),
    ],
)
def test_bad_input_exit_2_located(tmp_path, text, needle):
    f = tmp_path / "t.yaml"
    f.write_text(text)
    r = invoke("analyze", str(f))
    assert r.exit_code == 2
    assert needle in r.stderr and "Traceback" not in r.stderr


def test_physically_meaningless_is_named(tmp_path):
    # two fixels on the same side: no equilibrium with positive forces
    f = tmp_path / "t.yaml"
    f.write_text("""planar: true
preload: 10
part: {material: steel-1045}
fixels:
  - {point: [0, 0], normal: [1, 0], part_radius: .inf, tip: {radius: 5 mm}, material: rigid}
  - {point: [0, 0.01], normal: [1, 0], part_radius: .inf, tip: {radius: 5 mm}, material: rigid}
""")
    r = invoke("analyze", str(f))
    assert r.exit_code == 2 and "no equilibrium" in r.stderr
    assert r.stderr.startswith(f"fixstiff: error: {f}")


def test_concave_finger_tighter_than_part_is_named(tmp_path):
    f = tmp_path / "t.yaml"
    f.write_text("""planar: true
preload: 10
part: {material: steel-1045}
fixels:
  - {point: [-0.01, 0], normal: [1, 0], part_radius: 20 mm, tip: {radius: -10 mm}, material: rigid}
  - {point: [0.01, 0], normal: [-1, 0], part_radius: 20 mm, tip: {radius: 5 mm}, material: rigid}
""")
    r = invoke("analyze", str(f))
    assert r.exit_code == 2
    assert "concave surface is tighter" in r.stderr and "t.yaml:5:" in r.stderr


def test_usage_errors_exit_2(tmp_path):
    assert invoke("analyze").exit_code == 2  # no file
    assert invoke("analyze", str(tmp_path / "missing.yaml")).exit_code == 2
    r = invoke("analyze", "--example", "exampel4_triangle")
    assert r.exit_code == 2 and "did you mean" in r.stderr


def test_console_script_runs():
    r = subprocess.run(
        [sys.executable, "-m", "fixstiff", "analyze", "--example", "example7_two_fingers", "-q"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0 and "unstable" in r.stdout


@pytest.mark.parametrize(
    "name, suffix",
    [("example4_triangle", ".png"), ("block_321_clamp", ".svg"), ("example7_two_fingers", ".png")],
)
def test_fixture_plot(tmp_path, name, suffix):
    out = tmp_path / f"fixture{suffix}"
    r = invoke("analyze", "--example", name, "--plot", str(out), "-q")
    assert r.exit_code == 0 and out.stat().st_size > 1000


def test_fixture_figure_content():
    from fixstiff.analysis import analyze as run
    from fixstiff.io.fixture_file import load_fixture
    from fixstiff.render.fixture_plot import fixture_figure

    an = run(load_fixture(EXAMPLES / "example4_triangle.yaml").fixture)
    fig = fixture_figure(an)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x [mm]" and ax.get_ylabel() == "y [mm]"
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[0] == "locators" and "magnified x" in labels[1]
    assert "under load 'torque'" in fig.axes[1].get_ylabel()
    assert {t.get_text().split()[0] for t in ax.texts} == {"A", "B", "C"}
    unstable = run(load_fixture(EXAMPLES / "example7_two_fingers.yaml").fixture)
    colour_bar = fixture_figure(unstable).axes[1].get_ylabel()
    assert "softest mode (translation along y)" in colour_bar


def test_fixture_plot_bad_suffix(tmp_path):
    r = invoke("analyze", "--example", "example4_triangle", "--plot", str(tmp_path / "x.bmp"))
    assert r.exit_code == 2 and "unsupported format" in r.stderr
