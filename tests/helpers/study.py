"""Fixture files of the study tests (tests/test_study*.py)."""

from __future__ import annotations

from pathlib import Path

# Paper Example 8, the shipped file (four fingers on a square plate, edge 2a = 100 mm):
# the drilling torque's deflection is K^-1 w, linear in the load,
# Delta = sqrt(2)/(4a) tau / f' at the vertices; a deflection limit to fail some samples.
PLATE = (Path(__file__).resolve().parents[2] / "fixtures" / "example8_square_plate.yaml").read_text(
    encoding="utf-8"
) + "requirements:\n  max_deflection: 0.45 um\n"


def plate_study(study_yaml: str) -> str:
    """PLATE with a ``study:`` section (its lines, unindented)."""
    return PLATE + "study:\n" + "".join(f"  {ln}\n" for ln in study_yaml.splitlines())


#: PLATE with a small study of every kind of its scatter: points, tips, moduli, preload
#: and the load.
PLATE_STUDY = plate_study(
    "samples: 9\nseed: 4\nscatter: {point: 0.3 mm, tip_radius: 5 %, modulus: {uniform: 5 %}}\n"
    "preload: 10 %\nloads: 20 %"
)
