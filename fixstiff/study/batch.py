"""Study samples evaluated as a batch: B variants of one fixture through the one kernel.

The variants of a study differ in their geometry (points moved on the part), tip radii,
moduli, preload and loads.  Where all of these can be written as arrays over the batch --
a paper grasp of k = n + 1 Hertz point contacts on a part surface that locates points in
bulk (:meth:`fixstiff.geometry.shapes.Shape.locate_many`), without clamps, gravity,
friction or a per-fixel geometry override -- a block of samples is evaluated at once:

- the moved points are located on the part in one call, the curvature matrices and the
  Hertz laws follow as arrays (:func:`fixstiff.mechanics.hertz.hertz_many`);
- the preload is Lemma 4.2 for every variant (:func:`fixstiff.mechanics.preload.distribute_many`);
- the kernel (:func:`fixstiff.kernel.build`, :func:`fixstiff.kernel.evaluate`,
  :func:`fixstiff.kernel.respond`) takes the variants as its batch axis, and the loads go
  through the same nonlinear solve as ``analyze`` (:func:`fixstiff.response.full_load`);
- the requirements are judged by the vectorised forms of :mod:`fixstiff.check`'s rules.

A sample the batch cannot decide the way ``analyze`` would (a point at a degenerate place
of the surface, an eccentricity off the vectorised branch, a preload that is not an
essential grasp with positive forces, an overlap reaching a tip's radius) is evaluated
alone by :func:`fixstiff.study.evaluate.evaluate_sample`, which names what is wrong.
Every other sample equals that evaluation to round-off (tests/test_study_batch.py).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from fixstiff import check, kernel
from fixstiff.errors import ContactError
from fixstiff.geometry.contacts import ContactSet
from fixstiff.geometry.shapes import Shape
from fixstiff.geometry.surface import curvature_matrix
from fixstiff.linalg import dof_indices
from fixstiff.mechanics.contact_models import StiffnessLaw
from fixstiff.mechanics.deflection import full_twist, point_displacements
from fixstiff.mechanics.hertz import HertzMany, hertz_geometry, hertz_many
from fixstiff.mechanics.overlap import grad_delta, max_tip_curvature
from fixstiff.mechanics.stability import CLASSES
from fixstiff.model import Fixture
from fixstiff.study.evaluate import Measure, blank, column
from fixstiff.tolerances import DEFAULT, Tolerances
from fixstiff.vocabulary import Scatter, TipType

#: The requirement keys the batch judges: check's rules on the stiffness, deflection and
#: Hertz contacts (its first five), the clamping displacement and loads_held; the others
#: need a whole analysis per sample.
RULES = frozenset(check.RULES[:5]) | {"max_clamping_displacement", check.LOADS_HELD}


@dataclass(frozen=True)
class BatchPlan:
    """What a block of samples of one study shares: the nominal contacts and where each
    variable acts.

    Attributes
    ----------
    fixture : Fixture
    cs : ContactSet
        The nominal contacts (k of them).
    l_c : float [m]
        The nominal fixture's (a variant's follows its contacts when ``l_c_follows``).
    l_c_follows : bool
        No ``l_c`` and no part surface: l_c is the farthest contact from the origin
        (:func:`fixstiff.analysis.default_length`), which moves with the points.
    points : (k, 3) float [m]
        The fixels' given points (body frame): a moved point starts from it.
    frames : (k, 2, 3) float
        Tangent directions the point offsets run along.
    moved : (k,) bool
        Fixels whose point is scattered (located again per sample).
    samples : (M, 3) float [m]
        The deflection points all variants share: the part's ``points``, or its surface
        sample points (:func:`fixstiff.analysis.deflection_points`).
    contacts_deflect : bool
        The contact points are deflection points too (the part gives no ``points``).
    yield_pressure : (k,) float [Pa]
        First-yield peak pressure of each contact (NaN: unknown).
    pivot : int
        A paper grasp's contact with the largest nominal force
        (:func:`fixstiff.mechanics.preload.distribute_many`); -1 with clamps.
    gravity : (6,) float [N, N·m] or None
        The part's weight (clamped fixtures).
    tol : Tolerances
    """

    fixture: Fixture
    cs: ContactSet
    l_c: float
    l_c_follows: bool
    points: np.ndarray
    frames: np.ndarray
    moved: np.ndarray
    samples: np.ndarray
    contacts_deflect: bool
    yield_pressure: np.ndarray
    pivot: int
    gravity: np.ndarray | None
    tol: Tolerances


def why_not(fixture: Fixture, requirements: dict, lift_off: bool, variables) -> str:
    """Why a study of ``fixture`` cannot be batched ("" when it can)."""
    fx = fixture.fixels
    surface = fixture.part.surface
    paper = not fixture.clamps
    own = any(f.normal is not None or f.part_radii is not None for f in fx)
    reasons = [
        (fixture.planar, "a planar fixture"),
        (fixture.model != "hertz", f"model {fixture.model}"),
        (surface is not None and own, "a fixel's own normal or radii on a located part"),
        (
            surface is None and fixture.part.points is None and bool(fixture.loads),
            "no deflection points but the contacts",
        ),
        (fixture.forces is not None, "measured forces"),
        (paper and fixture.preload is None, "no total preload"),
        (
            paper and fixture.gravity is not None and bool(fixture.part.mass),
            "gravity on a grasp without clamps",
        ),
        (paper and len(fx) != 7, f"{len(fx)} contacts without clamps (Lemma 4.2 needs 7)"),
        (any(f.tip.kind != TipType.SPHERE for f in fx), "a pad or line contact"),
        (any(f.tip.directions is not None for f in fx), "a tip with its own directions"),
        (any(f.friction is not None for f in fx), "friction"),
        (any(f.tolerance is not None for f in fx), "locating tolerances"),
        (lift_off, "lift-off factors (a root search per sample)"),
        (bool(set(requirements) - set(RULES)), "a requirement judged per analysis"),
    ]
    return next((why for bad, why in reasons if bad), "")


def plan(fixture: Fixture, frames: np.ndarray, variables, tol: Tolerances = DEFAULT) -> BatchPlan:
    """The :class:`BatchPlan` of a study (its fixture passed :func:`why_not`)."""
    from fixstiff.analysis import (
        default_length,
        first_yield_pressure,
        gravity_load,
        part_deflection_points,
        solve_preload,
    )
    from fixstiff.geometry import contacts

    cs = contacts.build(fixture, tol=tol)
    l_c = fixture.l_c or default_length(fixture, cs)
    pivot = -1
    if not fixture.clamps:
        pivot = int(np.argmax(solve_preload(fixture, cs, l_c, tol)[0].forces))
    part = fixture.part
    moved = np.zeros(len(fixture.fixels), bool)
    for v in variables:
        if v.kind == Scatter.POINT:
            moved[v.index] = True
    py = [first_yield_pressure(f.material, fixture.part.material) for f in fixture.fixels]
    return BatchPlan(
        fixture,
        cs,
        float(l_c),
        fixture.l_c is None and part.surface is None,
        np.array([np.asarray(f.point, float) for f in fixture.fixels]),
        np.asarray(frames, float),
        moved,
        part_deflection_points(fixture),
        part.points is None,
        np.array([np.nan if y is None else y for y in py], float),
        pivot,
        gravity_load(fixture),
        tol,
    )


@dataclass(frozen=True)
class Block:
    """A block of evaluated samples.

    Attributes
    ----------
    columns : dict
        Measure name -> (B,) array; rows of ``alone`` are blank.
    alone : (B,) bool
        Samples to be evaluated alone (:func:`fixstiff.study.evaluate.evaluate_sample`).
    """

    columns: dict[str, np.ndarray]
    alone: np.ndarray


def _factors(bp: BatchPlan, variables, values: np.ndarray) -> dict[str, Any]:
    """Per-variant inputs from the sampled values (B, n_variables)."""
    B, k = len(values), len(bp.points)
    fixture = bp.fixture
    points = np.broadcast_to(bp.points, (B, k, 3)).copy()
    tip = np.ones((B, k))
    modulus = np.ones((B, k))
    preload = np.ones(B)
    force = np.ones((B, k))
    loads = np.ones((B, len(fixture.loads)))
    for j, v in enumerate(variables):
        x = values[:, j]
        if v.kind == Scatter.POINT:
            points[:, v.index] += x[:, None] * bp.frames[v.index, v.axis]
        elif v.kind == Scatter.TIP_RADIUS:
            tip[:, v.index] *= x
        elif v.kind == Scatter.MODULUS:
            modulus[:, v.index] *= x
        elif v.kind == Scatter.PRELOAD:
            preload *= x
        elif v.kind == Scatter.LOAD:
            loads[:, v.index] *= x
        elif v.kind == Scatter.FORCE:
            force[:, v.index] *= x
    return dict(points=points, tip=tip, modulus=modulus, preload=preload, force=force, loads=loads)


def _geometry(bp: BatchPlan, points: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Points, normals, part radii and directions of every variant (B, k, ...) -- moved
    points located on the part (in bulk on a sphere or ellipsoid, one by one on other
    parts), or kept in their tangent plane where the fixels give their own geometry --
    and which variants had every point located (B,)."""
    cs, B = bp.cs, len(points)
    surface = bp.fixture.part.surface
    nominal = {
        "point": np.array([sp.point for sp in cs.surface]),
        "normal": cs.N,
        "radii": np.array([sp.radii for sp in cs.surface]),
        "directions": np.array([sp.directions for sp in cs.surface]),
    }
    geo = {key: np.broadcast_to(a, (B,) + a.shape).copy() for key, a in nominal.items()}
    ok = np.ones(B, bool)
    if np.any(bp.moved) and surface is None:  # contacts.explicit_surface: the given point
        geo["point"][:, bp.moved] = points[:, bp.moved]
    elif np.any(bp.moved) and isinstance(surface, Shape):
        got = surface.locate_many(points[:, bp.moved])
        for key in nominal:
            geo[key][:, bp.moved] = getattr(got, key)
        ok &= np.all(got.ok, axis=1)
    elif np.any(bp.moved):  # a mesh or STEP part: each point as a variant locates it
        ok &= _locate_each(bp, points, geo)
    geo["p"] = geo["point"] - np.asarray(bp.fixture.part.origin, float)
    return geo, ok


