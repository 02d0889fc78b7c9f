"""Output files written whole or not at all.

Every file fixstiff writes (CSV, plots, HTML, reports) goes through :func:`atomic_write`:
the content goes to a temporary file in the target's directory, is flushed and fsynced,
and only then renamed over the target.  An interrupt, a full disk or a file-size limit
mid-write leaves the previous file intact and no truncated file that looks complete.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

from fixstiff.errors import OutputPathError


def check_output_path(path: Path, inputs: Iterable[str | os.PathLike[str]] = ()) -> None:
    """Refuse an output that is a directory or the same file as one of ``inputs``.

    Raises
    ------
    OutputPathError
    """
    path = Path(path)
    if path.is_dir():
        raise OutputPathError(f"{path}: is a directory", value=str(path), expected="a file name")
    for src in inputs:
        src = Path(src)
        if not src.exists() or not path.exists():
            if src.resolve() != path.resolve():
                continue
        elif not os.path.samefile(src, path):
            continue
        raise OutputPathError(
            f"{path}: is an input of this run; writing it would destroy it",
            value=str(path),
            expected="an output file name that is not one of the inputs",
        )


@contextlib.contextmanager
def atomic_write(
    path: str | os.PathLike[str], mode: str = "w", *, sync: bool = True, **open_kw: Any
) -> Iterator[IO[Any]]:
    """Open a temporary sibling of ``path`` for writing; rename it over ``path`` on success.

    Parameters
    ----------
    path : path-like
        Target file.
    mode : str
        ``"w"`` (text, UTF-8 unless ``encoding`` is given) or ``"wb"``.
    sync : bool
        ``fsync`` the data before the rename, so that after a crash the target is the old
        file or the whole new one.  False for files whose damage is detected on reading
        (the mesh cache's XXH3-128 checksums): the rename is still atomic for other processes.

    On any exception (KeyboardInterrupt and SystemExit included) the temporary file is
    removed and the target is left as it was.  A symbolic link is written through (the
    link stays, its target is replaced); a target that is not a regular file --
    ``/dev/stdout``, a FIFO, ``/dev/null`` -- is a stream, opened and written directly
    (renaming over it would replace the device, and cannot be atomic anyway).
    """
    if "b" not in mode:
        open_kw.setdefault("encoding", "utf-8")
        open_kw.setdefault("newline", "")
    try:
        is_stream = not stat.S_ISREG(os.stat(path).st_mode)
    except FileNotFoundError:
        is_stream = False
    if is_stream:
        with open(path, mode, **open_kw) as stream:
            yield stream
        return
    path = Path(os.path.realpath(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent or ".")
    try:
        with os.fdopen(fd, mode, **open_kw) as fh:
            yield fh
            fh.flush()
            if sync:
                os.fsync(fh.fileno())
        with contextlib.suppress(OSError):
            os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
