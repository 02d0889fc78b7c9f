# Paper Example 7 (Fig. 7a): two antipodal spherical fingers on a smooth convex part.
# K1 = diag(2, 0, 0) f': first order holds only x. Curvature always destabilises
# y-translation; rotation is stabilised because r_B (53.3 mm) > rho (30 mm).
name: Example 7 - two antipodal fingers
planar: true
model: hertz
preload: 50 N
l_c: 30 mm                      # the paper's l_c = rho
part:
  material: steel-4140
  shape: {type: ellipse, semi_axes: [30 mm, 40 mm]}   # r_B = b^2/a = 53.3 mm at (+-a, 0)
fixels:
  - {name: left, point: [-30 mm, 0], tip: {radius: 10 mm}, material: steel-4140}
  - {name: right, point: [30 mm, 0], tip: {radius: 10 mm}, material: steel-4140}
