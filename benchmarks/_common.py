"""Shared helpers of the benchmarks: repeated timing (median, min, max), whole-process
timing with the child's peak RSS, import-time parsing, Markdown tables, the machine."""

from __future__ import annotations

import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Stats:
    """Timings of repeated runs [s] (or any repeated measurement)."""

    values: tuple[float, ...]

    @property
    def median(self) -> float:
        return statistics.median(self.values)

    @property
    def min(self) -> float:
        return min(self.values)

    @property
    def max(self) -> float:
        return max(self.values)

    @property
    def n(self) -> int:
        return len(self.values)

    def per(self, count: int) -> Stats:
        """The same runs divided by the number of operations each run did."""
        return Stats(tuple(v / count for v in self.values))

    def fmt(self, unit: str = "s") -> str:
        """``median (min-max)`` in a readable unit."""
        scale, name = _unit(self.median, unit)
        return (
            f"{_g3(self.median * scale)} {name} "
            f"({_g3(self.min * scale)}-{_g3(self.max * scale)}, n={self.n})"
        )


def _g3(x: float) -> str:
    """Three significant digits, no exponent."""
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.3g}"


def _unit(value: float, unit: str) -> tuple[float, str]:
    if unit != "s":
        return 1.0, unit
    for scale, name in ((1.0, "s"), (1e3, "ms"), (1e6, "us")):
        if abs(value) * scale >= 1.0:
            return scale, name
    return 1e6, "us"


def measure(fn: Callable[[], object], repeat: int, *, number: int = 1, warmup: int = 1) -> Stats:
    """Time ``number`` calls of ``fn`` ``repeat`` times (after ``warmup`` calls); the
    values are per call."""
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        out.append((time.perf_counter() - t0) / number)
    return Stats(tuple(out))


def interleaved(
    fns: dict[str, Callable[[], object]],
    repeat: int,
    *,
    number: dict[str, int] | None = None,
    warmup: int = 1,
    timer: Callable[[], float] = time.perf_counter,
) -> dict[str, Stats]:
    """Time several alternatives side by side: each round runs every one of them once
    (``number[name]`` calls), so drifts of a shared machine hit them alike; ``timer``
    (wall clock by default; ``time.process_time`` for this process's CPU time)."""
    number = number or {}
    times: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(warmup):
        for fn in fns.values():
            fn()
    for _ in range(repeat):
        for name, fn in fns.items():
            n = number.get(name, 1)
            t0 = timer()
            for _ in range(n):
                fn()
            times[name].append((timer() - t0) / n)
    return {k: Stats(tuple(v)) for k, v in times.items()}


def fixstiff_command() -> list[str]:
    """The console script installed next to this Python (not a wrapper such as a pyenv
    shim found first on PATH), else the same entry point through this Python."""
    for script in (Path(sys.executable).parent / "fixstiff", shutil.which("fixstiff")):
        if script and Path(script).is_file():
            return [str(script)]
    return [sys.executable, "-c", "from fixstiff.cli import main; main()"]


@dataclass(frozen=True)
class ProcessStats:
    wall: Stats
    max_rss_mb: float  # largest peak resident set size of the process over the runs


