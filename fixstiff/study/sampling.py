"""Samples of a tolerance study and the fixture variants they describe.

Sample ``i`` of a study takes its values from a counter-based generator: the ``j``-th
variable's uniform number is a hash of ``(seed, i, j)`` (:func:`uniforms`), turned into
the variable's distribution by its inverse CDF.  A sample is therefore the same whichever
worker runs it and however the run is split into chunks -- a distributed study equals the
serial one sample for sample -- and a block of samples is drawn in a few array
operations.

A point is scattered in the tangent plane of the part at the nominal contact, along the
principal directions there (``u`` along the first, ``v`` along the second; planar: ``u``
only, in the plane), then located on the part again (its closest surface point; a fixel
with explicit geometry and no part surface stays in its tangent plane).  The other
quantities are relative: the variant's value is ``(1 + x)`` times the nominal one.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from fixstiff.model import Fixel, Fixture, Tip
from fixstiff.study.spec import Spread, StudySpec, Variable
from fixstiff.vocabulary import Distribution, Scatter

#: A normal scatter is truncated at this many standard deviations: a part measured in
#: tolerance has no unbounded errors, and a relative scatter below 1/TRUNCATION keeps
#: every factor positive.
TRUNCATION = 4.0

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


def _mix(z: np.ndarray) -> np.ndarray:
    """SplitMix64's output function (Steele, Lea and Flood, OOPSLA 2014): a bijection of
    uint64 whose outputs over a counter pass BigCrush."""
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


def uniforms(seed: int, start: int, stop: int, n: int) -> np.ndarray:
    """(stop - start, n) float in [0, 1) -- the uniform numbers of samples ``start ..
    stop - 1``, ``n`` per sample: number j of sample i is the top 53 bits of SplitMix64
    at counter ``j + 1`` of the stream seeded with ``mix(mix(seed) + (i + 1) golden)``
    (a stream per sample; numbers of one sample are successive outputs of its stream)."""
    with np.errstate(over="ignore"):  # uint64 arithmetic is modulo 2^64 by design
        key = _mix(np.array([seed % 2**64], np.uint64))
        i = np.arange(start, stop, dtype=np.uint64)
        stream = _mix(key + (i + np.uint64(1)) * _GOLDEN)
        j = np.arange(1, n + 1, dtype=np.uint64)
        bits = _mix(stream[:, None] + j[None, :] * _GOLDEN)
    return (bits >> np.uint64(11)).astype(float) * 2.0**-53


def transform(spread: Spread, u: np.ndarray) -> np.ndarray:
    """Draws of ``spread`` from uniforms ``u`` [0, 1): [m] for a point, the relative
    deviation ``x`` otherwise.  A normal's draw is its inverse CDF over the probabilities
    inside +-TRUNCATION standard deviations (an exact truncated normal)."""
    w = spread.width
    if spread.distribution == Distribution.UNIFORM:
        return -w + 2.0 * w * u
    from scipy.special import ndtr, ndtri

    lo = float(ndtr(-TRUNCATION))
    return w * ndtri(lo + u * (1.0 - 2.0 * lo))


def sample_block(spec: StudySpec, start: int, stop: int) -> np.ndarray:
    """The values of samples ``start .. stop - 1``.

    Returns
    -------
    (stop - start, n_variables) float
        Point offsets [m]; factors ``1 + x`` for the relative variables.
    """
    u = uniforms(spec.seed, start, stop, len(spec.variables))
    out = np.empty_like(u)
    for j, v in enumerate(spec.variables):
        out[:, j] = (1.0 if v.relative else 0.0) + transform(v.spread, u[:, j])
    return out


def sample_values(spec: StudySpec, i: int) -> np.ndarray:
    """The values of sample ``i`` (row 0 of :func:`sample_block` from ``i``)."""
    return sample_block(spec, i, i + 1)[0]


def tangent_frames(fixture: Fixture) -> np.ndarray:
    """The principal directions of the part at each nominal contact.

    Returns
    -------
    (k, 2, 3) float
        Unit tangents ``u``, ``v`` per fixel (body frame).
    """
    from fixstiff.geometry.contacts import locate

    return np.array([sp.directions for sp in locate(fixture)], float)


def _tip(tip: Tip, f: float) -> Tip:
    """The tip with its size scaled by ``f``: a sphere's (or general tip's) radii, a
    circular pad's radius, a rectangular pad's two sides, a cylinder's radius."""
    if tip.pad_radius is not None:
        return replace(tip, pad_radius=tip.pad_radius * f)
    if tip.pad_size is not None:
        return replace(tip, pad_size=(tip.pad_size[0] * f, tip.pad_size[1] * f))
    if tip.cylinder_radius is not None:
        return replace(tip, cylinder_radius=tip.cylinder_radius * f)
    radius = None if tip.radius is None else tip.radius * f
    return replace(tip, radius=radius, radii=(tip.radii[0] * f, tip.radii[1] * f))


def _fixel(
    fx: Fixel, frame: np.ndarray, changes: list[tuple[Variable, float]], surface, field: str
) -> Fixel:
    out = fx
    moved = False
    for var, x in changes:
        if var.kind == Scatter.POINT:
            out = replace(out, point=np.asarray(out.point, float) + x * frame[var.axis])
            moved = True
        elif var.kind == Scatter.TIP_RADIUS:
            out = replace(out, tip=_tip(out.tip, x))
        elif var.kind == Scatter.MODULUS:
            out = replace(out, material=replace(out.material, E=out.material.E * x))
        elif var.kind == Scatter.FORCE:
            assert out.force is not None  # the reader allows force scatter on clamps only
            out = replace(out, force=out.force * x)
    if moved and surface is not None:
        # back onto a curved face: the tangent-plane offset leaves it by ~ offset^2 / 2R
        out = replace(
            out, point=surface.locate(out.point, field=f"{field}.point", max_distance=np.inf).point
        )
    return out


def variant(
    fixture: Fixture, frames: np.ndarray, variables: tuple[Variable, ...], values: np.ndarray
) -> Fixture:
    """The fixture of one sample.

    Parameters
    ----------
    fixture : Fixture
        The nominal fixture.
    frames : (k, 2, 3) float
        :func:`tangent_frames` of the nominal fixture.
    variables : tuple of Variable
    values : (n_variables,) float
        :func:`sample_values`.
    """
    per_fixel: dict[int, list[tuple[Variable, float]]] = {}
    changes: dict[str, object] = {}
    loads = list(fixture.loads)
    for var, x in zip(variables, values):
        if var.kind == Scatter.PRELOAD:
            assert fixture.preload is not None  # the reader refuses it otherwise
            changes["preload"] = fixture.preload * x
        elif var.kind == Scatter.LOAD:
            ld = loads[var.index]
            loads[var.index] = replace(ld, wrench=np.asarray(ld.wrench, float) * x)
        else:
            per_fixel.setdefault(var.index, []).append((var, float(x)))
    surface = fixture.part.surface
    fixels = tuple(
        _fixel(fx, frames[i], per_fixel[i], surface, f"fixels[{i}]") if i in per_fixel else fx
        for i, fx in enumerate(fixture.fixels)
    )
    return fixture.replace(fixels=fixels, loads=tuple(loads), **changes)
