"""Tolerance (Monte Carlo) studies: ``fixstiff study``.

The pipeline of a study, one module each: what varies (:mod:`~fixstiff.study.spec`), the
samples and the fixture variants they make (:mod:`~fixstiff.study.sampling`), one
sample's analysis (:mod:`~fixstiff.study.evaluate`), the run in chunks, serial or on
Dask (:mod:`~fixstiff.study.run`), and the statistics (:mod:`~fixstiff.study.stats`)::

    from fixstiff import load_fixture
    from fixstiff.study import study, summarize

    doc = load_fixture("part.yaml")
    result = study(doc.fixture, doc.study, doc.requirements)
    summary = summarize(result)

Submodules are imported on use, so that reading a fixture file with a ``study:`` section
does not import the runner.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from fixstiff.tolerances import DEFAULT, Tolerances

if TYPE_CHECKING:
    from fixstiff.model import Fixture
    from fixstiff.study.run import Chunk, StudyResult
    from fixstiff.study.spec import StudySpec
    from fixstiff.study.stats import Summary


def study(
    fixture: Fixture,
    spec: StudySpec,
    requirements: dict | None = None,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    sink: Callable[[Chunk], None] | None = None,
    tol: Tolerances = DEFAULT,
) -> StudyResult:
    """Run a tolerance study of ``fixture``.

    Parameters
    ----------
    fixture : Fixture
        The nominal fixture.
    spec : StudySpec
        What varies, how many samples, the seed (``FixtureDocument.study``).
    requirements : dict, optional
        Parsed rules (``FixtureDocument.requirements``): each sample is checked against
        them as ``fixstiff check`` would check the variant.
    workers : int
        1: serially here; more: a local Dask cluster of that many processes.
    scheduler : str, optional
        A running ``dask.distributed`` scheduler's address (or ``DASK_SCHEDULER_ADDRESS``).
    progress : callable, optional
        ``progress(done, total)``.
    sink : callable, optional
        Receives each chunk of samples in order (:class:`fixstiff.study.run.Chunk`).
    tol : Tolerances

    Returns
    -------
    StudyResult
    """
    from fixstiff.study.run import execute, make_job

    job = make_job(fixture, spec, requirements or {}, tol)
    return execute(job, workers=workers, scheduler=scheduler, progress=progress, sink=sink)


def summarize(result: StudyResult) -> Summary:
    """The statistics of a study (:func:`fixstiff.study.stats.summarize`)."""
    from fixstiff.study.stats import summarize as _summarize

    return _summarize(result)


__all__ = ["study", "summarize"]
