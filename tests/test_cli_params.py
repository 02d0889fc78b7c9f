"""The CLI's pydantic-free parameter coercion (fixstiff.cli.plain_params) against typer's.

Every parameter of every command that gets a plain coercion is fed the same values as
typer's own (pydantic) coercion: the results must be equal and of the same type, or both
must refuse the value with the same message.
"""

from __future__ import annotations

import pytest

plain_params = pytest.importorskip("fixstiff.cli.plain_params")
_coercion = pytest.importorskip("typer._coercion")
pytest.importorskip("pydantic")

from typer.main import get_command  # noqa: E402

from fixstiff.cli import app  # noqa: E402

VALUES = {
    "bool": [True, False],
    "str": ["abc", "", " x ", "ünï", "1", "2 kN", "-", "a\tb"],
    "int": [
        *["0", "7", "-3", "12345678901234567890", "007", "+5", " 5", "5 ", "1_000"],
        *["1.0", "1.5", "abc", "", "-0", "٣", 0, 1, 5, -1, 10**20, 2.0],
    ],
    "str-list": [("a", "b"), [], ("x",), ["p", ""], ()],
}


def _params():
    root = get_command(app)
    ctx = root.make_context("fixstiff", [], resilient_parsing=True)
    out = [(root, p, ctx) for p in root.get_params(ctx)]
    for name, cmd in root.commands.items():
        sub = cmd.make_context(name, [], parent=ctx, resilient_parsing=True)
        out += [(cmd, p, sub) for p in cmd.get_params(sub)]
    return out


def _run(runtime, value, param, ctx):
    try:
        out = runtime._coerce_value(value, param=param, ctx=ctx)
    except Exception as exc:
        return ("error", type(exc).__name__, getattr(exc, "message", str(exc)))
    return ("ok", type(out), out)


def test_every_plain_coercion_matches_typers(tmp_path, monkeypatch):
    (tmp_path / "part.yaml").write_text("x")
    (tmp_path / "sub").mkdir()
    monkeypatch.chdir(tmp_path)
    paths = ["part.yaml", "sub", "sub/", "./sub//", "missing.yaml", "", "-", "a//b/../c"]
    kinds_seen = set()
    for _cmd, param, ctx in _params():
        kind = plain_params._kind(param.type_descriptor)
        if kind is None:
            continue
        kinds_seen.add(kind)
        ours = plain_params._Plain(
            annotation=param.type_descriptor.annotation,
            parameter_info=param.type_descriptor.parameter_info,
            descriptor=param.type_descriptor,
            kind=kind,
        )
        theirs = _coercion.build_runtime_param(param.type_descriptor)
        for value in paths if kind == "path" else VALUES[kind]:
            assert _run(ours, value, param, ctx) == _run(theirs, value, param, ctx), (
                param.name,
                value,
            )
    assert kinds_seen == {"bool", "str", "int", "path", "str-list"}


def test_dir_okay_false_is_still_checked(tmp_path):
    """--html (dir_okay=False): a directory is refused with typer's own message."""
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "fixstiff", "analyze", "--example", "example4_triangle"]
        + ["--html", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
    assert f"file {str(tmp_path)!r} is a directory" in out.stderr


def test_a_typed_integer_out_of_range_gets_pydantics_message():
    from typer.testing import CliRunner

    result = CliRunner().invoke(app, ["study", "--example", "housing_7fixel", "--samples", "0"])
    assert result.exit_code == 2
    assert "greater than or equal to 1" in result.output
