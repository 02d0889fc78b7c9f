# Paper Example 4 (Fig. 5): an equilateral triangle held by three spherical fingers at its
# edge midpoints. Stable only to second order: K1 leaves rotation about the centre free and
# the fingertips' curvature (K2) stiffens it.
name: Example 4 - triangle, three spherical fingers
planar: true
model: hertz
preload: 30 N
l_c: 40 mm                      # the paper's choice l_c = 2 rho (rho = inradius = 20 mm)
part:
  material: aluminium-6061
  shape:
    type: arc_polygon           # straight edges: circumradius 40 mm
    vertices: [[0, 40 mm], [-34.641016 mm, -20 mm], [34.641016 mm, -20 mm]]
fixels:
  - {name: A, point: [0, -20 mm], tip: {radius: 5 mm}, material: steel-4140}
  - {name: B, point: [17.320508 mm, 10 mm], tip: {radius: 5 mm}, material: steel-4140}
  - {name: C, point: [-17.320508 mm, 10 mm], tip: {radius: 5 mm}, material: steel-4140}
loads:
  - {name: torque, wrench: [0, 0, 0.05 N*m]}
  - {name: push-x, wrench: [5 N, 0, 0]}