def _locate_each(bp: BatchPlan, points: np.ndarray, geo: dict[str, np.ndarray]) -> np.ndarray:
    """The moved points of every variant located one by one on a part without a bulk
    locator, as :func:`fixstiff.study.sampling.variant` and then
    :func:`fixstiff.geometry.contacts.locate` locate them (onto the part, then within
    ``on_surface`` and away from edges); fills ``geo`` in place and returns the variants
    (B,) where every point was located (the others are evaluated alone and named)."""
    from fixstiff.errors import FixstiffError

    surface = bp.fixture.part.surface
    assert surface is not None
    limit = bp.tol.on_surface * surface.characteristic_length
    ok = np.ones(len(points), bool)
    for b in range(len(points)):
        for i in np.flatnonzero(bp.moved):
            field = f"fixels[{i}].point"
            try:
                on = surface.locate(points[b, i], field=field, max_distance=np.inf).point
                sp = surface.locate(on, field=field, max_distance=limit)
            except FixstiffError:
                ok[b] = False
                break
            geo["point"][b, i], geo["normal"][b, i] = sp.point, sp.normal
            geo["radii"][b, i], geo["directions"][b, i] = sp.radii, sp.directions
    return ok


def _contacts(bp: BatchPlan, geo: dict, f: dict) -> tuple[ContactSet, np.ndarray, HertzMany]:
    """The variants' contact set (leading batch axis), which variants have a Hertz contact
    at every fixel, and their Hertz geometry.  Contacts off the vectorised solve's branch
    (an eccentricity the scalar solve brackets) are solved by :func:`hertz_geometry`, as
    ``analyze`` solves them; a variant where that raises is evaluated alone."""
    fixture, cs = bp.fixture, bp.cs
    dirs = geo["directions"]
    tip_radii = cs.tip_radii[None] * f["tip"][..., None]
    L_B = curvature_matrix(geo["radii"], dirs)
    L_A = curvature_matrix(tip_radii, dirs)
    part = fixture.part.material.compliance
    fixel = np.array([fx.material.compliance for fx in fixture.fixels])
    E_star = 1.0 / (part + fixel[None] / f["modulus"])  # (1 - nu^2) / (x E) per fixel
    hz = hertz_many(L_A, L_B, geo["normal"], E_star, xtol=bp.tol.eccentricity_xtol)
    ok = np.ones(len(E_star), bool)
    if not hz.ok.all():
        ok = _scalar_hertz(hz, L_A, L_B, geo["normal"], E_star, bp.tol)
    ok &= np.all(np.isfinite(hz.c) & (hz.c > 0), axis=1)
    c = np.where(ok[:, None], hz.c, 1.0)  # refused rows are evaluated alone
    law = StiffnessLaw(c, np.full(c.shape, 1.5))
    variants = replace(
        cs,
        p=geo["p"],
        N=geo["normal"],
        L_A=L_A,
        L_B=L_B,
        tip_radii=tip_radii,
        law=law,
        hertz=None,
        clamp_force=cs.clamp_force * f["force"],
    )
    return variants, ok, hz


