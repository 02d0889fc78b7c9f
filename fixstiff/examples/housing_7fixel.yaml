# A seven-fixel 3-D fixture on an aluminium housing modelled as an ellipsoid with
# semi-axes 60 x 40 x 30 mm: seven spherical steel fixels (r = 15 mm) at generic points, the minimum
# for first-order stability in 3-D (Section IV). The points are located on the analytic
# surface; normals and principal curvatures come from it.
name: Aluminium housing, seven fixels
model: hertz
preload: 60 N
part:
  material: aluminium-6061
  shape: {type: ellipsoid, semi_axes: [60 mm, 40 mm, 30 mm]}
fixels:
  - {name: P1, point: [-1.2361 mm, -18.5409 mm, 26.5754 mm], tip: {radius: 15 mm}, material: steel-4140}
  - {name: P2, point: [28.0911 mm, -12.1302 mm, 24.8989 mm], tip: {radius: 15 mm}, material: steel-4140}
  - {name: P3, point: [13.4757 mm, -10.6876 mm, -28.1132 mm], tip: {radius: 15 mm}, material: steel-4140}
  - {name: P4, point: [-12.7764 mm, 20.2495 mm, 25.0708 mm], tip: {radius: 15 mm}, material: steel-4140}
  - {name: P5, point: [10.6213 mm, 35.4043 mm, -12.9122 mm], tip: {radius: 15 mm}, material: steel-4140}
  - {name: P6, point: [-21.767 mm, 27.4103 mm, -18.9454 mm], tip: {radius: 15 mm}, material: steel-4140}
  - {name: P7, point: [-28.2101 mm, -28.5717 mm, -15.5517 mm], tip: {radius: 15 mm}, material: steel-4140}
loads:
  - {name: finishing, wrench: [0.8 N, -0.5 N, -1.2 N, 0.008 N*m, -0.004 N*m, 0.025 N*m]}
  - {name: probe, wrench: [0, 0, -2 N, 0, 0, 0]}
requirements:
  stability: stable
  max_deflection: {finishing: 2 um, probe: 0.5 um}
  max_pressure_ratio: 1.0
  hertz_valid: true
study:                          # `fixstiff study`: what the tolerances of the fixture do
  samples: 200
  seed: 1
  max_failure_probability: 5 %
  scatter:
    point: 0.2 mm               # locating error of each fixel, along each tangent direction
    tip_radius: {uniform: 2 %}
    modulus: 2 %
  preload: 10 %                 # the fingers' total force
  loads: 15 %
