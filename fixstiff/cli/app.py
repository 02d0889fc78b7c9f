"""The shared Typer app and helpers of every command (the commands register on it).

Exit codes: 0 ok, 1 a check failed (``fixstiff check``), 2 bad input or usage, 141 stdout
closed early (a pipe into ``head``).  Every
:class:`~fixstiff.errors.FixstiffError` becomes one located message on stderr.
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import os
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Annotated, Any

import typer

from fixstiff.cli.plain_params import PlainCommand, PlainGroup
from fixstiff.errors import FixstiffError

EXIT_OK, EXIT_CHECK_FAILED, EXIT_BAD_INPUT = 0, 1, 2
#: Exit status after the reader of stdout went away (``fixstiff analyze f | head -1``):
#: 128 + SIGPIPE, as a tool killed by the signal reports it.
EXIT_CLOSED_PIPE = 141


class _App(typer.Typer):
    """The Typer app, whose commands end quietly when stdout is a closed pipe.

    Typer exits 1 on a broken pipe -- the code of a failed check here -- so each command
    catches it itself: stdout is pointed at devnull (so that the interpreter's last flush
    cannot fail again, as the Python docs on SIGPIPE recommend) and the command exits
    :data:`EXIT_CLOSED_PIPE`, or with the code it had already chosen (a failed check).
    Its commands are :class:`~fixstiff.cli.plain_params.PlainCommand`: no pydantic at
    start-up.
    """

    #: The command modules (``fixstiff.cli.<name>``) and the commands each registers on
    #: import.  They are imported when the commands are first read -- by typer building
    #: the CLI, by a test's CliRunner -- all of them, or only the one of the command being
    #: run (:meth:`load_only`, from :func:`fixstiff.cli.main`): building the click
    #: commands of every command costs ~10 ms, importing them ~5 ms more.
    MODULES = {
        "analyze": ("analyze",),
        "check": ("check",),
        "info": ("schema", "materials", "examples"),
        "locate": ("locate",),
        "optimize": ("optimize",),
        "study": ("study",),
        "sweep": ("sweep",),
    }

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self._pending: tuple[str, ...] = tuple(self.MODULES)
        super().__init__(*args, **kwargs)

    @property
    def registered_commands(self) -> list[Any]:
        pending, self._pending = self._pending, ()
        for module in pending:  # each registers its commands here (self._commands)
            importlib.import_module(f"fixstiff.cli.{module}")
        return self._commands

    @registered_commands.setter
    def registered_commands(self, value: list[Any]) -> None:
        self._commands = value

    def load_only(self, command: str | None) -> None:
        """Register only ``command``'s module (if it is one, and none is loaded yet)."""
        for module, names in self.MODULES.items():
            if command in names and self._pending == tuple(self.MODULES):
                self._pending = (module,)

    def command(self, *args: Any, **kwargs: Any) -> Callable[[Callable[..., Any]], Any]:
        # values coerced without pydantic where its adapter would return them unchanged
        kwargs.setdefault("cls", PlainCommand)
        register = super().command(*args, **kwargs)

        def decorator(fn: Callable[..., Any]) -> Any:
            @functools.wraps(fn)
            def run(*a: Any, **k: Any) -> Any:
                code = None
                try:
                    try:
                        return fn(*a, **k)
                    except typer.Exit as done:
                        code = done.exit_code
                        raise
                    finally:  # buffered output meets the closed pipe here, not at exit
                        sys.stdout.flush()
                except BrokenPipeError:
                    devnull = os.open(os.devnull, os.O_WRONLY)
                    os.dup2(devnull, sys.stdout.fileno())
                    raise typer.Exit(code or EXIT_CLOSED_PIPE) from None

            return register(run)

        return decorator


app = _App(
    name="fixstiff",
    cls=PlainGroup,
    help="Stiffness, stability and deflection of fixtures and grasps (Lin, Burdick, Rimon 2004).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # click's own help layout: it wraps the help text and never truncates an option name
    # (rich's option tables cut long names such as --min-scaled-eigenvalue at 80 columns)
    rich_markup_mode=None,
    context_settings={"max_content_width": 100},
)

COMMAND_LINE = "<command line>"


