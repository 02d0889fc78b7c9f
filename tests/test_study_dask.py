"""A study on a real dask.distributed cluster (the dask extra): a LocalCluster of two
worker processes gives the serial study sample for sample, in order, and the sample file
streamed from it equals the serial one byte for byte."""

from __future__ import annotations

import numpy as np
import pytest

distributed = pytest.importorskip("dask.distributed")

from fixstiff.io.fixture_file import parse_fixture  # noqa: E402
from fixstiff.io.sample_file import sample_writer  # noqa: E402
from fixstiff.study import run as study_run  # noqa: E402
from helpers.study import PLATE_STUDY  # noqa: E402


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as c:
        yield c


def run(job, tmp_path, name, **kw):
    out = tmp_path / name
    with sample_writer(out, job.spec.variables, job.measures) as sink:
        res = study_run.execute(job, sink=sink, **kw)
    return res, out.read_bytes()


def test_distributed_study_equals_serial(cluster, tmp_path, monkeypatch):
    monkeypatch.setattr(study_run, "CHUNK", 3)  # several chunks per worker, out of order
    doc = parse_fixture(PLATE_STUDY)
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    serial, serial_csv = run(job, tmp_path, "serial.csv")
    remote, remote_csv = run(job, tmp_path, "remote.csv", scheduler=cluster.scheduler_address)
    assert remote.n == serial.n == doc.study.samples
    assert remote.scheduler == cluster.scheduler_address and serial.scheduler is None
    assert np.array_equal(remote.values, serial.values)
    for name, col in serial.columns.items():
        assert np.array_equal(remote.columns[name], col, equal_nan=col.dtype == float), name
    assert remote.errors == serial.errors
    assert remote_csv == serial_csv


def test_scheduler_address_from_the_environment(cluster, monkeypatch):
    monkeypatch.setenv(study_run.SCHEDULER_ENV, cluster.scheduler_address)
    doc = parse_fixture(PLATE_STUDY.replace("samples: 9", "samples: 4"))
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    seen = []
    res = study_run.execute(job, progress=lambda done, total: seen.append((done, total)))
    assert res.n == 4 and seen[-1] == (4, 4)
    monkeypatch.delenv(study_run.SCHEDULER_ENV)
    assert np.array_equal(study_run.execute(job).values, res.values)


def test_local_cluster_from_workers(tmp_path):
    from typer.testing import CliRunner

    from fixstiff.cli import app

    p = tmp_path / "s.yaml"
    p.write_text(PLATE_STUDY.replace("samples: 9", "samples: 4"), encoding="utf-8")
    r = CliRunner().invoke(app, ["study", str(p), "--workers", "2", "-q"])
    assert r.exit_code == 0, r.output
    assert "P(fail)" in r.output
