"""Command-line values without pydantic, where pydantic would return them unchanged.

Typer 0.2x validates every non-flag parameter of the command being run through a
pydantic ``TypeAdapter``, built when the command parses its arguments -- even for an
option left at its default ``None``, and for the ``--help`` flag.  Importing pydantic and
building the adapters costs ~100 ms, about what ``import numpy`` costs (BENCHMARKS.md,
section 2).  For most values the adapter is the identity: a ``str`` typed for a ``str``
parameter, a flag's ``bool``, an ``int`` default, a plain decimal integer, a path (which
typer's own ``coerce_cli_path`` checks).  :class:`PlainCommand` gives each such parameter
a coercion that returns exactly what typer's adapter returns for those values and hands
every other value (a number with a sign or spaces, an out-of-range integer, a path that
``Path`` would normalise, ...) to typer's adapter, built on first use; results and error
messages are typer's own (``tests/test_cli_params.py`` compares them value by value).

With a typer that has no adapters (< 0.2x, on click) nothing is changed.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from typer.core import TyperCommand, TyperGroup

try:  # typer's internals of the pydantic era; absent before it
    from typer._coercion import RuntimeParam, TypeDescriptor, build_runtime_param
    from typer._param_types import coerce_cli_path, lenient_issubclass, routes_to_path
except ImportError:  # pragma: no cover - an older typer: nothing to avoid
    RuntimeParam = None  # type: ignore[assignment,misc]

_MISSING = object()


def _decimal(text: str) -> bool:
    """An integer as pydantic reads it and Python's ``int`` alike: ASCII digits, an
    optional ``-``, no leading zero, spaces, ``+`` or ``_`` (those go to pydantic)."""
    digits = text[1:] if text.startswith("-") else text
    return digits.isascii() and digits.isdigit() and (digits == "0" or digits[0] != "0")


if RuntimeParam is not None:

    @dataclass(frozen=True)
    class _Plain(RuntimeParam):
        """Typer's coercion of one parameter, without its adapter where that is the
        identity; ``descriptor`` builds typer's own for every other value."""

        descriptor: TypeDescriptor
        kind: str  # "bool", "str", "int", "path" or "str-list"

        def _coerce_value(self, value: Any, param: Any, ctx: Any) -> Any:
            out = self._plain(value, param, ctx)
            if out is _MISSING:
                return self._typer()._coerce_value(value, param=param, ctx=ctx)
            return out

        def _typer(self) -> Any:
            made = self.__dict__.get("_made")
            if made is None:
                made = build_runtime_param(self.descriptor)
                object.__setattr__(self, "_made", made)
            return made

        def _plain(self, value: Any, param: Any, ctx: Any) -> Any:
            info = self.parameter_info
            if self.kind == "bool":
                return value if type(value) is bool else _MISSING
            if self.kind == "str":
                return value if type(value) is str else _MISSING
            if self.kind == "str-list":
                ok = isinstance(value, (list, tuple)) and all(type(v) is str for v in value)
                return list(value) if ok else _MISSING
            if self.kind == "int":
                if type(value) is str and _decimal(value):
                    value = int(value)
                elif type(value) is not int:
                    return _MISSING
                if (info.min is not None and value < info.min) or (
                    info.max is not None and value > info.max
                ):
                    return _MISSING  # pydantic's range message
                return value
            # a path: pydantic makes Path(text) of it, which typer's own checks then stat
            # (and quote as typed); the same on the text where Path keeps it as it is
            if type(value) is not str or os.fspath(Path(value)) != value:
                return _MISSING  # "", "dir/", "a//b": Path normalises them
            out: Any = coerce_cli_path(value, info, path_type=None, param=param, ctx=ctx)
            return Path(out)

    def _kind(descriptor: TypeDescriptor) -> str | None:
        """Which plain coercion fits the parameter (None: leave it to typer)."""
        info = descriptor.parameter_info
        ann = descriptor.validation_annotation
        if descriptor.file_annotation is not None or info.parser is not None:
            return None
        if ann is bool:
            return "bool"
        if ann is str:
            return "str"
        if ann == list[str]:
            return "str-list"
        if ann is int and not info.clamp:
            return "int"
        if (
            ann is Path
            and info.path_type is None  # Path from the annotation (str, bytes: to typer)
            and lenient_issubclass(ann, Path)
            and routes_to_path(ann, info)
        ):
            return "path"
        return None

    def install(param: Any) -> bool:
        """Give ``param`` (a typer parameter) the plain coercion if one fits and typer has
        not built its own yet; True if it did."""
        descriptor = getattr(param, "type_descriptor", None)
        if descriptor is None or getattr(param, "_runtime_param", _MISSING) is not None:
            return False
        kind = _kind(descriptor)
        if kind is None:
            return False
        param._runtime_param = _Plain(
            annotation=descriptor.annotation,
            parameter_info=descriptor.parameter_info,
            descriptor=descriptor,
            kind=kind,
        )
        return True

else:  # pragma: no cover

    def install(param: Any) -> bool:
        return False


class PlainCommand(TyperCommand):
    """A typer command whose parameters are coerced by :func:`install` where it fits."""

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        for param in self.get_params(ctx):  # with the --help option
            install(param)
        return super().parse_args(ctx, args)


class PlainGroup(TyperGroup):
    """The group (``fixstiff`` itself: ``--version``, ``--help``), likewise."""

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        for param in self.get_params(ctx):  # with the --help option
            install(param)
        return super().parse_args(ctx, args)


__all__ = ["PlainCommand", "PlainGroup", "install"]
