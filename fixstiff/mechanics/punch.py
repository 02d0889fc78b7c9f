"""A rigid flat rectangular punch on an elastic half-space (docs/equations.md "Rectangular
pads"): its normal and two tilting stiffnesses and the edge-lift levers, by boundary-element
collocation of the Boussinesq integral equation.

A rigid punch over the region A pressed in by a rigid-body displacement
``w(x, y) = delta + theta_1 y - theta_2 x`` of its face has the pressure p that solves

    w(x) = 1 / (pi E*) int_A p(xi) / |x - xi| dA(xi)      (x in A)

(Johnson, *Contact Mechanics*, 1985, eq. 3.19 with the combined modulus of eq. 4).  The
rectangle is cut into cells of uniform pressure, graded towards its edges (where p has its
inverse-square-root singularity), and the equation is collocated at the cell centres; the
integral of ``1/r`` over a cell is Love's closed form (``_love``).  The three loadings are
even or odd about the rectangle's two axes, so one quarter is solved with its mirror
images folded in.  Two grids, m and 2m cells per half-side, are extrapolated (Richardson,
the error being O(m^-2)).  The same code on a disk converges to Boussinesq's ``2 a E*``
and ``4/3 E* a^3`` (tests/test_rect_pads.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

#: Cells per half-side of the coarse grid; the fine grid has twice as many.  The
#: extrapolated factors agree with a 24/48 extrapolation to 1.5e-4 with 8 cells, 4.3e-5
#: with 12, 7.7e-5 with 10 (aspect 0.1 to 1, measured); 10 costs about half a second per
#: aspect ratio (cached), and tests/test_rect_pads.py checks it against a 16/32
#: extrapolation to 1e-4.
PUNCH_CELLS = 10


@dataclass(frozen=True)
class PunchFactors:
    """Dimensionless stiffnesses of a rigid rectangle of half-sides 1 (along x) and
    ``aspect`` (along y) on a half-space of combined modulus E* = 1.

    Attributes
    ----------
    normal : float
        ``k_n / (E* u)`` with u the half-side along x.
    tilt : (2,) float
        ``k_t / (E* u^3)`` about x (the lever is y) and about y (the lever is x).
    lever : (M, 2) float
        Edge-lift levers of the cells along the quarter's two outer edges (u = 1):
        per unit force and unit moment about x (column 0) and about y (column 1), the
        moment's pressure over the force's, ``(p_t / k_t) / (p_n / k_n)`` [1/u]; the edge
        of a cell stays pressed while ``|M_1| lever_0 + |M_2| lever_1 <= F``.
    """

    normal: float
    tilt: np.ndarray
    lever: np.ndarray


def _love(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """``int_0^X int_0^Y dx dy / sqrt(x^2 + y^2)`` (Love 1929), odd in X and in Y:
    ``|X| asinh(|Y|/|X|) + |Y| asinh(|X|/|Y|)`` with the sign of XY (0 on the axes)."""
    ax, ay = np.abs(X), np.abs(Y)
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero side: that term is 0
        t1 = np.where(ax > 0, ax * np.arcsinh(ay / np.where(ax > 0, ax, 1.0)), 0.0)
        t2 = np.where(ay > 0, ay * np.arcsinh(ax / np.where(ay > 0, ay, 1.0)), 0.0)
    return np.sign(X) * np.sign(Y) * (t1 + t2)


def _graded(m: int) -> np.ndarray:
    """Cell edges on [0, 1], refined towards 1 as ``sin(pi t / 2)`` (the edge's cells
    O(m^-2) wide, where the pressure is singular)."""
    return np.sin(0.5 * np.pi * np.linspace(0.0, 1.0, m + 1))


def _influence_grid(ex: np.ndarray, ey: np.ndarray) -> dict[tuple[int, int], np.ndarray]:
    """:func:`_influence_cells` of the quarter's tensor grid with edges ``ex`` x ``ey``
    (ascending from 0; cells in C order): Love's function once per collocation point and
    node of the mirrored grid, each cell's integral the difference of its four corners."""
    mx, my = len(ex) - 1, len(ey) - 1
    X, Y = np.r_[-ex[:0:-1], ex], np.r_[-ey[:0:-1], ey]  # the whole rectangle's nodes
    cx = np.repeat(0.5 * (ex[:-1] + ex[1:]), my)
    cy = np.tile(0.5 * (ey[:-1] + ey[1:]), mx)
    G = _love(X[None, :, None] - cx[:, None, None], Y[None, None, :] - cy[:, None, None])
    cell = (G[:, 1:, 1:] - G[:, :-1, 1:] - G[:, 1:, :-1] + G[:, :-1, :-1]) / np.pi
    i = np.arange(mx)
    j = np.arange(my)
    out = {}
    for sx in (1, -1):
        for sy in (1, -1):
            ix = mx + i if sx > 0 else mx - 1 - i  # the mirrored cell in the whole grid
            iy = my + j if sy > 0 else my - 1 - j
            out[sx, sy] = cell[:, ix[:, None], iy[None, :]].reshape(len(cx), -1)
    return out