def _scalar_hertz(hz: HertzMany, L_A, L_B, N, E_star, tol: Tolerances) -> np.ndarray:
    """Fill the entries of ``hz`` that are not ``ok`` with :func:`hertz_geometry` (in
    place); returns the variants (B,) where it found a Hertz contact at every fixel."""
    ok = np.ones(len(E_star), bool)
    for b, i in np.argwhere(~hz.ok):
        try:
            g = hertz_geometry(
                L_A[b, i], L_B[b, i], N[b, i], E_star[b, i], xtol=tol.eccentricity_xtol
            )
        except ContactError:  # analyze names it
            ok[b] = False
            continue
        for name, value in (
            ("m1", g.m1),
            ("r_e", g.r_e),
            ("axes_factor", g.axes_factor),
            ("c", g.c),
        ):
            getattr(hz, name)[b, i] = value
    return ok


def _rows(cs: ContactSet, index: np.ndarray) -> ContactSet:
    """The contact set of some variants."""
    law = StiffnessLaw(cs.law.c[index], cs.law.p[index])
    return replace(
        cs,
        p=cs.p[index],
        N=cs.N[index],
        L_A=cs.L_A[index],
        L_B=cs.L_B[index],
        tip_radii=cs.tip_radii[index],
        law=law,
        clamp_force=cs.clamp_force[index],
    )


