"""``fixstiff study FILE``: a tolerance (Monte Carlo) study of a fixture file's ``study:``
section.

Exit codes: 0 done (and ``max_failure_probability`` met, when given), 1 the failure
probability's upper bound exceeds ``max_failure_probability``, 2 bad input, 130 / 143
interrupted by SIGINT / SIGTERM (the report covers, and the sample file holds, the samples
done so far).
"""

from __future__ import annotations

import signal
from pathlib import Path
from typing import Annotated

import typer

from fixstiff.cli.app import (
    EXIT_CHECK_FAILED,
    ExampleOpt,
    FileArg,
    JsonOpt,
    QuietOpt,
    app,
    check_outputs,
    console,
    fail,
    guarded,
    load_document,
    write_json,
)

#: The signal that stopped the run (SIGINT unless SIGTERM did): the exit status is 128 plus
#: it, as for the other commands.
_STOPPED_BY: dict[str, int] = {}

SamplesOpt = Annotated[
    int | None,
    typer.Option("--samples", "-n", help="Number of samples (default: study.samples).", min=1),
]
SeedOpt = Annotated[
    int | None, typer.Option("--seed", help="Random seed (default: study.seed).", min=0)
]
OutputOpt = Annotated[
    Path | None,
    typer.Option(
        "--output",
        "-o",
        help="Stream every sample to this file (.csv, or .parquet with the parquet extra).",
        show_default=False,
        dir_okay=False,
    ),
]
PlotOpt = Annotated[
    Path | None,
    typer.Option(
        "--plot",
        help="Write histograms and tornado charts of the drivers (.png, .svg or .pdf).",
        show_default=False,
        dir_okay=False,
    ),
]
WorkersOpt = Annotated[
    int,
    typer.Option(
        "--workers", "-w", help="Worker processes (a local Dask cluster when > 1).", min=1
    ),
]
SchedulerOpt = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        help="Run on an existing dask.distributed cluster: its scheduler address, e.g. "
        "tcp://host:8786 (default: $DASK_SCHEDULER_ADDRESS).",
        show_default=False,
    ),
]
LiftOffOpt = Annotated[
    bool,
    typer.Option(
        "--lift-off-factors",
        help="Search every sample's lift-off factor per load (several times slower; "
        "always with a no_lift_off requirement).",
    ),
]
PMaxOpt = Annotated[
    str | None,
    typer.Option(
        "--max-failure-probability",
        help="Fail (exit 1) when the 95 % upper bound of P(fail) exceeds this, e.g. '1 %'.",
        show_default=False,
    ),
]


@app.command()
def study(
    file: FileArg = None,
    example: ExampleOpt = None,
    samples: SamplesOpt = None,
    seed: SeedOpt = None,
    output: OutputOpt = None,
    plot: PlotOpt = None,
    workers: WorkersOpt = 1,
    scheduler: SchedulerOpt = None,
    max_failure_probability: PMaxOpt = None,
    lift_off_factors: LiftOffOpt = False,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Tolerance study: scatter the fixels, forces and loads of the file's study: section
    and report the distribution of stability, stiffness and deflection, the probability of
    failing each requirement and the variables that drive it."""
    from fixstiff.cli.progress import Progress, wanted

    show = wanted(json_out or quiet)
    with Progress("reading the fixture", enabled=show):
        doc, path = load_document(file, example)
    if doc.study is None:
        raise fail(
            f"{path}: has no study: section; add one, e.g.\n"
            "  study:\n    samples: 1000\n    scatter: {point: 0.05 mm, force: 10 %}"
        )
    spec = _overridden(doc.study, samples, seed, max_failure_probability)
    if lift_off_factors:
        spec = spec.replace(lift_off_factors=True)
    check_outputs([path, *doc.inputs], output, plot)
    if output is not None:
        from fixstiff.io.sample_file import sample_format

        guarded(lambda: sample_format(output), path=str(output))
    result = _run(doc, spec, output, workers, scheduler, show)
    from fixstiff.render.study_report import lines, render, to_dict, verdict
    from fixstiff.study import summarize

    summary = summarize(result)
    if plot is not None:
        from fixstiff.render.study_plot import save_study_plot

        guarded(lambda: save_study_plot(result, summary, plot), path=str(plot))
    ok, _ = verdict(result, summary)
    if json_out:
        write_json(to_dict(result, summary, path, None if output is None else str(output)))
    else:
        con = console()
        if quiet:
            con.print(lines(result, summary, path)[0], markup=False)
        else:
            render(result, summary, con, source=path)
            for w in doc.warnings:
                con.print(f"warning: {w}", markup=False)
    if result.interrupted:
        raise typer.Exit(128 + _STOPPED_BY.get("signal", signal.SIGINT))
    if ok is False:
        raise typer.Exit(EXIT_CHECK_FAILED)


def _overridden(spec, samples: int | None, seed: int | None, p_max: str | None):
    from fixstiff.io.study_spec import MAX_SAMPLES

    changes: dict = {}
    if samples is not None:
        if samples > MAX_SAMPLES:
            raise fail(f"--samples {samples}: at most {MAX_SAMPLES:,} samples in one study")
        changes["samples"] = samples
    if seed is not None:
        changes["seed"] = seed
    if p_max is not None:
        from fixstiff.units import parse_quantity

        p = guarded(
            lambda: parse_quantity(p_max, "dimensionless", field="--max-failure-probability"),
            path="<command line>",
        )
        if not 0 <= p < 1:
            raise fail(f"--max-failure-probability {p_max}: expected a probability in [0, 1)")
        changes["max_failure_probability"] = p
    return spec.replace(**changes) if changes else spec


def _stop(signum: int, frame: object) -> None:
    _STOPPED_BY["signal"] = signum
    raise KeyboardInterrupt


def _run(doc, spec, output: Path | None, workers: int, scheduler: str | None, show: bool):
    import contextlib

    from fixstiff.cli.progress import Progress
    from fixstiff.study.run import execute, make_job

    job = guarded(lambda: make_job(doc.fixture, spec, doc.requirements), doc=doc)
    with contextlib.ExitStack() as stack:
        sink = None
        if output is not None:
            from fixstiff.io.sample_file import sample_writer

            writer = sample_writer(output, spec.variables, job.measures)
            sink = guarded(lambda: stack.enter_context(writer), path=str(output))
        bar = stack.enter_context(Progress("sampling", spec.samples, enabled=show))
        # SIGTERM (a CI timeout) ends the run like Ctrl-C: the samples done are kept
        previous = signal.signal(signal.SIGTERM, _stop)
        stack.callback(signal.signal, signal.SIGTERM, previous)
        return guarded(
            lambda: execute(job, workers=workers, scheduler=scheduler, progress=bar, sink=sink),
            doc=doc,
        )