def _influence_cells(x1, x2, y1, y2) -> dict[tuple[int, int], np.ndarray]:
    """Collocation matrices of a quarter's cells (edges (M,) each): entry (i, j) of matrix
    (sx, sy) is ``1/pi`` times the integral of ``1/r`` from cell i's centre over cell j
    mirrored by (sx, sy)."""
    cx, cy = 0.5 * (x1 + x2), 0.5 * (y1 + y2)
    out = {}
    for sx in (1, -1):
        for sy in (1, -1):
            xa, xb = (x1, x2) if sx > 0 else (-x2, -x1)
            ya, yb = (y1, y2) if sy > 0 else (-y2, -y1)
            dx_a, dx_b = xa[None, :] - cx[:, None], xb[None, :] - cx[:, None]
            dy_a, dy_b = ya[None, :] - cy[:, None], yb[None, :] - cy[:, None]
            out[sx, sy] = (
                _love(dx_b, dy_b) - _love(dx_a, dy_b) - _love(dx_b, dy_a) + _love(dx_a, dy_a)
            ) / np.pi
    return out


def solve_quarter(x1, x2, y1, y2, grid=None) -> tuple[np.ndarray, np.ndarray]:
    """Solve the punch on a doubly symmetric region given by its quarter's cells
    (x, y >= 0; edges (x1, x2, y1, y2), (M,) each), E* = 1; ``grid`` = (ex, ey): the
    cells are that tensor grid's (a faster influence, :func:`_influence_grid`).

    Returns
    -------
    stiffness : (3,) float
        Force per unit approach, moments about x and about y per unit tilt.
    pressure : (3, M) float
        The cells' pressures of the three loadings (unit approach, unit tilts).
    """
    x1, x2, y1, y2 = (np.asarray(a, float) for a in (x1, x2, y1, y2))
    cx, cy = 0.5 * (x1 + x2), 0.5 * (y1 + y2)
    area = (x2 - x1) * (y2 - y1)
    M = _influence_cells(x1, x2, y1, y2) if grid is None else _influence_grid(*grid)
    # (parity about x = 0, parity about y = 0, the face's displacement, the lever)
    loadings = ((1, 1, np.ones_like(cx)), (1, -1, cy), (-1, 1, cx))
    stiffness, pressure = np.empty(3), np.empty((3, cx.size))
    for n, (px, py, w) in enumerate(loadings):
        A = sum((px if sx < 0 else 1) * (py if sy < 0 else 1) * Ms for (sx, sy), Ms in M.items())
        p = np.linalg.solve(A, w)
        pressure[n] = p
        stiffness[n] = 4.0 * np.sum(p * area * w)  # four quarters; w is also the lever
    return stiffness, pressure


def _rectangle(aspect: float, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ex, ey = _graded(m), aspect * _graded(m)
    X1, Y1 = np.meshgrid(ex[:-1], ey[:-1], indexing="ij")
    X2, Y2 = np.meshgrid(ex[1:], ey[1:], indexing="ij")
    k, p = solve_quarter(X1.ravel(), X2.ravel(), Y1.ravel(), Y2.ravel(), grid=(ex, ey))
    i, j = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
    edge = ((i == m - 1) | (j == m - 1)).ravel()
    return k, p, edge


@lru_cache(maxsize=64)
def rectangle_factors(aspect: float) -> PunchFactors:
    """:class:`PunchFactors` of the rectangle of half-sides 1 and ``aspect`` (0 < aspect),
    extrapolated from PUNCH_CELLS and 2 PUNCH_CELLS cells per half-side."""
    m = PUNCH_CELLS
    k_lo, _, _ = _rectangle(aspect, m)
    k_hi, p, edge = _rectangle(aspect, 2 * m)
    k = k_hi + (k_hi - k_lo) / 3.0  # Richardson: error O(m^-2)
    per_force = p[0, edge] / k_hi[0]
    lever = np.stack([p[1, edge] / k_hi[1], p[2, edge] / k_hi[2]], axis=1) / per_force[:, None]
    return PunchFactors(float(k[0]), k[1:].copy(), lever)


def rectangular_pad(
    width: float, height: float, E_star: float
) -> tuple[float, np.ndarray, np.ndarray]:
    """A rigid ``width`` x ``height`` [m] pad on a face of combined modulus ``E_star`` [Pa]:
    ``(k_n [N/m], k_t (2,) [N·m/rad] about the width's and the height's direction,
    levers (M, 2) [1/m])``.  The tilt about the width's direction (axis 1) has the
    height as its lever.  Scaling: ``k_n = E* u f_n``, ``k_t = E* u^3 f_t`` with u the
    half-width; the levers go as 1/u."""
    u = 0.5 * width
    f = rectangle_factors(float(height / width))
    return E_star * u * f.normal, E_star * u**3 * f.tilt, f.lever / u


def tilt_margin(lever: np.ndarray, force: float, moments: np.ndarray) -> float:
    """``1 - max_cells (|M_1| lever_0 + |M_2| lever_1) / F`` of one rectangular pad
    (moments (2,) [N·m] about its two axes): the least ratio of the edge pressure to the
    force's own over the pad's edge; < 0: an edge lifts."""
    if not force > 0:
        return -np.inf
    return float(1.0 - np.max(lever @ np.abs(moments)) / force)
