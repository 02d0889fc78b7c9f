"""The ``fixstiff`` command line: a thin layer over the library.

Exit codes: 0 ok, 1 a check failed (``fixstiff check``), 2 bad input or usage.  Every
:class:`~fixstiff.errors.FixstiffError` becomes one located message on stderr.  The app
lives in :mod:`fixstiff.cli.app`; each command module registers itself on it when the
app's commands are first read (only the module of the command run, from :func:`main`).
"""

from __future__ import annotations

import os
import signal
import sys

from fixstiff.cli.app import EXIT_BAD_INPUT, app, example_path

__all__ = ["app", "example_path", "main"]


def _terminated(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


def _command_named(args: list[str]) -> str | None:
    """The command of a command line (the root's options, --help and --version, take no
    value): its first word that is not an option."""
    return next((a for a in args if not a.startswith("-")), None)


def main() -> None:
    """Console-script entry point."""
    # SIGTERM (a CI timeout, kill) unwinds like Ctrl-C, so atomic_write removes its
    # temporary file and the previous output stays; the default action would just die
    signal.signal(signal.SIGTERM, _terminated)
    # the command owns its process, so a mesh build may keep its heap steady (far fewer
    # page faults); the library alone leaves the host's allocator as it is
    os.environ.setdefault("FIXSTIFF_STEADY_HEAP", "1")
    app.load_only(_command_named(sys.argv[1:]))
    try:
        app(standalone_mode=True)
    except KeyboardInterrupt:
        raise SystemExit(130) from None
    except Exception as err:  # a bug, not bad input: still no traceback unless asked
        if os.environ.get("FIXSTIFF_DEBUG"):
            raise
        sys.stderr.write(
            f"fixstiff: internal error: {type(err).__name__}: {err}\n"
            "  (a bug in fixstiff; set FIXSTIFF_DEBUG=1 for the traceback)\n"
        )
        raise SystemExit(EXIT_BAD_INPUT) from None
