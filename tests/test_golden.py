"""Every shipped example's ``fixstiff analyze --json`` output against tests/golden/<name>.json.

The golden files were captured before the package was restructured; the output must stay
the same.  Comparison: the structure (keys, list lengths), strings, booleans and nulls
exactly; numbers to the last digits a machine may change, and no further:

* a number in an array (a matrix, a twist, forces) to ``REL`` of the array's largest
  entry: floating-point sums and BLAS kernels differ between CPUs (AVX-512 on one, AVX2
  on another), so an entry that cancels to ~0 keeps only round-off of the array's scale;
* a scalar to ``REL`` of itself;
* the dimensionless results of Section V (``scaled``, ``margins``) and the relative
  ``residual``s, which are O(1) or O(1e-16) by construction, to ``ABS_DIMENSIONLESS`` as
  well (an analytically zero margin is round-off, 1e-33 on one machine, 1e-46 on another).

``REL`` is 1e-9: the iterative results (Newton equilibria to 1e-12 of the forces, the
lift-off root to 1e-13; docs/equations.md "Lift-off factor") agree to that between
machines; any change of a formula moves them by far more.  No key is ignored: the one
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
REL, ABS_DIMENSIONLESS = 1e-9, 1e-12


def _numbers(value):
    if isinstance(value, list):
        for v in value:
            yield from _numbers(v)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield float(value)


def _dimensionless(where: str) -> bool:
    return where.startswith(("$.scaled", "$.margins")) or where.endswith("residual")


def differences(actual, golden, where="$", scale=None):
    """Paths (JSONPath-like) at which ``actual`` differs from ``golden``, with both values.
    ``scale``: the largest magnitude of the enclosing array (None: not in one)."""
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
        if scale is None:
            scale = max((abs(x) for x in _numbers(golden)), default=0.0)
        return [
            d
            for i, (a, g) in enumerate(zip(actual, golden))
            for d in differences(a, g, f"{where}[{i}]", scale)
        ]
    # bool before numbers: True == 1 must not pass
    if isinstance(golden, (bool, str)) or golden is None:
        same = type(actual) is type(golden) and actual == golden
    else:
        floor = REL * (scale or 0.0) + (ABS_DIMENSIONLESS if _dimensionless(where) else 0.0)
        same = (
            isinstance(actual, (int, float))
            and not isinstance(actual, bool)
            and math.isclose(actual, golden, rel_tol=REL, abs_tol=max(floor, 1e-300))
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
    REL, a missing key and a shorter list are each found; last-bit noise is not, nor
    round-off of an array's scale in an entry that cancels to ~0."""
    golden = {"a": 1.0, "b": True, "c": [1, 2], "d": "x", "e": None, "f": 0.0}
    assert differences(dict(golden), golden) == []
    assert differences({**golden, "a": 1.0 + 4e-16}, golden) == []
    assert differences({**golden, "a": 1.0 + 1e-8}, golden)
    K = {"K": [[1e6, -3e-9], [-3e-9, 2e6]]}
    assert differences({"K": [[1e6, 5e-8], [5e-8, 2e6]]}, K) == []  # 1e-13 of max |K|
    assert differences({"K": [[1e6, 5e-3], [5e-3, 2e6]]}, K)  # 5e-9 of max |K|
    assert differences({"margins": {"m": 1e-40}}, {"margins": {"m": 1e-33}}) == []
    assert differences({"margins": {"m": 1e-10}}, {"margins": {"m": 1e-33}})
    assert differences({"x": 1e-40}, {"x": 1e-33})
    assert differences({**golden, "b": 1}, golden)
    assert differences({**golden, "c": [1]}, golden)
    assert differences({**golden, "d": "y"}, golden)
    assert differences({**golden, "e": 0.0}, golden)
    assert differences({**golden, "f": 1e-290}, golden)
    assert differences({k: v for k, v in golden.items() if k != "a"}, golden)
