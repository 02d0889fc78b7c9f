# Layout optimisation (`fixstiff optimize`): a steel block (100 x 60 x 40 mm, centred on
# the origin) on 3-2-1 locators with three clamps. The third bottom locator L3 sits close
# to the line of L1 and L2, so the block rests on a narrow triangle: it tips easily about
# an axis near that line (smallest scaled eigenvalue 0.062) and its worst-case locating
# error, 28.9 um for 5 um locators, exceeds the 20 um required. The optimize: section lets
# the top clamp C1 move over the top face and L3 over the back half of the bottom face.
name: 3-2-1 block, clamp and locator to place
model: hertz
locating_tolerance: 5 um
part:
  material: steel-1045
  shape: {type: box, size: [100 mm, 60 mm, 40 mm]}
fixels:
  - {name: L1, point: [-35 mm, -20 mm, -20 mm], tip: {radius: 25 mm}, material: tool-steel-d2}
  - {name: L2, point: [35 mm, -20 mm, -20 mm], tip: {radius: 25 mm}, material: tool-steel-d2}
  - {name: L3, point: [10 mm, 0, -20 mm], tip: {radius: 25 mm}, material: tool-steel-d2}
  - {name: L4, point: [-30 mm, -30 mm, 0], tip: {radius: 25 mm}, material: tool-steel-d2}
  - {name: L5, point: [30 mm, -30 mm, 0], tip: {radius: 25 mm}, material: tool-steel-d2}
  - {name: L6, point: [-50 mm, 0, 0], tip: {radius: 25 mm}, material: tool-steel-d2}
  - {name: C1, role: clamp, force: 150 N, point: [5 mm, -5 mm, 20 mm], tip: {radius: 25 mm}, material: steel-4140}
  - {name: C2, role: clamp, force: 150 N, point: [0, 30 mm, 0], tip: {radius: 25 mm}, material: steel-4140}
  - {name: C3, role: clamp, force: 100 N, point: [50 mm, 0, 0], tip: {radius: 25 mm}, material: steel-4140}
requirements:
  stability: first-order-stable
  deterministic_location: true
  max_locating_error: 20 um
optimize:
  objective: min_scaled_eigenvalue
  fixels:
    C1: {face: {angle: 1 deg}}          # anywhere on the top face (its normal within 1 deg)
    L3: {box: {min: [-40 mm, 0, -21 mm], max: [40 mm, 25 mm, -19 mm]}}   # bottom face, y >= 0
  seed: 1
  maxiter: 20
  popsize: 6
