"""Hostile input: no confident wrong answer, no memory bomb, no half-written file,
names as written, located messages, a quiet closed pipe.

Each class of defect has its cases here.  Bad input must give one located message and
exit 2 (never a traceback); a failed requirement exit 1.  Time and memory bounds are safety
bounds (refused in seconds instead of a minute; inside 1.5 GB of address space instead of
15 GB), not performance targets.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import resource
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from fixstiff.check import LOADS_HELD, evaluate, loads_held
from fixstiff.cli import app, main
from fixstiff.errors import FixstiffError, UnitError
from fixstiff.io.fixture_file import MAX_ALIAS_NODES, load_fixture, parse_fixture
from fixstiff.units import PLAUSIBLE, UNITS, parse_quantity

EXAMPLES = Path(__file__).resolve().parents[1] / "fixstiff" / "examples"
EX8 = (EXAMPLES / "example8_square_plate.yaml").read_text()
BLOCK = (EXAMPLES / "block_321_clamp.yaml").read_text()
HOUSING = (EXAMPLES / "housing_7fixel.yaml").read_text()
MESH_FIXTURE = (EXAMPLES / "housing_mesh.yaml").read_text()
runner = CliRunner()


def invoke(*args: str):
    return runner.invoke(app, [str(a) for a in args])


def write(tmp_path: Path, text: str, name: str = "f.yaml") -> Path:
    f = tmp_path / name
    f.write_bytes(text.encode("utf-8"))
    return f


def bad(result) -> bool:
    """Exit 2 with exactly one message line and no traceback."""
    return (
        result.exit_code == 2
        and "Traceback" not in result.stderr
        and "internal error" not in result.stderr
        and result.stderr.count("\n") == 1
    )


def replace_once(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


# ----------------------------------------------------- 1. finiteness and range at the key


@pytest.mark.parametrize(
    "old, new, where",
    [
        ("wrench: [0, 0, 2 N*m]", "wrench: [-1e308 kN, 0, 2 N*m]", "19:31: loads[0].wrench[0]"),
        ("preload: 400 N", "preload: 400 N\nk_c: 1e308 kN/mm", "10:6: k_c"),
        ("preload: 400 N", "preload: 400 N\nl_c: 1e308 km", "10:6: l_c"),
        (
            "tip: {radius: 5 mm}, material: steel-4140}\n  - {name: east",
            "tip: {radius: 1e308 km}, material: steel-4140}\n  - {name: east",
            "14:92: fixels[0].tip.radius",
        ),
        # a YAML float that overflows is not .inf (a flat tip): refused at its key
        (
            "tip: {radius: 5 mm}, material: steel-4140}\n  - {name: east",
            "tip: {radius: 1.0e+400}, material: steel-4140}\n  - {name: east",
            "14:92: fixels[0].tip.radius",
        ),
        (
            "tip: {radius: 5 mm}, material: steel-4140}\n  - {name: east",
            "tip: {radius: 1e300}, material: steel-4140}\n  - {name: east",
            "14:92: fixels[0].tip.radius",
        ),
        (
            "tip: {radius: 5 mm}, material: steel-4140}\n  - {name: east",
            "tip: {radius: 1e-300}, material: steel-4140}\n  - {name: east",
            "14:92: fixels[0].tip.radius",
        ),
        ("preload: 400 N", "preload: 1e-300 N", "9:10: preload"),
        ("preload: 400 N", "preload: 1e-320 mN", "9:10: preload"),  # subnormal in SI
        ("preload: 400 N", "preload: " + "9" * 5000, "9:10: preload"),
        ("material: steel-1045", "material: {E: 1e300 GPa, nu: 0.3}", "11:17: part.material.E"),
        ("wrench: [0, 0, 2 N*m]", "wrench: [0, 0, 1e20 N*m]", "19:37: loads[0].wrench[2]"),
    ],
)
def test_absurd_numbers_are_refused_at_their_key(tmp_path, old, new, where):
    f = write(tmp_path, replace_once(EX8, old, new))
    r = invoke("analyze", f)
    assert bad(r) and f"{f}:{where}:" in r.stderr
    assert re.search(r"plausible range of|overflows to infinity", r.stderr)


def test_mesh_scale_is_blamed_not_the_mesh(tmp_path):
    (tmp_path / "housing.stl").write_bytes((EXAMPLES / "housing.stl").read_bytes())
    for scale, needle in (
        ("1e307", "part.scale: 1.00e+307 is beyond the plausible range of a scale"),
        ("1e5", "part.scale: the mesh scaled by part.scale = 100000 has a characteristic length"),
    ):
        f = write(tmp_path, replace_once(MESH_FIXTURE, "scale: 0.001", f"scale: {scale}"))
        r = invoke("analyze", f)
        assert bad(r) and f"{f}:14:10: {needle}" in r.stderr


def test_plausible_ranges_are_the_bounds_that_are_enforced():
    for kind, rng in PLAUSIBLE.items():
        assert 0 <= rng.smallest < rng.largest < 1e100 and rng.why
        dim = kind if kind in UNITS else "dimensionless"
        top = rng.largest
        assert parse_quantity(top, dim, field="f", kind=kind) == top
        assert parse_quantity(-top, dim, field="f", kind=kind) == -top
        with pytest.raises(UnitError, match="beyond the plausible range"):
            parse_quantity(top * (1 + 1e-12), dim, field="f", kind=kind)
        if rng.smallest > 0:
            low = rng.smallest
            assert parse_quantity(low, dim, field="f", size=True, kind=kind) == low
            with pytest.raises(UnitError, match="below the plausible range"):
                parse_quantity(low * (1 - 1e-12), dim, field="f", size=True, kind=kind)
    # coordinates are not sizes: a round-off zero from a script is fine
    assert parse_quantity("3.06e-15 mm", "length", field="f") == pytest.approx(3.06e-18)
    assert parse_quantity(".inf", "length", field="f", allow_inf=True, size=True) == math.inf


@pytest.mark.parametrize(
    "args, needle",
    [
        (["sweep", "{f}", "--preload", "1e-300 N:1 N:10"], "below the plausible range"),
        (["sweep", "{f}", "--preload", "1 N:1e300 N:10"], "beyond the plausible range"),
        (["sweep", "{f}", "--nominal", "1e308 MN"], "--nominal"),
        (["analyze", "{f}", "--preload", "1e308 MN"], "--preload"),
        (["check", "{f}", "--max-deflection", "1e308 km"], "--max-deflection"),
    ],
)
def test_command_line_quantities_are_range_checked(tmp_path, args, needle):
    f = write(tmp_path, EX8)
    r = invoke(*(a.format(f=f) for a in args))
    assert bad(r) and needle in r.stderr


# ------------------------------------------------ 2. no requirement passes an invalid result


def _lifting(text: str) -> str:
    """Example 8 with a drilling torque 1000x larger: west and east lift off."""
    return replace_once(text, "wrench: [0, 0, 2 N*m]", "wrench: [0, 0, 2000 N*m]")


def test_a_lifting_load_fails_max_deflection_and_the_file(tmp_path):
    f = write(tmp_path, _lifting(EX8) + "requirements:\n  max_deflection: 1 m\n")
    r = invoke("check", f, "--format", "json")
    assert r.exit_code == 1
    import json

    results = {x["rule"]: x for x in json.loads(r.stdout)["files"][0]["results"]}
    assert not results["max_deflection"]["passed"]
    assert "lifts west, east off" in results["max_deflection"]["message"]
    held = results[f"{LOADS_HELD}.drilling"]
    assert not held["passed"] and held["line"] == 19  # the load's line in the file


def test_a_lifting_load_fails_whatever_the_other_rules_say(tmp_path):
    f = write(tmp_path, _lifting(EX8))
    r = invoke("check", f, "--stability", "stable")
    assert r.exit_code == 1
    assert f"FAIL {f}:19: {LOADS_HELD}.drilling" in r.stdout
    assert "it lifts west, east off" in r.stdout


def test_invalid_measurements_fail_every_rule():
    from fixstiff.analysis import analyze

    an = analyze(parse_fixture(BLOCK).fixture)
    assert not loads_held(an)  # the shipped example holds its loads
    d0, d1 = an.loads
    nan_load = dataclasses.replace(
        an, loads=(d0, dataclasses.replace(d1, max_point_deflection=math.nan))
    )
    # one limit for every load: the NaN one fails it even though the other is well inside
    (res,) = evaluate(nan_load, {"max_deflection": 1.0})
    assert not res.passed and "not a valid result" in res.message
    (res,) = evaluate(nan_load, {"max_deflection": {d1.name: 1.0}})
    assert not res.passed
    stab = dataclasses.replace(
        an.stability, eigenvalues=np.r_[math.nan, an.stability.eigenvalues[1:]]
    )
    (res,) = evaluate(dataclasses.replace(an, stability=stab), {"min_scaled_eigenvalue": 0.0})
    assert not res.passed
    lifted = dataclasses.replace(d0, lifted_off=("L1",), lift_off_factor=0.5)
    (res,) = evaluate(dataclasses.replace(an, loads=(lifted, d1)), {"max_deflection": 1.0})
    assert not res.passed and "lifts L1 off from 0.5 x the load" in res.message
    far = dataclasses.replace(d0, nonlinear_max_point_deflection=2 * d0.max_point_deflection)
    limit = 1.5 * d0.max_point_deflection  # the linear answer meets it, the nonlinear not
    (res,) = evaluate(dataclasses.replace(an, loads=(far,)), {"max_deflection": limit})
    assert not res.passed and res.measured == 2 * d0.max_point_deflection
    assert "nonlinear; K^-1 w gives" in res.message
    escaped = dataclasses.replace(d0, escaped=True)
    (res,) = evaluate(dataclasses.replace(an, loads=(escaped, d1)), {"max_deflection": 1.0})
    assert not res.passed and "no equilibrium" in res.message
    assert [r.rule for r in loads_held(dataclasses.replace(an, loads=(escaped, lifted)))] == [
        f"{LOADS_HELD}.{d0.name}",
        f"{LOADS_HELD}.{d0.name}",
    ]


# -------------------------------------------------------------- 3. bounded work on a small file

BOMB = (
    "a: &a ["
    + ",".join(['"lol"'] * 9)
    + "]\n"
    + "".join(
        f"{b}: &{b} [" + ",".join([f"*{a}"] * 9) + "]\n" for a, b in zip("abcdefgh", "bcdefghi")
    )
)


BOUNDED = textwrap.dedent(
    """
    import resource, sys
    resource.setrlimit(resource.RLIMIT_AS, (1536 * 2**20, resource.RLIM_INFINITY))
    from typer.testing import CliRunner
    from fixstiff.cli import app, main
    for args in (sys.argv[1:3], sys.argv[3:]):
        r = CliRunner().invoke(app, args)
        print(r.exit_code, r.stderr.strip())
    """
)


def test_alias_bomb_and_level_bomb_are_refused_in_bounded_memory(tmp_path):
    """In 1.5 GB of address space (a normal run needs well under half): before the fix the
    bomb took 4.6 GB and a minute, the level count 15 GB."""
    assert len(BOMB) < 800
    f = write(tmp_path, BOMB, "bomb.yaml")
    g = write(tmp_path, EX8)
    args = ["analyze", str(f), "sweep", str(g), "--preload", "100N:5kN:1000000000"]
    t0 = time.perf_counter()
    r = subprocess.run(
        [sys.executable, "-c", BOUNDED, *args], capture_output=True, text=True, timeout=60
    )
    assert time.perf_counter() - t0 < 20  # one start-up; refused in milliseconds each
    bomb, levels = r.stdout.splitlines()
    assert bomb.startswith(f"2 fixstiff: error: {f}:6:8: the YAML aliases expand too far")
    assert levels.startswith("2 ") and "at most 10000 levels" in levels


@pytest.mark.parametrize(
    "text, needle",
    [
        (BOMB, "bomb.yaml:6:8: the YAML aliases expand too far"),
        (
            "x: &a ["
            + ",".join(["1"] * (MAX_ALIAS_NODES // 100))
            + "]\ny: ["
            + ",".join(["*a"] * 101)
            + "]\n",
            "aliases expand too far",
        ),
        (
            "a: &a {k: 1}\nb: &b {<<: [*a, *a, *a]}\n"
            + "".join(
                f"m{i}: &m{i} [" + ",".join([f"*m{i - 1}" if i else "*b"] * 12) + "]\n"
                for i in range(8)
            ),
            "aliases expand too far",
        ),
        ("name: &a [*a]\n", "bomb.yaml:1:11: the alias *a is inside the node it names"),
    ],
)
def test_yaml_expansion_is_bounded_and_located(tmp_path, text, needle):
    f = write(tmp_path, text, "bomb.yaml")
    t0 = time.perf_counter()
    r = invoke("analyze", f)
    assert time.perf_counter() - t0 < 5.0
    assert bad(r) and needle in r.stderr


def test_reused_anchors_of_a_real_fixture_are_fine(tmp_path):
    tip = "tip: {radius: 5 mm}, material: steel-4140}"
    text = EX8.replace(tip, "tip: *tip, material: steel-4140}")
    text = text.replace("tip: *tip", "tip: &tip {radius: 5 mm}", 1)
    assert text.count("*tip") == 3
    r = invoke("analyze", write(tmp_path, text), "-q")
    assert r.exit_code == 0 and "first-order-stable" in r.stdout


def test_oversized_and_non_utf8_files(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_bytes(b"# " + b"x" * (17 * 2**20) + b"\n")
    r = invoke("analyze", big)
    assert bad(r) and "too large" in r.stderr
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"name: ok\npart:\n  material: caf\xe9\n")
    r = invoke("analyze", latin)
    assert bad(r) and f"{latin}:3:16: byte 0xe9 is not UTF-8" in r.stderr


# ------------------------------------------------------------------ 4. output files


def test_an_output_that_is_an_input_is_refused_before_work(tmp_path):
    f = write(tmp_path, EX8 + "requirements: {stability: stable}\n")
    before = f.read_bytes()
    for args in (
        ["check", f, "-o", f],
        ["check", str(tmp_path / "*.yaml"), "-o", tmp_path / "." / "f.yaml"],
        ["sweep", f, "--preload", "1N:10N:3", "--csv", f],
        [
            "sweep",
            f,
            "--preload",
            "1N:10N:3",
            "--csv",
            tmp_path / "x.svg",
            "--plot",
            tmp_path / "x.svg",
        ],
        ["analyze", f, "--plot", tmp_path],
    ):
        r = invoke(*args)
        assert bad(r), args
    assert f.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.yaml"]


def test_links_and_streams_are_written_through_not_replaced(tmp_path):
    from fixstiff.io.atomic import atomic_write

    (tmp_path / "real.csv").write_text("old\n")
    (tmp_path / "link.csv").symlink_to("real.csv")
    (tmp_path / "null.csv").symlink_to(os.devnull)
    os.mkfifo(tmp_path / "fifo")
    reader = os.open(tmp_path / "fifo", os.O_RDONLY | os.O_NONBLOCK)
    for name in ("link.csv", "null.csv", "fifo"):
        with atomic_write(tmp_path / name) as fh:
            fh.write("new\n")
    assert os.read(reader, 100) == b"new\n"
    os.close(reader)
    assert (tmp_path / "link.csv").is_symlink() and (tmp_path / "null.csv").is_symlink()
    assert (tmp_path / "real.csv").read_text() == "new\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fifo",
        "link.csv",
        "null.csv",
        "real.csv",
    ]


def test_the_mesh_is_an_input(tmp_path):
    (tmp_path / "housing.stl").write_bytes((EXAMPLES / "housing.stl").read_bytes())
    doc = load_fixture(write(tmp_path, MESH_FIXTURE))
    assert doc.inputs == (str(tmp_path / "housing.stl"),)


def _fork_cli(args: list[str], setup: Any = None) -> int:
    """Run the CLI in a forked child -- a real process, without paying the imports again --
    after ``setup()`` (a stalled fsync, a resource limit, another stdout); returns its pid."""
    pid = os.fork()
    if pid:
        return pid
    code = 99  # setup failed
    try:
        if setup is not None:
            setup()
        sys.argv = ["fixstiff", *args]
        main()
    except SystemExit as done:
        code = done.code if isinstance(done.code, int) else 98
    finally:
        os._exit(code)


def _exit_code(pid: int) -> int:
    return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])


def _stderr_to(w: int) -> None:
    os.dup2(w, 2)
    sys.stderr = open(2, "w", buffering=1, closefd=False)  # os._exit does not flush


def test_a_signal_mid_write_keeps_the_previous_file(tmp_path):
    import fixstiff.render.fixture_plot
    import fixstiff.render.sweep_plot  # noqa: F401  (imported before the fork, once)

    f = write(tmp_path, EX8 + "requirements: {stability: stable}\n")
    cases = [
        (signal.SIGINT, "out.csv", ["sweep", f, "--preload", "100N:5kN:50", "--csv"]),
        (signal.SIGTERM, "out.png", ["sweep", f, "--preload", "100N:5kN:20", "--plot"]),
        (signal.SIGTERM, "out.svg", ["analyze", f, "--plot"]),
        (signal.SIGINT, "out.xml", ["check", f, "--format", "junit", "-o"]),
    ]
    for i, (sig, out, args) in enumerate(cases):
        work = tmp_path / f"run{i}"
        work.mkdir()
        (work / out).write_text("previous\n")
        marker = tmp_path / f"writing{i}"

        def stall(marker: Path = marker) -> None:  # inside atomic_write, before the rename
            def stalled_fsync(fd: int) -> None:
                marker.touch()
                time.sleep(60)

            os.fsync = stalled_fsync
            # Ctrl-C as at a terminal: a runner started in the background without job
            # control (SIGINT ignored, so Python installs no handler) would pass that on
            signal.signal(signal.SIGINT, signal.default_int_handler)

        pid = _fork_cli([*map(str, args), str(work / out)], stall)
        deadline = time.monotonic() + 60
        while not marker.exists():
            assert os.waitpid(pid, os.WNOHANG) == (0, 0), out  # still running
            assert time.monotonic() < deadline
            time.sleep(0.01)
        os.kill(pid, sig)
        assert _exit_code(pid) == 128 + sig, out
        assert (work / out).read_text() == "previous\n"
        assert [x.name for x in work.iterdir()] == [out]  # no temporary file left


def test_a_file_size_limit_keeps_the_previous_file(tmp_path):
    f = write(tmp_path, EX8)
    out = tmp_path / "out.csv"
    out.write_text("previous\n")
    r, w = os.pipe()

    def limit() -> None:  # the CSV of 500 levels is ~60 kB
        _stderr_to(w)
        resource.setrlimit(resource.RLIMIT_FSIZE, (16 * 2**10, resource.RLIM_INFINITY))

    pid = _fork_cli(["sweep", str(f), "--preload", "1N:1kN:500", "--csv", str(out), "-q"], limit)
    os.close(w)
    code = _exit_code(pid)
    with os.fdopen(r) as fh:
        err = fh.read()
    assert code == 2 and err.startswith(f"fixstiff: error: {out}: File too large")
    assert out.read_text() == "previous\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.yaml", "out.csv"]


# ------------------------------------------------------------------ 5. names as written

NAMES = {
    "name: Example 8 - square plate under a drilling torque": (
        'name: "Op 10 [rev B] clamp [/] $^$ :ok:"'
    ),
    "name: drilling": 'name: "drill [/] $x^$ [bold]"',
    "name: west": 'name: "west [/] $^$"',
}


def _named(tmp_path: Path) -> Path:
    text = EX8
    for old, new in NAMES.items():
        text = replace_once(text, old, new)
    return write(tmp_path, text)


def test_names_print_as_written_in_every_command(tmp_path):
    f = _named(tmp_path)
    runs = {
        "sweep": invoke(
            "sweep",
            f,
            "--preload",
            "100N:1kN:5",
            "--csv",
            tmp_path / "s.csv",
            "--plot",
            tmp_path / "s.png",
        ),
        "sweep -q": invoke("sweep", f, "--preload", "100N:1kN:5", "-q"),
        "analyze": invoke("analyze", f, "--plot", tmp_path / "a.svg"),
        "analyze -q": invoke("analyze", f, "-q"),
        "check": invoke("check", f, "--max-deflection", "drill [/] $x^$ [bold]=1 m"),
    }
    for what, r in runs.items():
        assert r.exit_code == 0, (what, r.stderr)
    assert "Op 10 [rev B] clamp [/] $^$ :ok:" in runs["sweep"].stdout
    assert "drill [/] $x^$ [bold] deflection" in runs["sweep"].stdout
    assert "west [/] $^$" in runs["analyze"].stdout
    assert "(drill [/] $x^$ [bold])" in runs["analyze -q"].stdout
    assert "max_deflection.drill [/] $x^$ [bold]" in runs["check"].stdout
    assert (tmp_path / "s.png").stat().st_size > 0 and (tmp_path / "a.svg").stat().st_size > 0
    assert "drill [/] $x^$ [bold]" in (tmp_path / "s.csv").read_text()


def test_coloured_check_table_and_figures_show_names_as_written(tmp_path):
    from matplotlib.text import Text

    from fixstiff.analysis import analyze
    from fixstiff.check import check_file
    from fixstiff.render.check_formats import format_text
    from fixstiff.render.fixture_plot import fixture_figure
    from fixstiff.render.sweep_plot import sweep_figure
    from fixstiff.sweep import sweep

    f = _named(tmp_path)
    report = check_file(str(f), {"max_deflection": {"drill [/] $x^$ [bold]": "1 m"}})
    from fixstiff.check import CheckReport

    text = format_text(CheckReport((report,)), color=True)
    assert "drill [/] $x^$ [bold]" in re.sub(r"\x1b\[[0-9;]*m", "", text)
    fx = load_fixture(f).fixture
    figs = [fixture_figure(analyze(fx)), sweep_figure(sweep(fx, np.linspace(100, 1000, 4)))]
    for fig in figs:
        ticks = {
            id(lab)
            for ax in fig.axes
            for axis in (ax.xaxis, ax.yaxis)
            for tick in axis.get_major_ticks() + axis.get_minor_ticks()
            for lab in (tick.label1, tick.label2)
        }
        texts = [t for t in fig.findobj(Text) if id(t) not in ticks]  # ticks are ours
        assert any("[/] $" in t.get_text() for t in texts)  # a fixel or load name
        assert all(not t.get_usetex() and not t.get_parse_math() for t in texts)
        fig.canvas.draw()  # mathtext would raise on "$^$"


# ------------------------------------------------------------------ 6. located messages


def test_equilibrium_failures_are_located_and_name_the_cause(tmp_path):
    lines = HOUSING.splitlines(keepends=True)
    fixels = [i for i, ln in enumerate(lines) if ln.lstrip().startswith("- {name: P")]
    three = "".join(ln for i, ln in enumerate(lines) if i not in fixels[3:])
    f = write(tmp_path, three, "three.yaml")
    r = invoke("analyze", f)
    line = three[: three.index("fixels:")].count("\n") + 2
    assert bad(r) and f"{f}:{line}:3: fixels: no equilibrium" in r.stderr
    assert "nothing opposes a translation along" in r.stderr

    f = write(tmp_path, BLOCK.replace("mass: 1.884 kg", "mass: 1e6 kg"), "heavy.yaml")
    r = invoke("analyze", f)
    assert (
        bad(r)
        and f"{f}:12:9: part.mass: the part's weight exceeds what the preload holds" in r.stderr
    )
    needed = float(re.search(r"above ([0-9.e+]+) N", r.stderr).group(1))
    assert needed == pytest.approx(1e6 * 9.81, rel=0.05)  # the clamp carries the weight

    f = write(
        tmp_path,
        EX8.replace(
            "point: [50 mm, 50 mm], normal: [0, -1]", "point: [50 mm, 50 mm], normal: [-1, 0]"
        ),
        "on.yaml",
    )
    r = invoke("analyze", f)
    assert (
        bad(r)
        and f"{f}:17:5: fixels[3]: no equilibrium fixes the forces: north coincides with east"
        in r.stderr
    )
    assert not re.search(r"e-1\d", r.stderr)  # no round-off printed as a force

    pad = "part_radius: .inf, tip: {radius: 5 mm}, material: steel-4140}"
    planar_three = f"""planar: true
