"""A study's samples as Parquet (the parquet extra): the same values as the CSV file,
typed columns with their units, and a valid file after an interrupt."""

from __future__ import annotations

import csv
import math

import pytest

pq = pytest.importorskip("pyarrow.parquet")

from fixstiff.io.fixture_file import parse_fixture  # noqa: E402
from fixstiff.io.sample_file import sample_writer  # noqa: E402
from fixstiff.study import run as study_run  # noqa: E402
from helpers.study import PLATE_STUDY  # noqa: E402


def test_parquet_holds_the_csv_values(tmp_path, monkeypatch):
    monkeypatch.setattr(study_run, "CHUNK", 4)
    doc = parse_fixture(PLATE_STUDY)
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    files = {}
    for suffix in ("csv", "parquet"):
        files[suffix] = tmp_path / f"s.{suffix}"
        with sample_writer(files[suffix], job.spec.variables, job.measures) as sink:
            study_run.execute(job, sink=sink)
    table = pq.read_table(files["parquet"])
    rows = list(csv.DictReader(files["csv"].open()))
    assert table.num_rows == len(rows) == doc.study.samples
    assert table.schema.names == list(rows[0])
    assert table.schema.field("west.point.u").metadata == {b"unit": b"m"}
    assert table.schema.field("deflection.drilling").metadata == {b"unit": b"m"}
    assert str(table.schema.field("passed").type) == "bool"
    cols = table.to_pydict()
    for name in table.schema.names:
        for i, row in enumerate(rows):
            got, text = cols[name][i], row[name]
            if isinstance(got, bool):
                assert text == ("true" if got else "false")
            elif isinstance(got, float):
                assert (text == "" and math.isnan(got)) or float(text) == got, name
            elif got is None:
                assert text == "", name
            else:
                assert str(got) == text, name


def test_interrupted_parquet_is_valid(tmp_path, monkeypatch):
    monkeypatch.setattr(study_run, "CHUNK", 2)
    doc = parse_fixture(PLATE_STUDY)
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    out = tmp_path / "s.parquet"

    def stop(done, total):
        if done >= 4:
            raise KeyboardInterrupt

    with sample_writer(out, job.spec.variables, job.measures) as sink:
        res = study_run.execute(job, sink=sink, progress=stop)
    assert res.interrupted
    assert pq.read_table(out).column("sample").to_pylist() == [0, 1, 2, 3]
