"""Streamed sweep output (issue 18, goal 4): ``sweep --json`` / ``--format ndjson|csv``
written chunk by chunk through :class:`fixstiff.sweep.SweepRun`.

The reference is the non-streaming result: :func:`fixstiff.sweep.sweep` +
:func:`fixstiff.sweep.compare_models` + :func:`fixstiff.io.serialize.sweep_to_dict`.
Every per-level value, critical preload and lift-off onset must be the same double (the
same kernel on the same levels); the deflection exponents, accumulated chunk by chunk,
agree to 1e-12 (absolute: a dimensionless slope of order one, ~1e-15 observed).
"""

import csv
import io
import json
import math
import os
import tracemalloc

import numpy as np
import pytest
from typer.testing import CliRunner

from fixstiff.cli import app, example_path
from fixstiff.errors import ContactError
from fixstiff.io import sweep_stream
from fixstiff.io.atomic import atomic_write
from fixstiff.io.fixture_file import load_fixture
from fixstiff.io.serialize import dumps, summary_to_dict, sweep_to_dict
from fixstiff.sweep import LogLogSlope, SweepRun, compare_models, sweep

EXP_TOL = 1e-12  # deflection exponents: chunked centred sums vs one pass
runner = CliRunner()

# (example, models): one planar model; a planar pair with a critical preload and a
# disagreement interval; a 3-D pair with two load cases
CASES = [
    ("example4_triangle", None),
    ("example9_four_fingers", "all"),
    ("housing_7fixel", "hertz,linear"),
]


def fixture(name):
    return load_fixture(example_path(name)).fixture


def levels(fx, n=600):
    return np.geomspace(fx.preload / 20, fx.preload * 20, n)


def reference(fx, f, models):
    """The non-streaming --json object, through the JSON text (NaN -> null)."""
    res = sweep(fx, f, models=models)
    cmp = compare_models(res) if len(res) > 1 else []
    return res, json.loads(dumps(sweep_to_dict(res, cmp, "f.yaml")))


def streamed(fx, f, models, size, *formats):
    run = SweepRun(fx, f, models=models)
    bufs = {fmt: io.StringIO() for fmt in formats}
    writers = [sweep_stream.writer(fmt, run, bufs[fmt], "f.yaml") for fmt in formats]
    sweep_stream.stream(run, writers, size=size)
    return {fmt: b.getvalue() for fmt, b in bufs.items()}


