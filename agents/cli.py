"""Command lines from dataclasses, CleanRL style: the docstring under each field is its ``--help``.

CleanRL uses ``tyro`` for this; we keep the same reading habit (a ``@dataclass Args`` whose
fields document themselves) with a small ``argparse`` bridge, so no extra dependency is needed.

Supported field types: ``str``, ``int``, ``float``, ``bool`` (``--flag`` / ``--no-flag``),
``X | None`` and ``list[X]`` (space separated, ``nargs="*"``). A field's ``metadata`` may hold
``choices`` (a tuple of allowed values) and ``positional=True``. Field ``foo_bar`` is ``--foo-bar``.
A ``ValueError`` raised by the dataclass's ``__post_init__`` (range or cross-field checks) is
reported as an argparse usage error (exit status 2).
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import textwrap
import types
import typing
from typing import Any, TypeVar

T = TypeVar("T")


def field_docs(cls: type) -> dict[str, str]:
    """The string literal that follows each annotated field in ``cls``'s source, by field name."""
    source = textwrap.dedent(inspect.getsource(cls))
    body = ast.parse(source).body[0].body  # the class body
    docs: dict[str, str] = {}
    for node, nxt in zip(body, body[1:]):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(nxt, ast.Expr)
            and isinstance(nxt.value, ast.Constant)
            and isinstance(nxt.value.value, str)
        ):
            docs[node.target.id] = " ".join(nxt.value.value.split())
    return docs


def _unwrap_optional(tp: Any) -> tuple[Any, bool]:
    """``(X, True)`` for ``X | None``, ``(tp, False)`` otherwise."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(tp)) == 2:
            return args[0], True
    return tp, False


def build_parser(cls: type, description: str | None = None) -> argparse.ArgumentParser:
    """An ``ArgumentParser`` with one option per field of the dataclass ``cls``."""
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    parser = argparse.ArgumentParser(
        description=description or (inspect.getdoc(cls) or "").split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    for f in dataclasses.fields(cls):
        tp, optional = _unwrap_optional(hints[f.name])
        kwargs: dict[str, Any] = {"help": docs.get(f.name, " ")}
        if f.default is not dataclasses.MISSING:
            kwargs["default"] = f.default
        elif f.default_factory is not dataclasses.MISSING:
            kwargs["default"] = f.default_factory()
        if "choices" in f.metadata:
            kwargs["choices"] = f.metadata["choices"]
        if tp is bool:
            kwargs["action"] = argparse.BooleanOptionalAction
        elif typing.get_origin(tp) is list:
            (item,) = typing.get_args(tp)
            kwargs.update(nargs="*", type=item)
        elif tp in (str, int, float):
            kwargs["type"] = tp
        else:
            raise TypeError(f"{cls.__name__}.{f.name}: unsupported CLI type {hints[f.name]!r}")
        if f.metadata.get("positional"):
            kwargs.pop("default", None)
            parser.add_argument(f.name, metavar=f.name.upper(), **kwargs)
        else:
            kwargs.setdefault("required", "default" not in kwargs)
            if optional:
                kwargs["metavar"] = f.name.upper()
            parser.add_argument("--" + f.name.replace("_", "-"), dest=f.name, **kwargs)
    return parser


def parse_args(cls: type[T], argv: list[str] | None = None, description: str | None = None) -> T:
    """Parse ``argv`` (default ``sys.argv[1:]``) into an instance of the dataclass ``cls``."""
    parser = build_parser(cls, description)
    namespace = parser.parse_args(argv)
    try:
        return cls(**vars(namespace))
    except ValueError as e:
        parser.error(str(e))
