"""Fixture files of the study tests (tests/test_study*.py)."""

from __future__ import annotations

# Paper Example 8 (four fingers on a square plate, edge 2a = 100 mm): the drilling torque's
# deflection is K^-1 w, linear in the load, Delta = sqrt(2)/(4a) tau / f' at the vertices.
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
requirements:
  max_deflection: 0.45 um
"""  # noqa: E501


def plate_study(study_yaml: str) -> str:
    """PLATE with a ``study:`` section (its lines, unindented)."""
    return PLATE + "study:\n" + "".join(f"  {ln}\n" for ln in study_yaml.splitlines())


#: PLATE with a small study of every kind of its scatter: points, tips, moduli, preload
#: and the load.
PLATE_STUDY = plate_study(
    "samples: 9\nseed: 4\nscatter: {point: 0.3 mm, tip_radius: 5 %, modulus: {uniform: 5 %}}\n"
    "preload: 10 %\nloads: 20 %"
)
