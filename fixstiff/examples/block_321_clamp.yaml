# A 3-2-1 locator layout on a steel block (100 x 60 x 40 mm, centred on the origin) with
# one clamp on a 45-degree chamfer at the (+x, +y, +z) corner (plane x + y + z = 85 mm).
# Hardened crowned locator buttons (spherical, r = 25 mm) on the flat faces; the clamp has a
# 40 mm spherical crown. Seven contacts: first-order stable, forces fixed by geometry, preload and
# the block's weight.
name: 3-2-1 block with chamfer clamp
model: hertz
preload: 500 N
gravity: [0, 0, -9.81]
part:
  material: steel-1045
  mass: 1.884 kg                # 7850 kg/m^3 x 100 x 60 x 40 mm
  points:                        # the block's corners (the chamfer corner cut off)
    - [-50 mm, -30 mm, -20 mm]
    - [50 mm, -30 mm, -20 mm]
    - [50 mm, 30 mm, -20 mm]
    - [-50 mm, 30 mm, -20 mm]
    - [-50 mm, -30 mm, 20 mm]
    - [50 mm, -30 mm, 20 mm]
    - [-50 mm, 30 mm, 20 mm]
    - [35 mm, 30 mm, 20 mm]
    - [50 mm, 15 mm, 20 mm]
    - [50 mm, 30 mm, 5 mm]
fixels:
  # primary datum (bottom face z = -20 mm): three locators
  - {name: L1, point: [-36 mm, -20 mm, -20 mm], normal: [0, 0, 1], part_radii: [.inf, .inf], tip: {radius: 25 mm}, material: tool-steel-d2}
  - {name: L2, point: [44 mm, -19 mm, -20 mm], normal: [0, 0, 1], part_radii: [.inf, .inf], tip: {radius: 25 mm}, material: tool-steel-d2}
  - {name: L3, point: [5 mm, 21 mm, -20 mm], normal: [0, 0, 1], part_radii: [.inf, .inf], tip: {radius: 25 mm}, material: tool-steel-d2}
  # secondary datum (side face y = -30 mm): two locators
  - {name: L4, point: [-16 mm, -30 mm, -13 mm], normal: [0, 1, 0], part_radii: [.inf, .inf], tip: {radius: 25 mm}, material: tool-steel-d2}
  - {name: L5, point: [25 mm, -30 mm, -13 mm], normal: [0, 1, 0], part_radii: [.inf, .inf], tip: {radius: 25 mm}, material: tool-steel-d2}
  # tertiary datum (end face x = -50 mm): one locator
  - {name: L6, point: [-50 mm, -17 mm, -13.5 mm], normal: [1, 0, 0], part_radii: [.inf, .inf], tip: {radius: 25 mm}, material: tool-steel-d2}
  # clamp on the chamfer
  - {name: clamp, point: [42.4 mm, 24.3 mm, 18.3 mm], normal: [-0.5773502692, -0.5773502692, -0.5773502692], part_radii: [.inf, .inf], tip: {radius: 40 mm}, material: steel-4140}
loads:
  - {name: face-milling, wrench: [40 N, 12 N, -60 N, 0, 0, 0.5 N*m]}
  - {name: drilling, wrench: [0, 0, -100 N, 0, 0, 0.6 N*m]}
requirements:                   # `fixstiff check` fails a CI run when a change breaks these
  stability: first-order-stable
  min_scaled_eigenvalue: 0.05
  max_deflection: 5 um
  max_pressure_ratio: 1.0       # no yield at first loading (p0 < 1.6 Y of the softer body)
  hertz_valid: true
  stable_over_preload: [100 N, 2 kN]
