# Paper Example 9 (Fig. 8): four spherical fingers near an antipodal pair on a lens whose
# sides are arcs of radius r_B = 50 mm centred at (+-20 mm, 0). The normals make
# phi = 0.688 deg with the x axis -- inside the interval where the grasp is stable under
# Hertz but unstable under linear springs of the same overlap (eq. 18, m = 2/3 vs 1).
# Run it twice to see Section VII's point:
#   fixstiff analyze --example example9_four_fingers                    (first-order-stable)
#   fixstiff analyze --example example9_four_fingers --model linear     (unstable)
# The spring stiffness is the secant F/delta of the Hertz contact at this preload.
name: Example 9 - model-dependent stability
planar: true
model: hertz
preload: 2 kN
l_c: 40 mm
part:
  material: steel-4140
  points: [[-30 mm, 0], [30 mm, 0], [0, 46 mm], [0, -46 mm]]
fixels:
  - {name: F1, point: [-29.996393 mm, 0.600571 mm], normal: [0.99992786, -0.012011419], part_radius: 50 mm, tip: {radius: 10 mm}, material: steel-4140, stiffness: 4.668779e7}
  - {name: F2, point: [-29.996393 mm, -0.600571 mm], normal: [0.99992786, 0.012011419], part_radius: 50 mm, tip: {radius: 10 mm}, material: steel-4140, stiffness: 4.668779e7}
  - {name: F3, point: [29.996393 mm, 0.600571 mm], normal: [-0.99992786, -0.012011419], part_radius: 50 mm, tip: {radius: 10 mm}, material: steel-4140, stiffness: 4.668779e7}
  - {name: F4, point: [29.996393 mm, -0.600571 mm], normal: [-0.99992786, 0.012011419], part_radius: 50 mm, tip: {radius: 10 mm}, material: steel-4140, stiffness: 4.668779e7}
loads:
  - {name: side-push, wrench: [0, 0.1 N, 0]}     # near-marginal in y: keep it small