def evaluate_block(
    bp: BatchPlan, variables, requirements: dict, ms: tuple[Measure, ...], values: np.ndarray
) -> Block:
    """Evaluate the samples with ``values`` (B, n_variables) as a batch.

    Returns
    -------
    Block
        The measures of every sample the batch decided; ``alone`` marks the others.
    """
    from fixstiff.mechanics.preload import distribute_many

    fixture, tol = bp.fixture, bp.tol
    B = len(values)
    f = _factors(bp, variables, values)
    geo, ok = _geometry(bp, f["points"])
    cs_all, ok_hz, hz = _contacts(bp, geo, f)
    ok &= ok_hz
    l_c = np.full(B, bp.l_c)
    if bp.l_c_follows:  # analysis.default_length of each variant
        l_c = np.max(np.linalg.norm(cs_all.p, axis=-1), axis=-1)
    forces = None
    if bp.pivot >= 0:  # a paper grasp: Lemma 4.2 with unit wrenches (N, p x N) = -grad delta
        W = -np.swapaxes(grad_delta(cs_all.p, cs_all.N), -1, -2)
        assert fixture.preload is not None  # why_not refuses a grasp without one
        total = fixture.preload * f["preload"]
        forces, ok_pre = distribute_many(W, l_c, total, bp.pivot, tol)
        ok &= ok_pre
    columns = {m.name: column(m, [blank(m)] * B) for m in ms}
    good = np.flatnonzero(ok)
    while len(good):
        hz_good = replace(hz, **{f.name: getattr(hz, f.name)[good] for f in fields(hz)})
        out, decided = _judge(
            bp,
            requirements,
            _rows(cs_all, good),
            l_c[good] if bp.l_c_follows else bp.l_c,
            None if forces is None else forces[good],
            f["loads"][good],
            geo["radii"][good],
            hz_good,
        )
        if decided.all():  # else again without the undecided (each variant is its own)
            for name, col in out.items():
                columns[name][good] = col
            break
        ok[good[~decided]] = False
        good = good[decided]
    return Block(columns, ~ok)


