"""Sweep output written while the levels are evaluated: compact JSON, NDJSON and CSV.

A :class:`fixstiff.sweep.SweepRun` yields its levels chunk by chunk; each writer here
encodes a chunk as soon as it is done, so memory does not grow with the number of levels
(the run itself keeps one class index per level and model).  The formats:

* ``json`` -- exactly the object of :func:`fixstiff.io.serialize.sweep_to_dict`, compact
  (no indentation).  Its keys put per-level arrays between whole-range ones (``critical``
  after ``classes``), so each array is spooled, already encoded, to an anonymous
  temporary file and the document is assembled from the spools at the end; nothing is
  written to the output before every level is done.
* ``ndjson`` -- one JSON object per line: a ``sweep`` header, one ``level`` record per
  model and level (in chunk order), then one ``model`` record per model and one
  ``comparison`` record per pair of models (docs/fixture-format.md).
* ``csv`` -- the columns of ``sweep --csv`` (model, preload_N, class, lambda_1..n,
  deflection_<load>_m), one row per model and level, model by model.

Numbers are written as Python's ``repr`` writes them (the shortest text that reads back
the same double), NaN and infinities as ``null`` (JSON) or an empty cell (CSV).
"""

from __future__ import annotations

import contextlib
import csv
import json
import re
import shutil
import tempfile
import uuid
from collections.abc import Callable, Iterable
from itertools import combinations
from typing import IO, Any, Protocol

import numpy as np

from fixstiff.io.serialize import SWEEP_UNITS, comparison_summary_to_dict, summary_to_dict
from fixstiff.mechanics.stability import CLASSES
from fixstiff.sweep import LevelChunk, ModelSummary, SweepRun, pair_levels
from fixstiff.vocabulary import SweepFormat

FORMATS = SweepFormat.values()
_COMPACT = (",", ":")
_CLASS_JSON = [json.dumps(c) for c in CLASSES]
_NON_FINITE = re.compile(r"-?Infinity|NaN")


def _items(a: np.ndarray) -> str:
    """The JSON elements of an array along its first axis, comma-separated, non-finite
    numbers as null (what :func:`fixstiff.io.serialize.json_array` gives, encoded)."""
    a = np.asarray(a)
    if a.dtype != bool:
        a = a.astype(float)
    text = json.dumps(a.tolist(), separators=_COMPACT)[1:-1]
    if a.dtype == bool or np.all(np.isfinite(a)):
        return text
    return _NON_FINITE.sub("null", text)


def _split(a: np.ndarray) -> list[str]:
    """One JSON text per element of a 1-D array (:func:`_items` split)."""
    return _items(a).split(",")


def _rows(a: np.ndarray) -> list[str]:
    """The comma-separated JSON numbers of each row of a 2-D float array, without
    brackets (one encoding of the whole array, split: per-row encoding is ~3x slower)."""
    if a.shape[0] == 0:
        return []
    return _items(a)[1:-1].split("],[")


class Writer(Protocol):
    """Receives every chunk of a run, then its summaries."""

    def add(self, chunk: dict[str, LevelChunk]) -> None: ...

    def finish(self, summaries: dict[str, ModelSummary], comparisons: list[dict]) -> None: ...


class _Spool:
    """Comma-separated JSON elements appended chunk by chunk to an anonymous temporary
    file (deleted when closed, or by the OS if the process dies)."""

    def __init__(self) -> None:
        self.fh: IO[str] = tempfile.TemporaryFile("w+", encoding="utf-8", newline="")
        self.empty = True

    def add(self, text: str) -> None:
        if text:
            self.fh.write(text if self.empty else "," + text)
            self.empty = False

    def copy_to(self, out: IO[str], *, brackets: bool = True) -> None:
        self.fh.flush()
        self.fh.seek(0)
        if brackets:
            out.write("[")
        shutil.copyfileobj(self.fh, out, 1 << 20)
        if brackets:
            out.write("]")

    def close(self) -> None:
        self.fh.close()


