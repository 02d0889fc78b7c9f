# A machined aluminium plate (5 x 2.5 x 1.375 in, plate.stl in inches) on a 3-2-1 locator
# layout: three crowned rest buttons (R 100 mm) under it, two on the back face, one on the end,
# each on a locator body of 200 N/um; four clamps press it onto them -- two hydraulic
# swing clamps on top (force-controlled), a pneumatic side clamp, and a screw clamp on the
# far end (its spring, 40 N/um, preloaded to 300 N).  Gravity; a face-milling force at
# the tool tip.  The clamped state, the locator reactions (statically indeterminate: ten
# contacts), the clamping displacement and the deflection under the cut follow from the
# nonlinear contact statics.  See plate_321_roughing.yaml for the heavier cut that lifts
# the plate off a rest button.
name: Plate on 3-2-1 locators, four clamps, face milling
model: hertz
part:
  material: aluminium-6061
  mesh: plate.stl
  scale: 1 in
  mass: 0.59 kg
gravity: [0, 0, -9.81]
# ground rest buttons and back stops within 5 um of nominal along their normals; the end
# stop E1 is an adjustable screw, 10 um
locating_tolerance: 5 um
fixels:
  - {name: R1, point: [-1.9 in, -0.8 in, -0.6875 in], tip: {radius: 100 mm}, material: steel-4140, support_stiffness: 200 N/um}
  - {name: R2, point: [1.9 in, -0.8 in, -0.6875 in], tip: {radius: 100 mm}, material: steel-4140, support_stiffness: 200 N/um}
  - {name: R3, point: [0.1 in, 0.9 in, -0.6875 in], tip: {radius: 100 mm}, material: steel-4140, support_stiffness: 200 N/um}
  - {name: B1, point: [-1.6 in, -1.25 in, -0.1 in], tip: {radius: 100 mm}, material: steel-4140, support_stiffness: 200 N/um}
  - {name: B2, point: [1.6 in, -1.25 in, -0.1 in], tip: {radius: 100 mm}, material: steel-4140, support_stiffness: 200 N/um}
  - {name: E1, point: [-2.5 in, 0.05 in, -0.1 in], tip: {radius: 100 mm}, material: steel-4140, support_stiffness: 200 N/um, tolerance: 10 um}
  - {name: C1, role: clamp, force: 900 N, point: [-1.7 in, -0.3 in, 0.6875 in], tip: {radius: 100 mm}, material: steel-4140}
  - {name: C2, role: clamp, force: 900 N, point: [1.7 in, -0.3 in, 0.6875 in], tip: {radius: 100 mm}, material: steel-4140}
  - {name: C3, role: clamp, force: 600 N, point: [0.0 in, 1.25 in, -0.05 in], tip: {radius: 100 mm}, material: steel-4140}
  - {name: C4, role: clamp, force: 300 N, point: [2.5 in, -0.05 in, -0.05 in], tip: {radius: 100 mm}, material: steel-4140, clamp_stiffness: 40 N/um}
loads:
  # a 63 mm face mill at the plate's centre: feed along +x, 0.3 mm cut
  - {name: face-milling, force: [-180 N, 120 N, -420 N], at: [0.4 in, 0.2 in, 0.6875 in], torque: [0, 0, 2.1 N*m]}
requirements:
  stability: stable
  max_deflection: 10 um
  max_clamping_displacement: 30 um
  min_contact_force: {fraction: 0.2}
  no_lift_off: 1.5
  max_pressure_ratio: 1.0
  deterministic_location: true
  max_locating_error: 25 um
