"""Command lines from dataclasses: one ``--flag`` per field, and the command that gives a value."""

from __future__ import annotations

import argparse
import dataclasses
import shlex
import types
import typing
from typing import Any

from sphere_env.cli import HelpFormatter

__all__ = ["build_parser", "command_line"]


def _field_type(annotation) -> type:
    """The base type of a field annotation: ``float`` for ``float | None``."""
    if typing.get_origin(annotation) not in (typing.Union, types.UnionType):
        return annotation
    return next(a for a in typing.get_args(annotation) if a is not type(None))


def build_parser(cls, prog: str, description: str) -> argparse.ArgumentParser:
    """An argparse parser with one ``--flag`` per field of the dataclass ``cls``: a field's
    ``metadata`` gives its ``help`` (and ``metavar``), a bool becomes ``--flag/--no-flag``, a
    list takes any number of values, a field without default is required."""
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter, prog=prog, description=description
    )
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        flag = "--" + f.name.replace("_", "-")
        kind = _field_type(hints[f.name])
        kwargs: dict[str, Any] = {"help": f.metadata.get("help", "")}
        if kind is bool:
            kwargs.update(action=argparse.BooleanOptionalAction, default=f.default)
        elif typing.get_origin(kind) is list:
            kwargs.update(nargs="*", default=[], metavar=f.metadata.get("metavar", "KEY=VALUE"))
        else:
            kwargs["type"] = kind
            if f.default is dataclasses.MISSING:
                kwargs["required"] = True
            else:
                kwargs["default"] = f.default
        parser.add_argument(flag, **kwargs)
    return parser


def command_line(args, prog: str) -> str:
    """The command ``prog --flag value ...`` that gives the dataclass value ``args`` (fields at
    their default left out)."""
    parts = [prog]
    for f in dataclasses.fields(args):
        value = getattr(args, f.name)
        flag = "--" + f.name.replace("_", "-")
        if f.default is not dataclasses.MISSING and value == f.default:
            continue
        if isinstance(value, bool):
            parts.append(flag if value else "--no-" + flag[2:])
        elif isinstance(value, list):
            parts += [flag, *(shlex.quote(v) for v in value)] if value else []
        elif value is not None:
            parts += [flag, shlex.quote(str(value))]
    return " ".join(parts)
