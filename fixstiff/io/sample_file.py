"""A study's samples streamed to a file, chunk by chunk: CSV, or Parquet with pyarrow.

Memory stays constant in the number of samples: each chunk is written as it arrives and
dropped.  The file goes through :func:`fixstiff.io.atomic.atomic_write`: complete when the
run ends (an interrupted study ends too, with the samples done so far, so the file is
valid and says how far it got), absent when the run fails.

Columns: ``sample`` (the sample index), the study's variables (point offsets [m], factors
otherwise), its measures (SI: deflections and locating errors [m]; see
:func:`fixstiff.study.evaluate.measures`), and ``error`` (why a sample is invalid, empty
otherwise).  Infinite factors (no lift-off) are written ``inf``, undefined values empty
(CSV) or null (Parquet).  Parquet fields carry their unit in the field metadata.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from fixstiff.errors import MissingDependencyError, OutputPathError
from fixstiff.io.atomic import atomic_write
from fixstiff.study.evaluate import Measure
from fixstiff.study.run import Chunk
from fixstiff.study.spec import Variable

#: Sample file formats by suffix.
FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}


def sample_format(path: Path) -> str:
    """``csv`` or ``parquet`` from the file's suffix."""
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise OutputPathError(
            f"{path}: unknown sample file type {path.suffix!r}",
            field="--output",
            value=str(path),
            expected="a .csv or .parquet file",
        )
    return fmt


def _number(x: float) -> str:
    if math.isnan(x):
        return ""
    return repr(float(x))  # shortest round-trip digits; inf as "inf"


class _Csv:
    def __init__(self, fh, names: list[str]) -> None:
        self.fh = fh
        self.buf = io.StringIO()
        self.csv = csv.writer(self.buf, lineterminator="\n")
        self._flush([names])

    def _flush(self, rows: list[list[str]]) -> None:
        self.csv.writerows(rows)
        # one write per chunk: an interrupt between chunks leaves only whole rows
        self.fh.write(self.buf.getvalue())
        self.fh.flush()
        self.buf.seek(0)
        self.buf.truncate()

    def write(self, chunk: Chunk, measures: tuple[Measure, ...]) -> None:
        rows = []
        for j in range(len(chunk)):
            row = [str(chunk.start + j)] + [_number(v) for v in chunk.values[j]]
            for m in measures:
                v = chunk.columns[m.name][j]
                row.append(
                    _number(v)
                    if m.kind == "float"
                    else ("true" if v else "false")
                    if m.kind == "bool"
                    else str(v)
                )
            row.append(chunk.errors[j])
            rows.append(row)
        self._flush(rows)

    def close(self) -> None:
        self.fh.flush()


class _Parquet:
    def __init__(self, fh, variables: tuple[Variable, ...], measures: tuple[Measure, ...]):
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError as err:
            raise MissingDependencyError(
                "a Parquet sample file needs pyarrow",
                field="--output",
                expected="pip install 'fixstiff[parquet]', or a .csv file",
            ) from err
        self.pa = pa
        types = {"float": pa.float64(), "bool": pa.bool_(), "str": pa.string()}
        fields = [pa.field("sample", pa.int64())]
        fields += [pa.field(v.name, pa.float64(), metadata={"unit": v.unit}) for v in variables]
        fields += [pa.field(m.name, types[m.kind], metadata={"unit": m.unit}) for m in measures]
        fields.append(pa.field("error", pa.string()))
        self.schema = pa.schema(fields)
        self.writer = pq.ParquetWriter(fh, self.schema)

    def write(self, chunk: Chunk, measures: tuple[Measure, ...]) -> None:
        import numpy as np

        pa = self.pa
        cols: list[Any] = [pa.array(np.arange(chunk.start, chunk.start + len(chunk)))]
        cols += [pa.array(chunk.values[:, j]) for j in range(chunk.values.shape[1])]
        for m in measures:
            col = chunk.columns[m.name]
            if m.kind == "float":
                cols.append(pa.array(col, mask=np.isnan(col.astype(float))))
            elif m.kind == "bool":
                cols.append(pa.array(col.astype(bool)))
            else:
                cols.append(pa.array([str(v) for v in col]))
        cols.append(pa.array(list(chunk.errors)))
        self.writer.write_table(pa.Table.from_arrays(cols, schema=self.schema))

    def close(self) -> None:
        self.writer.close()


@contextlib.contextmanager
def sample_writer(
    path: Path, variables: tuple[Variable, ...], measures: tuple[Measure, ...]
) -> Iterator[Any]:
    """Open ``path`` for a study's samples; yields ``write(chunk)`` (the study's sink).

    Raises
    ------
    OutputPathError
        Unknown suffix.
    MissingDependencyError
        A ``.parquet`` file without pyarrow.
    """
    fmt = sample_format(path)
    with atomic_write(path, "wb" if fmt == "parquet" else "w") as fh:
        names = ["sample", *(v.name for v in variables), *(m.name for m in measures), "error"]
        out = _Parquet(fh, variables, measures) if fmt == "parquet" else _Csv(fh, names)
        yield lambda chunk: out.write(chunk, measures)
        out.close()