def _judge(
    bp: BatchPlan,
    requirements: dict,
    cs: ContactSet,
    l_c: float | np.ndarray,
    forces: np.ndarray | None,
    load_factors: np.ndarray,
    part_radii: np.ndarray,
    hz: HertzMany,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The measures and verdicts of G variants with contacts ``cs`` and l_c (float, or
    (G,) [m]): a paper grasp with contact ``forces`` (G, k), or (None) a fixture whose
    clamps seat the part first.  Also returns which variants it decided (G,): all, unless
    a clamped state has no equilibrium or an overlap reaches a tip's radius (``analyze``
    names either)."""
    from fixstiff import response
    from fixstiff.analysis import fixture_kernel

    fixture, tol, req = bp.fixture, bp.tol, requirements
    kern = fixture_kernel(fixture, cs, l_c, tol, points=bp.samples)
    G = len(cs.p)
    clamping = None
    if forces is None:
        w = None if bp.gravity is None else bp.gravity[dof_indices(False)]
        base, decided = response.clamped_states(kern, w)
        forces = np.where(decided[:, None], base.state.forces, 0.0)
        grad = base.state.grad
        clamping = _max_deflection(bp, kern, cs.p, np.nan_to_num(base.q)[:, None])[:, 0]
    else:
        base, decided, grad = None, np.ones(G, bool), None
    decided &= np.all(cs.law.finv(forces) * max_tip_curvature(cs.L_A) < 1.0, axis=1)
    if not decided.all():
        return {}, decided
    st = kernel.evaluate(kern, forces, grad=grad)
    if base is None:  # the state's overlap Hessians are the model's at these forces
        base = response.preloaded_state(kern, forces, st.hess)
    lam, stable = st.eigenvalues[:, 0], st.stable
    out: dict[str, np.ndarray] = {
        "class": np.array(CLASSES, object)[st.cls],
        "min_scaled_eigenvalue": lam,
    }
    verdicts: dict[str, np.ndarray] = {}
    if "stability" in req:
        want = req["stability"]
        verdicts["stability"] = stable if want == "stable" else st.cls == CLASSES.index(want)
    if "min_scaled_eigenvalue" in req:
        verdicts["min_scaled_eigenvalue"] = np.isfinite(lam) & (lam >= req["min_scaled_eigenvalue"])
    if "max_clamping_displacement" in req:  # check._clamping: 0 without clamps
        moved = np.zeros(G) if clamping is None else clamping
        verdicts["max_clamping_displacement"] = moved <= req["max_clamping_displacement"]
    wrenches = np.array([np.asarray(ld.wrench, float) for ld in fixture.loads]).reshape(-1, 6)
    held, linear, compared = _loads(bp, kern, st, base, wrenches, load_factors)
    for j, ld in enumerate(fixture.loads):
        out[f"deflection.{ld.name}"] = np.where(held[:, j], compared[:, j], np.nan)
    if fixture.loads:  # check.loads_held: an unstable grasp has no load cases to fail
        verdicts["loads_held"] = ~stable | np.all(held, axis=1)
    if "max_deflection" in req:
        verdicts["max_deflection"] = _deflection_rule(
            fixture, req["max_deflection"], stable, held, linear, compared
        )
    delta = cs.law.finv(forces)
    ab = hz.semi_axes(delta)  # HertzGeometry.semi_axes and max_pressure, per variant
    with np.errstate(invalid="ignore", divide="ignore"):  # no force: p0 = 0, as analyze
        p0 = np.where(delta > 0, hz.max_pressure(delta), 0.0)
    known = bool(np.all(np.isfinite(bp.yield_pressure)))
    worst = np.max(p0 / bp.yield_pressure, axis=1) if known else np.full(G, np.nan)
    out["max_pressure_ratio"] = worst
    if "max_pressure_ratio" in req:  # check._pressure
        verdicts["max_pressure_ratio"] = np.isfinite(worst) & (worst <= req["max_pressure_ratio"])
    if "hertz_valid" in req:  # check._hertz with analysis.hertz_size_ratio
        smallest = np.min(np.abs(np.concatenate([part_radii, cs.tip_radii], axis=-1)), axis=-1)
        size = np.max(ab[..., 0] / np.minimum(smallest, np.reshape(l_c, (-1, 1))), axis=1)
        valid = np.isfinite(size) & (size <= tol.hertz_size_ratio)
        verdicts["hertz_valid"] = valid | (not req["hertz_valid"])
    passed = np.ones(G, bool)
    for rule, ok in verdicts.items():
        out[f"pass.{rule}"] = ok
        passed &= ok
    out["passed"] = passed
    return out, decided


def _max_deflection(
    bp: BatchPlan,
    kern: kernel.Kernel,
    p: np.ndarray,
    twist: np.ndarray,
    shared: np.ndarray | None = None,
) -> np.ndarray:
    """(G, L) [m] -- the largest point displacement of twists (G, L, n) over the
    deflection points of :func:`fixstiff.analysis.deflection_points`: the shared ones and
    (when the part gives no points) each variant's contacts ``p`` (G, k, 3), relative to
    the origin.  ``shared`` (G, L): the maximum over the shared points when known
    (``kernel.respond``)."""
    G, L, n = twist.shape
    if shared is None:
        shared = np.zeros((G, L))
        if len(bp.samples):
            flat, _ = kernel.displacement(kern, np.swapaxes(twist, 0, 1).reshape(L * G, n))
            shared = flat.reshape(L, G).T
    if not bp.contacts_deflect:
        return shared
    t6 = full_twist(twist, kern.planar)
    u = point_displacements(t6, p[:, None], np.zeros(3))  # (G, L, k, 3)
    return np.maximum(shared, np.linalg.norm(u, axis=-1).max(axis=-1))


def _loads(
    bp: BatchPlan,
    kern: kernel.Kernel,
    st: kernel.State,
    base: Any,
    wrenches: np.ndarray,
    factors: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per variant and load case: held (G, L) bool, the linear and the compared deflection
    (G, L) [m] (:func:`fixstiff.check.compared`) under ``factors`` (G, L) times the load
    ``wrenches`` (L, n), from the linear response and the nonlinear solve of ``analyze``
    (stable variants only; the others are not held and have NaN), from the ``base``
    state (:class:`fixstiff.response.BaseState` of the variants)."""
    from fixstiff import response
    from fixstiff.check import compared
    from fixstiff.response import LINEAR_AGREEMENT

    G, L = factors.shape
    held = np.zeros((G, L), bool)
    linear = np.full((G, L), np.nan)
    both = np.full((G, L), np.nan)
    sel = np.flatnonzero(st.stable)
    if L == 0 or not len(sel):
        return held, linear, both
    W = factors[sel][:, :, None] * wrenches[None]  # (S, L, n)
    resp = kernel.respond(kern, st, W, select=st.stable)
    p = kern.cs.p[sel]
    lin = _max_deflection(bp, kern, p, resp.twist, resp.max_point_deflection)
    nl = np.full((len(sel), L), np.nan)
    reach = _reach(kern, p)
    for j in range(L):
        eq = response.full_load(base, W[:, j], resp.twist[:, j], select=sel)
        lifted = np.any(base.in_contact[sel] & (eq.state.forces <= 0), axis=1)
        held[sel, j] = eq.ok & ~lifted
        twist = np.where(eq.ok[:, None], eq.state.q - base.q[sel], 0.0)
        # |v + w x r| moves by at most |dv| + |dw| max|r| from the linear twist: where that
        # keeps the nonlinear maximum within LINEAR_AGREEMENT of the linear one, the
        # compared deflection is the linear one and the maximum is not needed
        dt = twist - resp.twist[:, j]
        bound = (
            lin[:, j]
            + np.linalg.norm(dt[:, :3], axis=1)
            + reach * np.linalg.norm(dt[:, 3:], axis=1)
        )
        need = np.flatnonzero(eq.ok & (bound * (1 + 1e-9) >= lin[:, j] * (1 + LINEAR_AGREEMENT)))
        if len(need):
            nl[need, j] = _max_deflection(bp, kern, p[need], twist[need, None])[:, 0]
    linear[sel] = lin
    both[sel] = compared(lin, nl)
    return held, linear, both


