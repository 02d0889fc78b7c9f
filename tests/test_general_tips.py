"""3-D overlap Hessians (eqs. 9-10) for non-spherical fingertips with rotated principal
directions against convex, flat and concave parts: K against the central-difference
Hessian of the exact energy (tests/exact_tips.py).  Tolerances: K per entry 1e-4 of
sqrt(|K_ii K_jj|); the curvature part K2 = H - K1 to 1.5e-4 of max |K2| (Howard and
Kumar's undeformed curvature misses by 3e-4 to 8e-4 on the same cases)."""

import pytest

from helpers.exact_tips import run

CASES = [
    (("sphere", "plane"), [(0.004, 0.007, 0.011), (0.009, 0.005, 0.006)], [0.03, None]),
    (("cavity", "sphere"), [(0.004, 0.007, 0.011), (0.009, 0.005, 0.006)], [0.08, 0.02]),
    (("cyl", "groove"), [(0.004, 0.007, 0.011), (0.009, 0.005, 0.006)], [0.02, 0.06]),
    (("groove", "cavity"), [(0.006, 0.003, 0.008), (0.004, 0.0055, 0.005)], [0.03, 0.05]),
]


@pytest.mark.parametrize("model, f_T", [("linear", 200.0), ("hertz", 400.0)])
@pytest.mark.parametrize("kinds, tip_axes, part_radii", CASES)
def test_rotated_ellipsoidal_tips(model, f_T, kinds, tip_axes, part_radii):
    err, err_K2, an = run(kinds, tip_axes, part_radii, f_T, model=model, seed=1)
    assert err <= 1e-4
    assert err_K2 <= 1.5e-4


@pytest.mark.parametrize("kinds, tip_axes, part_radii", CASES)
def test_undeformed_curvature_is_distinguishable(kinds, tip_axes, part_radii):
    """With L_A for L_Abar (Howard and Kumar) the curvature part misses by O(delta/r)."""
    _, exact, _ = run(kinds, tip_axes, part_radii, 400.0, model="hertz", seed=1)
    _, approx, _ = run(
        kinds, tip_axes, part_radii, 400.0, model="hertz", seed=1, curvature="undeformed"
    )
    assert exact <= 1.5e-4 < approx
