"""Stiffness functions F = f(delta) of Section III (eq. 2), vectorised over contacts.

Every model fixstiff offers is a power law ``F = c * delta**p``:

* linear spring (Example 1): ``p = 1``, ``c = kappa`` [N/m];
* Hertz point contact (eq. 4): ``p = 3/2``, ``c = 4/3 beta(e) E* sqrt(r_e)``
  (the coefficient comes from :mod:`fixstiff.hertz`);
* power law (Kao's soft fingertips, Section VI): any ``p >= 1``, ``c`` [N/m^p].

so one small class serves them all, with arrays ``c`` and ``p`` of one entry per contact.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fixstiff.errors import ContactError


@dataclass(frozen=True)
class StiffnessLaw:
    """Power-law stiffness functions of k contacts.

    Attributes
    ----------
    c : (k,) float [N/m^p]
        Coefficients.
    p : (k,) float
        Exponents (>= 1).
    """

    c: np.ndarray
    p: np.ndarray
    _pc: np.ndarray = field(init=False, repr=False, compare=False)
    _p_minus_1: np.ndarray = field(init=False, repr=False, compare=False)
    _inv_p: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        c = np.atleast_1d(np.asarray(self.c, dtype=float))
        p = np.asarray(self.p, dtype=float)
        p = p.copy() if p.shape == c.shape else np.broadcast_to(p, c.shape).copy()
        # array methods, not np.all/np.any (their dispatch costs as much as the test)
        if not np.isfinite(c).all() or (c <= 0).any():
            raise ContactError("stiffness coefficient must be finite and > 0", value=c)
        if not np.isfinite(p).all() or (p < 1).any():
            raise ContactError("power-law exponent must be >= 1", value=p, expected="p >= 1")
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "p", p)
        # the exponents' constants, which the kernel would otherwise recompute per call
        object.__setattr__(self, "_pc", p * c)
        object.__setattr__(self, "_p_minus_1", p - 1.0)
        object.__setattr__(self, "_inv_p", 1.0 / p)

    def f(self, delta: np.ndarray) -> np.ndarray:
        """F : (..., k) float [N] -- contact force at overlap ``delta`` [m] (eq. 2)."""
        return self.c * np.asarray(delta, dtype=float) ** self.p

    def df(self, delta: np.ndarray) -> np.ndarray:
        """f' : (..., k) float [N/m] -- contact stiffness ``df/d delta`` (eq. 7)."""
        return self._pc * np.asarray(delta, dtype=float) ** self._p_minus_1

    def finv(self, force: np.ndarray) -> np.ndarray:
        """delta : (..., k) float [m] -- overlap that carries ``force`` [N] (Section IV-A)."""
        return (np.asarray(force, dtype=float) / self.c) ** self._inv_p

    def energy(self, delta: np.ndarray) -> np.ndarray:
        """Elastic energy [J] of each contact, ``int_0^delta f`` (eq. 5)."""
        d = np.asarray(delta, dtype=float)
        return self.c * d ** (self.p + 1.0) / (self.p + 1.0)


def linear(kappa: np.ndarray) -> StiffnessLaw:
    """Linear springs ``F = kappa delta`` (Example 1); kappa : (k,) float [N/m]."""
    return StiffnessLaw(np.asarray(kappa, dtype=float), np.ones(np.size(kappa)))


def power(c: np.ndarray, p: np.ndarray) -> StiffnessLaw:
    """Power law ``F = c delta^p`` (soft fingertips, [36]); c [N/m^p], p >= 1."""
    return StiffnessLaw(np.asarray(c, dtype=float), np.asarray(p, dtype=float))