def assert_same(a, b, path="$"):
    """Equal JSON values; numbers under a ``deflection_exponents`` key to EXP_TOL."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), path  # same keys, same order
        for k in a:
            assert_same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) and "deflection_exponents" in path:
        assert isinstance(b, float) and abs(a - b) <= EXP_TOL, (path, a, b)
    else:
        assert type(a) is type(b) and a == b, (path, a, b)


@pytest.mark.parametrize("name, models", CASES)
def test_json_equals_the_non_streaming_object(name, models):
    fx = fixture(name)
    f = levels(fx)
    _, ref = reference(fx, f, models)
    text = streamed(fx, f, models, 128, "json")["json"]
    assert text.endswith("}\n") and text.count("\n") == 1  # compact: one line
    assert_same(ref, json.loads(text))


@pytest.mark.parametrize(
    "name, models, n, sizes",
    [(*CASES[1], 600, (1, 7, 4096)), (*CASES[2], 200, (3, 7, 4096))],
)
def test_chunk_boundaries_do_not_change_the_output(name, models, n, sizes):
    """Chunks of one or a few levels, 7 (dividing neither count) and more than all
    levels: the same document; every per-level number bit-identical (only the
    exponents' summation order moves)."""
    fx = fixture(name)
    f = levels(fx, n)
    docs = [json.loads(streamed(fx, f, models, size, "json")["json"]) for size in sizes]
    for d in docs[1:]:
        assert_same(docs[0], d)
    nd = [streamed(fx, f, models, size, "ndjson")["ndjson"].splitlines() for size in sizes[:2]]
    # models interleave per chunk, so the order moves; the lines themselves do not
    levels_of = [sorted(x for x in lines if '"record":"level"' in x) for lines in nd]
    assert levels_of[0] == levels_of[1] and nd[0][0] == nd[1][0]


@pytest.mark.parametrize("name, models", CASES)
def test_ndjson_parses_and_matches(name, models):
    fx = fixture(name)
    f = levels(fx, 300)
    res, _ = reference(fx, f, models)
    lines = streamed(fx, f, models, 64, "ndjson")["ndjson"].splitlines()
    recs = [json.loads(line) for line in lines]
    head, body = recs[0], recs[1:]
    assert head["record"] == "sweep" and head["models"] == list(res)
    assert head["levels"] == len(f) and head["units"]["preloads"] == "N"
    level = [r for r in body if r["record"] == "level"]
    assert len(level) == len(f) * len(res)
    for m, r in res.items():
        mine = sorted((x for x in level if x["model"] == m), key=lambda x: x["index"])
        assert [x["index"] for x in mine] == list(range(len(f)))
        assert [x["preload"] for x in mine] == r.preloads.tolist()
        assert [x["class"] for x in mine] == list(r.classes)
        assert np.array_equal([x["eigenvalues"] for x in mine], r.eigenvalues)
        for ld, d in r.deflections.items():
            got = np.array(
                [np.nan if x["deflections"][ld] is None else x["deflections"][ld] for x in mine]
            )
            assert np.array_equal(got, d, equal_nan=True)
            assert [x["held"][ld] for x in mine] == r.held[ld].tolist()
    summ = [r for r in body if r["record"] == "model"]
    assert [s["model"] for s in summ] == list(res)
    for s, r in zip(summ, res.values()):
        want = json.loads(json.dumps({"record": "model", **summary_to_dict(r)}))
        assert_same(want, s)
    comp = [r for r in body if r["record"] == "comparison"]
    assert len(comp) == len(res) * (len(res) - 1) // 2
    for c, want in zip(comp, compare_models(res)):
        assert c["models"] == list(want["models"]) and c["intervals"] == want["intervals"]


@pytest.mark.parametrize("name, models", CASES)
def test_csv_parses_and_matches(name, models):
    fx = fixture(name)
    f = levels(fx, 300)
    res, _ = reference(fx, f, models)
    rows = list(csv.reader(io.StringIO(streamed(fx, f, models, 50, "csv")["csv"])))
    loads = list(next(iter(res.values())).deflections)
    n_eig = next(iter(res.values())).eigenvalues.shape[1]
    assert rows[0] == (
        ["model", "preload_N", "class"]
        + [f"lambda_{i + 1}" for i in range(n_eig)]
        + [f"deflection_{ld}_m" for ld in loads]
    )
    body = rows[1:]
    assert len(body) == len(f) * len(res)
    for k, (m, r) in enumerate(res.items()):  # model by model, levels ascending
        mine = body[k * len(f) : (k + 1) * len(f)]
        assert {row[0] for row in mine} == {m}
        assert [float(row[1]) for row in mine] == r.preloads.tolist()
        assert [row[2] for row in mine] == list(r.classes)
        assert np.array_equal(
            [[float(x) for x in row[3 : 3 + n_eig]] for row in mine], r.eigenvalues
        )
        for j, ld in enumerate(loads):
            got = [
                math.nan if row[3 + n_eig + j] == "" else float(row[3 + n_eig + j]) for row in mine
            ]
            assert np.array_equal(got, r.deflections[ld], equal_nan=True)


@pytest.mark.parametrize("name, models", CASES[1:])
def test_csv_text_is_what_sweep_csv_wrote_before(name, models):
    """The former ``write_csv``: csv.writer rows of repr'd numbers, empty where not
    stable, model by model -- the same bytes."""
    fx = fixture(name)
    f = levels(fx, 200)
    res, _ = reference(fx, f, models)
    first = next(iter(res.values()))
    loads = list(first.deflections)
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(
        ["model", "preload_N", "class"]
        + [f"lambda_{i + 1}" for i in range(first.eigenvalues.shape[1])]
        + [f"deflection_{ld}_m" for ld in loads]
    )
    for r in res.values():
        for i, p in enumerate(r.preloads):
            d = [r.deflections[ld][i] for ld in loads]
            w.writerow(
                [r.model, repr(float(p)), r.classes[i]]
                + [repr(float(x)) for x in r.eigenvalues[i]]
                + ["" if not math.isfinite(x) else repr(float(x)) for x in d]
            )
    assert streamed(fx, f, models, 64, "csv")["csv"] == buf.getvalue()


def test_log_log_slope_closed_form_and_chunks():
    """y = 3 x^-1/3 exactly: slope -1/3; random data: np.polyfit's slope; any split of
    the points into chunks: the same slope; NaN / non-positive y skipped."""
    x = np.geomspace(1.0, 1e4, 1001)
    fit = LogLogSlope()
    fit.add(x, 3.0 * x ** (-1.0 / 3.0))
    assert abs(fit.slope + 1.0 / 3.0) <= 1e-14
    rng = np.random.default_rng(7)
    y = np.exp(0.7 * np.log(x) + rng.normal(0.0, 0.5, x.size))
    y[::17] = np.nan
    y[5] = -1.0
    ok = np.isfinite(y) & (y > 0)
    want = np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0]
    for cuts in ([], [1], [3, 4, 500], list(range(1, 1001, 9))):
        fit = LogLogSlope()
        for a, b in zip([0, *cuts], [*cuts, x.size]):
            fit.add(x[a:b], y[a:b])
        assert abs(fit.slope - want) <= 1e-12, cuts
    one = LogLogSlope()
    one.add(x[:1], y[:1])
    assert math.isnan(one.slope)
    same_x = LogLogSlope()
    same_x.add(np.full(3, 2.0), np.array([1.0, 2.0, 3.0]))
    assert math.isnan(same_x.slope)


