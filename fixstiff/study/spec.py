"""What a tolerance study varies: the ``study:`` section of a fixture file, in SI.

A :class:`StudySpec` lists the scattered quantities (:class:`Variable`), each with its
distribution (:class:`Spread`).  It is plain data: :mod:`fixstiff.study.sampling` draws
the samples and builds the fixture variants, :mod:`fixstiff.io.study_spec` reads it from
a file.
"""

from __future__ import annotations

from dataclasses import dataclass

from fixstiff.vocabulary import Scatter


@dataclass(frozen=True)
class Spread:
    """One distribution.

    Attributes
    ----------
    distribution : str
        ``normal`` (``width`` is the standard deviation; truncated, see
        :data:`fixstiff.study.sampling.TRUNCATION`) or ``uniform`` (over ``+-width``).
    width : float
        [m] for a point, otherwise relative (0.05: 5 % of the nominal value).
    """

    distribution: str
    width: float


@dataclass(frozen=True)
class Variable:
    """One scattered quantity of a study.

    Attributes
    ----------
    name : str
        Column name in the sample file: ``<fixel>.point.u``, ``<fixel>.point.v`` (tangent
        offsets [m]), ``<fixel>.tip_radius``, ``<fixel>.modulus``, ``<fixel>.force``
        (factors on the nominal value), ``preload`` and ``load.<name>`` (factors).
    kind : str
        :class:`fixstiff.vocabulary.Scatter`.
    spread : Spread
    index : int
        The fixel's (or load's) index; -1 for the preload.
    axis : int
        For a point: 0 (``u``) or 1 (``v``) of the tangent basis at the nominal contact.
    """

    name: str
    kind: str
    spread: Spread
    index: int = -1
    axis: int = 0

    @property
    def unit(self) -> str:
        """SI unit of the sampled value: ``m`` for a point offset, ``""`` for a factor."""
        return "m" if self.kind == Scatter.POINT else ""

    @property
    def relative(self) -> bool:
        """The sample is a factor ``1 + x`` on the nominal value."""
        return self.kind != Scatter.POINT


@dataclass(frozen=True)
class StudySpec:
    """A tolerance (Monte Carlo) study of one fixture.

    Attributes
    ----------
    variables : tuple of Variable
        In a fixed order (fixels in file order, then the preload, then the loads): the
        columns of the sample file and the order in which each sample draws them.
    samples : int
        Number of samples.
    seed : int
        Seed of the generator; sample ``i`` draws from a counter-based stream of
        ``(seed, i)`` (:func:`fixstiff.study.sampling.uniforms`), so a sample's values do
        not depend on how the run is split over workers.
    max_failure_probability : float or None
        The study fails (exit 1) when the upper end of the confidence interval of the
        probability of failing the requirements exceeds this.
    lift_off_factors : bool
        Search every sample's lift-off factor per load (a root search of nonlinear solves,
        several times the rest of a sample); always done when the requirements have
        ``no_lift_off``.  Whether each load is held is solved either way.
    """

    variables: tuple[Variable, ...]
    samples: int = 1000
    seed: int = 0
    max_failure_probability: float | None = None
    lift_off_factors: bool = False

    def replace(self, **changes) -> StudySpec:
        from dataclasses import replace

        return replace(self, **changes)


__all__ = ["Spread", "StudySpec", "Variable"]
