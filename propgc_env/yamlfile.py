"""Reading the project's YAML files (robots, scenarios, studies, agent configs, run records)
safely, and quoting their values.

A config file is small and written by hand, so :func:`read` refuses what only an attack or a
mistake produces: a file over :data:`MAX_BYTES`, YAML aliases (``*name``: a few hundred bytes
of nested aliases expand to gigabytes, the "billion laughs"), a key given twice in one mapping
(YAML keeps the last one silently) and keys that are not strings. With ``merges=True`` (the
agent configs, whose entries share settings as the zoo's do) an alias is allowed as the value of
a merge key only (``<<: *defaults``), and the value read is refused past :data:`MAX_NODES`
nodes counted as a tree, so shared parts cannot expand either. :func:`loads` reads one
command-line value the same way. Messages quote values through :func:`excerpt`, never more than
a short excerpt.
"""

from __future__ import annotations

import reprlib
from pathlib import Path
from typing import Any

import yaml

MAX_BYTES = 1 << 16
"""Largest config file read, bytes (64 KiB; the shipped files are under 3 kB, and PyYAML reads
about 100 kB/s)."""

MAX_NODES = 20_000
"""Most nodes (mappings, sequences, scalars, each counted every time it occurs) in a value read
with merge aliases; the shipped agent config expands to about 600."""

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

    merges = False
    """Allow an alias as the value of a merge key (``<<: *x``)."""

    def compose_node(self, parent, index):
        merge_value = isinstance(index, yaml.ScalarNode) and index.tag == "tag:yaml.org,2002:merge"
        if self.check_event(yaml.AliasEvent) and not (self.merges and merge_value):
            event = self.peek_event()
            raise yaml.composer.ComposerError(
                None, None, f"YAML aliases (*{event.anchor}) are not allowed here: write the value out",
                event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:             # the keys written here (a merged key may be overridden)
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, str):
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {excerpt(key)} is not a string (quote it)", key_node.start_mark)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {excerpt(key)} is given twice in one mapping", key_node.start_mark)
            seen.add(key)
        self.flatten_mapping(node)                 # merge keys (<<) first, as SafeLoader does
        return super().construct_mapping(node, deep)


class _MergingLoader(_StrictLoader):
    merges = True


def read(path: Path, merges: bool = False) -> Any:
    """The content of the YAML file ``path``.

    Raises:
        OSError: unreadable file. ValueError: larger than :data:`MAX_BYTES`, not YAML, nested
        too deeply, an alias (other than a merge's with ``merges``), a duplicate or non-string
        key (the message gives the line), more than :data:`MAX_NODES` nodes.
    """
    with open(path, "rb") as f:
        data = f.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise ValueError(f"larger than {MAX_BYTES} bytes")
    return loads(data, merges)


def loads(text: str | bytes, merges: bool = False) -> Any:
    """:func:`read` of ``text`` (at most :data:`MAX_BYTES`)."""
    if len(text) > MAX_BYTES:
        raise ValueError(f"larger than {MAX_BYTES} bytes")
    try:
        value = yaml.load(text, Loader=_MergingLoader if merges else _StrictLoader)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        what = "; ".join(s for s in (e.context, e.problem) if s)
        raise ValueError(f"not valid YAML: {where}{what}") from None
    except yaml.YAMLError as e:
        raise ValueError(f"not valid YAML: {excerpt(str(e))}") from None
    except RecursionError:
        raise ValueError("nested too deeply") from None
    _check_size(value)
    return value


def _check_size(value: Any) -> None:
    """ValueError if ``value`` has more than :data:`MAX_NODES` nodes counted as a tree (stops
    counting there, so a value whose shared parts expand exponentially costs no more)."""
    count, stack = 0, [value]
    while stack:
        v = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise ValueError(f"more than {MAX_NODES} values once its merges are expanded")
        if isinstance(v, dict):
            stack.extend(v.values())
        elif isinstance(v, list):
            stack.extend(v)