def run_process(cmd: Sequence[str], env: dict | None = None) -> tuple[float, float]:
    """One whole process (start-up included): wall time [s] and peak RSS [MiB] (by
    ``/usr/bin/time -f %M`` when present, else NaN: ``wait4`` of a child forked from this
    big process would report this process's RSS).  Output goes to /dev/null; a non-zero
    exit raises with the child's stderr."""
    gnu_time = Path("/usr/bin/time")
    with tempfile.NamedTemporaryFile("r", suffix=".rss") as rss_file:
        full = list(cmd)
        if gnu_time.exists():
            full = [str(gnu_time), "-f", "%M", "-o", rss_file.name] + full
        t0 = time.perf_counter()
        code = subprocess.call(full, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        wall = time.perf_counter() - t0
        text = rss_file.read().strip().splitlines()
    if code != 0:
        err = subprocess.run(list(cmd), capture_output=True, text=True, env=env).stderr
        raise RuntimeError(f"{' '.join(cmd)} exited {code}: {err.strip()[-2000:]}")
    try:
        rss = int(text[-1]) / 1024.0  # KiB
    except (IndexError, ValueError):
        rss = float("nan")
    return wall, rss


def time_processes(
    cmds: dict[str, tuple[Sequence[str], dict | None]], repeat: int, *, warmup: int = 1
) -> dict[str, ProcessStats]:
    """:func:`run_process` of several (command, environment) side by side (interleaved
    rounds)."""
    walls: dict[str, list[float]] = {k: [] for k in cmds}
    rss = dict.fromkeys(cmds, 0.0)
    for i in range(warmup + repeat):
        for name, (cmd, env) in cmds.items():
            wall, peak = run_process(cmd, env)
            if i >= warmup:
                walls[name].append(wall)
                rss[name] = max(rss[name], peak)
    return {k: ProcessStats(Stats(tuple(walls[k])), rss[k]) for k in cmds}


_IMPORT_LINE = re.compile(r"import time:\s+(\d+) \|\s+(\d+) \| (\s*)(\S+)")


@dataclass(frozen=True)
class ImportEntry:
    name: str
    self_us: int
    cumulative_us: int
    depth: int


def import_times(code: str, env: dict | None = None) -> list[ImportEntry]:
    """Run ``python -X importtime -c code`` and parse its report (stdout discarded)."""
    res = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", code],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    if res.returncode != 0:
        raise RuntimeError(f"python -X importtime -c {code!r} failed: {res.stderr[-2000:]}")
    out = []
    for line in res.stderr.splitlines():
        m = _IMPORT_LINE.match(line)
        if m:
            out.append(ImportEntry(m[4], int(m[1]), int(m[2]), len(m[3]) // 2))
    return out


def by_package(entries: list[ImportEntry]) -> dict[str, float]:
    """Self import time [s] summed per top-level package, largest first."""
    tot: dict[str, float] = {}
    for e in entries:
        top = e.name.split(".")[0]
        tot[top] = tot.get(top, 0.0) + e.self_us * 1e-6
    return dict(sorted(tot.items(), key=lambda kv: -kv[1]))


def table(
    headers: Sequence[str], rows: Sequence[Sequence[object]], align: str | None = None
) -> str:
    """A Markdown pipe table (``align``: one of l/r per column, default r but the first)."""
    align = align or "l" + "r" * (len(headers) - 1)
    cells = [[str(c) for c in headers]] + [[str(c) for c in r] for r in rows]
    width = [max(len(r[i]) for r in cells) for i in range(len(headers))]

    def line(r):
        return (
            "| "
            + " | ".join(c.ljust(w) if a == "l" else c.rjust(w) for c, w, a in zip(r, width, align))
            + " |"
        )

    sep = (
        "|"
        + "|".join(
            ("-" * (w + 1) + ":") if a == "r" else (":" + "-" * (w + 1))
            for w, a in zip(width, align)
        )
        + "|"
    )
    return "\n".join([line(cells[0]), sep] + [line(r) for r in cells[1:]])


def growth_exponent(x: Sequence[float], y: Sequence[float]) -> float:
    """Slope of log y against log x (least squares)."""
    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)[0])


def machine() -> list[str]:
    """Lines describing this machine and the software versions."""
    cpu, info = "unknown", {}
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                key, _, value = line.partition(":")
                info.setdefault(key.strip(), value.strip())
        cpu = info.get("model name", cpu)
        extra = [
            f"family {info['cpu family']} model {info['model']}" if "cpu family" in info else "",
            f"{float(info['cpu MHz']) / 1e3:.1f} GHz" if "cpu MHz" in info else "",
            "virtual machine" if "hypervisor" in info.get("flags", "").split() else "",
        ]
        cpu += "".join(f", {e}" for e in extra if e)
    except (OSError, ValueError):
        cpu = platform.processor() or "unknown"
    mem = "unknown"
    try:
        with open("/proc/meminfo", encoding="utf-8") as fh:
            kb = int(fh.readline().split()[1])
        mem = f"{kb / 2**20:.1f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    import scipy

    versions = [
        f"Python {platform.python_version()}",
        f"numpy {np.__version__}",
        f"scipy {scipy.__version__}",
    ]
    from importlib.metadata import PackageNotFoundError, version

    for dist in ("trimesh", "typer", "pydantic", "rich", "PyYAML"):
        try:
            versions.append(f"{dist} {version(dist)}")
        except PackageNotFoundError:
            pass
    blas = ""
    try:
        cfg = np.show_config(mode="dicts")  # numpy >= 2
        blas = cfg["Build Dependencies"]["blas"]["name"]
    except Exception:  # only a description
        pass
    return [
        f"CPU: {cpu}, nproc {os.cpu_count()} (affinity {len(os.sched_getaffinity(0))}), RAM {mem}",
        f"OS: {platform.system()} {platform.release()}",
        ", ".join(versions) + (f", BLAS {blas}" if blas else ""),
    ]