preload: 10
l_c: 10 mm
part: {{material: steel-1045}}
fixels:
  - {{name: A, point: [0, 0], normal: [1, 0], {pad}
  - {{name: B, point: [10 mm, 0], normal: [-1, 0], {pad}
  - {{name: C, point: [5 mm, 0], normal: [0, -1], {pad}
"""
    r = invoke("analyze", write(tmp_path, planar_three, "p.yaml"))
    assert bad(r) and "C (no force)" in r.stderr and "(it leaves C)" in r.stderr
    assert not re.search(r"e-1\d", r.stderr)


# ------------------------------------------------------------------ 7. a closed pipe


def test_a_closed_pipe_exits_quietly(tmp_path):
    f = write(tmp_path, EX8)
    r, w = os.pipe()
    os.close(r)  # no reader at all: the first write, or the last flush, meets EPIPE
    err_r, err_w = os.pipe()

    def closed_stdout() -> None:
        os.dup2(w, 1)
        sys.stdout = open(1, "w", closefd=False)
        _stderr_to(err_w)

    pid = _fork_cli(["analyze", str(f)], closed_stdout)
    os.close(w)
    os.close(err_w)
    assert _exit_code(pid) == 141
    with os.fdopen(err_r) as fh:
        assert fh.read() == ""  # quietly: no "Exception ignored", no traceback


# ------------------------------------------------------------------ the loader, fuzzed

_SPECIAL = [
    "1e308",
    "-1e308 kN",
    "1.0e+400",
    ".nan",
    "-.inf",
    "1e-320",
    "0",
    "-0",
    "''",
    "[]",
    "{}",
    "null",
    "&x",
    "*x",
    "<<: *x",
    "!!binary",
    "~",
    "true",
    "'[/]'",
    "$^$",
    "\u00e9",
    "\t",
    "9" * 40,
]


@st.composite
def _mutant(draw) -> str:
    text = draw(st.sampled_from([EX8, BLOCK]))
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(["delete", "insert", "special", "number"]))
        if op == "delete":
            text = text[:i] + text[i + draw(st.integers(1, 30)) :]
        elif op == "insert":
            text = (
                text[:i]
                + draw(st.text(alphabet="[]{}:,-&*!|>'\"%@` \n#01eE.abN", max_size=8))
                + text[i:]
            )
        elif op == "special":
            text = text[:i] + draw(st.sampled_from(_SPECIAL)) + text[i:]
        else:  # replace the next number by an extreme one
            m = re.compile(r"-?\d+(\.\d+)?").search(text, i)
            if m:
                text = text[: m.start()] + draw(st.sampled_from(_SPECIAL[:8])) + text[m.end() :]
    return text


@settings(
    max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(_mutant())
def test_loader_fuzz_never_a_traceback(text):
    """A mutated shipped example either loads and analyses, or raises FixstiffError."""
    from fixstiff.analysis import analyze

    try:
        doc = parse_fixture(text)
        analyze(doc.fixture)
    except FixstiffError as err:
        assert err.format()
