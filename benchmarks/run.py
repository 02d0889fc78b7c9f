"""fixstiff benchmarks (issue 7): the closed form against the alternatives, side by side.

One run measures, each comparison in the same process and run:

1. closed-form K (eq. 7) against a central-difference Hessian of the exact elastic energy
   (sphere tips on an ellipsoid, ``tests/helpers/exact_overlap.py``), 7-contact fixture: time
   ratio and agreement;
2. ``fixstiff analyze`` as a whole process (start-up included) on analytic examples, the
   shipped mesh example and a 100k-face mesh fixture, ``fixstiff --help``, each as a
   multiple of ``python -c 'import numpy'`` against issue 18's start-up targets, and where
   the start-up time goes (``python -X importtime``, cold imports of the heavy modules);
   with ``--baseline DIR`` the analytic and shipped-mesh examples of DIR's code in the
   same rounds;
3. preload sweep: vectorised ``fixstiff.sweep.sweep`` against a loop over ``analyze``;
4. mesh pipeline (load + 7 fixels) against face count, 10k..1M faces: time, peak memory
   and the fitted growth exponents (``benchmarks/bench_mesh.py``);
5. tolerance study (``fixstiff study``) of the housing example: the analyze loop, the study
   in one process and on a Dask LocalCluster of 2 workers.
6. clamped fixtures (issue 11): the clamped-state solve, one nonlinear load solve (alone
   and with the lift-off search) and a 1,000-level clamp-force sweep on a 13-contact plate
   and the shipped 10-contact plate on a mesh, against their targets.
7. streamed sweep output (issue 18): 1M levels of ``sweep --json`` / ``--format ndjson|csv``
   to a file against the API's time, and the former indented ``--json``; peak memory.
8. mesh cache (issue 18): cold and warm ``load_mesh`` of the housing fixture's mesh at 1M
   and 5M faces against ``numpy.fromfile`` of the same STL, in-process (with the warm
   load's parts) and as whole ``analyze`` processes, against issue 18's targets; with
   ``--baseline DIR`` (a source tree of an earlier commit) also the warm processes
   before (start-up and the repeat ``analyze``, in the same interleaved rounds) and the
   cold load before and after, each load a fresh process (8a; ``--cold-only`` runs only
   that table).

Section 1 also has issue 18's kernel ratio: one K of ``housing_7fixel`` against the FD
Hessian (target >= 1000x) and the per-K time of a batch of 4096.

Timings are medians of several runs with (min-max) beside them.  Output is Markdown.

Run: ``python benchmarks/run.py [--quick] [--only 1,6,...] [--baseline DIR [--cold-only]]
[--cache-faces 1000000,5000000]``
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path[:0] = [str(HERE), str(ROOT / "tests")]

from _common import (  # noqa: E402
    Stats,
    by_package,
    fixstiff_command,
    growth_exponent,
    import_times,
    interleaved,
    machine,
    measure,
    run_process,
    table,
    time_processes,
)


def say(text: str = "") -> None:
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


def ratio(a: float, b: float) -> str:
    return f"{a / b:.3g}x"


# ---------------------------------------------------------------------------------------
# 1. closed form against the central-difference Hessian of the exact energy
# ---------------------------------------------------------------------------------------


def bench_closed_form(cfg) -> dict:
    import test_finite_difference as tfd
    from fixstiff import kernel
    from fixstiff.analysis import analyze, fixture_kernel
    from fixstiff.geometry import contacts

    r_A, f_T = 0.005, 50.0
    say("## 1. Closed-form K against a finite-difference Hessian of the exact energy\n")
    say(
        f"Fixture: 7 sphere-tipped steel fingers (r_A = {r_A * 1e3:g} mm) on an aluminium "
        "ellipsoid 60 x 40 x 30 mm, f_T = 50 N (`tests/test_finite_difference.py`). "
        "Reference: Richardson-extrapolated central differences of the exact energy of eq. (5), "
        "overlap = r_A - distance(tip centre, ellipsoid) by a root solve per contact "
        "(`tests/helpers/exact_overlap.py`), at the equilibrium the analysis found. Agreement: max "
        "|K - H|_ij / sqrt(|K_ii K_jj|) (the test's measure) and the relative Frobenius error.\n"
    )
    rows, out = [], {}
    for model in ("hertz", "linear"):
        fx = tfd.ellipsoid_fixture(tfd.SEVEN, r_A, f_T, model=model, stiffness=3e7)
        an = analyze(fx)
        cs = contacts.build(fx)
        forces = an.preload.forces

        calls = [0]
        energy = tfd.energy

        def counted(*a, _energy=energy, _calls=calls, **k):
            _calls[0] += 1
            return _energy(*a, **k)

        tfd.energy = counted
        try:
            H = tfd.fd_stiffness(an, r_A)
        finally:
            tfd.energy = energy
        n_energy = calls[0]
        kern = fixture_kernel(fx, cs, an.scaling.l_c)
        assert np.allclose(kernel.evaluate(kern, forces[None]).K[0], an.K)
        err = tfd.compare(an.K, H)
        frob = np.linalg.norm(an.K - H) / np.linalg.norm(H)

        t = interleaved(
            {
                "kernel": lambda kern=kern, forces=forces: kernel.evaluate(kern, forces[None]),
                "build": lambda fx=fx, forces=forces, l_c=an.scaling.l_c: kernel.evaluate(
                    fixture_kernel(fx, contacts.build(fx), l_c), forces[None]
                ),
                "analyze": lambda fx=fx: analyze(fx),
                "fd": lambda an=an: tfd.fd_stiffness(an, r_A),
            },
            cfg.repeat,
            number={"kernel": 200, "build": 20, "analyze": 20},
        )
        t_kernel, t_build, t_analyze, t_fd = t["kernel"], t["build"], t["analyze"], t["fd"]
        for what, st in (
            ("kernel: `kernel.evaluate` (K, K~, classes; contacts given)", t_kernel),
            ("contacts.build + kernel", t_build),
            ("full `analyze` (preload, K, stability, scaling)", t_analyze),
        ):
            rows.append(
                [model, what, st.fmt(), ratio(t_fd.median, st.median), f"{err:.1e}", f"{frob:.1e}"]
            )
        rows.append(
            [
                model,
                f"FD Hessian of the exact energy ({n_energy} energy evaluations)",
                t_fd.fmt(),
                "1x",
                "reference",
                "",
            ]
        )
        out[model] = {"kernel": t_kernel, "analyze": t_analyze, "fd": t_fd, "err": err}
    say(
        table(
            [
                "model",
                "method",
                "time per K",
                "FD time / this",
                "max rel. error",
                "Frobenius rel. error",
            ],
            rows,
            "llrrrr",
        )
    )
    say()
    out["housing"] = bench_kernel_target(cfg)
    return out


#: Issue 18: one K for seven contacts >= 1000x faster than the FD Hessian, a whole
#: analytic ``analyze`` >= 100x.
KERNEL_RATIO_TARGET = 1000.0
KERNEL_TIME_TARGET = 50e-6  # issue 18: one K of seven contacts [s]
ANALYZE_RATIO_TARGET = 100.0
#: The loads' nonlinear solves and lift-off search: a full `analyze` of
#: ``housing_7fixel`` at most this multiple of the unloaded one (branch `liftoff`).
LOADS_RATIO_TARGET = 3.0
#: Batch of the batched per-K time (the sweep's chunk).
KERNEL_BATCH = 4096


def seconds(t: float) -> str:
    return f"{t * 1e3:g} ms" if t < 1 else f"{t:g} s"


def met(ok: bool) -> str:
    return "met" if ok else "**NOT met**"


def python_calls(fn, n: int) -> float:
    """Python-level function calls (cProfile's count, C functions included) per call of
    ``fn``, over n calls."""
    import cProfile
    import pstats

    prof = cProfile.Profile()
    prof.enable()
    for _ in range(n):
        fn()
    prof.disable()
    return pstats.Stats(prof).total_calls / n


def bench_kernel_target(cfg) -> dict:
    """Issue 18's kernel ratio on the shipped ``housing_7fixel`` example."""
    import test_finite_difference as tfd
    from fixstiff import kernel, load_fixture
    from fixstiff.analysis import analyze, fixture_kernel
    from fixstiff.cli import example_path
    from fixstiff.geometry import contacts

    fx = load_fixture(example_path("housing_7fixel")).fixture
    radii = {r for f in fx.fixels for r in f.tip.radii}
    assert len(radii) == 1, "the FD reference needs equal sphere tips"
    r_A = radii.pop()
    an = analyze(fx)
    unloaded = dataclasses.replace(fx, loads=())
    kern = fixture_kernel(fx, contacts.build(fx), an.scaling.l_c)
    F = an.preload.forces
    assert np.allclose(kernel.evaluate(kern, F[None]).K[0], an.K)
    # a batch of preload levels: forces of a paper grasp scale with f_T
    FB = np.geomspace(0.5, 2.0, KERNEL_BATCH)[:, None] * F[None, :]
    H = tfd.fd_stiffness(an, r_A)
    err = tfd.compare(an.K, H)
    per_load = load_solves(fx)
    t = interleaved(
        {
            "kernel": lambda: kernel.evaluate(kern, F[None]),
            "batch": lambda: kernel.evaluate(kern, FB),
            "unloaded": lambda: analyze(unloaded),
            "contacts": lambda: contacts.build(unloaded),
            "analyze": lambda: analyze(fx),
            "fd": lambda: tfd.fd_stiffness(an, r_A),
        },
        cfg.repeat,
        number={"kernel": 200, "unloaded": 20, "contacts": 50, "analyze": 5},
    )
    # CPU time of this process, the same interleaving: waiting for a core (a shared
    # machine's load) does not count, so the ratio swings less than the wall clock's
    cpu = interleaved(
        {"unloaded": lambda: analyze(unloaded), "fd": lambda: tfd.fd_stiffness(an, r_A)},
        cfg.repeat,
        number={"unloaded": 20},
        timer=time.process_time,
    )
    r_cpu = cpu["fd"].median / cpu["unloaded"].median
    per_k = t["batch"].per(KERNEL_BATCH)
    r_kernel = t["fd"].median / t["kernel"].median
    r_batch = t["fd"].median / per_k.median
    # the target's `analyze` is the analysis itself (contacts, preload, K, stability); the
    # loads' nonlinear response and lift-off search are a separate cost, timed beside it
    r_analyze = t["fd"].median / t["unloaded"].median
    loads_ms = 1e3 * (t["analyze"].median - t["unloaded"].median)
    say(
        f"Issue 18's kernel target on the shipped `housing_7fixel` example (7 Hertz contacts, "
        f"r_A = {r_A * 1e3:g} mm, f_T = {an.preload.total:g} N, 2 load cases): "
        "`kernel.evaluate(kern, forces)` (K1, K2, K, K~, eigenvalues, classes; contacts "
        "and `fixture_kernel` built once) against the same FD Hessian of the exact energy at "
        f"the analysed state (agreement {err:.1e}). Batched: {KERNEL_BATCH} preload levels "
        "(f_T x 0.5..2) in one call, per K.\n"
    )
    rows = [
        [
            "`kernel.evaluate`, batch of one",
            t["kernel"].fmt(),
            ratio(t["fd"].median, t["kernel"].median),
            f">= {KERNEL_RATIO_TARGET:g}x; <= {KERNEL_TIME_TARGET * 1e6:g} us",
            f"{met(r_kernel >= KERNEL_RATIO_TARGET)}; "
            f"{met(t['kernel'].median <= KERNEL_TIME_TARGET)}",
        ],
        [
            f"`kernel.evaluate`, batch of {KERNEL_BATCH}, per K",
            per_k.fmt(),
            ratio(t["fd"].median, per_k.median),
            "",
            "",
        ],
        [
            "`analyze` without the loads (contacts, preload, K, stability, margins)",
            t["unloaded"].fmt(),
            ratio(t["fd"].median, t["unloaded"].median),
            f">= {ANALYZE_RATIO_TARGET:g}x",
            met(r_analyze >= ANALYZE_RATIO_TARGET),
        ],
        [
            "`analyze` without the loads, CPU time (`time.process_time`)",
            cpu["unloaded"].fmt(),
            ratio(cpu["fd"].median, cpu["unloaded"].median),
            f">= {ANALYZE_RATIO_TARGET:g}x",
            met(r_cpu >= ANALYZE_RATIO_TARGET),
        ],
        [
            "of it: `contacts.build` (locate, curvatures, Hertz laws; branch `contacts3`)",
            t["contacts"].fmt(),
            ratio(t["fd"].median, t["contacts"].median),
            "",
            "",
        ],
        [
            f"full `analyze` (adds {len(fx.loads)} loads' nonlinear solves and lift-off "
            f"search: {loads_ms:.3g} ms; nonlinear solves per load "
            + ", ".join(str(n) for n in per_load)
            + ")",
            t["analyze"].fmt(),
            ratio(t["fd"].median, t["analyze"].median),
            "",
            "",
        ],
        [
            "full `analyze` / `analyze` without the loads",
            ratio(t["analyze"].median, t["unloaded"].median),
            "",
            f"<= {LOADS_RATIO_TARGET:g}x",
            met(t["analyze"].median <= LOADS_RATIO_TARGET * t["unloaded"].median),
        ],
        ["FD Hessian of the exact energy", t["fd"].fmt(), "1x", "", "reference"],
        ["FD Hessian of the exact energy, CPU time", cpu["fd"].fmt(), "1x", "", "reference"],
    ]
    say(table(["method", "time per K", "FD time / this", "target", ""], rows, "lrrrl"))
    say()
    # what the load of a shared machine does not change: Python-level calls (cProfile)
    calls_k = python_calls(lambda: kernel.evaluate(kern, F[None]), 200)
    calls_u = python_calls(lambda: analyze(unloaded), 20)
    say(
        f"Python-level calls (cProfile): {calls_k:.0f} per K (batch of one), "
        f"{calls_u:.0f} per `analyze` without the loads.\n"
    )
    return {
        "calls_kernel": calls_k,
        "calls_unloaded": calls_u,
        "kernel": t["kernel"],
        "per_k": per_k,
        "analyze": t["analyze"],
        "unloaded": t["unloaded"],
        "contacts": t["contacts"],
        "fd": t["fd"],
        "ratio": r_kernel,
        "ratio_batch": r_batch,
        "ratio_analyze": r_analyze,
        "unloaded_cpu": cpu["unloaded"],
        "fd_cpu": cpu["fd"],
        "ratio_analyze_cpu": r_cpu,
        "err": err,
        "solves_per_load": per_load,
    }


def load_solves(fx) -> list[int]:
    """Nonlinear solves of each load's `response.respond` in one `analyze` of ``fx``: the
    whole load, the lift-off search's trials and the probe past its root, each a
    globalised `statics.solve` or (branch `liftoff`) plain Newton steps from the tangent
    (`response._corrected`, counted where it reached an equilibrium)."""
    from fixstiff import response
    from fixstiff.analysis import analyze
    from fixstiff.mechanics import statics

    counts: list[int] = []
    solve, respond = statics.solve, response.respond
    corrected = getattr(response, "_corrected", None)

    def counted_solve(*a, **k):
        if counts:
            counts[-1] += 1
        return solve(*a, **k)

    def counted_corrected(*a, **k):
        assert corrected is not None
        st = corrected(*a, **k)
        counts[-1] += st is not None
        return st

    def counted_respond(*a, **k):
        counts.append(0)
        return respond(*a, **k)

    statics.solve, response.respond = counted_solve, counted_respond
    if corrected is not None:
        response._corrected = counted_corrected
    try:
        analyze(fx)
    finally:
        statics.solve, response.respond = solve, respond
        if corrected is not None:
            response._corrected = corrected
    return counts


# ---------------------------------------------------------------------------------------
# 2. the command line as a whole process, and where start-up goes
# ---------------------------------------------------------------------------------------


def ellipsoid_mesh(n_faces: int, semi_axes_mm=(60.0, 40.0, 30.0)):
    """UV ellipsoid with about ``n_faces`` triangles, poles on the long (x) axis."""
    import trimesh

    n = max(8, int(round(np.sqrt(n_faces / 4.0))))
    sphere = trimesh.creation.uv_sphere(radius=1.0, count=[n, n])
    v = sphere.vertices[:, [2, 0, 1]] * np.asarray(semi_axes_mm)  # cyclic: keeps winding
    return trimesh.Trimesh(v, sphere.faces, process=False)


def housing_mesh_fixture(tmp: Path, n_faces: int) -> tuple[Path, int]:
    """The housing example with its ellipsoid replaced by an STL mesh (mm) next to it."""
    import yaml

    from fixstiff.cli import example_path

    mesh = ellipsoid_mesh(n_faces)
    stl = tmp / "housing.stl"
    mesh.export(stl)
    doc = yaml.safe_load(example_path("housing_7fixel").read_text(encoding="utf-8"))
    doc["name"] = f"Aluminium housing, seven fixels, {len(mesh.faces)}-face mesh"
    del doc["part"]["shape"]
    doc["part"]["mesh"] = stl.name
    doc["part"]["scale"] = "1 mm"
    path = tmp / "housing_mesh.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path, len(mesh.faces)


COLD_IMPORTS = (
    "numpy",
    "yaml",
    "rich.console",
    "typer",
    "pydantic",
    "typer._adapters",
    "fixstiff.cli",
    "fixstiff.io.fixture_file",
    "fixstiff.analysis",
    "scipy.special",
    "scipy.linalg",
    "scipy.optimize",
    "scipy.spatial",
    "trimesh",
    "matplotlib.pyplot",
)


def environments(tmp: Path) -> dict[str, dict | None]:
    """The environment as it is, and one with a bytecode cache (``PYTHONPYCACHEPREFIX`` in
    the temp dir, ``PYTHONDONTWRITEBYTECODE`` unset) as an installed package has it.  An
    editable install under ``PYTHONDONTWRITEBYTECODE=1`` compiles fixstiff's sources at
    every start.  Both use a mesh cache in the temp dir (the warm-up run fills it)."""
    as_is = {**os.environ, "FIXSTIFF_CACHE_DIR": str(tmp / "mesh-cache")}
    cached = dict(as_is)
    cached.pop("PYTHONDONTWRITEBYTECODE", None)
    cached["PYTHONPYCACHEPREFIX"] = str(tmp / "pycache")
    return {"as is": as_is, "bytecode cached": cached}


#: Issue 18's start-up targets: whole-process wall time over ``python -c 'import
#: numpy'``'s, medians of the same interleaved rounds.
STARTUP_TARGETS = {"help": 1.5, "analytic": 2.5, "mesh example": 3.0}


def bench_cli(cfg, tmp: Path) -> dict:
    say("## 2. `fixstiff analyze` as a whole process\n")
    fx_cmd = fixstiff_command()
    py = sys.executable
    mesh_yaml, faces = housing_mesh_fixture(tmp, 100_000)
    rep = cfg.process_repeat
    envs = environments(tmp)
    as_is = "as is" if os.environ.get("PYTHONDONTWRITEBYTECODE") else None
    # (label, command, issue 18 target key or None)
    cases = [
        ("`python -c pass` (interpreter alone)", [py, "-c", "pass"], None),
        ("`python -c 'import numpy'`", [py, "-c", "import numpy"], None),
        ("`fixstiff --help`", fx_cmd + ["--help"], "help"),
        (
            "`fixstiff analyze --example housing_7fixel` (analytic ellipsoid, 7 fixels, 3-D)",
            fx_cmd + ["analyze", "--example", "housing_7fixel"],
            "analytic",
        ),
        (
            "`fixstiff analyze --example example4_triangle` (analytic, planar, 3 fixels)",
            fx_cmd + ["analyze", "--example", "example4_triangle"],
            "analytic",
        ),
        (
            "`fixstiff analyze --example housing_mesh` (the shipped 5,120-face STL, 7 fixels; "
            "mesh cache warm)",
            fx_cmd + ["analyze", "--example", "housing_mesh"],
            "mesh example",
        ),
        (
            f"`fixstiff analyze housing_mesh.yaml` ({faces:,}-face STL, 7 fixels; mesh cache warm)",
            fx_cmd + ["analyze", str(mesh_yaml)],
            None,
        ),
        (
            "the same with `--no-cache` (the mesh read and cleaned)",
            fx_cmd + ["analyze", str(mesh_yaml), "--no-cache"],
            None,
        ),
    ]
    # the code before (section 8's --baseline tree) in the same rounds, its own mesh cache
    # and bytecode: the rows whose multiples the start-up targets are about
    before: dict[str, dict[str, str]] = {}
    if cfg.baseline is not None:
        for label, cmd, _ in [cases[1 + k] for k in (2, 4)]:
            name = f"{label}, before (`{cfg.baseline.name}`)"
            cases.append((name, cmd, None))
            before[name] = {
                "PYTHONPATH": str(cfg.baseline),
                "FIXSTIFF_CACHE_DIR": str(tmp / "mesh-cache-baseline"),
            }
    on_path = shutil.which("fixstiff")
    if on_path and Path(on_path).resolve() != Path(fx_cmd[0]).resolve():
        cases.append(
            (
                f"`fixstiff --help` through `{on_path}` (e.g. a pyenv shim)",
                [on_path, "--help"],
                None,
            )
        )
    runs = {}
    for env_name, env in envs.items():
        if env_name == "as is" and as_is is None:
            continue  # bytecode is written here anyway: one column suffices

        def env_of(label, env=env, env_name=env_name):
            if label not in before:
                return env
            extra = dict(before[label])
            if "PYTHONPYCACHEPREFIX" in env:
                extra["PYTHONPYCACHEPREFIX"] = str(tmp / f"pycache-baseline-{env_name}")
            return {**env, **extra}

        timed = time_processes({label: (cmd, env_of(label)) for label, cmd, _ in cases}, rep)
        runs[env_name] = timed
    cols = list(runs)
    numpy_label = cases[1][0]
    rows = []
    status = {}
    for label, _, target in cases:
        row = [label]
        for env_name in cols:
            ps = runs[env_name][label]
            x = ps.wall.median / runs[env_name][numpy_label].wall.median
            row.append(f"{ps.wall.fmt()} = {x:.2f}x")
        if target is None:
            row.append("")
        else:
            xs = [runs[c][label].wall.median / runs[c][numpy_label].wall.median for c in cols]
            goal = STARTUP_TARGETS[target]
            ok = [x <= goal for x in xs]
            status[label] = (xs[-1], goal, ok[-1])
            row.append(
                f"<= {goal:g}x: "
                + " / ".join("met" if o else "**not met**" for o in ok)
                + ("" if len(cols) == 1 else f" ({' / '.join(cols)})")
            )
        row.append(f"{runs[cols[-1]][label].max_rss_mb:.0f}")
        rows.append(row)
    say(
        f"Whole-process wall time (`{fx_cmd[0]}`; output to /dev/null; {rep} interleaved "
        "rounds after a warm-up) and its multiple of `python -c 'import numpy'`'s in the "
        "same rounds; peak RSS by `/usr/bin/time -f %M`. Issue 18's targets: `--help` <= "
        "1.5x, an analytic `analyze` <= 2.5x, the shipped mesh example <= 3x `import "
        "numpy` (issue 7's was < 0.5 s). "
        + (
            "'as is': this environment sets `PYTHONDONTWRITEBYTECODE=1` and fixstiff is an "
            "editable install, so its modules are compiled from source at every start; "
            "'bytecode cached': `PYTHONPYCACHEPREFIX` in a temp dir, as an installed package "
            "runs.\n"
            if as_is
            else "\n"
        )
    )
    say(
        table(
            ["command"] + [f"wall, {c}" for c in cols] + ["target (issue 18)", "peak RSS MB"],
            rows,
            "l" + "r" * len(cols) + "lr",
        )
    )
    say()
    out = {
        "runs": runs,
        "numpy": runs[cols[-1]][numpy_label].wall,
        "help": runs[cols[-1]][cases[2][0]].wall,
        "analytic": runs[cols[-1]][cases[3][0]].wall,
        "mesh example": runs[cols[-1]][cases[5][0]].wall,
        "mesh": runs[cols[-1]][cases[6][0]].wall,
        "status": {key: status[cases[i][0]] for key, i in (("help", 2), ("analytic", 3))}
        | {"mesh example": status[cases[5][0]]},
    }

    # in-process split of the analytic run: imports vs work
    from fixstiff import analyze, load_fixture
    from fixstiff.cli import example_path

    t_work = measure(
        lambda: analyze(load_fixture(example_path("housing_7fixel")).fixture), rep, number=10
    )
    say(
        f"In-process, after the imports, loading and analysing `housing_7fixel` takes "
        f"{t_work.fmt()}: the rest of the process is interpreter start-up and imports.\n"
    )
    out["report"] = bench_plain_report(rep)
    import trimesh  # noqa: F401 - imported before timing, as the process imports it

    from fixstiff.geometry.mesh import cache as mesh_cache

    def mesh_parts():
        t0 = time.perf_counter()
        with mesh_cache.disabled():  # the pipeline itself (section 8 times the cache)
            fx = load_fixture(mesh_yaml).fixture
        t1 = time.perf_counter()
        fx.part.mesh.sample_points()  # the deflection points (cached on the PartMesh)
        t2 = time.perf_counter()
        analyze(fx)
        return t1 - t0, t2 - t1, time.perf_counter() - t2

    mesh_parts()
    parts = [mesh_parts() for _ in range(max(3, rep - 2))]
    t_load, t_hull, t_rest = (Stats(tuple(p[i] for p in parts)) for i in range(3))
    say(
        f"The {faces:,}-face mesh fixture in-process, after the imports: `load_fixture` "
        f"(mesh read and cleaned) {t_load.fmt()}; `PartMesh.sample_points()` (the "
        f"deflection points: trimesh's convex hull) {t_hull.fmt()}; the rest of `analyze` "
        f"(7 fixels located, K, stability, deflections) {t_rest.fmt()}.\n"
    )
    out["mesh_parts"] = (t_load, t_hull, t_rest)

    # where the start-up goes
    entry = "import sys; sys.argv = {!r}; from fixstiff.cli import main; main()"
    codes = {
        "import fixstiff.cli": "import fixstiff.cli",
        "fixstiff --help": entry.format(["fixstiff", "--help"]),
        "analyze housing_7fixel": entry.format(
            ["fixstiff", "analyze", "--example", "housing_7fixel"]
        ),
        "analyze --example housing_mesh": entry.format(
            ["fixstiff", "analyze", "--example", "housing_mesh"]
        ),
        "analyze housing_mesh.yaml": entry.format(["fixstiff", "analyze", str(mesh_yaml)]),
    }
    cached = envs["bytecode cached"]
    reports = {k: [import_times(c, env=cached) for _ in range(3)] for k, c in codes.items()}
    if as_is:
        reports["analyze housing_7fixel, as is"] = [
            import_times(codes["analyze housing_7fixel"]) for _ in range(3)
        ]
    packages: dict[str, dict[str, float]] = {}
    for key, rs in reports.items():
        per = [by_package(r) for r in rs]
        names = set().union(*per)
        packages[key] = {n: float(np.median([p.get(n, 0.0) for p in per])) for n in names}
    top = sorted(packages["analyze housing_mesh.yaml"].items(), key=lambda kv: -kv[1])[:16]
    rows = [
        [name] + [f"{1e3 * packages[k].get(name, 0.0):.0f}" for k in reports] for name, _ in top
    ]
    rows.append(["**total**"] + [f"{1e3 * sum(packages[k].values()):.0f}" for k in reports])
    say(
        "Import time by top-level package, ms (`python -X importtime`, self times summed per "
        "package, median of 3, bytecode cached unless 'as is'; importtime adds overhead of "
        "its own):\n"
    )
    say(table(["package"] + [f"`{k}`" for k in reports], rows))
    say()

    for key, what in (
        ("analyze housing_7fixel", "analyze --example housing_7fixel"),
        ("analyze --example housing_mesh", "analyze --example housing_mesh"),
        ("analyze housing_mesh.yaml", "analyze housing_mesh.yaml"),
    ):
        roots = sorted((e for e in reports[key][0] if e.depth == 0), key=lambda e: -e.cumulative_us)
        say(
            f"Largest top-level imports of `fixstiff {what}` (cumulative ms, "
            "one run, bytecode cached): "
            + ", ".join(f"`{e.name}` {e.cumulative_us / 1e3:.0f}" for e in roots[:8])
            + ".\n"
        )

    # cold import of each heavy module in a fresh process, minus the bare interpreter
    loaded = {k: {e.name for e in rs[0]} for k, rs in reports.items()}
    mods = [m for m in COLD_IMPORTS if _importable(m)]
    cmds = {"": ([py, "-c", "pass"], cached)}
    cmds.update({m: ([py, "-c", f"import {m}"], cached) for m in mods})
    cold = time_processes(cmds, max(3, rep - 2))
    base = cold[""].wall.median
    rows = []
    for mod in COLD_IMPORTS:
        if mod not in cold:
            rows.append([f"`{mod}`", "not installed", "", "", "", ""])
            continue
        rows.append(
            [f"`{mod}`", f"{max(0.0, 1e3 * (cold[mod].wall.median - base)):.0f}"]
            + [
                "yes" if mod in loaded[k] else "no"
                for k in (
                    "fixstiff --help",
                    "analyze housing_7fixel",
                    "analyze --example housing_mesh",
                    "analyze housing_mesh.yaml",
                )
            ]
        )
    say(
        "Cold import of single modules in a fresh process (median wall minus the bare "
        "interpreter's, ms, bytecode cached) and whether each is loaded by `--help` / by "
        "`analyze` (mesh: the shipped example and the 100k-face fixture, cache warm):\n"
    )
    say(
        table(
            [
                "module",
                "cold import ms",
                "in --help",
                "in analyze (analytic)",
                "in analyze (mesh example)",
                "in analyze (100k mesh)",
            ],
            rows,
            "lrllll",
        )
    )
    say()
    out["work"] = t_work
    out["packages"] = packages
    return out


def bench_plain_report(rep: int) -> tuple[Stats, Stats]:
    """The piped report of `housing_7fixel` in-process: rich's plain console against the
    rich-free writer the CLI uses where its bytes are certain (fixstiff.render.plain);
    the bytes are compared, and the process-level gain includes rich's imports too."""
    import importlib
    import io

    from fixstiff import analyze, load_fixture
    from fixstiff.cli import example_path
    from fixstiff.render.plain import PlainConsole
    from fixstiff.render.report import render

    cli_app = importlib.import_module("fixstiff.cli.app")
    path = example_path("housing_7fixel")
    an = analyze(load_fixture(path).fixture)
    old_stdout = sys.stdout

    def with_rich() -> str:
        sys.stdout = buf = io.StringIO()  # console() picks the piped (plain) console
        try:
            render(an, cli_app.console(), source=str(path), plain=True)
        finally:
            sys.stdout = old_stdout
        return buf.getvalue()

    def without_rich() -> str:
        con = PlainConsole(cli_app.PLAIN_WIDTH)
        render(an, con, source=str(path), plain=True)
        return con.text()

    if with_rich() != without_rich():
        raise SystemExit("the plain writer's report differs from rich's")
    t_rich = measure(with_rich, rep, number=10)
    t_plain = measure(without_rich, rep, number=10)
    say(
        f"The piped report of `housing_7fixel` in-process (after the imports, the same "
        f"bytes): rich's console {t_rich.fmt()}, the plain writer {t_plain.fmt()} "
        f"({t_rich.median / t_plain.median:.0f}x); the process also no longer imports "
        f"rich (see the tables below).\n"
    )
    return t_rich, t_plain


def _importable(module: str) -> bool:
    from importlib.util import find_spec

    try:
        return find_spec(module) is not None
    except ModuleNotFoundError:
        return False


# ---------------------------------------------------------------------------------------
# 3. preload sweep: vectorised against a loop over analyze
# ---------------------------------------------------------------------------------------


def bench_sweep(cfg) -> dict | None:
    say("## 3. Preload sweep: vectorised against a loop over `analyze`\n")
    try:
        from fixstiff.sweep import sweep
    except ImportError as exc:
        say(f"skipped: `fixstiff.sweep` is not available ({exc})\n")
        return None
    from fixstiff import analyze, load_fixture
    from fixstiff.cli import example_path

    rows, out = [], {}
    for name in ("housing_7fixel", "example4_triangle", "example9_four_fingers"):
        fx = load_fixture(example_path(name)).fixture
        f0 = fx.preload or 100.0
        for n in cfg.sweep_levels:
            levels = np.geomspace(0.1 * f0, 10.0 * f0, n)
            step = max(1, n // 100)
            loop_levels = levels[::step]

            def vectorised(fx=fx, levels=levels):
                return sweep(fx, levels, models=[fx.model])[fx.model]

            def loop(fx=fx, loop_levels=loop_levels):
                return [analyze(fx.replace(preload=float(f))) for f in loop_levels]

            t = interleaved({"sweep": vectorised, "loop": loop}, cfg.repeat)
            res, ans = vectorised(), loop()
            agree = max(
                np.max(np.abs(res.eigenvalues[i * step] - a.stability.eigenvalues))
                for i, a in enumerate(ans)
            )
            same_cls = all(res.classes[i * step] == a.stability.cls for i, a in enumerate(ans))
            t_v, t_loop = t["sweep"].per(n), t["loop"].per(len(loop_levels))
            rows.append(
                [
                    f"`{name}`",
                    n,
                    len(res.critical),
                    f"{1 / t_v.median:,.0f} ({1 / t_v.max:,.0f}-{1 / t_v.min:,.0f})",
                    f"{1 / t_loop.median:,.0f} ({1 / t_loop.max:,.0f}-{1 / t_loop.min:,.0f})",
                    ratio(t_loop.median, t_v.median),
                    f"{agree:.0e}, classes {'equal' if same_cls else 'DIFFER'}",
                ]
            )
            out[(name, n)] = (t_v, t_loop)
    say(
        "Levels per second, median (min-max). `sweep(fixture, levels, models=[model])` "
        "evaluates all levels at once (eigenvalues of K~ and K~1, classes, deflections of "
        "every load case, and the critical preloads refined by Brent's method); the loop "
        "calls `analyze(fixture.replace(preload=f))` per level, timed on every "
        "ceil(n/100)-th level (at most 100). f_T from 0.1 to 10 times the example's "
        "preload, geometric. Agreement: max |eigenvalue of K~ (sweep) - (analyze)| at the "
        "looped levels.\n"
    )
    say(
        table(
            [
                "fixture",
                "levels",
                "critical preloads",
                "sweep levels/s",
                "`analyze` loop levels/s",
                "speed-up",
                "agreement",
            ],
            rows,
            "lrrrrrl",
        )
    )
    say()
    return out


# ---------------------------------------------------------------------------------------
# 4. mesh pipeline against face count
# ---------------------------------------------------------------------------------------


def bench_mesh_growth(cfg, tmp: Path) -> dict:
    import bench_mesh

    say("## 4. Mesh pipeline against face count\n")
    points = bench_mesh.fixel_points()
    rows, faces, totals, peaks = [], [], [], []
    for n in cfg.mesh_sizes:
        path = tmp / f"torus_{n}.stl"
        mesh = bench_mesh.torus(n)
        mesh.export(path)
        bench_mesh.run(path, points)  # warm the page cache and imports
        runs = [bench_mesh.run(path, points) for _ in range(cfg.mesh_repeat)]
        total = Stats(tuple(r["total"] for r in runs))
        load = Stats(tuple(r["load"] for r in runs))
        per_fixel = Stats(tuple(r["per_fixel"] for r in runs))
        peak = bench_mesh.peak_memory(path, points)
        faces.append(len(mesh.faces))
        totals.append(total.median)
        peaks.append(peak)
        rows.append(
            [
                f"{len(mesh.faces):,}",
                load.fmt(),
                total.fmt(),
                f"{1e3 * per_fixel.median:.1f}",
                f"{peak:.0f}",
                f"{runs[0]['own_mb']:.1f}",
            ]
        )
        path.unlink()
    say(
        "UV-torus binary STL in mm (`bench_mesh.torus`), `load_mesh(path, scale=0.001)` + the "
        "first 7 `locate` calls (closest point, feature check, curvature fit; the first also "
        "builds the vertex grid) = total. Peak memory by tracemalloc over load + 7 fixels "
        "(separate run). 'mesh MB' = the cleaned vertex and face arrays.\n"
    )
    say(
        table(
            [
                "faces",
                "load",
                "total (load + 7 fixels)",
                "ms/fixel after load",
                "peak MB",
                "mesh MB",
            ],
            rows,
        )
    )
    big = [i for i, f in enumerate(faces) if f >= 1e5]
    out = {"faces": faces, "totals": totals, "peaks": peaks}
    if len(big) >= 2:
        fb = [faces[i] for i in big]
        e_t = growth_exponent(fb, [totals[i] for i in big])
        e_m = growth_exponent(fb, [peaks[i] for i in big])
        say(
            f"\nGrowth over {fb[0]:,}..{fb[-1]:,} faces: time ~ faces^{e_t:.2f}, "
            f"peak memory ~ faces^{e_m:.2f}."
        )
        out.update(time_exponent=e_t, memory_exponent=e_m)
    say()
    return out


# ---------------------------------------------------------------------------------------
# 5. batch tolerance study
# ---------------------------------------------------------------------------------------

#: Issue 17's scale target: variants per second on one core, geometry included.
STUDY_TARGET = 20_000


def bench_batch(cfg, cli: dict | None = None) -> dict:
    """``fixstiff study`` of the shipped housing example: a loop of ``analyze`` over
    variants (what a user writes by hand), the study sample by sample (the path of studies
    the batch does not cover), the batched study serially on one core, and on a local Dask
    cluster of 2 workers (start-up included) when the dask extra is installed."""
    from dataclasses import replace

    from fixstiff import load_fixture
    from fixstiff.analysis import analyze
    from fixstiff.cli import example_path
    from fixstiff.study import run as study_run
    from fixstiff.study.sampling import sample_values, variant

    n, n_slow = cfg.study_variants, cfg.variants
    say(f"## 5. Tolerance study: {n:,} variants (`fixstiff study`)\n")
    doc = load_fixture(example_path("housing_7fixel"))
    job = study_run.make_job(doc.fixture, doc.study.replace(samples=n), doc.requirements)
    slow = replace(job, spec=job.spec.replace(samples=n_slow), batch=None)
    spec = slow.spec

    def loop():
        for i in range(n_slow):
            analyze(variant(job.fixture, job.frames, spec.variables, sample_values(spec, i)))

    modes = {
        "loop": (loop, n_slow),
        "alone": (lambda: study_run.execute(slow), n_slow),
        "batch": (lambda: study_run.execute(job), n),
    }
    dask = _importable("dask.distributed")
    if dask:
        modes["dask"] = (lambda: study_run.execute(job, workers=2), n)
    t = interleaved({k: f for k, (f, _) in modes.items()}, cfg.batch_repeat, warmup=0)
    labels = {
        "loop": "`analyze` of each variant in a loop (with each load's lift-off search)",
        "alone": "`study`, sample by sample (analyze + check rules per sample)",
        "batch": "`study`, batched (this process, one core)",
        "dask": "`study --workers 2`, batched, Dask LocalCluster (start-up included)",
    }
    rows = []
    for k, st in t.items():
        m = modes[k][1]
        rate = f"{m / st.median:,.0f} ({m / st.max:,.0f}-{m / st.min:,.0f})"
        rows.append([labels[k], f"{m:,}", st.fmt(), rate, f"{1e6 * st.median / m:,.1f}"])
    res = study_run.execute(job)
    alone = len(res.errors)
    say(
        f"`housing_7fixel` and its `study:` section ({len(job.spec.variables)} variables: "
        "points in the tangent plane re-located on the ellipsoid, tip radii, moduli, "
        f"preload, loads; 2 load cases, 4 requirements and loads_held). "
        f"{cfg.batch_repeat} runs each, interleaved; blocks of {study_run.BATCH_CHUNK} "
        f"samples. Samples the batch handed to the one-by-one path: {alone} of {n:,}.\n"
    )
    say(table(["mode", "samples", "time for all", "variants/s", "us/variant"], rows))
    rate = n / t["batch"].median
    per = n_slow / t["alone"].median
    say(
        f"\nIssue 17's target, {STUDY_TARGET:,} variants/s on one core: "
        f"{met(rate >= STUDY_TARGET)} ({rate:,.0f}/s"
        + ("" if rate >= STUDY_TARGET else f", {STUDY_TARGET / rate:.1f}x short")
        + f"); the batch is {ratio(rate, per)} the sample-by-sample study."
        + (
            f" Dask speed-up {ratio(t['batch'].median, t['dask'].median)} on 2 workers, "
            "the cluster's start-up (about 2 s) included "
            f"(1-min load average {os.getloadavg()[0]:.2f})."
            if dask
            else " (dask not installed: `pip install 'fixstiff[dask]'` for the 2-worker row.)"
        )
        + "\n"
    )
    return {"single": t["batch"], "pool": t.get("dask"), "n": n, "rate": rate}


# ---------------------------------------------------------------------------------------
# 6. clamped fixtures: clamped state, nonlinear load solve, clamp-force sweep
# ---------------------------------------------------------------------------------------

#: Issue 11's speed targets [s]: each solve after geometry, the sweep as a whole.
CLAMP_TARGETS = {"clamped": 2e-3, "solve": 2e-3, "respond": 2e-3, "sweep": 1.0}
CLAMP_SWEEP_LEVELS = 1000


def clamp_fixtures():
    """(label, description, fixture) of the clamped fixtures timed in section 6."""
    import test_clamps
    from fixstiff import load_fixture
    from fixstiff.cli import example_path
    from helpers import plate

    fx, _ = test_clamps._overconstrained()
    mill = plate.cutting_load(
        "face-milling", [-180.0, 120.0, -420.0], [0.01, 0.005, float(plate.HALF[2])]
    )
    shipped = load_fixture(example_path("plate_321_clamps")).fixture
    return [
        (
            f"{len(fx.fixels)}-contact plate",
            "`tests/test_clamps.py::_overconstrained` (analytic box 5 x 2.5 x 1.375 in, "
            "8 locators + 5 clamps, support springs on 3 fixels, a screw clamp, gravity) "
            "with a face-milling load at the tool tip added",
            fx.replace(loads=(mill,)),
        ),
        (
            f"`plate_321_clamps` ({len(shipped.fixels)} contacts)",
            f"the shipped example on its {shipped.part.mesh.n_faces:,}-face plate mesh "
            "(3-2-1 locators + 4 clamps, gravity, its face-milling load)",
            shipped,
        ),
    ]


def bench_clamped(cfg) -> dict:
    from fixstiff import kernel, response
    from fixstiff.analysis import analyze, default_length, fixture_kernel, gravity_load
    from fixstiff.clamp_sweep import clamp_sweep
    from fixstiff.geometry import contacts
    from fixstiff.linalg import dof_indices
    from fixstiff.mechanics import statics

    say("## 6. Clamped fixtures: clamped state, nonlinear load solve, clamp-force sweep\n")
    say(
        "Issue 11's targets: the clamped-state solve and one nonlinear load solve each "
        f"< {CLAMP_TARGETS['clamped'] * 1e3:g} ms after geometry (`contacts.build` and "
        "`analysis.fixture_kernel` done once, outside the timing), a clamp-scale sweep of "
        f"{CLAMP_SWEEP_LEVELS:,} levels < {CLAMP_TARGETS['sweep']:g} s. Timed: "
        "`response.clamped_state(kern, gravity)` (seating Newton solve, spring-clamp "
        "presets, the contact state at q*); `statics.solve` for the load on top of the "
        "clamped state from the linear guess (the solve `response.respond` makes at load "
        "factor 1); `response.respond(kern, base, w, K^-1 w)` as `analyze` calls it per "
        "load (that solve + the lift-off factor search by safeguarded Newton + a probe past "
        "the lift-off), and `response.lift_off_factor` alone; `clamp_sweep(fixture, "
        f"linspace(0.2, 3, {CLAMP_SWEEP_LEVELS}))` as a whole (contacts located once, "
        "batched seated states, K, classes, held / lift-off per load, onsets); a whole "
        "`analyze` for scale. Interleaved rounds, per call.\n"
    )
    rows, out = [], {}
    for label, description, fx in clamp_fixtures():
        cs = contacts.build(fx)
        kern = fixture_kernel(fx, cs, fx.l_c or default_length(fx, cs))
        g = gravity_load(fx)
        g = None if g is None else g[dof_indices(fx.planar)]
        base = response.clamped_state(kern, g)
        st = kernel.evaluate(kern, base.forces[None], grad=base.state.grad)
        w = np.asarray(fx.loads[0].wrench, float)
        lin = kernel.respond(kern, st, w[None]).twist[0, 0]
        nl = response.respond(kern, base, w, lin)
        # the benchmark times what analyze does
        an = analyze(fx)
        assert np.allclose([c.force for c in an.contacts], base.forces, rtol=1e-12, atol=0)
        assert an.loads[0].lift_off_factor == nl.lift_off_factor
        levels = np.linspace(0.2, 3.0, CLAMP_SWEEP_LEVELS)

        solves = [0]
        solve = statics.solve

        def counted(*a, _solve=solve, _n=solves, **k):
            _n[0] += 1
            return _solve(*a, **k)

        statics.solve = counted
        try:
            response.respond(kern, base, w, lin)
        finally:
            statics.solve = solve
        n_solves = solves[0]
        loaded = statics.solve(base.model, (base.wrench + w)[None], (base.q + lin)[None])

        t = interleaved(
            {
                "clamped": lambda kern=kern, g=g: response.clamped_state(kern, g),
                "solve": lambda base=base, w=w, lin=lin: statics.solve(
                    base.model, (base.wrench + w)[None], (base.q + lin)[None]
                ),
                "respond": lambda kern=kern, base=base, w=w, lin=lin: response.respond(
                    kern, base, w, lin
                ),
                "lift_off": lambda base=base, w=w, lin=lin, at=loaded.state: (
                    response.lift_off_factor(base, w, lin, at)
                ),
                "sweep": lambda fx=fx, levels=levels: clamp_sweep(fx, levels),
                "analyze": lambda fx=fx: analyze(fx),
            },
            cfg.repeat,
            number={"clamped": 20, "solve": 20, "respond": 3, "lift_off": 3, "analyze": 3},
        )
        res = clamp_sweep(fx, levels)
        factor = "none" if nl.lift_off_factor is None else f"{nl.lift_off_factor:.4g}"
        what = {
            "clamped": f"`clamped_state` ({base.iterations} Newton iterations)",
            "solve": f"`statics.solve`, one load ({loaded.iterations} Newton iterations)",
            "respond": f"`respond`, one load ({n_solves} `statics.solve` calls; "
            f"lift-off factor {factor})",
            "lift_off": "of which `lift_off_factor`",
            "sweep": f"`clamp_sweep`, {CLAMP_SWEEP_LEVELS:,} levels "
            f"({1e6 * t['sweep'].median / CLAMP_SWEEP_LEVELS:.0f} us/level)",
            "analyze": f"whole `analyze` ({len(fx.loads)} load)",
        }
        for key, desc in what.items():
            target = CLAMP_TARGETS.get(key)
            rows.append(
                [
                    label if key == "clamped" else "",
                    desc,
                    "" if target is None else f"< {seconds(target)}",
                    t[key].fmt(),
                    "" if target is None else met(t[key].median < target),
                ]
            )
        out[label] = {
            "k": cs.k,
            "t": t,
            "solves": n_solves,
            "sweep": res,
        }
        say(
            f"- {label}: {description}. Clamped state residual {base.residual:.1e}, "
            "clamping displacement "
            f"{1e6 * float(kernel.displacement(kern, base.q[None])[0][0]):.2f} um; sweep: "
            f"{len(res.critical)} class changes, least scale holding "
            + ", ".join(
                f"{n} {'none' if v is None else f'{v:.4g}'}" for n, v in res.min_scale.items()
            )
            + f", yield onset {'none' if res.yield_onset is None else f'{res.yield_onset:.4g}'}"
        )
    say()
    say(table(["fixture", "operation", "target", "time, median (min-max)", ""], rows, "llrrl"))
    say()
    return out


# ---------------------------------------------------------------------------------------
# 7. streamed sweep output (issue 18, goal 4)
# ---------------------------------------------------------------------------------------

#: Issue 18's targets for 1M levels of output: time against the API's, peak memory.
STREAM_TIME_RATIO, STREAM_MB = 2.0, 500.0
STREAM_EXAMPLE = "example9_four_fingers"

_API_SWEEP = """
import sys, numpy as np
from fixstiff.cli import example_path
from fixstiff.io.fixture_file import load_fixture
from fixstiff.sweep import sweep
fx = load_fixture(example_path({name!r})).fixture
res = sweep(fx, np.geomspace(100.0, 1e4, {n}))
"""
_OLD_JSON = (
    _API_SWEEP
    + """
from fixstiff.io.serialize import dumps, sweep_to_dict
with open({out!r}, "w") as fh:  # what `sweep --json` did: the whole object, indented
    fh.write(dumps(sweep_to_dict(res, [], "f.yaml")))
"""
)


def bench_stream(cfg, tmp: Path) -> dict:
    say("## 7. Streamed sweep output (issue 18, goal 4)\n")
    n, name = cfg.stream_levels, STREAM_EXAMPLE
    out = tmp / "sweep.out"
    fx_cmd = fixstiff_command()
    cli = [*fx_cmd, "sweep", "-e", name, "-p", f"100 N:10 kN:{n}", "--log", "-o", str(out)]
    py = sys.executable
    cmds = {
        "API `sweep()`": ([py, "-c", _API_SWEEP.format(name=name, n=n)], None),
        "before: `sweep()` + indented `json.dumps`": (
            [py, "-c", _OLD_JSON.format(name=name, n=n, out=str(out))],
            None,
        ),
        "`sweep --json -o`": ([*cli, "--json"], None),
        "`sweep --format ndjson -o`": ([*cli, "--format", "ndjson"], None),
        "`sweep --format csv -o`": ([*cli, "--format", "csv"], None),
    }
    sizes = {}
    for key, (cmd, env) in cmds.items():
        if key.startswith("API"):
            continue
        run_process(cmd, env)
        sizes[key] = out.stat().st_size / 2**20
    t = time_processes(cmds, cfg.stream_repeat, warmup=0)
    api = t["API `sweep()`"]
    rows = []
    for key, st in t.items():
        r = st.wall.median / api.wall.median
        streamed = key.startswith("`")
        rows.append(
            [
                key,
                st.wall.fmt(),
                f"{st.max_rss_mb:.0f}",
                "" if key.startswith("API") else f"{sizes[key]:.0f}",
                f"{r:.2f}x",
                met(r <= STREAM_TIME_RATIO and st.max_rss_mb <= STREAM_MB) if streamed else "",
            ]
        )
    say(
        f"`{name}` (4 Hertz fingers, planar, one load case) over {n:,} preload levels "
        "100 N .. 10 kN (geometric), each a whole process (start-up, loading the example, "
        "the sweep, critical preload refined; wall time median (min-max), peak RSS by "
        "`/usr/bin/time`). The API row keeps the result in memory and writes nothing; "
        "'before' is the former `sweep --json`: the whole result, `sweep_to_dict` and "
        "`json.dumps(indent=2)`. The streamed rows evaluate the levels in chunks of "
        "4096 and write each chunk as it is done (JSON: spooled and assembled at the end, "
        f"the file renamed into place). Targets: <= {STREAM_TIME_RATIO:g}x the API time, "
        f"<= {STREAM_MB:g} MB.\n"
    )
    say(table(["run", "wall time", "peak RSS MB", "output MB", "vs API", "target"], rows))
    say()
    return {"levels": n, "t": t, "sizes": sizes}


# ---------------------------------------------------------------------------------------
# 8. mesh cache (issue 18, goal 1)
# ---------------------------------------------------------------------------------------


#: Issue 18's targets for the mesh cache: a repeat ``analyze`` within this many I/O floors
#: (``numpy.fromfile`` of the STL) plus start-up; a cold load within this many seconds
#: with a peak of at most this many times the mesh's own arrays.
CACHE_WARM_FLOORS, CACHE_COLD_S, CACHE_COLD_PEAK = 3.0, 5.0, 3.0


#: One cold load in a fresh process: ``load_mesh`` of the STL in argv[1] (mm), with the
#: cache off ("none") or on an empty cache directory ("cold"), timed after the imports;
#: "peak": the "none" load under tracemalloc.  Prints JSON.
_COLD_CHILD = """
import json, sys, time, tracemalloc
import numpy
from fixstiff.geometry.mesh import load_mesh
stl, mode = sys.argv[1], sys.argv[2]
stages = []
if mode == "stages":  # each stage of the uncached load timed, its tracemalloc peak
    from fixstiff.geometry.mesh import load, repair
    from fixstiff.geometry.mesh.part import PartMesh

    def wrap(owner, name, label):
        fn = getattr(owner, name)
        def timed(*args, **kw):
            tracemalloc.reset_peak()
            held = tracemalloc.get_traced_memory()[0]
            t = time.perf_counter()
            result = fn(*args, **kw)
            took = time.perf_counter() - t
            stages.append([label, took, held, tracemalloc.get_traced_memory()[1]])
            return result
        setattr(owner, name, timed)

    for owner, name, label in _STAGES:
        wrap({"load": load, "repair": repair, "PartMesh": PartMesh}[owner], name, label)
if mode in ("peak", "stages"):
    tracemalloc.start()
t0 = time.perf_counter()
mesh = load_mesh(stl, 0.001, cache=mode == "cold")
out = {"t": time.perf_counter() - t0, "own": mesh._vertices.nbytes + mesh._faces.nbytes}
if mode in ("peak", "stages"):
    out["peak"] = tracemalloc.get_traced_memory()[1]
out["stages"] = stages
print(json.dumps(out))
"""
#: The stages of an uncached ``load_mesh`` that the "stages" child times: (module or
#: class, attribute, row name); the names exist in the baseline trees too.
_STAGES = (
    ("load", "read_mesh_file", "read: STL records, corners merged"),
    ("repair", "merge_close", "vertices closer than the merge distance merged"),
    ("repair", "drop_degenerate", "degenerate faces dropped, face data"),
    ("load", "Topology", "edge topology"),
    ("repair", "drop_duplicates", "duplicate faces"),
    ("repair", "orient", "winding, shells (labels, volumes, nesting)"),
    ("PartMesh", "_from_arrays", "PartMesh: normals, edge tables, face and edge grids"),
)


def _cold_child(stl: Path, mode: str, baseline: Path | None, cache: Path) -> tuple[dict, float]:
    """:data:`_COLD_CHILD` once (the code of ``baseline`` if given, else this tree's):
    its JSON and the process's peak RSS [MiB] (``/usr/bin/time``, NaN without it)."""
    import json
    import subprocess

    # FIXSTIFF_STEADY_HEAP as the fixstiff command sets it: the first run is the command's
    env = dict(
        os.environ,
        FIXSTIFF_CACHE_DIR=str(cache),
        OPENBLAS_NUM_THREADS="1",
        FIXSTIFF_STEADY_HEAP="1",
    )
    if baseline is not None:
        env["PYTHONPATH"] = str(baseline)
    shutil.rmtree(cache, ignore_errors=True)
    child = _COLD_CHILD.replace("_STAGES", repr(_STAGES))
    cmd = [sys.executable, "-c", child, str(stl), mode]
    gnu_time = Path("/usr/bin/time")
    with tempfile.NamedTemporaryFile("r", suffix=".rss") as rss:
        if gnu_time.exists():
            cmd = [str(gnu_time), "-f", "%M", "-o", rss.name, *cmd]
        done = subprocess.run(
            cmd, env=env, capture_output=True, text=True, cwd=tempfile.gettempdir()
        )
        if done.returncode:
            raise RuntimeError(f"cold load failed: {done.stderr[-2000:]}")
        text = Path(rss.name).read_text().strip().splitlines()
    peak_rss = float(text[-1]) / 1024 if text else float("nan")
    return json.loads(done.stdout.strip().splitlines()[-1]), peak_rss


def bench_mesh_cold(cfg, tmp: Path, baseline: Path) -> dict:
    """The cold load (issue 18 goal 1, first run) before and after: this tree against the
    source tree ``baseline`` (e.g. ``git archive <commit> | tar -x -C DIR``), each load
    in a fresh process (imports out of the timing), before and after alternately in
    every round."""
    say("### 8a. Cold load before and after (issue 18, goal 1: the first run)\n")
    say(
        f"`load_mesh(stl, 0.001)` of the section's UV-sphere STL, before = `{baseline}`, "
        "after = this tree; each load a fresh process (imports not timed, scipy's lazy "
        "imports in the load are), before and after alternately in each of "
        f"{cfg.cache_repeat} rounds; `OPENBLAS_NUM_THREADS=1`. Peak: tracemalloc over the "
        "uncached load (a separate process), and the peak RSS of those processes "
        "(`/usr/bin/time`). Targets: the first load within "
        f"{CACHE_COLD_S:g} s, peak <= {CACHE_COLD_PEAK:g}x the mesh arrays.\n"
    )
    out = {}
    for n_faces in cfg.cache_faces:
        case = tmp / f"cold-{n_faces}"
        case.mkdir(parents=True)
        stl = case / "part.stl"
        mesh = ellipsoid_mesh(n_faces)
        mesh.export(stl)
        faces = len(mesh.faces)
        del mesh
        sides = {"before": baseline, "after": None}
        t = {(s, m): [] for s in sides for m in ("none", "cold")}
        rss = dict.fromkeys(sides, 0.0)
        for _ in range(cfg.cache_repeat):
            for mode in ("none", "cold"):
                for side, tree in sides.items():
                    got, peak_rss = _cold_child(stl, mode, tree, case / "cache")
                    t[side, mode].append(got["t"])
                    if mode == "none":
                        rss[side] = max(rss[side], peak_rss)
        peak = {s: _cold_child(stl, "peak", tree, case / "cache")[0] for s, tree in sides.items()}
        own = peak["after"]["own"]
        stats = {k: Stats(tuple(v)) for k, v in t.items()}

        def row(name, before, after, ratio):
            return [name, before, after, ratio]

        rows = [
            row(
                f"`load_mesh(..., cache=False)`: {what}",
                stats["before", mode].fmt(),
                stats["after", mode].fmt(),
                f"{stats['before', mode].median / stats['after', mode].median:.2f}x faster",
            )
            for mode, what in (
                ("none", "read, merge, topology, orient, shells, face data, grids"),
                ("cold", "the same + vertex grid + hash + entry written (cache on, empty)"),
            )
        ]
        rows[1][0] = "`load_mesh` on an empty cache: " + rows[1][0].split(": ", 1)[1]
        rows.append(
            row(
                "peak by tracemalloc, uncached (x mesh arrays)",
                f"{peak['before']['peak'] / 2**20:.0f} MB ({peak['before']['peak'] / own:.1f}x)",
                f"{peak['after']['peak'] / 2**20:.0f} MB ({peak['after']['peak'] / own:.1f}x)",
                "",
            )
        )
        rows.append(
            row(
                "peak RSS of the uncached process",
                f"{rss['before']:.0f} MB",
                f"{rss['after']:.0f} MB",
                "",
            )
        )
        first = stats["after", "cold"].median
        ratio_peak = peak["after"]["peak"] / own
        say(f"#### {faces:,} faces (mesh arrays {own / 2**20:.0f} MB)\n")
        say(table(["cold load", "before", "after", "ratio"], rows, "lrrr"))
        say(
            f"\nTargets: first load {first:.2f} s (target {CACHE_COLD_S:g} s: "
            f"{met(first <= CACHE_COLD_S)}), peak {ratio_peak:.1f}x the mesh arrays (target "
            f"{CACHE_COLD_PEAK:g}x: {met(ratio_peak <= CACHE_COLD_PEAK)}).\n"
        )
        staged = {
            s: _cold_child(stl, "stages", tree, case / "cache")[0] for s, tree in sides.items()
        }
        say(_stage_table(staged, own))
        out[n_faces] = {"faces": faces, "t": stats, "peak": peak, "rss": rss, "stages": staged}
        shutil.rmtree(case, ignore_errors=True)
    return out


def _stage_table(staged: dict, own: int) -> str:
    """Stage by stage, before and after (one uncached load each under tracemalloc, so
    slower than the timed rounds): time, the memory held when the stage began and its
    peak, as MB and multiples of the mesh arrays."""
    rows = []
    by_side = {side: {row[0]: row for row in got["stages"]} for side, got in staged.items()}
    for _, _, label in _STAGES:
        cells = [label]
        for side in ("before", "after"):
            row = by_side[side].get(label)
            if row is None:
                cells += ["", ""]
                continue
            _, t, held, peak = row
            cells += [
                f"{t:.2f} s",
                f"{held / 2**20:.0f} -> {peak / 2**20:.0f} MB ({peak / own:.1f}x)",
            ]
        rows.append(cells)
    head = ["stage (tracemalloc on)", "before", "held -> peak", "after", "held -> peak"]
    return "\n" + table(head, rows, "lrrrr") + "\n"


def bench_mesh_cache(cfg, tmp: Path) -> dict:
    say("## 8. Mesh cache: cold and warm loads against `numpy.fromfile` (issue 18, goal 1)\n")
    say(
        "The housing example with its ellipsoid as a UV-sphere STL in mm (as in section 2), "
        "page cache warm. In-process: interleaved rounds, median (min-max); peak by "
        'tracemalloc (separate runs). "mesh arrays": vertices + faces. Whole processes: '
        "peak RSS by `/usr/bin/time`. Start-up is `fixstiff analyze --example housing_mesh` "
        "(the shipped 5,120-face mesh, cache warm: start-up, imports and the analysis, "
        "everything but the mesh's size). Targets (issue 18): a repeat `analyze` within "
        f"{CACHE_WARM_FLOORS:g}x the I/O floor plus start-up; the first load within "
        f"{CACHE_COLD_S:g} s with a peak <= {CACHE_COLD_PEAK:g}x the mesh arrays.\n"
    )
    out = {}
    if not cfg.cold_only:
        for n_faces in cfg.cache_faces:
            out[n_faces] = _mesh_cache_case(cfg, tmp / f"cache-case-{n_faces}", n_faces)
    if cfg.baseline is not None:
        out["cold"] = bench_mesh_cold(cfg, tmp, cfg.baseline)
    return out


def _fit_replay(fixture, baseline: Path | None) -> tuple[dict, dict]:
    """The height fits of locating ``fixture``'s fixels, recorded and replayed: what a
    warm ``analyze`` spends in ``fit_height``, and, with ``baseline``, the same calls by
    the baseline's ``fit.py`` (loaded alone: it imports numpy only) and how far its
    results are from this tree's (coefficients exactly, covariances relative)."""
    import importlib.util

    from fixstiff.geometry import contacts
    from fixstiff.geometry.mesh import fit, part

    calls = []
    original = part.fit_height

    def record(*args):
        calls.append(args)
        return original(*args)

    part.fit_height = record
    try:
        contacts.build(fixture)
    finally:
        part.fit_height = original
    info = {"n": len(calls), "largest": max(int((c[1] <= c[3]).sum()) for c in calls)}
    jobs = {"fits": lambda: [fit.fit_height(*c) for c in calls]}
    source = None if baseline is None else baseline / "fixstiff/geometry/mesh/fit.py"
    if source is not None and source.exists():
        spec = importlib.util.spec_from_file_location("_baseline_fit", source)
        assert spec is not None and spec.loader is not None
        old = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(old)
        jobs["fits_before"] = lambda: [old.fit_height(*c) for c in calls]
        exact, rel = True, 0.0
        for c in calls:
            a, b = old.fit_height(*c), fit.fit_height(*c)
            if a is None or b is None:
                exact &= a is b
                continue
            for k in ("gradient", "hessian", "offset", "residual", "n_vertices", "degree"):
                exact &= a[k] == b[k]
            for k in ("gradient_cov", "hessian_cov", "sigma"):
                x, y = np.asarray(a[k], float), np.asarray(b[k], float)
                if not np.array_equal(x, y):
                    rel = max(rel, float(np.max(np.abs(x - y) / np.abs(x))))
        info.update(exact=exact, rel=rel)
    return info, jobs


def _deflection_replay(fixture, baseline: Path | None) -> tuple[dict, dict]:
    """The maximal deflections of a warm ``analyze`` of ``fixture``, recorded and replayed
    each on a new point set (as every ``analyze`` makes one: its coarse cells and seeds
    included), and, with ``baseline``, the same by the baseline's ``deflection.py``
    (loaded alone: it imports numpy only) on a point set of its own over the same points
    and grid keys, and whether the two give the same maxima and vertices."""
    import importlib.util
    import sys

    from fixstiff import analyze, kernel
    from fixstiff.mechanics import deflection

    calls = []
    original = kernel.max_displacement

    def record(t6, pts):
        calls.append((np.array(t6, copy=True), pts.points, pts.origin, pts._given))
        return original(t6, pts)

    kernel.max_displacement = record
    try:
        analyze(fixture)
    finally:
        kernel.max_displacement = original

    def replay(mod, grid_of):
        def run():
            out, made = [], {}
            for t6, points, origin, grid in calls:
                key = id(points)  # one point set per analyze, shared by its calls
                if key not in made:
                    made[key] = mod.PointBoxes(points, origin, grid_of(grid))
                out.append(mod.max_displacement(t6, made[key]))
            return out

        return run

    info = {"n": len(calls), "twists": sum(len(np.atleast_2d(c[0])) for c in calls)}
    jobs = {"defl": replay(deflection, lambda g: g)}
    source = None if baseline is None else baseline / "fixstiff/mechanics/deflection.py"
    if source is not None and source.exists():
        spec = importlib.util.spec_from_file_location("_baseline_deflection", source)
        assert spec is not None and spec.loader is not None
        old = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = old  # its dataclasses look their module up
        spec.loader.exec_module(old)

        def old_grid(g):
            return None if g is None else old.CoarseGrid(g.lo, g.hi, g.key)

        jobs["defl_before"] = replay(old, old_grid)
        info["same"] = all(
            np.array_equal(x, y)
            for a, b in zip(jobs["defl"](), jobs["defl_before"](), strict=True)
            for x, y in zip(a, b, strict=True)
        )
    return info, jobs


def _mesh_cache_case(cfg, tmp: Path, n_faces: int) -> dict:
    import tracemalloc

    from fixstiff import analyze, load_fixture
    from fixstiff.geometry import contacts
    from fixstiff.geometry.mesh import cache as mesh_cache
    from fixstiff.geometry.mesh import load_mesh
    from fixstiff.geometry.mesh.part import PartMesh
    from fixstiff.mechanics.deflection import (
        full_twist,
        max_displacement,
        point_displacements,
        point_features,
    )
    from fixstiff.tolerances import DEFAULT

    tmp.mkdir(parents=True)
    yaml_path, faces = housing_mesh_fixture(tmp, n_faces)
    stl = yaml_path.parent / "housing.stl"
    key = mesh_cache.entry_key(mesh_cache.file_digest(stl), 0.001, DEFAULT)
    entry = mesh_cache.entry_path(key)

    def cold():
        entry.unlink(missing_ok=True)
        return load_mesh(stl, 0.001)

    def warm():
        return load_mesh(stl, 0.001)

    def restore():
        arrays, meta = mesh_cache.read(entry, key)
        return PartMesh.from_cache_state(
            arrays, tuple(meta["shell_notes"]), warnings=meta["warnings"], tol=DEFAULT, field="x"
        )

    cold()
    ref = load_mesh(stl, 0.001, cache=False)
    same, ref_state = warm().cache_state(), ref.cache_state()
    identical = sorted(same) == sorted(ref_state) and all(
        same[k].dtype == ref_state[k].dtype and np.array_equal(same[k], ref_state[k])
        for k in ref_state
    )
    del same, ref_state
    # the warm analysis' size-dependent steps: the contacts (7 fixels) and the maximal
    # deflection over every vertex, brute force against the branch and bound
    fixture = load_fixture(yaml_path).fixture
    vertices = fixture.part.surface.sample_points()
    twist = full_twist(analyze(fixture).loads[0].twist, False)[None]
    origin = np.asarray(fixture.part.origin, float)

    def brute():
        d = np.linalg.norm(point_displacements(twist, vertices, origin), axis=-1)
        return d.max(axis=1), np.argmax(d, axis=1)

    def bounded():
        return max_displacement(twist, point_features(vertices, origin))

    # the grid a warm analyze takes: restored from the entry with the mesh
    grid = fixture.part.surface.deflection_grid

    def restored():
        return max_displacement(twist, point_features(vertices, origin, grid))

    same_max = all(
        np.array_equal(a, b) and np.array_equal(a, c)
        for a, b, c in zip(brute(), bounded(), restored(), strict=True)
    )
    fits, fit_jobs = _fit_replay(fixture, cfg.baseline)
    defl, defl_jobs = _deflection_replay(fixture, cfg.baseline)
    t = interleaved(
        {
            **fit_jobs,
            **defl_jobs,
            "floor": lambda: np.fromfile(stl, dtype=np.uint8),
            "hash": lambda: mesh_cache.file_digest(stl),
            "read": lambda: mesh_cache.read(entry, key),
            "restore": restore,
            "warm": warm,
            "none": lambda: load_mesh(stl, 0.001, cache=False),
            "cold": cold,
            "locate": lambda: contacts.build(fixture),
            "brute": brute,
            "bounded": bounded,
            "restored": restored,
        },
        cfg.cache_repeat,
        number={
            "floor": 3,
            "hash": 3,
            "read": 2,
            "restore": 2,
            "warm": 2,
            "bounded": 3,
            "restored": 3,
        },
        warmup=0,
    )
    peaks = {}
    for name, fn in (("none", lambda: load_mesh(stl, 0.001, cache=False)), ("cold", cold)):
        tracemalloc.start()
        mesh = fn()
        peaks[name] = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
        del mesh
    own = (ref._vertices.nbytes + ref._faces.nbytes) / 2**20
    entry_mb = entry.stat().st_size / 2**20
    stl_mb = stl.stat().st_size / 2**20
    floor = t["floor"].median
    what = {
        "floor": "`numpy.fromfile(stl, uint8)` (the I/O floor)",
        "hash": "XXH3-128 of the STL (the key; part of every cached load)",
        "read": "entry mapped, XXH3-128 of every array, validated",
        "restore": "the same + PartMesh with its 3 cell grids restored",
        "warm": "`load_mesh` from the entry: hash + read + restore",
        "none": "`load_mesh(stl, 0.001, cache=False)`: read, merge, topology, orient, "
        "shells, face data, grids",
        "cold": "`load_mesh` on an empty cache: the same + vertex grid + hash + entry written",
        "locate": "warm `analyze`'s contacts: the 7 fixels located, surfaces fitted",
        "brute": "maximal deflection of one load over every vertex, brute force",
        "bounded": "the same by branch and bound (`max_displacement`, its grid built)",
        "restored": "the same with the mesh's deflection grid (restored from the entry)",
        "fits": f"the contacts' {fits['n']} height fits alone (`fit_height`, largest "
        f"n = {fits['largest']:,} vertices), replayed",
    }
    if "fits_before" in t:
        what["fits_before"] = f"the same by `{cfg.baseline.name}`'s `fit_height`"
    what["defl"] = (
        f"warm `analyze`'s {defl['n']} maximal deflections ({defl['twists']} twists, a new "
        "point set as each `analyze` makes, grid from the entry), replayed"
    )
    if "defl_before" in t:
        what["defl_before"] = f"the same by `{cfg.baseline.name}`'s `max_displacement`"
    rows = [
        [
            desc,
            t[k].fmt(),
            f"{t[k].median / floor:.2f}x",
            f"{peaks[k]:.0f} ({peaks[k] / own:.1f}x)" if k in peaks else "",
        ]
        for k, desc in what.items()
    ]
    say(
        f"### {faces:,} faces\n\n{ref.n_vertices:,} vertices; STL {stl_mb:.0f} MB, cache "
        f"entry {entry_mb:.0f} MB, mesh arrays {own:.0f} MB. Warm load bit-identical to an "
        f"uncached one (every cached array, grids included): "
        f"{'yes' if identical else '**NO**'}. Branch-and-bound maximal deflection equal to "
        f"the brute force's (value and vertex): {'yes' if same_max else '**NO**'}."
        + (
            f" Height fits against `{cfg.baseline.name}`'s: coefficients, offsets and "
            f"residuals {'bit for bit' if fits['exact'] else '**NOT** bit for bit'}, "
            f"covariances and sigma within {fits['rel']:.1e} relative."
            if "rel" in fits
            else ""
        )
        + (
            f" Maximal deflections against `{cfg.baseline.name}`'s: the same maxima and "
            f"vertices: {'yes' if defl['same'] else '**NO**'}."
            if "same" in defl
            else ""
        )
        + "\n"
    )
    say(table(["load", "time", "vs floor", "peak MB (x mesh arrays)"], rows, "lrrr"))
    say()
    del ref

    fx_cmd = fixstiff_command()
    py = sys.executable
    analyze = [*fx_cmd, "analyze", str(yaml_path)]
    names = {
        "floor": "`python -c 'import numpy; numpy.fromfile(stl)'`",
        "startup": "`fixstiff analyze --example housing_mesh` (start-up)",
        "warm": f"`fixstiff analyze` of the {faces:,}-face fixture, cache warm",
        "none": "the same with `--no-cache`",
    }
    # bytecode cached (as an installed package runs), the mesh cache filled above
    env = {
        **environments(tmp)["bytecode cached"],
        mesh_cache.ENV: str(mesh_cache.cache_dir().parent),
    }
    baseline_runs = {}
    if cfg.baseline is not None:  # the code before, in the same rounds (its own entry)
        old_env = {
            **env,
            "PYTHONPATH": str(cfg.baseline),
            "PYTHONPYCACHEPREFIX": str(tmp / "pycache-baseline"),
            mesh_cache.ENV: str(tmp / "mesh-cache-baseline"),
        }
        names["startup_before"] = f"{names['startup']}, before (`{cfg.baseline.name}`)"
        names["warm_before"] = f"{names['warm']}, before"
        baseline_runs = {
            names["startup_before"]: ([*fx_cmd, "analyze", "--example", "housing_mesh"], old_env),
            names["warm_before"]: (analyze, old_env),
        }
    procs = time_processes(
        {
            names["floor"]: (
                [py, "-c", f"import numpy; numpy.fromfile({str(stl)!r}, numpy.uint8)"],
                env,
            ),
            names["startup"]: ([*fx_cmd, "analyze", "--example", "housing_mesh"], env),
            names["warm"]: (analyze, env),
            names["none"]: ([*analyze, "--no-cache"], env),
            **baseline_runs,
        },
        cfg.cache_repeat,
    )
    startup = procs[names["startup"]].wall.median
    budget = startup + CACHE_WARM_FLOORS * floor
    # each side's repeat analyze over its own start-up
    startups = {names["warm"]: startup, names["none"]: startup}
    if baseline_runs:
        startups[names["warm_before"]] = procs[names["startup_before"]].wall.median
    say(
        "Whole processes, bytecode cached (`analyze` loads the fixture and its mesh, "
        "locates 7 fixels, analyses; a warm process's RSS counts the mapped entry's pages "
        "it touched):\n"
    )
    say(
        table(
            ["process", "wall time", "minus start-up", "vs floor", "peak RSS MB"],
            [
                [
                    k,
                    p.wall.fmt(),
                    f"{p.wall.median - startups[k]:.2f} s" if k in startups else "",
                    f"{(p.wall.median - startups[k]) / floor:.2f}x" if k in startups else "",
                    f"{p.max_rss_mb:.0f}",
                ]
                for k, p in procs.items()
            ],
            "lrrrr",
        )
    )
    warm_wall = procs[names["warm"]].wall.median
    cold_t, cold_peak = t["cold"].median, peaks["cold"] / own
    say(
        f"\nTargets: repeat `analyze` {warm_wall:.2f} s against start-up + "
        f"{CACHE_WARM_FLOORS:g} x floor = {startup:.2f} + {CACHE_WARM_FLOORS:g} x {floor:.3f} = "
        f"{budget:.2f} s: {met(warm_wall <= budget)}; first load {cold_t:.1f} s "
        f"(target {CACHE_COLD_S:g} s: {met(cold_t <= CACHE_COLD_S)}), peak "
        f"{cold_peak:.1f}x the mesh arrays (target {CACHE_COLD_PEAK:g}x: "
        f"{met(cold_peak <= CACHE_COLD_PEAK)}).\n"
    )
    return {
        "faces": faces,
        "t": t,
        "procs": procs,
        "identical": identical,
        "same_max": same_max,
        "warm_wall": warm_wall,
        "budget": budget,
        "cold_peak": cold_peak,
    }


# ---------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="fewer repeats, meshes to 300k faces, 200 batch variants",
    )
    parser.add_argument(
        "--only",
        default="1,2,3,4,5,6,7,8",
        help="comma-separated sections to run (default all: 1,2,3,4,5,6,7,8)",
    )
    parser.add_argument(
        "--baseline",
        type=Path,
        help="sections 2 and 8: a source tree of an earlier fixstiff (git archive COMMIT | "
        "tar -x -C DIR) whose start-up (2: the analytic and shipped-mesh examples), warm "
        "and cold mesh loads and fits (8) are timed against this tree's in the same rounds",
    )
    parser.add_argument(
        "--cold-only",
        action="store_true",
        help="section 8: only the cold before/after table (needs --baseline)",
    )
    parser.add_argument(
        "--cache-faces",
        help="section 8: comma-separated face counts (default 1000000,5000000; --quick 300000)",
    )
    args = parser.parse_args(argv)
    only = {int(s) for s in args.only.split(",") if s.strip()}
    cfg = argparse.Namespace(
        repeat=3 if args.quick else 7,
        mesh_sizes=(10_000, 30_000, 100_000, 300_000)
        if args.quick
        else (10_000, 30_000, 100_000, 300_000, 1_000_000),
        mesh_repeat=2 if args.quick else 3,
        variants=int(os.environ.get("FIXSTIFF_BENCH_VARIANTS", 200 if args.quick else 1000)),
        study_variants=20_000 if args.quick else 100_000,
        batch_repeat=2 if args.quick else 3,
        sweep_levels=(10, 100) if args.quick else (10, 100, 1000, 10_000),
        process_repeat=3 if args.quick else 5,
        stream_levels=200_000 if args.quick else 1_000_000,
        stream_repeat=1 if args.quick else 3,
        cache_faces=tuple(int(s) for s in args.cache_faces.split(","))
        if args.cache_faces
        else (300_000,)
        if args.quick
        else (1_000_000, 5_000_000),
        baseline=args.baseline.resolve() if args.baseline else None,
        cold_only=args.cold_only,
        cache_repeat=2 if args.quick else 3,
    )
    t0 = time.perf_counter()
    load0 = os.getloadavg()
    say("# fixstiff benchmarks\n")
    say("Machine: " + "; ".join(machine()) + ("; --quick" if args.quick else "") + "\n")
    results = {}
    with tempfile.TemporaryDirectory(prefix="fixstiff-bench-") as tmp:
        tmp = Path(tmp)
        # the mesh cache of every run here (and of the processes it starts) stays in tmp
        os.environ["FIXSTIFF_CACHE_DIR"] = str(tmp / "cache")
        if 1 in only:
            results[1] = bench_closed_form(cfg)
        if 2 in only:
            results[2] = bench_cli(cfg, tmp)
        if 3 in only:
            results[3] = bench_sweep(cfg)
        if 4 in only:
            results[4] = bench_mesh_growth(cfg, tmp)
        if 5 in only:
            results[5] = bench_batch(cfg, results.get(2))
        if 6 in only:
            results[6] = bench_clamped(cfg)
        if 7 in only:
            results[7] = bench_stream(cfg, tmp)
        if 8 in only:
            results[8] = bench_mesh_cache(cfg, tmp)
    summary(results)
    say(
        f"Benchmark wall time {time.perf_counter() - t0:.0f} s; load average at the start "
        f"{load0[0]:.2f}, at the end {os.getloadavg()[0]:.2f} (1 min; this benchmark alone "
        "adds about 1, its pool section 2)."
    )


def summary(results: dict) -> None:
    lines = []
    if 1 in results:
        r = results[1]["hertz"]
        lines.append(
            f"closed-form K vs FD Hessian of the exact energy (Hertz, 7 contacts): "
            f"kernel {ratio(r['fd'].median, r['kernel'].median)} faster, full "
            f"`analyze` {ratio(r['fd'].median, r['analyze'].median)} faster; max "
            f"relative difference {r['err']:.1e}"
        )
    if 1 in results and "housing" in results[1]:
        r = results[1]["housing"]
        lines.append(
            f"kernel target (issue 18, `housing_7fixel`): one K {r['kernel'].fmt()} = "
            f"{r['ratio']:.3g}x faster than FD (target >= {KERNEL_RATIO_TARGET:g}x: "
            f"{met(r['ratio'] >= KERNEL_RATIO_TARGET)}); batched ({KERNEL_BATCH}) "
            f"{r['per_k'].fmt()} per K = {r['ratio_batch']:.3g}x; `analyze` without loads "
            f"{r['unloaded'].fmt()} = {r['ratio_analyze']:.3g}x "
            f"(target >= {ANALYZE_RATIO_TARGET:g}x: "
            f"{met(r['ratio_analyze'] >= ANALYZE_RATIO_TARGET)})"
        )
    if 2 in results:
        r = results[2]
        st = r["status"]
        lines.append(
            f"whole process (bytecode cached): `import numpy` {r['numpy'].fmt()}; `--help` "
            f"{r['help'].fmt()} = {st['help'][0]:.2f}x (target <= 1.5x: "
            f"{met(st['help'][2])}), analytic `analyze` {r['analytic'].fmt()} = "
            f"{st['analytic'][0]:.2f}x (<= 2.5x: {met(st['analytic'][2])}), the shipped mesh "
            f"example {r['mesh example'].fmt()} = {st['mesh example'][0]:.2f}x (<= 3x: "
            f"{met(st['mesh example'][2])}), 100k-face mesh `analyze` {r['mesh'].fmt()}"
        )
    if results.get(3):
        best = {}
        for (name, n), (t_v, t_loop) in results[3].items():
            best[name] = (n, t_loop.median / t_v.median)
        lines.append(
            "sweep vs `analyze` loop at the largest level count: "
            + ", ".join(f"`{k}` {sp:.0f}x ({n:,} levels)" for k, (n, sp) in best.items())
        )
    if 4 in results and "time_exponent" in results[4]:
        r = results[4]
        lines.append(
            f"mesh pipeline: {r['faces'][-1]:,} faces in {r['totals'][-1]:.2f} s; "
            f"time ~ faces^{r['time_exponent']:.2f}, memory ~ "
            f"faces^{r['memory_exponent']:.2f}"
        )
    if 5 in results:
        r = results[5]
        lines.append(
            f"study: {r['n']:,} variants at {r['n'] / r['single'].median:,.0f}/s in one "
            "process"
            + (
                ""
                if r["pool"] is None
                else f", {r['n'] / r['pool'].median:,.0f}/s with 2 Dask workers "
                f"({ratio(r['single'].median, r['pool'].median)})"
            )
        )
    for r in results.get(6, {}).values():
        t = r["t"]
        lines.append(
            f"clamped, {r['k']} contacts: "
            + ", ".join(
                f"{key} {t[key].fmt()} ({met(t[key].median < target)})"
                for key, target in CLAMP_TARGETS.items()
            )
        )
    if 7 in results:
        r = results[7]
        api = r["t"]["API `sweep()`"].wall.median
        lines.append(
            f"streamed sweep output, {r['levels']:,} levels: "
            + ", ".join(
                f"{k} {st.wall.median / api:.2f}x the API time, {st.max_rss_mb:.0f} MB"
                for k, st in r["t"].items()
                if not k.startswith("API")
            )
        )
    for key, r in results.get(8, {}).items():
        if key == "cold":
            for c in r.values():
                before, after = c["t"]["before", "cold"].median, c["t"]["after", "cold"].median
                peak = c["peak"]["after"]["peak"] / c["peak"]["after"]["own"]
                lines.append(
                    f"cold mesh load, {c['faces']:,} faces: {before:.1f} s before, "
                    f"{after:.1f} s after ({before / after:.2f}x; target {CACHE_COLD_S:g} s: "
                    f"{met(after <= CACHE_COLD_S)}), peak {peak:.1f}x the mesh arrays "
                    f"({met(peak <= CACHE_COLD_PEAK)})"
                )
            continue
        t, floor = r["t"], r["t"]["floor"].median
        lines.append(
            f"mesh cache, {r['faces']:,} faces: warm load {t['warm'].median / floor:.2f}x "
            f"`numpy.fromfile`, cold {t['cold'].median / floor:.1f}x, uncached "
            f"{t['none'].median / floor:.1f}x; repeat `analyze` {r['warm_wall']:.2f} s "
            f"against start-up + {CACHE_WARM_FLOORS:g}x floor = {r['budget']:.2f} s "
            f"({met(r['warm_wall'] <= r['budget'])}); first load {t['cold'].median:.1f} s "
            f"({met(t['cold'].median <= CACHE_COLD_S)}), peak {r['cold_peak']:.1f}x the "
            f"mesh arrays ({met(r['cold_peak'] <= CACHE_COLD_PEAK)})"
        )
    if lines:
        say("## Summary\n")
        for line in lines:
            say(f"- {line}")
        say()


if __name__ == "__main__":
    main()
