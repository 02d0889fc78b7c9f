# The 3-2-1 block of block_321_clamp.yaml held the way a shop holds it: six crowned
# locator buttons (r = 40 mm) on the flat faces, each face given by its normal (no part
# model), and a screw clamp of 350 N on the chamfer that seats the block on them against
# its weight; face milling and drilling. The nominal layout meets every requirement
# (`fixstiff check`). The study asks what the tolerances do -- each button within
# +-0.1 mm on its face, crowns and moduli within 2 %, the clamp's force within 10 %, the
# cutting loads within 15 % -- over 5,000 variants, evaluated as a batch in about two
# seconds: about 9 % of the built fixtures yield at the clamp's contact (driven by the
# clamp force, rho +0.45, and its crown), so `fixstiff study` exits 1 -- torque the clamp
# more precisely or give it a larger crown.
name: 3-2-1 block, screw clamp, tolerance study
model: hertz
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
  - {name: L1, point: [-36 mm, -20 mm, -20 mm], normal: [0, 0, 1], part_radii: [.inf, .inf], tip: {radius: 40 mm}, material: tool-steel-d2}
  - {name: L2, point: [44 mm, -19 mm, -20 mm], normal: [0, 0, 1], part_radii: [.inf, .inf], tip: {radius: 40 mm}, material: tool-steel-d2}
  - {name: L3, point: [5 mm, 21 mm, -20 mm], normal: [0, 0, 1], part_radii: [.inf, .inf], tip: {radius: 40 mm}, material: tool-steel-d2}
  # secondary datum (side face y = -30 mm): two locators
  - {name: L4, point: [-16 mm, -30 mm, -13 mm], normal: [0, 1, 0], part_radii: [.inf, .inf], tip: {radius: 40 mm}, material: tool-steel-d2}
  - {name: L5, point: [25 mm, -30 mm, -13 mm], normal: [0, 1, 0], part_radii: [.inf, .inf], tip: {radius: 40 mm}, material: tool-steel-d2}
  # tertiary datum (end face x = -50 mm): one locator
  - {name: L6, point: [-50 mm, -17 mm, -13.5 mm], normal: [1, 0, 0], part_radii: [.inf, .inf], tip: {radius: 40 mm}, material: tool-steel-d2}
  # clamp on the chamfer
  - {name: clamp, role: clamp, force: 350 N, point: [42.4 mm, 24.3 mm, 18.3 mm], normal: [-0.5773502692, -0.5773502692, -0.5773502692], part_radii: [.inf, .inf], tip: {radius: 40 mm}, material: steel-4140}
loads:
  - {name: face-milling, wrench: [40 N, 12 N, -60 N, 0, 0, 0.5 N*m]}
  - {name: drilling, wrench: [0, 0, -100 N, 0, 0, 0.6 N*m]}
requirements:
  stability: stable
  min_scaled_eigenvalue: 0.05
  max_deflection: 5 um
  max_clamping_displacement: 15 um
  max_pressure_ratio: 1.0
  hertz_valid: true
study:
  samples: 5000
  seed: 7
  max_failure_probability: 1 %
  scatter:
    point: {uniform: 0.1 mm}    # button position on its face, along each in-plane axis
    tip_radius: 2 %
    modulus: 2 %
    force: 10 %                 # the clamp's torque-to-force scatter
  loads: 15 %
