"""Output files are written whole or not at all (fixstiff.io.atomic)."""

from __future__ import annotations

import pytest

from fixstiff.errors import OutputPathError
from fixstiff.io.atomic import atomic_write, check_output_path


def test_success_replaces_target(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old\n")
    with atomic_write(target) as fh:
        fh.write("new\n")
    assert target.read_text() == "new\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]


def test_failure_keeps_previous_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old\n")
    with pytest.raises(KeyboardInterrupt), atomic_write(target) as fh:
        fh.write("half")
        raise KeyboardInterrupt
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]


def test_binary_mode(tmp_path):
    target = tmp_path / "a.bin"
    with atomic_write(target, "wb") as fh:
        fh.write(b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"


@pytest.mark.parametrize("sync", [True, False])
def test_sync_flag_decides_the_fsync(tmp_path, monkeypatch, sync):
    """``sync=False`` (the mesh cache, which detects damage itself) skips the fsync; the
    file is renamed into place either way."""
    import os

    synced = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real(fd)))
    target = tmp_path / "a.bin"
    with atomic_write(target, "wb", sync=sync) as fh:
        fh.write(b"\x02")
    assert target.read_bytes() == b"\x02" and len(synced) == (1 if sync else 0)
    assert [p.name for p in tmp_path.iterdir()] == ["a.bin"]


def test_output_that_is_an_input_is_refused(tmp_path):
    src = tmp_path / "f.yaml"
    src.write_text("x: 1\n")
    with pytest.raises(OutputPathError, match="input"):
        check_output_path(src, [src])
    with pytest.raises(OutputPathError, match="input"):
        check_output_path(tmp_path / "." / "f.yaml", [str(src)])
    with pytest.raises(OutputPathError, match="directory"):
        check_output_path(tmp_path, [])
    check_output_path(tmp_path / "other.yaml", [src])
