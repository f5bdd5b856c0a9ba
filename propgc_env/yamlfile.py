"""Reading the project's YAML files (robots, scenarios) safely, and quoting their values.

A config file is small and written by hand, so :func:`read` refuses what only an attack or a
mistake produces: a file over :data:`MAX_BYTES`, YAML aliases (``*name``: a few hundred bytes
of nested aliases expand to gigabytes, the "billion laughs"), a key given twice in one mapping
(YAML keeps the last one silently) and keys that are not strings. Messages quote values
through :func:`excerpt`, never more than a short excerpt.
"""

from __future__ import annotations

import reprlib
from pathlib import Path
from typing import Any

import yaml

MAX_BYTES = 1 << 16
"""Largest config file read, bytes (64 KiB; the shipped files are under 3 kB, and PyYAML reads
about 100 kB/s)."""

EXCERPT_CHARS = 80
"""Longest quotation of a value in an error message, characters."""

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 3, 6, 6, 6
_REPR.maxstring, _REPR.maxother, _REPR.maxlong = EXCERPT_CHARS, EXCERPT_CHARS, 40


def excerpt(value: Any) -> str:
    """``repr(value)`` cut to at most :data:`EXCERPT_CHARS` characters (built without
    expanding the whole value, so it is cheap for any size)."""
    text = _REPR.repr(value)
    return text if len(text) <= EXCERPT_CHARS else text[:EXCERPT_CHARS - 3] + "..."


class _StrictLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` without aliases, duplicate keys or non-string keys."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(
                None, None, f"YAML aliases (*{event.anchor}) are not allowed here: write the value out",
                event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        self.flatten_mapping(node)                 # merge keys (<<) first, as SafeLoader does
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, str):
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {excerpt(key)} is not a string (quote it)", key_node.start_mark)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {excerpt(key)} is given twice in one mapping", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


def read(path: Path) -> Any:
    """The content of the YAML file ``path``.

    Raises:
        OSError: unreadable file. ValueError: larger than :data:`MAX_BYTES`, not YAML, nested
        too deeply, an alias, a duplicate or non-string key (the message gives the line).
    """
    with open(path, "rb") as f:
        data = f.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise ValueError(f"larger than {MAX_BYTES} bytes")
    try:
        return yaml.load(data, Loader=_StrictLoader)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        what = "; ".join(s for s in (e.context, e.problem) if s)
        raise ValueError(f"not valid YAML: {where}{what}") from None
    except yaml.YAMLError as e:
        raise ValueError(f"not valid YAML: {excerpt(str(e))}") from None
    except RecursionError:
        raise ValueError("nested too deeply") from None
