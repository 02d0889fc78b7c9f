"""Small numerical kernels kept free of scipy so that start-up stays fast.

``import scipy.special`` / ``scipy.optimize`` cost 0.3-0.5 s here, more than the whole
analysis of a fixture; the two things the Hertz model needs from them -- complete
elliptic integrals and a bracketed root finder -- are a few lines each.  The tests
compare both with scipy.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: Below this many entries the vectorised iterations (:func:`elliptic_ke_many`,
#: :func:`fixstiff.mechanics.hertz.hertz_many`'s Newton for eq. (3),
#: ``Ellipsoid.locate_many``'s root) run the scalar iteration per entry in Python floats:
#: a numpy call costs microseconds whatever its size, so for a fixture's handful of
#: contacts the ~20 array operations per step cost more than the scalar loop's few float
#: operations per entry (the same operations either way, so the same bits).
SMALL_BATCH = 32


def elliptic_ke(m: float, m1: float) -> tuple[float, float]:
    """Complete elliptic integrals K(m) and E(m) by the arithmetic-geometric mean.

    Parameters
    ----------
    m : float
        The parameter ``m = e^2`` (scipy's convention, docs/equations.md E2), ``0 <= m < 1``.
    m1 : float
        ``1 - m``, given separately so that ``m -> 1`` keeps full precision (as
        ``scipy.special.ellipkm1`` does).

    Returns
    -------
    K, E : float
        Abramowitz & Stegun 17.6: ``a0 = 1, b0 = sqrt(m1), c0^2 = m``;
        ``K = pi / (2 a_N)``, ``E = K (1 - sum 2^(n-1) c_n^2)``.
    """
    a, b = 1.0, math.sqrt(m1)
    c2 = m  # c_n^2, updated as c_{n+1} = c_n^2 / (4 a_{n+1})
    s = 0.5 * c2
    weight = 0.5
    for _ in range(64):
        a0, b0 = a, b
        a, b = 0.5 * (a + b), math.sqrt(a * b)
        c2 = c2 * c2 / (16.0 * a * a) if c2 else 0.0
        weight *= 2.0
        # a term below 1e-30 s rounds away in s + term, and so do the ever smaller ones
        # after it: c^2 = 0 gives the same s and the same stopping test, without
        # subnormal arithmetic (elliptic_ke_many does the same)
        if weight * c2 < 1e-30 * s:
            c2 = 0.0
        s += weight * c2
        if abs(a - b) <= 1e-16 * a and weight * c2 <= 1e-17:
            break
        # |a - b| <= 1e-16 a asks for a == b at most magnitudes and may never hold; at a
        # fixed point of the step (a, b unmoved, c^2 = 0) the remaining iterations change
        # nothing, so stopping gives the same K and E
        if a == a0 and b == b0 and c2 == 0.0:
            break
    K = math.pi / (2.0 * a)
    return K, K * (1.0 - s)


def elliptic_ke_many(m: np.ndarray, m1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`elliptic_ke` of arrays ``m``, ``m1`` (broadcast together), entry by entry the
    same operations and the same stopping rule: each entry stops updating once
    ``|a - b| <= 1e-16 a`` and ``2^(n-1) c_n^2 <= 1e-17``, or once the step leaves it
    unchanged (so the values are the scalar function's to the bit); the iteration ends
    when every entry has stopped."""
    m, m1 = np.broadcast_arrays(np.asarray(m, dtype=float), np.asarray(m1, dtype=float))
    shape = m.shape
    if m.size < SMALL_BATCH and np.all((m >= 0.0) & (m1 >= 0.0) & np.isfinite(m + m1)):
        ke = [elliptic_ke(x, x1) for x, x1 in zip(m.ravel().tolist(), m1.ravel().tolist())]
        out = np.array(ke).reshape(shape + (2,))
        return out[..., 0], out[..., 1]
    a_out = np.ones(m.size)
    s_out = 0.5 * m.reshape(-1)
    # the entries still iterating, compacted (idx: where they go in the output)
    idx = np.arange(m.size)
    a, b, c2, s = a_out.copy(), np.sqrt(m1.reshape(-1)), m.reshape(-1).copy(), s_out.copy()
    weight = 0.5
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for _ in range(64):
            if idx.size == 0:
                break
            a0, b0 = a, b
            a, b = 0.5 * (a0 + b0), np.sqrt(a0 * b0)
            c2 = c2 * c2 / (16.0 * a * a)  # 0 stays 0, as the scalar's "if c2 else 0"
            weight *= 2.0
            # a term below 1e-30 s rounds away in s + term, and so do the ever smaller
            # ones after it: c^2 = 0 from here gives the same s and the same stopping
            # test, without the subnormal c^4 that costs ~100x a normal multiply
            c2 = np.where(weight * c2 < 1e-30 * s, 0.0, c2)
            s = s + weight * c2
            stop = (np.abs(a - b) <= 1e-16 * a) & (weight * c2 <= 1e-17)
            # |a - b| <= 1e-16 a asks for a == b at most magnitudes, so the scalar may run
            # on; an entry whose a and b no longer move and whose c^2 is 0 is at a fixed
            # point of the step, and dropping it changes none of its values
            stop |= (a == a0) & (b == b0) & (c2 == 0.0)
            a_out[idx], s_out[idx] = a, s
            if stop.any():
                keep = ~stop
                idx, a, b, c2, s = idx[keep], a[keep], b[keep], c2[keep], s[keep]
    K = math.pi / (2.0 * a_out)
    return K.reshape(shape), (K * (1.0 - s_out)).reshape(shape)


def pow_many(x: np.ndarray, y: float) -> np.ndarray:
    """``x ** y`` elementwise by libm's ``pow``, bit for bit as Python's ``float ** float``
    (the vectorised paths reproduce scalar code that way).  numpy's power with a scalar
    exponent takes shortcuts (``x ** 2`` is ``x * x``, an ulp off pow on ~0.1% of inputs);
    with an array of exponents it calls pow."""
    x = np.asarray(x, dtype=float)
    return np.power(x, np.full_like(x, y))


def bracketed_root(
    f: Callable[[float], float],
    a: float,
    b: float,
    *,
    rtol: float = 1e-14,
    maxiter: int = 200,
    fa: float | None = None,
    fb: float | None = None,
) -> float:
    """Root of ``f`` in ``[a, b]`` by Brent's method (f(a) and f(b) of opposite sign).

    Converges to ``|x - root| <= 2 eps |x| + rtol |x|`` (Brent 1973, zero()).  ``fa``,
    ``fb``: f(a), f(b) if the caller has them already (each evaluation of the lift-off
    search is a nonlinear solve).

    Raises
    ------
    ValueError
        When the bracket holds no sign change or the iteration does not converge.
    """
    fa = f(a) if fa is None else fa
    fb = f(b) if fb is None else fb
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if (fa > 0) == (fb > 0):
        raise ValueError(f"no sign change in [{a}, {b}]")
    c, fc, d = a, fa, b - a
    e = d
    for _ in range(maxiter):
        if (fb > 0) == (fc > 0):
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * 2.2e-16 * abs(b) + 0.5 * rtol * abs(b) + 1e-300
        half = 0.5 * (c - b)
        if abs(half) <= tol or fb == 0.0:
            return b
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:  # secant
                p, q = 2.0 * half * s, 1.0 - s
            else:  # inverse quadratic interpolation
                q_, r = fa / fc, fb / fc
                p = s * (2.0 * half * q_ * (q_ - r) - (b - a) * (r - 1.0))
                q = (q_ - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0:
                q = -q
            p = abs(p)
            if 2.0 * p < min(3.0 * half * q - abs(tol * q), abs(e * q)):
                e, d = d, p / q
            else:
                d = e = half
        else:
            d = e = half
        a, fa = b, fb
        b += d if abs(d) > tol else math.copysign(tol, half)
        fb = f(b)
    raise ValueError("root finder did not converge")
