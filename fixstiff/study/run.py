"""Running a study: samples in chunks, in this process or on a Dask cluster.

The samples are cut into chunks of :data:`CHUNK`; a chunk is one task
(:func:`run_chunk`), which draws its samples (:mod:`fixstiff.study.sampling`) and
evaluates them (:mod:`fixstiff.study.evaluate`).  Serially the chunks run here; with
``workers > 1`` on a ``dask.distributed`` ``LocalCluster`` of that many processes, or with
``scheduler`` on an existing cluster.  Either way the chunks reach ``sink`` in sample
order, so the streamed sample file and the result are the same sample for sample.

An interrupt (Ctrl-C, SIGTERM) ends the run after the last chunk in order: the result
holds the samples done so far and says it was interrupted.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fixstiff.errors import FixstiffError, MissingDependencyError
from fixstiff.model import Fixture
from fixstiff.study.batch import BatchPlan
from fixstiff.study.evaluate import (
    Measure,
    blank,
    column,
    evaluate_sample,
    invalid,
    measures,
    rule_keys,
)
from fixstiff.study.sampling import sample_block, tangent_frames, variant
from fixstiff.study.spec import StudySpec
from fixstiff.tolerances import DEFAULT, Tolerances

log = logging.getLogger(__name__)

#: Samples per task: large enough that a task's overhead (scheduling, pickling the
#: results) is small against its ~6 ms per sample, small enough to keep two workers
#: busy and the progress bar moving on a few hundred samples.
CHUNK = 32
#: Samples per task of a batched study: large enough that numpy's per-call overhead is
#: spread over many samples, small enough for the memory of the batched overlap
#: Hessians (~ 40 kB per sample) and a moving progress bar.
BATCH_CHUNK = 1024
#: Chunks in flight per worker on a cluster: enough to hide the scheduler's latency,
#: few enough that the reorder buffer (and memory) stays small.
IN_FLIGHT = 4
#: Environment variable naming a Dask scheduler, as dask.distributed reads it.
SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"


@dataclass(frozen=True)
class Job:
    """Everything a worker needs to evaluate samples (pickled once per cluster)."""

    fixture: Fixture
    frames: np.ndarray
    spec: StudySpec
    requirements: dict
    measures: tuple[Measure, ...]
    tol: Tolerances = DEFAULT
    lift_off: bool = True
    batch: BatchPlan | None = None
    """Set when the samples are evaluated as a batch (:mod:`fixstiff.study.batch`)."""
    unbatched: str = ""
    """Why they are not ("" when they are)."""

    @property
    def chunk(self) -> int:
        """Samples per task."""
        return BATCH_CHUNK if self.batch is not None else CHUNK


@dataclass(frozen=True)
class Chunk:
    """The evaluated samples ``start .. start + len(values) - 1``.

    Attributes
    ----------
    start : int
    values : (n, n_variables) float
        The sampled values (:func:`fixstiff.study.sampling.sample_values`).
    columns : dict
        Measure name -> (n,) array (float, bool or str).
    errors : tuple of str
        Per sample: ``""`` or why it is invalid.
    alone : int
        Samples of a batched chunk that were evaluated one by one.
    """

    start: int
    values: np.ndarray
    columns: dict[str, np.ndarray]
    errors: tuple[str, ...]
    alone: int = 0

    def __len__(self) -> int:
        return len(self.values)


def make_job(
    fixture: Fixture, spec: StudySpec, requirements: dict, tol: Tolerances = DEFAULT
) -> Job:
    """The study's job: the nominal tangent frames and the measures of the fixture; the
    lift-off factors are searched when the spec asks or the rules need them.  A study the
    batch can evaluate (:func:`fixstiff.study.batch.why_not`) gets its plan."""
    from fixstiff.study import batch

    lift_off = spec.lift_off_factors or "no_lift_off" in requirements
    ms = measures(fixture, rule_keys(requirements, fixture), lift_off)
    frames = tangent_frames(fixture)
    why = batch.why_not(fixture, requirements, lift_off, spec.variables)
    bp = None
    if not why:
        try:
            bp = batch.plan(fixture, frames, spec.variables, tol)
        except FixstiffError as err:  # the nominal fixture itself fails: every sample alone
            why = err.format()
    if why:
        log.info("study evaluated sample by sample: %s", why)
    return Job(fixture, frames, spec, dict(requirements), ms, tol, lift_off, bp, why)


def run_chunk(job: Job, start: int, stop: int) -> Chunk:
    """Draw and evaluate samples ``start .. stop - 1`` (a Dask task): as a batch where the
    job has a plan (the samples it cannot decide alone), else one by one."""
    values = sample_block(job.spec, start, stop)
    n = stop - start
    alone = np.ones(n, bool)
    columns = {m.name: column(m, [blank(m)] * n) for m in job.measures}
    errors = [""] * n
    if job.batch is not None:
        from threadpoolctl import threadpool_limits

        from fixstiff.study.batch import evaluate_block

        try:
            # thousands of 6x6 products: BLAS threads only add their wake-up latency
            # (2-3x slower on a busy machine), and Dask runs one task per core anyway
            with threadpool_limits(limits=1, user_api="blas"):
                block = evaluate_block(
                    job.batch, job.spec.variables, job.requirements, job.measures, values
                )
        except FixstiffError as err:  # a block the batch cannot evaluate: one by one
            log.info("samples %d-%d evaluated one by one: %s", start, stop - 1, err.format())
        else:
            columns, alone = block.columns, block.alone
    for i in np.flatnonzero(alone):
        row, errors[i] = _alone(job, values[i])
        for m in job.measures:
            columns[m.name][i] = row[m.name]
    return Chunk(start, values, columns, tuple(errors), int(alone.sum()) if job.batch else 0)


def _alone(job: Job, x: np.ndarray) -> tuple[dict, str]:
    """One sample through ``analyze`` and ``check`` (:func:`evaluate_sample`)."""
    try:
        fx = variant(job.fixture, job.frames, job.spec.variables, x)
    except FixstiffError as error:  # a moved point off the part, at an edge
        return invalid(job.measures, error)
    return evaluate_sample(fx, job.requirements, job.measures, job.tol, job.lift_off)


def _ranges(n: int, size: int) -> list[tuple[int, int]]:
    return [(a, min(a + size, n)) for a in range(0, n, size)]


def _serial(job: Job, ranges: list[tuple[int, int]]) -> Iterator[Chunk]:
    for a, b in ranges:
        yield run_chunk(job, a, b)


def _client(workers: int, scheduler: str | None):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as err:
        raise MissingDependencyError(
            "a parallel or distributed study needs dask.distributed",
            field="--workers" if scheduler is None else "--scheduler",
            value=scheduler or workers,
            expected="pip install 'fixstiff[dask]', or --workers 1 (serial)",
        ) from err
    if scheduler is not None:
        return Client(scheduler), None
    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    return Client(cluster), cluster


def _distributed(
    job: Job, ranges: list[tuple[int, int]], workers: int, scheduler: str | None
) -> Iterator[Chunk]:
    client, cluster = _client(workers, scheduler)
    from dask.distributed import as_completed

    try:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or workers)
        remote_job = client.scatter(job, broadcast=True)
        todo = iter(enumerate(ranges))
        index: dict[Any, int] = {}

        def submit() -> Any:
            nxt = next(todo, None)
            if nxt is None:
                return None
            i, (a, b) = nxt
            fut = client.submit(run_chunk, remote_job, a, b, pure=False)
            index[fut] = i
            return fut

        first = [f for f in (submit() for _ in range(IN_FLIGHT * n_workers)) if f is not None]
        done: dict[int, Chunk] = {}
        turn = 0
        pending = as_completed(first)
        for fut in pending:
            done[index.pop(fut)] = fut.result()
            more = submit()
            if more is not None:
                pending.add(more)
            while turn in done:
                yield done.pop(turn)
                turn += 1
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


@dataclass(frozen=True)
class StudyResult:
    """The evaluated samples of a study (the first ``n`` of ``spec.samples``).

    Attributes
    ----------
    spec : StudySpec
    measures : tuple of Measure
    values : (n, n_variables) float
        Sampled values: point offsets [m], factors otherwise.
    columns : dict
        Measure name -> (n,) array.
    errors : tuple of (int, str)
        Invalid samples: index and message.
    interrupted : bool
        The run was stopped before ``spec.samples`` were done.
    elapsed : float [s]
    workers : int
        Worker processes of the local cluster (1: this process); not used with
        ``scheduler``.
    scheduler : str or None
        The address of the existing Dask cluster that ran the study.
    batched : bool
        The samples were evaluated as a batch (:mod:`fixstiff.study.batch`).
    unbatched : str
        Why not ("" when they were).
    alone : int
        Samples of a batched study evaluated one by one (the batch could not decide them).
    """

    spec: StudySpec
    measures: tuple[Measure, ...]
    values: np.ndarray
    columns: dict[str, np.ndarray]
    errors: tuple[tuple[int, str], ...] = ()
    interrupted: bool = False
    elapsed: float = 0.0
    workers: int = 1
    fixture_name: str = ""
    requirements: dict = field(default_factory=dict)
    scheduler: str | None = None
    batched: bool = False
    unbatched: str = ""
    alone: int = 0

    @property
    def n(self) -> int:
        return len(self.values)


def execute(
    job: Job,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    sink: Callable[[Chunk], None] | None = None,
) -> StudyResult:
    """Run a study.

    Parameters
    ----------
    job : Job
        :func:`make_job`.
    workers : int
        1: serially in this process; more: a local Dask cluster of that many processes.
    scheduler : str, optional
        Address of a running ``dask.distributed`` scheduler (``tcp://host:8786``); the
        default is ``DASK_SCHEDULER_ADDRESS`` when ``workers > 1`` is not asked for.
    progress : callable, optional
        ``progress(done, total)`` after each chunk.
    sink : callable, optional
        Receives each chunk in sample order (the sample file writer).

    Returns
    -------
    StudyResult
    """
    if scheduler is None and workers <= 1:
        scheduler = os.environ.get(SCHEDULER_ENV) or None
    n = job.spec.samples
    ranges = _ranges(n, job.chunk)
    chunks = (
        _serial(job, ranges)
        if scheduler is None and workers <= 1
        else _distributed(job, ranges, workers, scheduler)
    )
    t0 = time.perf_counter()
    got: list[Chunk] = []
    done, interrupted = 0, False
    try:
        for chunk in chunks:
            if sink is not None:
                sink(chunk)
            got.append(chunk)
            done += len(chunk)
            if progress is not None:
                progress(done, n)
    except KeyboardInterrupt:
        interrupted = True
        log.warning("study interrupted after %d of %d samples", done, n)
    finally:
        close = getattr(chunks, "close", None)
        if close is not None:
            close()
    return _collect(job, got, interrupted, time.perf_counter() - t0, workers, scheduler)


def _collect(
    job: Job, got: list[Chunk], interrupted: bool, elapsed: float, workers: int, scheduler
) -> StudyResult:
    nv = len(job.spec.variables)
    values = np.concatenate([c.values for c in got]) if got else np.zeros((0, nv))
    columns = {
        m.name: (np.concatenate([c.columns[m.name] for c in got]) if got else column(m, []))
        for m in job.measures
    }
    errors = tuple((c.start + j, e) for c in got for j, e in enumerate(c.errors) if e)
    return StudyResult(
        job.spec,
        job.measures,
        values,
        columns,
        errors,
        interrupted,
        elapsed,
        workers,
        job.fixture.name,
        job.requirements,
        scheduler,
        job.batch is not None,
        job.unbatched,
        sum(c.alone for c in got),
    )
