# Paper Example 8 (Fig. 1): a thick square plate of edge 2a = 100 mm held by four
# spherical fingers whose lines of action have lever arm a about the centre; a drilling
# torque acts at the centre. K = f' diag(2, 2, 4a^2) (+ a small curvature term) and the
# maximal deflection is at the vertices: Delta = sqrt(2)/(4a) tau / f'.
# Contacts are given explicitly (flat faces: part_radius .inf), as in the paper's figure.
name: Example 8 - square plate under a drilling torque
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
