"""Local surface fits on a mesh: weighted least-squares height polynomials in the tangent
frame of the contact, chosen among several degrees and radii by Lepski's rule.  Where
the mesh is noisy (:func:`noise_level`) the neighbourhood grows with the noise: degree-4
fits on up to 7.5 times the radius (:data:`NOISY_CANDIDATES`), the curvature's chosen by
:func:`goldenshluger_lepski`, the normal's by :func:`lepski` on the slope.

Normal, principal curvatures and directions follow from the fitted height function's
first and second fundamental forms (:meth:`PartMesh._surface_point`).
"""

from __future__ import annotations

import functools
import math

import numpy as np

#: Vertices the smallest fit neighbourhood must hold (before the normal filter).
MIN_VERTICES = 30
#: Neighbourhood radius at least this many shortest edges of the closest face.
MIN_EDGES = 3.0
#: Faces whose normal is farther than this from the closest face's stay out of the fit [deg].
NORMAL_WINDOW_DEG = 45.0
#: Candidate fits: (polynomial degree, neighbourhood radius over the base radius), from the
#: most flexible (least bias, most noise) to the smoothest (least noise, most bias).
FIT_CANDIDATES: tuple[tuple[int, float], ...] = (
    (4, 1.0),
    (4, 1.5),
    (3, 1.5),
    (2, 1.7),
    (2, 2.7),
)
#: Candidate fits on a noisy mesh (``Tolerances.mesh_noise``): degree 4 on growing
#: neighbourhoods.  Its bias stays ~0.1 % of the curvature out to 2.2 base radii on an
#: exact icosphere-5 ellipsoid (degree 2-3 are biased by 1-4 % from 1.5 base radii), while
#: the Hessian's noise falls as radius^-3 (radius^-2 from the lever, radius^-1 from the
#: vertex count); Lepski's rule stops where the bias shows.
NOISY_CANDIDATES: tuple[tuple[int, float], ...] = tuple(
    (4, f) for f in (1.0, 1.5, 2.2, 3.3, 5.0, 7.5)
)
#: Lepski's rule: two fits agree when their second derivatives differ by at most this many
#: combined standard errors.
AGREEMENT_SIGMAS = 4.0
#: A curvature within this many standard errors of zero is reported flat.
FLAT_SIGMAS = 3.0
#: Neighbouring faces whose normals' cosine is within this of 1 are coplanar.
PLANAR_COS = 1e-10


def frame(n: np.ndarray) -> np.ndarray:
    """Two unit tangent vectors (2, 3) orthogonal to ``n``."""
    from fixstiff.geometry.surface import tangent_basis

    return tangent_basis(n)


def _monomials(degree: int) -> list[tuple[int, int]]:
    return [(i, d - i) for d in range(degree + 1) for i in range(d, -1, -1)]


@functools.cache
def _terms(degree: int) -> tuple[list[tuple[int, int]], np.ndarray, np.ndarray]:
    """The monomials of one degree, their total degrees and the Jacobian (3, p) of the
    unit-radius Hessian (f_ss, f_st, f_tt) in the coefficients."""
    terms = _monomials(degree)
    idx = {t: k for k, t in enumerate(terms)}
    jac = np.zeros((3, len(terms)))
    jac[0, idx[(2, 0)]], jac[1, idx[(1, 1)]], jac[2, idx[(0, 2)]] = 2.0, 1.0, 2.0
    deg = np.array([i + j for i, j in terms])
    jac.flags.writeable = deg.flags.writeable = False  # shared by every call
    return terms, deg, jac