class JsonWriter:
    """``sweep --json``: the :func:`~fixstiff.io.serialize.sweep_to_dict` object, compact.

    The document is built by :func:`~fixstiff.io.serialize.sweep_to_dict` itself with a
    placeholder string for each per-level array, encoded, and written with each
    placeholder replaced by its spool -- one source for the keys and their order."""

    def __init__(self, run: SweepRun, out: IO[str], path: str):
        self.run, self.out, self.path = run, out, path
        self.token = uuid.uuid4().hex
        self.spools: list[_Spool] = []
        self.preloads = self._spool()
        self.models: dict[str, dict[str, Any]] = {
            m: {
                "eigenvalues": self._spool(),
                "classes": self._spool(),
                "deflections": {ld: self._spool() for ld in run.loads},
                "held": {ld: self._spool() for ld in run.loads},
            }
            for m in run.models
        }
        self.pairs: dict[tuple[str, ...], dict[str, Any]] = {
            pair: {
                "disagree": self._spool(),
                "deflection_ratio": {ld: self._spool() for ld in run.loads},
            }
            for pair in combinations(run.models, 2)
        }

    def _spool(self) -> _Spool:
        self.spools.append(_Spool())
        return self.spools[-1]

    def add(self, chunk: dict[str, LevelChunk]) -> None:
        first = chunk[self.run.models[0]]
        self.preloads.add(_items(first.preloads))
        for m, c in chunk.items():
            sp = self.models[m]
            sp["eigenvalues"].add(_items(c.eigenvalues))
            sp["classes"].add(",".join([_CLASS_JSON[k] for k in c.cls.tolist()]))
            for ld in self.run.loads:
                sp["deflections"][ld].add(_items(c.deflections[ld]))
                sp["held"][ld].add(_items(c.held[ld]))
        for (a, b), sp in self.pairs.items():
            ca, cb = chunk[a], chunk[b]
            dis, ratio = pair_levels(ca.cls, cb.cls, ca.deflections, cb.deflections)
            sp["disagree"].add(_items(dis))
            for ld, r in ratio.items():
                sp["deflection_ratio"][ld].add(_items(r))

    def _mark(self, spool: _Spool) -> str:
        return f"\x00{self.token}:{self.spools.index(spool)}"

    def finish(self, summaries: dict[str, ModelSummary], comparisons: list[dict]) -> None:
        from fixstiff.io.serialize import sweep_to_dict

        mark = self._mark
        levels = {
            "models": {
                m: {
                    "preloads": mark(self.preloads),
                    "eigenvalues": mark(sp["eigenvalues"]),
                    "classes": mark(sp["classes"]),
                    "deflections": {ld: mark(s) for ld, s in sp["deflections"].items()},
                    "held": {ld: mark(s) for ld, s in sp["held"].items()},
                }
                for m, sp in self.models.items()
            },
            "comparison": [
                {
                    "disagree": mark(sp["disagree"]),
                    "deflection_ratio": {ld: mark(s) for ld, s in sp["deflection_ratio"].items()},
                }
                for sp in self.pairs.values()
            ],
        }
        text = json.dumps(
            sweep_to_dict(summaries, comparisons, self.path, levels),
            separators=_COMPACT,
            allow_nan=False,
        )
        # json.dumps escapes the NUL of a placeholder; no user text can contain the token
        pieces = re.split(rf'"\\u0000{self.token}:(\d+)"', text)
        for k, piece in enumerate(pieces):
            if k % 2:
                self.spools[int(piece)].copy_to(self.out)
            else:
                self.out.write(piece)
        self.out.write("\n")

    def close(self) -> None:
        for s in self.spools:
            s.close()


class NdjsonWriter:
    """``--format ndjson``: a header line, a line per model and level, summary lines."""

    def __init__(self, run: SweepRun, out: IO[str], path: str):
        self.run, self.out = run, out
        self._model = {m: json.dumps(m) for m in run.models}
        self._loads = [json.dumps(ld) for ld in run.loads]
        head = {
            "record": "sweep",
            "file": path,
            "models": list(run.models),
            "levels": len(run.preloads),
            "dof": list(run.dof),
            "loads": list(run.loads),
            "units": dict(SWEEP_UNITS),
        }
        out.write(json.dumps(head, separators=_COMPACT) + "\n")

    def _map(self, columns: list[list[str]], n: int) -> list[str]:
        """Per level, the JSON object {load: value} of one column per load."""
        if not self._loads:
            return ["{}"] * n
        keyed = [[f"{k}:{v}" for v in col] for k, col in zip(self._loads, columns)]
        if len(keyed) == 1:
            return ["{" + x + "}" for x in keyed[0]]
        return ["{" + ",".join(vals) + "}" for vals in zip(*keyed)]

    def add(self, chunk: dict[str, LevelChunk]) -> None:
        for m, c in chunk.items():
            n = len(c.preloads)
            defl = self._map([_split(c.deflections[ld]) for ld in self.run.loads], n)
            held = self._map([_split(c.held[ld]) for ld in self.run.loads], n)
            head = f'{{"record":"level","model":{self._model[m]},"index":'
            lines = [
                f'{head}{c.start + i},"preload":{f},"class":{_CLASS_JSON[k]},'
                f'"eigenvalues":[{e}],"deflections":{d},"held":{h}}}\n'
                for i, (f, k, e, d, h) in enumerate(
                    zip(_split(c.preloads), c.cls.tolist(), _rows(c.eigenvalues), defl, held)
                )
            ]
            self.out.write("".join(lines))

    def finish(self, summaries: dict[str, ModelSummary], comparisons: list[dict]) -> None:
        for s in summaries.values():
            rec = {"record": "model", **summary_to_dict(s)}
            self.out.write(json.dumps(rec, separators=_COMPACT, allow_nan=False) + "\n")
        for c in comparisons:
            rec = {"record": "comparison", **comparison_summary_to_dict(c)}
            self.out.write(json.dumps(rec, separators=_COMPACT, allow_nan=False) + "\n")

    def close(self) -> None:
        pass


