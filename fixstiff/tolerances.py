"""Every numerical tolerance fixstiff uses, in one documented place.

All tolerances are *relative*: they compare dimensionless numbers (scaled stiffness
matrices of Section V of the paper, normalised forces, lengths over a part size) so they
do not depend on units or on the size of the part.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    """Tolerances of the analysis.

    Attributes
    ----------
    eig_zero : float
        An eigenvalue of a scaled stiffness matrix (K~ or K~1, Section V-A) counts as zero
        when its magnitude is at most ``eig_zero * max(||K~1||, ||K~||)``.  Curvature terms
        are of order delta_c / l_c (>= 1e-8 for any real preload), round-off of order
        1e-15, so 1e-11 separates the two by three decades on each side.
    eig_degenerate : float
        Scaled eigenvalues within ``eig_degenerate * max |lambda|`` of each other are one
        (degenerate) eigenvalue: the softest mode is then described canonically
        (:func:`fixstiff.mechanics.stability.softest_vector`), not by ``eigh``'s round-off
        basis.  Equal stiffnesses by symmetry agree to ~1e-15; distinct modes of real
        fixtures differ by far more than 1e-9.
    marginal : float
        A stable grasp whose smallest scaled eigenvalue is below ``marginal`` is reported
        as near-marginal (a warning, not a different class).
    rank : float
        Relative singular-value threshold for the rank and null space of the (scaled)
        unit-wrench matrix in the preload distribution (Lemma 4.2).
    locating_rank : float
        Rank of the locating Jacobian (docs/equations.md, "Locating accuracy"): a singular
        value of the scaled Jacobian ``J diag(I, I/l_c)`` counts as zero when it is at most
        ``locating_rank`` times the largest.  An exactly singular layout (a missing
        locator, two locators on one line of action, three rest buttons in a line) gives
        round-off, ~1e-16; a real layout's smallest singular value is of the order of its
        locator spacing over l_c (>= 1e-3 for buttons a thousandth of the part apart):
        1e-9 is six decades from either.  Below it a locator error of 1 um would move the
        part by more than 1 km: not a location.
    force_positive : float
        A normalised force gamma_i at or below ``force_positive`` is not a positive
        contact force: the grasp has no equilibrium with all fingers pushing.
    equilibrium_residual_warn, equilibrium_residual_error : float
        Measured forces: residual wrench ``||W F + w_g||`` (torques over l_c) relative
        to the sum of forces.  Above ``warn`` a warning, above ``error`` an error.
    on_surface : float
        A fixel point may be at most ``on_surface * l_c`` from the part's surface
        (analytic shapes and meshes); farther is refused with the distance named.
    unit_normal : float
        A normal given in a fixture file must have ``| |N| - 1 | <= unit_normal``.
    hertz_size_ratio : float
        Hertz validity: the major semi-axis ``a`` must be at most this fraction of every
        principal radius of both bodies and of ``l_c``.  Stricter than the paper, whose
        Table I accepts ``sqrt(ab)/r_A <= 0.08`` and ``sqrt(ab)/l_c <= 0.24``
        (docs/equations.md, E5: its "a" is sqrt(ab)); the major axis is what runs into an
        edge or a change of curvature.
    line_size_ratio : float
        Half-space validity of a line contact (docs/equations.md "Line contacts"): the
        two-dimensional Hertz half-width b must be at most this fraction of the smaller
        radius of the two bodies (Johnson, *Contact Mechanics*, sec. 4.1: the contact
        small against the bodies' radii; a pin in a hole of nearly its size widens b as
        ``sqrt(R_rel)`` while the hole's radius stays); the point contacts' 0.1
        (``hertz_size_ratio``).  Beyond it a warning names the contact.
    eccentricity_xtol : float
        Relative tolerance of the root finder that solves eq. (3) for the eccentricity.
    tangent_operator : float
        A curvature matrix counts as acting on the tangent plane alone (``L N = 0``,
        symmetric) within this fraction of its norm; the kernel then evaluates eqs.
        (9)-(10) in a tangent basis (docs/equations.md "Overlap Hessians in a tangent
        basis").  Round-off of a projected matrix is ~1e-16; a larger residual means a
        curvature with a normal part, which eq. (9) as written handles.
    mesh_flat : float
        A principal curvature fitted on a mesh with ``|kappa| * l_c <= mesh_flat`` (a radius
        beyond 1000 part sizes) is reported as flat (radius ``inf``).
    mesh_sharp_angle : float [deg]
        Mesh edges whose two faces' normals differ by more than this are sharp edges
        (a circle needs at least 12 facets to count as smooth).
    mesh_edge_clearance : float
        A mesh contact closer than ``mesh_edge_clearance * l_c`` to a sharp edge, a corner
        or an open edge is refused: a Hertz contact there is not smooth.
    mesh_merge : float
        Mesh vertices closer than ``mesh_merge`` times the bounding-box diagonal are one
        vertex.  CAD exports round the shared corners of adjacent faces separately (a
        hole rim at z = -2.7e-16 on one face, 0 on the next): double round-off is
        ~1e-16 relative, so 1e-9 merges it with seven decades to spare, and stays six
        decades below the shortest edge of a 1M-face mesh (~1e-3 of the diagonal).
    mesh_noise : float
        A mesh is noisy at a contact when the most flexible height fit's (degree 4 on the
        smallest neighbourhood, :mod:`fixstiff.geometry.mesh.fit`) largest Hessian
        standard error, estimated from its residual, exceeds ``mesh_noise`` times its
        largest Hessian entry (or ``1 / l_c``) -- its curvature is uncertain by more than
        1 % -- and that residual is noise, not misfit (it does not grow with the radius,
        ``fit.NOISE_GROWTH``).  The neighbourhood is then chosen among larger degree-4
        fits (``fit.NOISY_CANDIDATES``).  Exact tessellations: at most 2e-3 (housing,
        icosphere-4/5 ellipsoids, 20k-face torus); 0.02 % vertex noise: 1.3e-2 to 0.2
        (icosphere 4 and 5).  Icosphere 3 and coarser (a neighbourhood spanning a radian)
        reach 7e-2 from misfit, and a few of their contacts take the noisy fits.
    cad_flat : float
        An exact (CAD) principal curvature with ``|kappa| * l_c <= cad_flat`` is round-off
        of a flat direction (a radius beyond 1e10 part sizes) and is reported as ``inf``.
    cad_smooth : float
        Two CAD faces meet smoothly at an edge point (no edge to a contact: a seam, a split
        of one surface) when their unit normals differ by at most ``cad_smooth`` and their
        curvature matrices by at most ``cad_smooth * max(|L|, 1 / l_c)``.
    """

    eig_zero: float = 1e-11
    eig_degenerate: float = 1e-9
    marginal: float = 1e-3
    rank: float = 1e-9
    locating_rank: float = 1e-9
    force_positive: float = 1e-9
    equilibrium_residual_warn: float = 1e-6
    equilibrium_residual_error: float = 1e-2
    on_surface: float = 1e-3
    unit_normal: float = 1e-3
    hertz_size_ratio: float = 0.1
    line_size_ratio: float = 0.1
    eccentricity_xtol: float = 1e-14
    tangent_operator: float = 1e-12
    mesh_flat: float = 1e-3
    mesh_sharp_angle: float = 30.0
    mesh_edge_clearance: float = 1e-2
    mesh_merge: float = 1e-9
    mesh_noise: float = 1e-2
    cad_flat: float = 1e-10
    cad_smooth: float = 1e-6


DEFAULT = Tolerances()