def _pinv_svd(design: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``numpy.linalg.pinv(design)`` (p, rows) by the same operations, bit for bit (its
    default cutoff, 1e-15 of the largest singular value), and the left singular vectors
    (rows, r) of the r singular values it keeps."""
    u, sv, vt = np.linalg.svd(design, full_matrices=False)
    large = sv > 1e-15 * np.amax(sv, axis=-1, keepdims=True)
    sv = np.divide(1, sv, where=large, out=sv)
    sv[~large] = 0
    return np.matmul(np.transpose(vt), np.multiply(sv[..., np.newaxis], np.transpose(u))), u[
        :, large
    ]


def residual_trace(u: np.ndarray, wts: np.ndarray) -> float:
    """``tr(M^T W M)`` of a weighted fit's residual operator ``M = I - A P`` in O(n r^2),
    without the n x n matrix and without ``P`` (docs/equations.md "Mesh fits: the residual's
    trace without the hat matrix").

    With the (ridged) design ``[S A; R] = U Sigma V^T`` (``S = W^(1/2)``) and ``U_1`` its
    first n rows (the kept singular values' columns), ``A P = S^-1 U_1 U_1^T S``, so
    ``tr(M^T W M) = tr W - 2 sum_i w_i |u_i|^2 + tr(K U_1^T W U_1)``, ``K = U_1^T U_1``.
    Every term is built of orthonormal columns: no cancellation grows with the design's
    condition (expanding ``I - A P`` through ``P`` loses ~cond * eps).

    Parameters
    ----------
    u : (n, r) float
        ``U_1``.
    wts : (n,) float
        The weights ``w_i``.
    """
    g = u.T @ (u * wts[:, None])  # U_1^T W U_1, whose trace is sum_i w_i |u_i|^2
    return float(wts.sum() - 2.0 * np.trace(g) + np.vdot(u.T @ u, g))


def fit_height(local: np.ndarray, r: np.ndarray, degree: int, radius: float) -> dict | None:
    """Weighted least-squares height fit ``h(u, v)`` of one degree on one neighbourhood.

    Parameters
    ----------
    local : (n, 3) float [m]
        Vertices in the local frame (u, v, h), origin at the contact.
    r : (n,) float [m]
        Their distances from the contact.
    degree : int
    radius : float [m]
        Neighbourhood radius; Gaussian weights with standard deviation radius / 2.

    Returns
    -------
    dict or None
        ``gradient`` (2,), ``gradient_cov`` (2, 2), ``hessian`` (3,) [1/m] (h_uu, h_uv,
        h_vv), ``hessian_cov`` (3, 3) [1/m^2],
        ``offset`` [m], ``residual`` [m], ``radius``, ``n_vertices``, ``degree``, ``sigma``
        (largest Hessian standard error); None if the neighbourhood is too small.
    """
    inside = r <= radius
    terms, deg, jac0 = _terms(degree)
    n, p = int(inside.sum()), len(terms)
    if n < p + 5:
        return None
    s = local[inside] / radius  # dimensionless: coefficients of similar size
    wts = np.exp(-2.0 * (r[inside] / radius) ** 2)
    # each power of u and v once (the same operations on the same views as one power per
    # monomial: the same bits)
    su = [s[:, 0] ** i for i in range(degree + 1)]
    sv = [s[:, 1] ** j for j in range(degree + 1)]
    design = np.empty((n + p, p))
    a = np.empty((n, p))
    for k, (i, j) in enumerate(terms):
        np.multiply(su[i], sv[j], out=a[:, k])
    sw = np.sqrt(wts)
    # tiny ridge growing with the degree: pins coefficients the data cannot see (CAD
    # cylinders have vertices on two rims only) to zero, i.e. to "straight" there
    ridge = np.where(deg >= 2, 1e-6 * math.sqrt(wts.sum()) * 10.0 ** (deg - 2), 0.0)
    np.multiply(a, sw[:, None], out=design[:n])
    design[n:] = np.diag(ridge)
    full, u = _pinv_svd(design)
    pinv = full[:, :n] * sw  # coefficients = pinv @ h
    coef = pinv @ s[:, 2]
    resid = s[:, 2] - a @ coef
    # unbiased noise variance of a weighted fit: E[r^T W r] = var * tr(M^T W M), M = I - A P,
    # from the design's singular vectors, no n x n matrix (:func:`residual_trace`)
    gram = pinv @ pinv.T
    rss = float(wts @ resid**2)
    var = rss / residual_trace(u[:n], wts)
    cov = var * gram
    # h = radius * f(u / radius, v / radius): h_uu = f_ss / radius etc.
    jac = jac0 / radius
    hess = jac @ coef
    hcov = jac @ cov @ jac.T
    return {
        # h_u = f_s: slopes are scale-free (terms 1 and 2 are u and v)
        "gradient": (float(coef[1]), float(coef[2])),
        "gradient_cov": cov[1:3, 1:3].copy(),
        "hessian": tuple(hess.tolist()),
        "hessian_cov": hcov,
        "sigma": float(np.sqrt(np.max(np.diag(hcov)))),
        "offset": float(coef[0] * radius),
        "residual": math.sqrt(rss / float(wts.sum())) * radius,
        "radius": float(radius),
        "n_vertices": n,
        "degree": degree,
    }


def lepski(fits: list[dict], key: str = "hessian") -> dict:
    """Lepski's rule: walking from the most flexible fit to the smoothest, the last fit
    whose ``key`` (``"hessian"`` or ``"gradient"``) agrees with every more flexible one
    within their standard errors (``key + "_cov"``).

    Residuals hold model misfit as well as noise, so a smooth fit that is biased on an
    exact mesh disagrees with the (nearly exact) flexible fits and is not taken, while on
    a noisy mesh the flexible fits' large errors let the smooth fit through."""
    chosen = fits[0]
    for k, cand in enumerate(fits[1:], start=1):
        hk, vk = np.array(cand[key]), np.diag(cand[key + "_cov"])
        agrees = all(
            np.all(
                np.abs(hk - np.array(f[key]))
                <= AGREEMENT_SIGMAS * np.sqrt(vk + np.diag(f[key + "_cov"]))
            )
            for f in fits[:k]
        )
        if not agrees:
            break
        chosen = cand
    return chosen


#: Goldenshluger-Lepski selection on noisy meshes: differences within this many combined
#: standard errors are noise, and a fit's noise counts at this many standard errors.
#: 3 beats 2 and 4 on the noisy ellipsoids of ``benchmarks/bench_curvature_noise.py``.
GL_SIGMAS = 3.0


def goldenshluger_lepski(fits: list[dict]) -> dict:
    """The fit minimising a bias bound plus its noise (Goldenshluger and Lepski, "Bandwidth
    selection in kernel density estimation", Ann. Statist. 39(3), 2011).

    Fit k's bias is bounded by how far its Hessian is from every more flexible fit's
    beyond their combined noise, ``A_k = max_{j<k} max(|H_k - H_j| - c sqrt(v_k + v_j))+``
    (per component), its noise by ``c max sqrt(v_k)``; the fit minimising ``A_k + c max
    sqrt(v_k)`` (``c`` = :data:`GL_SIGMAS`) is taken.  Unlike :func:`lepski`'s walk, one
    chance disagreement among many noisy flexible fits does not stop the neighbourhood's
    growth: it only adds its excess to the score."""
    hess = [np.array(f["hessian"]) for f in fits]
    var = [np.diag(f["hessian_cov"]) for f in fits]
    best, best_score = fits[0], math.inf
    for k, fit in enumerate(fits):
        bias = max(
            [0.0]
            + [
                float(np.max(np.abs(hess[k] - hess[j]) - GL_SIGMAS * np.sqrt(var[k] + var[j])))
                for j in range(k)
            ]
        )
        score = bias + GL_SIGMAS * math.sqrt(float(var[k].max()))
        if score < best_score:
            best, best_score = fit, score
    return best


#: A residual that grows by less than this factor from the smallest degree-4 fit to the
#: next (1.5 times the radius) is noise: noise leaves the residual unchanged (1.0-2.2 on
#: noisy ellipsoids), while the misfit of an exact tessellation grows as radius^5
#: (1.5^5 = 7.6; 3.7-53 on clean icosphere-4/5 ellipsoids, the housing, a 20k-face torus
#: and a capsule; down to 1.7 on an icosphere 3 and 2.6 on a 2k-face torus, whose
#: smallest neighbourhoods span most of a radian).
NOISE_GROWTH = 2.5


def noise_level(fits: list[dict], length: float) -> float:
    """The relative curvature noise of a contact's fits, 0 when their residual is misfit.

    The most flexible fit's largest Hessian standard error (from its residual) over its
    largest Hessian entry (at least ``1 / length``), when its residual grows by less than
    :data:`NOISE_GROWTH` to the next degree-4 fit; compared with ``Tolerances.mesh_noise``.

    Parameters
    ----------
    fits : list of dict
        :func:`fit_height` results of :data:`FIT_CANDIDATES`, most flexible first.
    length : float [m]
        The part's characteristic length (a flat patch is compared with ``1 / length``).
    """
    flexible = [f for f in fits if f["degree"] == 4]
    if len(flexible) < 2 or flexible[1]["residual"] >= NOISE_GROWTH * flexible[0]["residual"]:
        return 0.0
    f = flexible[0]
    return f["sigma"] / max(float(np.abs(f["hessian"]).max()), 1.0 / length)


def curvature_sigma(hcov: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """Standard errors (2,) [1/m] of the principal curvatures ``c^T H c`` (first order)."""
    out = []
    for c in coef.T:
        g = np.array([c[0] ** 2, 2 * c[0] * c[1], c[1] ** 2])
        out.append(math.sqrt(max(0.0, float(g @ hcov @ g))))
    return np.array(out)


#: The neighbourhood's faces are a faceted cylinder when the smallest eigenvalue of their
#: normals' scatter matrix is below this fraction of the middle one (the normals' spread
#: along the axis under 1e-3 of their spread around it; float32 corners of a CAD export
#: leave ~1e-9 here).
CYLINDER_AXIS = 1e-6
#: ... and their vertices, seen along the axis, lie on one circle to this fraction of its
#: radius (CAD tessellations put the vertices on the surface; noisy meshes fail this and
#: are fitted by the height polynomials).
CYLINDER_RESIDUAL = 1e-4


def fit_cylinder(normals: np.ndarray, points: np.ndarray, x: np.ndarray) -> dict | None:
    """A circular cylinder through the neighbourhood of a contact, or None.

    A CAD cylinder is tessellated as long strips whose vertices all lie on the two rims:
    a height polynomial then sees the surface only along two lines and its curvature is
    off by ~15 % (every vertex is far along the axis).  The facets themselves say what
    the surface is: their normals are all perpendicular to the axis (the null direction
    of their scatter matrix), and the vertices project along the axis onto a circle,
    fitted here by algebraic least squares (Kasa, IEEE Trans. Instrum. Meas. 25(1),
    1976; exact for points on a circle).

    Parameters
    ----------
    normals : (k, 3) float
        Unit outward normals of the neighbourhood's faces.
    points : (n, 3) float [m]
        Their vertices.
    x : (3,) float [m]
        The contact (closest point on the mesh).

    Returns
    -------
    dict or None
        ``axis`` (3,), ``centre`` (3,) [m] (the axis point nearest ``x``), ``radius`` [m],
        ``residual`` [m] (rms distance of the vertices from the circle), ``span`` [m]
        (farthest vertex from ``x``); None when the faces are not a faceted cylinder.
    """
    if len(normals) < 3:
        return None
    lam, vec = np.linalg.eigh(normals.T @ normals)
    if lam[0] > CYLINDER_AXIS * lam[1]:
        return None
    axis, plane = vec[:, 0], vec[:, 1:].T
    q = (points - x) @ plane.T  # (n, 2): along the axis every vertex projects onto a circle
    design = np.column_stack([2.0 * q, np.ones(len(q))])
    if len(q) < 4 or np.linalg.matrix_rank(design) < 3:
        return None
    sol = np.linalg.lstsq(design, np.einsum("ij,ij->i", q, q), rcond=None)[0]
    centre2, c = sol[:2], sol[2]
    radius = math.sqrt(max(c + float(centre2 @ centre2), 0.0))
    if radius == 0.0:
        return None
    residual = float(np.sqrt(np.mean((np.linalg.norm(q - centre2, axis=1) - radius) ** 2)))
    if residual > CYLINDER_RESIDUAL * radius:
        return None
    return {
        "primitive": "cylinder",
        "axis": axis,
        "centre": x + centre2 @ plane,
        "radius": radius,
        "slope": 0.0,
        "residual": residual,
        "span": float(np.linalg.norm(points - x, axis=1).max()),
    }


#: A faceted cone: the tips of its face normals lie on a plane (a circle on the unit
#: sphere around the axis) to this fraction of their spread in it (the variance ratio).
CONE_PLANE = 1e-6
#: ... and spread over at least this angle around the axis [deg]: a small patch of any
#: smooth surface has a nearly planar normal image, a cone's stays exactly planar.
CONE_SPREAD_DEG = 10.0


def fit_cone(normals: np.ndarray, points: np.ndarray, x: np.ndarray) -> dict | None:
    """A circular cone through the neighbourhood of a contact, or None.

    The strip tessellation of a conical face (a countersink, a tapered seat) has the
    same defect as a cylinder's (:func:`fit_cylinder`).  The facets of a regularly
    tessellated cone are congruent, so the tips of their normals lie on a circle around
    the axis: the axis is the smallest eigenvector of their centred scatter.  (Their
    angle to the axis is not the cone's: a facet is a chord plane.)  The vertices lie on
    the cone: seen along the axis they are on circles about one centre ``c``, fitted as
    ``|q|^2 = 2 c.q + g(h)`` with ``g`` a quadratic in the height ``h`` along the axis
    (the Kasa fit of :func:`fit_cylinder`, one circle per height), and their distances
    ``rho = |q - c|`` from the axis are a line ``rho0 + k h``.

    Returns
    -------
    dict or None
        As :func:`fit_cylinder`, with ``radius`` the distance ``rho0`` [m] from the axis
        to the surface at the contact's height and ``slope`` ``k = d rho / d h``.
    """
    if len(normals) < 4:
        return None
    mean = normals.mean(axis=0)
    lam, vec = np.linalg.eigh((normals - mean).T @ (normals - mean))
    if lam[1] <= 0.0 or lam[0] > CONE_PLANE * lam[1]:
        return None
    axis, plane = vec[:, 0], vec[:, 1:].T
    around = normals @ plane.T  # the normals' directions around the axis
    around /= np.linalg.norm(around, axis=1)[:, None]
    centre_dir = around.mean(axis=0)
    centre_dir /= np.linalg.norm(centre_dir)
    spread = 2.0 * math.degrees(math.acos(min(1.0, float((around @ centre_dir).min()))))
    if spread < CONE_SPREAD_DEG:
        return None
    rel = points - x
    q, h = rel @ plane.T, rel @ axis
    scale = float(np.abs(h).max()) or 1.0
    design = np.column_stack([2.0 * q, np.ones(len(q)), h / scale, (h / scale) ** 2])
    if len(q) < 6 or np.linalg.matrix_rank(design[:, :4]) < 4:  # two heights at least
        return None
    centre2 = np.linalg.lstsq(design, np.einsum("ij,ij->i", q, q), rcond=None)[0][:2]
    rho = np.linalg.norm(q - centre2, axis=1)
    (rho0, slope), *_ = np.linalg.lstsq(np.column_stack([np.ones(len(h)), h]), rho, rcond=None)
    if rho0 <= 0.0:
        return None
    residual = float(np.sqrt(np.mean((rho - rho0 - slope * h) ** 2)))
    if residual > CYLINDER_RESIDUAL * rho0:
        return None
    return {
        "primitive": "cone",
        "axis": axis,
        "centre": x + centre2 @ plane,
        "radius": float(rho0),
        "slope": float(slope),
        "residual": residual,
        "span": float(np.linalg.norm(points - x, axis=1).max()),
    }