def _version(value: bool) -> None:
    if value:
        from fixstiff import __version__

        sys.stdout.write(f"fixstiff {__version__}\n")
        raise typer.Exit(EXIT_OK)


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Stiffness, stability and deflection of fixtures and grasps (Lin, Burdick, Rimon 2004)."""


def plain_output(stream=None) -> bool:
    """Plain text (no colour, ASCII tables) when the stream is not a terminal or NO_COLOR."""
    stream = stream or sys.stdout
    return bool(os.environ.get("NO_COLOR")) or not stream.isatty()


@functools.cache
def _console_class():
    from rich.console import Console

    class QuietPipeConsole(Console):
        """rich exits 1 on a broken pipe -- a failed check's code; hand it to the command
        wrapper of :class:`_App` instead."""

        def on_broken_pipe(self) -> None:
            self.quiet = True
            raise BrokenPipeError

    return QuietPipeConsole


#: The plain console's width (pipes, NO_COLOR): wide enough for the reports' tables, so
#: that they are not wrapped (:mod:`fixstiff.render.plain` draws them at the same width).
PLAIN_WIDTH = 160


def console(stderr: bool = False):
    stream = sys.stderr if stderr else sys.stdout
    plain = plain_output(stream)
    return _console_class()(
        file=stream,
        no_color=plain,
        highlight=False,
        emoji=False,  # names as written: ":ok:" in a fixel name stays ":ok:"
        soft_wrap=plain,
        width=PLAIN_WIDTH if plain else None,
        force_terminal=False if plain else None,
    )


def fail(message: str, code: int = EXIT_BAD_INPUT) -> typer.Exit:
    sys.stderr.write(f"fixstiff: error: {message}\n")
    return typer.Exit(code)


def guarded(fn: Callable[..., Any], doc=None, path: str | None = None) -> Any:
    """Run ``fn``; turn FixstiffError and I/O errors into a located message and exit 2."""
    try:
        return fn()
    except FixstiffError as err:
        if err.location is None:
            from fixstiff.errors import Location

            err.location = doc.location(err.field) if doc is not None else Location(path)
        raise fail(err.format()) from None
    except BrokenPipeError:  # stdout's reader left: the command wrapper ends quietly
        raise
    except OSError as err:
        raise fail(f"{path or ''}: {err.strerror or err}") from None


def check_outputs(inputs: list[str], *outputs: Path | None) -> None:
    """Refuse (exit 2) an output file that is a directory, one of the run's ``inputs``, or
    another output of the same run -- before any work is done."""
    given = [p for p in outputs if p is not None]
    if not given:
        return
    from fixstiff.io.atomic import check_output_path

    for i, out in enumerate(given):
        try:
            check_output_path(out, inputs)
        except FixstiffError as err:  # the message starts with the path
            raise fail(err.format()) from None
        if any(out.resolve() == other.resolve() for other in given[:i]):
            raise fail(f"{out}: given for two outputs of this run; one would overwrite the other")


def examples_dir() -> Path:
    """The directory of the shipped examples (package data beside the modules; read as
    files, so the package is installed as files -- ``importlib.resources``, ~5 ms of
    start-up, would give the same path)."""
    return Path(__file__).resolve().parent.parent / "examples"


def example_path(name: str) -> Path:
    """Path of a shipped example by name (with or without ``.yaml``)."""
    root = examples_dir()
    stem = name[:-5] if name.endswith(".yaml") else name
    p = root / f"{stem}.yaml"
    if not p.exists():
        import difflib

        names = sorted(x.stem for x in root.glob("*.yaml"))
        close = difflib.get_close_matches(stem, names, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise fail(f"no shipped example named {name!r}{hint} (see `fixstiff examples`)")
    return p


@contextlib.contextmanager
def mesh_cache(no_cache: bool) -> Iterator[None]:
    """Within the block, mesh parts bypass the mesh cache when ``no_cache`` (the
    ``--no-cache`` flag; :mod:`fixstiff.geometry.mesh.cache`)."""
    if not no_cache:
        yield
        return
    from fixstiff.geometry.mesh.cache import disabled

    with disabled():
        yield


def load_document(
    file: Path | None,
    example: str | None,
    overrides: dict | None = None,
    *,
    no_cache: bool = False,
):
    """Read a fixture file (or a shipped example), exiting 2 with a located message;
    ``no_cache``: its mesh part bypasses the mesh cache."""
    from fixstiff.io.fixture_file import load_fixture

    if file is None and example is None:
        raise fail("give a fixture FILE or --example NAME")
    if file is not None and example is not None:
        raise fail("give a fixture FILE or --example NAME, not both")
    path = example_path(example) if example is not None else file
    assert path is not None  # one of the two was given (checked above)
    if path.is_dir():
        raise fail(f"{path}: is a directory, not a fixture file")
    if not path.exists():
        raise fail(f"{path}: no such file")
    with mesh_cache(no_cache):
        doc = guarded(lambda: load_fixture(path, overrides=overrides), path=str(path))
    return doc, str(path)


def overrides_from(model: str | None, preload: str | None) -> dict:
    out: dict[str, Any] = {}
    if model is not None:
        out["model"] = model
    if preload is not None:
        from fixstiff.units import parse_quantity

        out["preload"] = guarded(
            lambda: parse_quantity(preload, "force", field="--preload"), path=COMMAND_LINE
        )
    return out


def write_json(obj: Any) -> None:
    from fixstiff.io.serialize import dumps

    sys.stdout.write(dumps(obj))


FileArg = Annotated[Path | None, typer.Argument(help="Fixture file (YAML).", show_default=False)]
ExampleOpt = Annotated[
    str | None, typer.Option("--example", "-e", help="Run a shipped example by name.")
]
ModelOpt = Annotated[
    str | None, typer.Option("--model", "-m", help="Contact model: hertz | linear | power.")
]
PreloadOpt = Annotated[
    str | None, typer.Option("--preload", "-p", help="Total preload f_T, e.g. 50 or '2 kN'.")
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object (SI units).")]
NoCacheOpt = Annotated[
    bool,
    typer.Option(
        "--no-cache",
        help="Read mesh parts from their files, neither using nor writing the mesh cache "
        "($FIXSTIFF_CACHE_DIR, else the user cache directory).",
    ),
]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="Only the verdict line.")]
VerboseOpt = Annotated[
    bool, typer.Option("--verbose", "-v", help="Also K1, K2, scaled K and Section V margins.")
]
PlotOpt = Annotated[
    Path | None,
    typer.Option(
        "--plot",
        help="Write a drawing sheet of the fixture (.png, .svg or .pdf): isometric, top, "
        "front and right views of the part coloured by its displacement under the worst "
        "load (or its softest mode), fixels, contact forces.",
        show_default=False,
    ),
]
HtmlOpt = Annotated[
    Path | None,
    typer.Option(
        "--html",
        help="Write a self-contained HTML report (no network): verdict, contacts, K, "
        "loads, requirements and an interactive 3-D view with the deflected shape and modes.",
        show_default=False,
        dir_okay=False,
    ),
]
