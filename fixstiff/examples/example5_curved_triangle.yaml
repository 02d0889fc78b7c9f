# Paper Example 5 (Fig. 6a, Table I, t = 0.99): a triangle with concave circular sides of
# radius |r_B| = 3 l_c held by three rigid spherical fingers of radius r_A = t |r_B|.
# The close curvature match makes curvature effects as strong as first-order ones:
# K~ = diag(1.047, 1.047, 1.06) with k_c = 3 f'/2 as in the paper.
# The preload reproduces Table I's xi_T = 0.047 for l_c = 10 mm (a dimensionless load
# f_T / (E* l_c^2) = 3.4e-3). fixstiff's warnings are real: the contact ellipse's major
# semi-axis (10 mm, in the plane) is as long as the part -- Table I's "a" is sqrt(a b).
name: Example 5 - curved triangle, t = 0.99
planar: true
model: hertz
preload: 27816 N
l_c: 10 mm
k_c: 9.16844e8 N/m              # 3 f'/2 at this preload, as the paper scales
part:
  material: {name: aluminium (paper), E: 73 GPa, nu: 0.33}
  shape:
    type: arc_polygon           # vertices on a circle of radius l_c, concave arcs r = -3 l_c
    vertices: [[0, 10 mm], [-8.660254 mm, -5 mm], [8.660254 mm, -5 mm]]
    edge_radii: [-30 mm, -30 mm, -30 mm]
fixels:                          # arc midpoints, rho = 0.3723 l_c from the centre
  - {name: A, point: [-3.2240458 mm, 1.8614066 mm], tip: {radius: 29.7 mm}, material: rigid}
  - {name: B, point: [0, -3.7228132 mm], tip: {radius: 29.7 mm}, material: rigid}
  - {name: C, point: [3.2240458 mm, 1.8614066 mm], tip: {radius: 29.7 mm}, material: rigid}
