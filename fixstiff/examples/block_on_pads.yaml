# A steel block (120 x 80 x 50 mm) on the catalogue 3-2-1 set-up: three hardened flat
# rest pads (12 mm diameter) under it, two crowned side stops and one end stop (R 150 mm), with
# three swing clamps over the pads, a side clamp and an end clamp.  The rest pads are
# flat punches (normal 2 a E*, tilting 4/3 E* a^3; docs/equations.md "Flat pads"), the
# stops Hertz spheres; gravity; a drilling thrust and a side-milling cut at their tool
# tips.  `fixstiff check` passes every requirement, pad edge margins included.
name: Steel block on rest pads, 3-2-1, five clamps
model: hertz
part:
  material: steel-1045
  shape: {type: box, size: [120 mm, 80 mm, 50 mm]}
  mass: 3.77 kg
gravity: [0, 0, -9.81]
locating_tolerance: 5 um
fixels:
  - {name: R1, point: [-45 mm, -25 mm, -25 mm], tip: {type: pad, radius: 6 mm}, material: steel-4140}
  - {name: R2, point: [45 mm, -25 mm, -25 mm], tip: {type: pad, radius: 6 mm}, material: steel-4140}
  - {name: R3, point: [0, 28 mm, -25 mm], tip: {type: pad, radius: 6 mm}, material: steel-4140}
  - {name: S1, point: [-40 mm, -40 mm, -5 mm], tip: {radius: 150 mm}, material: steel-4140}
  - {name: S2, point: [40 mm, -40 mm, -5 mm], tip: {radius: 150 mm}, material: steel-4140}
  - {name: E1, point: [-60 mm, 0, -5 mm], tip: {radius: 150 mm}, material: steel-4140}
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