def test_memory_does_not_grow_with_the_levels():
    """Peak traced memory of a 4x longer streamed sweep grows only by the ~9 bytes per
    level the run keeps (the preloads and a class index), not by its output."""
    fx = fixture("example4_triangle")

    def peak(n):
        f = levels(fx, n)
        run = SweepRun(fx, f)
        with open(os.devnull, "w") as sink:
            tracemalloc.start()
            try:
                sweep_stream.stream(run, [sweep_stream.writer("json", run, sink, "f")])
                return tracemalloc.get_traced_memory()[1]
            finally:
                tracemalloc.stop()

    # kept by the whole --json object at 15,000 more levels: > 5 MB of text and lists
    small, large = peak(5_000), peak(20_000)
    assert large < small + 9 * 15_000 + 1e6, (small, large)


# ------------------------------------------------------------------ the command line
EX9 = ["sweep", "--example", "example9_four_fingers", "--preload", "100 N:10 kN:200", "--log"]


def test_cli_json_is_the_non_streaming_object():
    fx = fixture("example9_four_fingers")
    f = np.geomspace(100.0, 1e4, 200)
    r = runner.invoke(app, [*EX9, "-m", "all", "--json"])
    assert r.exit_code == 0, r.output
    _, ref = reference(fx, f, "all")
    ref["file"] = str(example_path("example9_four_fingers"))
    assert_same(ref, json.loads(r.stdout))
    assert "\n  " not in r.stdout


def test_cli_json_waits_for_the_plot(tmp_path):
    # a plot that cannot be written fails the run (exit 2) before any JSON reaches stdout
    bad = tmp_path / "missing-dir" / "s.png"
    r = runner.invoke(app, [*EX9, "--json", "--plot", str(bad)])
    assert r.exit_code == 2 and r.stdout == "", r.output
    good = tmp_path / "s.png"
    r = runner.invoke(app, [*EX9, "--json", "--plot", str(good)])
    assert r.exit_code == 0, r.output
    assert good.read_bytes()[:4] == b"\x89PNG" and len(json.loads(r.stdout)["preloads"]) == 200


