# A steel block (120 x 80 x 50 mm) on the catalogue 3-2-1 set-up with pins: three
# hardened rectangular rest pads (20 x 12 mm) under it, two cylindrical locating pins
# (diameter 16 mm, 20 mm of their length on the face) against its long side and one
# against its end, three swing clamps over the pads, a side clamp and an end clamp.  The
# rest pads are rigid rectangular punches (normal and two tilting stiffnesses;
# docs/equations.md "Rectangular pads"), the pins line contacts under Palmgren's steel
# law ("Line contacts"); gravity; a drilling thrust and a side-milling cut at their tool
# tips.  `fixstiff check` passes every requirement, pad and pin edge margins included.
name: Steel block on rest pads and pins, 3-2-1, five clamps
model: hertz
part:
  material: steel-1045
  shape: {type: box, size: [120 mm, 80 mm, 50 mm]}
  mass: 3.77 kg
gravity: [0, 0, -9.81]
locating_tolerance: 5 um
fixels:
  - {name: R1, point: [-45 mm, -25 mm, -25 mm], tip: {type: pad, size: [20 mm, 12 mm], axis: [1, 0, 0]}, material: steel-4140}
  - {name: R2, point: [45 mm, -25 mm, -25 mm], tip: {type: pad, size: [20 mm, 12 mm], axis: [1, 0, 0]}, material: steel-4140}
  - {name: R3, point: [0, 28 mm, -25 mm], tip: {type: pad, size: [20 mm, 12 mm], axis: [1, 0, 0]}, material: steel-4140}
  - {name: P1, point: [-40 mm, -40 mm, -5 mm], tip: {type: cylinder, radius: 8 mm, length: 20 mm, axis: [0, 0, 1]}, material: steel-4140}
  - {name: P2, point: [40 mm, -40 mm, -5 mm], tip: {type: cylinder, radius: 8 mm, length: 20 mm, axis: [0, 0, 1]}, material: steel-4140}
  - {name: P3, point: [-60 mm, 0, -5 mm], tip: {type: cylinder, radius: 8 mm, length: 20 mm, axis: [0, 0, 1]}, material: steel-4140}
  - {name: C1, role: clamp, force: 1.5 kN, point: [-45 mm, -25 mm, 25 mm], tip: {radius: 150 mm}, material: steel-4140}
  - {name: C2, role: clamp, force: 1.5 kN, point: [45 mm, -25 mm, 25 mm], tip: {radius: 150 mm}, material: steel-4140}
  - {name: C3, role: clamp, force: 1.5 kN, point: [0, 28 mm, 25 mm], tip: {radius: 150 mm}, material: steel-4140}
  - {name: C4, role: clamp, force: 800 N, point: [0, 40 mm, -5 mm], tip: {radius: 150 mm}, material: steel-4140}
  - {name: C5, role: clamp, force: 600 N, point: [60 mm, 0, -5 mm], tip: {radius: 150 mm}, material: steel-4140, clamp_stiffness: 50 N/um}
loads:
  - {name: drilling, force: [0, 0, -900 N], at: [20 mm, 10 mm, 25 mm], torque: [0, 0, 4 N*m]}
  - {name: side-milling, force: [-350 N, 500 N, -120 N], at: [30 mm, -40 mm, 10 mm]}
requirements:
  stability: stable
  max_deflection: 8 um
  max_pressure_ratio: 1.0
  deterministic_location: true
  max_locating_error: 30 um
  max_clamping_displacement: 20 um
  min_contact_force: {fraction: 0.3}
  no_lift_off: 1.5