def _reach(kern: kernel.Kernel, p: np.ndarray) -> np.ndarray:
    """(G,) [m] -- the largest distance from the origin of any deflection point: the
    kernel's shared points and each variant's contacts ``p`` (G, k, 3)."""
    assert kern.features is not None  # built with points
    shared = kern.features.radius
    return np.maximum(shared, np.linalg.norm(p, axis=-1).max(axis=-1))


def _deflection_rule(
    fixture: Fixture,
    limit: float | dict,
    stable: np.ndarray,
    held: np.ndarray,
    linear: np.ndarray,
    compared: np.ndarray,
) -> np.ndarray:
    """check._deflection over the variants: a named limit fails where its load has no
    valid deflection (an unstable grasp, a load not held, a non-finite one) or exceeds it;
    one limit applies to every load, and fails without loads."""
    names = [ld.name for ld in fixture.loads]
    each = stable[:, None] & held & np.isfinite(linear)
    if isinstance(limit, dict):
        out = np.ones(len(stable), bool)
        for name, lim in limit.items():
            if name not in names:
                return np.zeros(len(stable), bool)
            j = names.index(name)
            out &= each[:, j] & (compared[:, j] <= lim)
        return out
    if not names:
        return np.zeros(len(stable), bool)
    return np.all(each & (compared <= float(limit)), axis=1)
