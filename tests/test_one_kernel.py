"""analyze, sweep and check share one batched kernel (fixstiff.kernel).

Two kinds of check: the modules that evaluate a fixture do not assemble, scale, classify
or solve for deflections themselves (an AST scan of their calls and imports), and the
single and batched evaluations agree at the same preload to 1e-13 relative (analyze asks
LAPACK for eigenvectors, the sweep for eigenvalues only, and rebuilds gravity-loaded forces
from the affine map F_0 + f_T F_1: both differ from each other in the last bits only).
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import fixstiff
from fixstiff import analyze, load_fixture
from fixstiff.sweep import sweep

PKG = Path(fixstiff.__file__).parent
FIXTURES = Path(__file__).parent.parent / "fixtures"

# What only the kernel (and the mechanics it composes) may do.
FORBIDDEN_CALLS = {
    "np.linalg.eigh",
    "np.linalg.eigvalsh",
    "np.linalg.solve",
    "K1",
    "K2",
    "assemble_K1",
    "assemble_K2",
}
FORBIDDEN_IMPORTS = {
    "fixstiff.mechanics.stability": {"classify_stacked", "classify_eigenvalues", "zero_threshold"},
    "fixstiff.mechanics.deflection": {"max_displacement", "point_features", "point_displacements"},
    "fixstiff.mechanics.stiffness": {"K1"},
}


def _dotted(node: ast.expr) -> str:
    """``np.linalg.solve`` for an attribute chain, the name for a plain call."""
    if isinstance(node, ast.Attribute):
        return f"{_dotted(node.value)}.{node.attr}"
    return getattr(node, "id", "")


def _calls_and_imports(path: Path) -> tuple[set[str], set[tuple[str, str]]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    calls, imports = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            calls.add(_dotted(node.func))
        elif isinstance(node, ast.ImportFrom) and node.module:
            imports |= {(node.module, a.name) for a in node.names}
    return calls, imports


@pytest.mark.parametrize("module", ["analysis.py", "sweep.py", "check.py", "response.py"])
def test_evaluating_modules_do_not_reimplement_the_kernel(module):
    calls, imports = _calls_and_imports(PKG / module)
    assert not (calls & FORBIDDEN_CALLS), f"{module} calls {calls & FORBIDDEN_CALLS}"
    for mod, names in FORBIDDEN_IMPORTS.items():
        got = {n for m, n in imports if m == mod} & names
        assert not got, f"{module} imports {got} from {mod}"


def test_scaling_exists_once():
    """The S^T K S product of Section V-A is written in the kernel only (and in the
    Scaling helper the Proposition 7.2 margins use)."""
    hits = []
    for path in PKG.rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        if "s[:, :, None] * s[:, None, :]" in text or "ss = s[" in text:
            hits.append(path.relative_to(PKG).as_posix())
    assert hits == ["kernel.py"]


@pytest.mark.parametrize(
    "name", ["example9_four_fingers", "example8_square_plate", "housing_7fixel", "block_321_clamp"]
)
def test_single_and_batched_evaluations_agree_exactly(name):
    fx = load_fixture(FIXTURES / f"{name}.yaml").fixture
    an = analyze(fx)
    f_T = an.preload.total
    levels = np.array([0.5 * f_T, f_T, 2.0 * f_T])
    run = sweep(fx, levels)[fx.model]
    assert run.classes[1] == an.stability.cls
    rtol, scale = 1e-13, np.abs(an.stability.eigenvalues).max()
    np.testing.assert_allclose(run.eigenvalues[1], an.stability.eigenvalues, rtol, rtol * scale)
    np.testing.assert_allclose(
        run.eigenvalues_K1[1], an.stability.eigenvalues_K1, rtol, rtol * scale
    )
    for d in an.loads:
        np.testing.assert_allclose(run.deflections[d.name][1], d.max_point_deflection, rtol)
