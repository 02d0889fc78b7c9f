"""The lift-off search (``response.lift_off_factor``: safeguarded Newton on the load
factor, docs/equations.md "Lift-off factor") against independent references, and the
statics solve's single-entry shortcuts against the general code they replace.

References: a linear-spring model whose lift-off factor is exact by hand; for Hertz
contacts, a bisection to 2e-16 on the held contacts' smallest approach at equilibria of
the existing solver (``statics.solve``), each polished by plain Newton steps at fixed load
so that the solver's 1e-12 residual does not blur the sign.  Tolerances are stated per
test."""

from __future__ import annotations

import numpy as np
import pytest

from fixstiff import kernel, load_fixture, response
from fixstiff.analysis import analyze, fixture_kernel, gravity_load
from fixstiff.cli import example_path
from fixstiff.geometry import contacts
from fixstiff.linalg import dof_indices
from fixstiff.mechanics import statics
from fixstiff.vocabulary import Role

# --- a linear-spring model: lift-off by hand -------------------------------------------

#: Planar part (n = 3: x, y, rz), four contacts: unit normals and points (lever arms).
_NORMALS = np.array([[0.0, 1.0], [0.0, 1.0], [1.0, 0.0], [-1.0, 0.0]])
_POINTS = np.array([[-0.04, 0.0], [0.05, 0.0], [-0.06, 0.01], [0.06, 0.02]])


def _linear_base(compliance: np.ndarray) -> response.BaseState:
    """Four linear springs (F = c u, p = 1) with series compliances, constant gradients
    (H = 0): the response to any load is exactly linear while every contact presses.
    Preloaded at q = 0 with forces F0, balanced by their own wrench (as
    ``preloaded_state``)."""
    g = np.column_stack(
        [_NORMALS, (_POINTS[:, 0] * _NORMALS[:, 1] - _POINTS[:, 1] * _NORMALS[:, 0])]
    )  # unit wrenches (k, 3)
    k = len(g)
    c = np.array([2e7, 3e7, 2.5e7, 4e7])
    F0 = np.array([120.0, 80.0, 60.0, 60.0])
    model = statics.ContactModel(
        g=g,
        H=np.zeros((k, 3, 3)),
        delta0=F0 * (1.0 / c + compliance),
        c=c,
        p=np.ones(k),
        compliance=compliance,
        controlled=np.zeros(k, bool),
        clamp_force=np.zeros(k),
        D2U=np.zeros((3, 3)),
        scale=np.array([1.0, 1.0, 1.0 / 0.05]),
        tilt=np.zeros((k, 2)),
        tilt_rows=np.zeros((k, 2, 3)),
        tilt_lever=np.zeros(k),
    )
    st = statics.state(model, np.zeros((1, 3)))
    return response.BaseState(model, np.zeros(3), st, F0 @ g, F0 > 0, 0, 0.0)


def _by_hand(base: response.BaseState, w: np.ndarray) -> float | None:
    """s* = min over the contacts whose approach falls of delta0_i / -(g_i . K^-1 w), with
    K = sum k_i g_i g_i^T and k_i = 1 / (1/c_i + s_i): the approach is linear in s."""
    m = base.model
    k = 1.0 / (1.0 / m.c + m.compliance)
    K = np.einsum("i,ij,ik->jk", k, m.g, m.g)
    rate = m.g @ np.linalg.solve(K, w)
    down = rate < 0
    return float(np.min(m.delta0[down] / -rate[down])) if np.any(down) else None


def _factor(base: response.BaseState, w: np.ndarray) -> float | None:
    """``lift_off_factor`` called as ``respond`` calls it (the whole load solved first)."""
    m = base.model
    k = 1.0 / (1.0 / m.c + m.compliance)
    linear = np.linalg.solve(np.einsum("i,ij,ik->jk", k, m.g, m.g), w)
    at_one = response._solve_at(base, w, 1.0, base.q + linear)
    return response.lift_off_factor(base, w, linear, at_one)