def test_cli_formats_to_files(tmp_path):
    out, table = tmp_path / "s.ndjson", tmp_path / "s.csv"
    r = runner.invoke(
        app, [*EX9, "-m", "all", "--format", "ndjson", "-o", str(out), "--csv", str(table)]
    )
    assert r.exit_code == 0, r.output
    assert r.stdout == ""
    recs = [json.loads(line) for line in out.read_text().splitlines()]
    assert sum(x["record"] == "level" for x in recs) == 400
    assert len(table.read_text().splitlines()) == 1 + 400
    r = runner.invoke(app, [*EX9, "--format", "csv"])
    assert r.exit_code == 0 and len(r.stdout.splitlines()) == 201


def test_cli_streams_more_levels_than_a_report_takes():
    many = ["sweep", "--example", "example4_triangle", "--preload", "1 N:1 kN:20000"]
    r = runner.invoke(app, [*many, "--format", "ndjson"])
    assert r.exit_code == 0, r.output
    assert len(r.stdout.splitlines()) == 1 + 20_000 + 1
    r = runner.invoke(app, many)
    assert r.exit_code == 2 and "at most 10000 levels" in r.output
    assert "with --json or --format" in r.output


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--json", "--format", "csv"], "two outputs on stdout"),
        (["--format", "xml"], "expected json | ndjson | csv"),
        (["-o", "x.json"], "--output writes the --json or --format output"),
    ],
)
def test_cli_bad_output_flags(extra, needle):
    r = runner.invoke(app, [*EX9, *extra])
    assert r.exit_code == 2 and needle in r.output


def test_cli_clamp_scale_refuses_format():
    r = runner.invoke(
        app, ["sweep", "-e", "block_321_clamp", "--clamp-scale", "0.5:2:5", "--format", "csv"]
    )
    assert r.exit_code == 2 and "--format and --output stream preload sweeps" in r.output


@pytest.mark.parametrize("fmt", ["json", "ndjson", "csv"])
def test_interrupted_output_is_not_left_behind(tmp_path, monkeypatch, fmt):
    """A failure after some chunks were written (here the kernel failing at the third
    chunk): the previous file is intact, no partial file or temporary is left."""
    target = tmp_path / f"s.{fmt}"
    target.write_text("previous\n")
    calls = {"n": 0}
    evaluate = SweepRun._evaluate

    def failing(self, m, start, f):
        calls["n"] += 1
        if calls["n"] == 3:
            raise ContactError("injected failure", field="preload")
        return evaluate(self, m, start, f)

    monkeypatch.setattr(SweepRun, "_evaluate", failing)
    monkeypatch.setattr("fixstiff.sweep.CHUNK", 10)
    r = runner.invoke(app, [*EX9, "--format", fmt, "-o", str(target)])
    assert r.exit_code == 2 and "injected failure" in r.output
    assert target.read_text() == "previous\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]
    fresh = tmp_path / "new.json"
    calls["n"] = 0
    r = runner.invoke(app, [*EX9, "--json", "-o", str(fresh)])
    assert r.exit_code == 2 and not fresh.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]


def test_keyboard_interrupt_in_the_library_leaves_nothing(tmp_path):
    fx = fixture("example9_four_fingers")
    run = SweepRun(fx, np.geomspace(100.0, 1e4, 100), models="all")
    target = tmp_path / "s.json"

    def stop(done, total):
        if done > 40:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt), atomic_write(target) as fh:
        sweep_stream.stream(run, [sweep_stream.JsonWriter(run, fh, "f")], size=20, progress=stop)
    assert list(tmp_path.iterdir()) == []
