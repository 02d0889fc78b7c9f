"""The ellipsoidal part and its fingertip directions shared by the finite-difference and
invariance tests: semi-axes ``AXES`` [m], contact directions from the centre (``SEVEN``:
a first-order grasp in 3-D; ``ANTIPODAL``: two opposed fingers), aluminium part, steel tips."""

import numpy as np

from fixstiff.mechanics.materials import Material

AXES = np.array([0.06, 0.04, 0.03])
SEVEN = [
    [-0.02, -0.3, 0.43],
    [0.44, -0.19, 0.39],
    [0.58, -0.46, -1.21],
    [-1.06, 1.68, 2.08],
    [0.51, 1.7, -0.62],
    [-0.54, 0.68, -0.47],
    [-0.78, -0.79, -0.43],
]
ANTIPODAL = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]
PART = Material("al", 70e9, 0.33, 276e6)
TIP = Material("steel", 210e9, 0.3, 350e6)
