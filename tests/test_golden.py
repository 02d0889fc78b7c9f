"""Every shipped example's ``fixstiff analyze --json`` output against tests/golden/<name>.json.

The golden files were captured before the package was restructured; the output must stay
the same.  Comparison: the structure (keys, list lengths), strings, booleans and nulls
exactly; numbers to rel 1e-12 or abs 1e-300 (``math.isclose``), which allows only the
last-bits differences of a reordered floating-point sum.  No key is ignored: the one
machine-dependent value, ``file``, is the path as typed, and the command runs from the
repository root with ``fixtures/<name>.yaml`` as the golden files were made.

To regenerate one after an intended change of output (say why in the commit), from the
repository root: ``fixstiff analyze fixtures/<name>.yaml --json > tests/golden/<name>.json``.
"""

import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fixstiff.cli import app

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden"
EXAMPLES = sorted(p.stem for p in (ROOT / "fixtures").glob("*.yaml"))
REL, ABS = 1e-12, 1e-300


def differences(actual, golden, where="$"):
    """Paths (JSONPath-like) at which ``actual`` differs from ``golden``, with both values."""
    if isinstance(golden, dict):
        if not isinstance(actual, dict):
            return [f"{where}: {actual!r} is not an object"]
        odd = sorted(set(actual) ^ set(golden))
        out = [f"{where}: keys {odd} are in only one of the two"] if odd else []
        for key in sorted(golden.keys() & actual.keys()):
            out += differences(actual[key], golden[key], f"{where}.{key}")
        return out
    if isinstance(golden, list):
        if not isinstance(actual, list) or len(actual) != len(golden):
            return [f"{where}: {actual!r} is not a list of {len(golden)}"]
        return [
            d
            for i, (a, g) in enumerate(zip(actual, golden))
            for d in differences(a, g, f"{where}[{i}]")
        ]
    # bool before numbers: True == 1 must not pass
    if isinstance(golden, (bool, str)) or golden is None:
        same = type(actual) is type(golden) and actual == golden
    else:
        same = (
            isinstance(actual, (int, float))
            and not isinstance(actual, bool)
            and math.isclose(actual, golden, rel_tol=REL, abs_tol=ABS)
        )
    return [] if same else [f"{where}: {actual!r} != golden {golden!r}"]


def test_every_example_has_a_golden_file_and_no_golden_file_is_stale():
    assert EXAMPLES, "no shipped examples found"
    assert sorted(p.stem for p in GOLDEN.glob("*.json")) == EXAMPLES


@pytest.mark.parametrize("name", EXAMPLES)
def test_analyze_json_equals_golden(name, monkeypatch):
    monkeypatch.chdir(ROOT)
    result = CliRunner().invoke(app, ["analyze", f"fixtures/{name}.yaml", "--json"])
    assert result.exit_code == 0, result.stderr
    actual = json.loads(result.stdout)
    golden = json.loads((GOLDEN / f"{name}.json").read_text())
    diff = differences(actual, golden)
    assert not diff, f"{len(diff)} difference(s), first ones:\n" + "\n".join(diff[:20])


def test_comparison_catches_what_it_must():
    """The comparison itself: a type change, a bool for an int, a number off by more than
    rel 1e-12, a missing key and a shorter list are each found; last-bit noise is not."""
    golden = {"a": 1.0, "b": True, "c": [1, 2], "d": "x", "e": None, "f": 0.0}
    assert differences(dict(golden), golden) == []
    assert differences({**golden, "a": 1.0 + 4e-16}, golden) == []
    assert differences({**golden, "a": 1.0 + 1e-11}, golden)
    assert differences({**golden, "b": 1}, golden)
    assert differences({**golden, "c": [1]}, golden)
    assert differences({**golden, "d": "y"}, golden)
    assert differences({**golden, "e": 0.0}, golden)
    assert differences({**golden, "f": 1e-290}, golden)
    assert differences({k: v for k, v in golden.items() if k != "a"}, golden)