@pytest.mark.parametrize("springs", [False, True])
@pytest.mark.parametrize(
    "w",
    [
        [150.0, -40.0, 3.0],  # lifts a side contact below the whole load
        [20.0, 30.0, -0.8],  # lifts above it
        [2.0, -3.0, 0.1],  # lifts far above it
    ],
)
def test_linear_springs_lift_off_at_the_hand_factor(w, springs):
    """The factor equals the hand calculation to 1e-14 relative (round-off of a 3x3
    solve; the search is Newton on an exactly linear function)."""
    compliance = np.array([0.0, 2e-8, 0.0, 1e-8]) if springs else np.zeros(4)
    base = _linear_base(compliance)
    w = np.asarray(w)
    expected = _by_hand(base, w)
    assert expected is not None and expected < response.MAX_LOAD_FACTOR
    assert _factor(base, w) == pytest.approx(expected, rel=1e-14)


def test_a_load_no_contact_yields_to_has_no_factor():
    """A load that moves the part into every contact (all approaches grow: a twist
    between the two side contacts with a push down): None."""
    base = _linear_base(np.zeros(4))
    m = base.model
    d = 1e-6 * np.array([0.0015, 1.0, 0.1])  # g_i . d > 0 for every contact
    assert np.all(m.g @ d > 0)
    w = np.einsum("i,ij,ik->jk", m.c, m.g, m.g) @ d
    assert _by_hand(base, w) is None
    assert _factor(base, w) is None


# --- Hertz contacts: bisection on polished equilibria ----------------------------------


def _bases(name: str):
    """(base, wrench, linear) of each load of a shipped example, as ``analyze`` builds
    them (a paper grasp's preloaded state or the clamped state)."""
    fx = load_fixture(example_path(name)).fixture
    an = analyze(fx)
    cs = contacts.build(fx)
    kern = fixture_kernel(fx, cs, an.scaling.l_c if fx.l_c is None else fx.l_c)
    if any(r == Role.CLAMP for r in cs.roles):
        g = gravity_load(fx)
        base = response.clamped_state(kern, None if g is None else g[dof_indices(fx.planar)])
        st = kernel.evaluate(kern, base.forces[None], grad=base.state.grad)
    else:
        base = response.preloaded_state(kern, an.preload.forces)
        st = kernel.evaluate(kern, an.preload.forces[None])
    out = []
    for ld in fx.loads:
        w = np.asarray(ld.wrench, float)
        out.append((base, w, kernel.respond(kern, st, w[None]).twist[0, 0]))
    _bases.kern = kern  # type: ignore[attr-defined]
    return an, out


def _polished_margin(base, w, s, q0):
    """Smallest approach of the held contacts at the equilibrium under s w: the solver's,
    then three plain Newton steps at fixed s (its 1e-12 residual to round-off)."""
    m = base.model
    W = (base.wrench + s * w)[None]
    q = statics.solve(m, W, q0[None]).state.q[0]
    for _ in range(3):
        st = statics.state(m, q[None])
        q = q - np.linalg.solve(statics.jacobian(m, st)[0], statics.residual(m, st, W)[0])
    return float(np.min(statics.approach(m, q[None])[0][base.in_contact])), q


def _bisection(base, w, near: float) -> float:
    lo, hi = near * (1 - 1e-8), near * (1 + 1e-8)
    m_lo, q_lo = _polished_margin(base, w, lo, base.q)
    assert m_lo > 0 > _polished_margin(base, w, hi, q_lo)[0]
    while hi - lo > 2e-16 * hi:
        mid = 0.5 * (lo + hi)
        m, q = _polished_margin(base, w, mid, q_lo)
        lo, hi, q_lo = (mid, hi, q) if m > 0 else (lo, mid, q_lo)
    return hi