class CsvWriter:
    """``--csv`` / ``--format csv``: one row per model and level, model by model (the
    first model's rows are written as they come, the others spooled until the end)."""

    def __init__(self, run: SweepRun, out: IO[str]):
        self.run, self.out = run, out
        self.spools = {m: _Spool() for m in run.models[1:]}
        n_eig = len(run.dof)
        head = (
            ["model", "preload_N", "class"]
            + [f"lambda_{i + 1}" for i in range(n_eig)]
            + [f"deflection_{ld}_m" for ld in run.loads]
        )
        csv.writer(out).writerow(head)

    def add(self, chunk: dict[str, LevelChunk]) -> None:
        # the text the csv module writes for these rows (str(float) is repr, "\r\n"),
        # composed from one JSON encoding per column: a row of Python floats through
        # csv.writer costs ~2x as much; model and class names need no quoting
        for m, c in chunk.items():
            target = self.out if m == self.run.models[0] else self.spools[m].fh
            cells = [_split(c.preloads), [CLASSES[k] for k in c.cls.tolist()]]
            cells.append(_rows(c.eigenvalues))
            for ld in self.run.loads:
                cells.append(["" if x == "null" else x for x in _split(c.deflections[ld])])
            target.write("".join(f"{m}," + ",".join(row) + "\r\n" for row in zip(*cells)))

    def finish(self, summaries: dict[str, ModelSummary], comparisons: list[dict]) -> None:
        for s in self.spools.values():
            s.copy_to(self.out, brackets=False)

    def close(self) -> None:
        for s in self.spools.values():
            s.close()


def writer(
    fmt: str, run: SweepRun, out: IO[str], path: str
) -> JsonWriter | NdjsonWriter | CsvWriter:
    """The writer of format ``fmt`` (one of :data:`FORMATS`) onto the text stream ``out``;
    ``path`` is the fixture file named in the output."""
    if fmt == SweepFormat.JSON:
        return JsonWriter(run, out, path)
    if fmt == SweepFormat.NDJSON:
        return NdjsonWriter(run, out, path)
    if fmt == SweepFormat.CSV:
        return CsvWriter(run, out)
    raise ValueError(f"unknown sweep format {fmt!r} (expected {SweepFormat.choices()})")


def stream(
    run: SweepRun,
    writers: Iterable[Any],
    *,
    size: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[dict[str, ModelSummary], list[dict]]:
    """Evaluate every level of ``run`` in chunks of ``size`` (default
    :data:`fixstiff.sweep.CHUNK`), hand each chunk to every writer (or any object with
    ``add``/``finish``, e.g. a :class:`fixstiff.sweep.Collector`), then finish them.
    Temporary spools are removed whatever happens.  Returns the summaries and the
    whole-range comparisons."""
    from fixstiff.sweep import CHUNK

    sinks = list(writers)
    with contextlib.ExitStack() as stack:
        for w in sinks:
            if hasattr(w, "close"):
                stack.callback(w.close)
        for chunk in run.chunks(size or CHUNK, progress=progress):
            for w in sinks:
                w.add(chunk)
        summaries = run.summaries()
        comparisons = run.comparisons(summaries)
        for w in sinks:
            if hasattr(w, "finish"):
                w.finish(summaries, comparisons)
    return summaries, comparisons


__all__ = ["FORMATS", "CsvWriter", "JsonWriter", "NdjsonWriter", "Writer", "stream", "writer"]