@pytest.mark.parametrize("name", ["housing_7fixel", "plate_321_roughing", "block_321_clamp"])
def test_hertz_lift_off_factor_is_the_root_to_1e13(name):
    """A paper grasp (housing, 7 Hertz contacts) and clamped fixtures (spring clamps,
    support springs, gravity): every load's factor against the bisection on polished
    equilibria, to 1e-13 relative (measured: 5e-16 or better); ``analyze`` reports the
    same factor."""
    an, cases = _bases(name)
    for d, (base, w, linear) in zip(an.loads, cases):
        at_one = response._solve_at(base, w, 1.0, base.q + linear)
        factor = response.lift_off_factor(base, w, linear, at_one)
        assert factor is not None
        assert factor == pytest.approx(_bisection(base, w, factor), rel=1e-13)
        assert d.lift_off_factor == pytest.approx(factor, rel=1e-13)


def test_the_search_takes_few_solves():
    """The housing example's two loads: at most 6 nonlinear solves each in ``respond``
    (the whole load, 3-4 Newton trials, the probe past the root; Brent took ~20), of
    which only the whole load's is the globalised ``statics.solve``: the trials and the
    probe converge by plain Newton steps from the tangent."""
    _, cases = _bases("housing_7fixel")
    kern = _bases.kern  # type: ignore[attr-defined]
    solve, corrected = statics.solve, response._corrected
    for base, w, linear in cases:
        solves, trials = [], []

        def counted_solve(*a, _n=solves, **k):
            _n.append(1)
            return solve(*a, **k)

        def counted_corrected(*a, _n=trials, **k):
            st = corrected(*a, **k)
            _n.append(st is not None)
            return st

        statics.solve, response._corrected = counted_solve, counted_corrected
        try:
            nl = response.respond(kern, base, w, linear)
        finally:
            statics.solve, response._corrected = solve, corrected
        assert nl.lift_off_factor is not None and nl.first_lift_off is not None
        assert len(solves) == 1 and all(trials)
        assert len(solves) + len(trials) <= 6


def test_lost_equilibrium_is_bracketed_to_the_escape_tolerance():
    """example9 (four fingers, a side push): the equilibrium ends at a limit point before
    any contact lifts.  The factor is that end to ``ESCAPE_RTOL``: held just below it (every
    contact pressing), no equilibrium just above it (from the state below), as the
    bisection of before."""
    an, [(base, w, linear)] = _bases("example9_four_fingers")
    factor = an.loads[0].lift_off_factor
    assert an.loads[0].first_lift_off is None
    below = response._solve_at(base, w, factor * (1 - 1e-9), base.q + factor * linear)
    assert below is not None and response._margin(base, below) > 0
    assert response._solve_at(base, w, factor * (1 + 1e-9), below.q[0]) is None


# --- statics: the single-entry shortcuts are the general code's bits -------------------


def test_single_entry_line_search_and_state_reuse_are_bit_identical():
    """``_line_search_one`` returns the general batch line search's q and V to the bit, and
    the contacts it hands on give the state ``statics.state`` computes afresh, on steps
    that are accepted at once, after halvings, and not at all (a zero step)."""
    _, [(base, w, linear), _] = _bases("housing_7fixel")
    m, W = base.model, (base.wrench + w)[None]
    q = (base.q + linear)[None]
    st = statics.state(m, q)
    r = statics.residual(m, st, W)
    newton = statics._newton_step(m, statics.jacobian(m, st), r)
    for step in (newton, 40.0 * newton, np.zeros_like(newton)):
        q1, V1, known = statics._line_search_one(m, q, step, r, W, None)
        q2, V2, _ = statics._line_search(m, q, step, r, W, None)
        assert np.array_equal(q1, q2) and np.array_equal(V1, V2)
        if known is not None:
            fresh, reused = statics.state(m, q1), statics.state(m, q1, known)
            for name in ("approach", "overlap", "forces", "stiffness", "grad"):
                assert np.array_equal(getattr(fresh, name), getattr(reused, name))
    assert not np.array_equal(statics._line_search_one(m, q, 40.0 * newton, r, W, None)[0], q)
