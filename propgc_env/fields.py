"""Dataclasses from mappings, each field checked and converted by its type hint: the one home of
that check for the scenario files, the env's keywords, the agent configs and the study files.

:func:`build` makes a dataclass from a mapping (a YAML file's content, a dict): it refuses an
unknown key (naming it, with the closest known one and the list of known ones) and a missing
required field, converts each value by the field's type hint, then constructs the class, whose
``__post_init__`` makes the range checks that are particular to a field. :func:`convert` does the
same conversion in place, from a ``__post_init__``, for a dataclass built from keywords (the env's).

What each hint accepts (anything else is an error):

* ``bool``: ``True`` or ``False`` (a numpy bool too), nothing else (not 0 or 1);
* ``int``: an integer (a numpy one too), not a bool; inside ``Rules.int_range`` if given;
* ``float``: a real number (an int too, not a bool) that is finite; returned as a ``float``;
  with ``Rules.number_strings`` also a string that reads as one;
* ``str``; ``None``; ``Any`` (the value as it is); any other class: an instance of it;
* ``X | Y`` (``Optional``, ``Union``): the first option that takes the value;
* ``tuple[X, ...]`` and ``tuple[X, Y]``: a list, tuple or 1-D array, entry by entry, of at most
  ``Rules.max_list`` entries (``tuple[X, ...]``) or of exactly as many as the hint has;
* ``Mapping[K, V]`` / ``dict[K, V]``: a mapping, keys by ``K`` and values by ``V``; returned as a dict;
* a dataclass: an instance of it (as it is) or a mapping, built by the same rules.

Errors are :class:`FieldError` (a ``ValueError``) whose message starts with ``where`` (the file,
given by the caller) and names the field by its path: ``loads.mass_range[1]`` is entry 1 of the
field ``mass_range`` of the nested dataclass in the field ``loads``. A ``ValueError`` from a
``__post_init__`` that starts ``field 'x'`` gets the path of ``x`` in its place, others the path of
the dataclass. Values are quoted with :func:`propgc_env.yamlfile.excerpt`, at most a short excerpt.
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import functools
import math
import numbers
import types
import typing
from collections.abc import Iterator, Mapping, Set
from dataclasses import dataclass
from typing import Any

import numpy as np

from .yamlfile import excerpt

MAX_MESSAGE = 240
"""Longest message kept from a ``__post_init__`` check (one that quotes a value), characters."""

LABEL_CHARS = 60
"""Longest key quoted in a path (an unknown key's), characters."""


@dataclass(frozen=True)
class Rules:
    """Bounds that hold for every field of one kind of file, beyond the type hints."""

    int_range: tuple[int, int] | None = None
    """Every integer, a tuple's entries too, in ``[lo, hi]`` (None: any integer)."""
    max_list: int | None = None
    """Most entries of a ``tuple[X, ...]`` field (None: any number)."""
    number_strings: bool = False
    """A ``float`` also reads from a string ``float()`` reads (YAML 1.1 reads ``3e-4``, without a
    dot, as a string); the number must still be finite."""


class FieldError(ValueError):
    """A field that cannot be used; ``path`` is its path ('' for the mapping as a whole)."""

    def __init__(self, message: str, path: str = ""):
        super().__init__(message)
        self.path = path


class _Mismatch(FieldError):
    """A value not of its field's type; ``what`` says in words what the field takes."""

    def __init__(self, path: str, what: str, value: Any):
        subject = f"field {excerpt(path)} must be" if path else "expected"
        super().__init__(f"{subject} {what}, got {excerpt(value)}", path)
        self.what = what


def label(key: Any) -> str:
    """A key or a name for a message: a string cut to :data:`LABEL_CHARS` characters, else an excerpt."""
    if isinstance(key, str):
        return key if len(key) <= LABEL_CHARS else key[:LABEL_CHARS - 3] + "..."
    return excerpt(key)


def is_number(value: Any) -> bool:
    """A real number (an int, a float or a numpy one, not a bool) that converts to a float (an int
    of 400 digits does not)."""
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        return False
    try:
        float(value)
    except OverflowError:
        return False
    return True


def reads_as_float(text: str) -> bool:
    """``float(text)`` reads the string ``text`` (``'3e-4'``, ``'nan'``: finite or not)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def build(cls: type, raw: Any, where: str = "", rules: Rules = Rules()) -> Any:
    """The dataclass ``cls`` from the mapping ``raw`` (a file's content: ``where`` names the file),
    every field checked by its type hint (see the module's docstring).

    Raises:
        FieldError: an unknown key, a missing required field, a value of the wrong type, or the
        ``ValueError`` of a check in ``cls``'s ``__post_init__``; the message starts with ``where``
        and names the field by its path.
    """
    with _in(where):
        return _build(cls, raw, "", rules)


def check_keys(raw: Mapping, known: Set, where: str = "") -> None:
    """:class:`FieldError` naming the first key of ``raw`` not in ``known`` (with the closest known
    one and the list of known ones); for a mapping that holds the fields of several dataclasses."""
    with _in(where):
        _check_keys(raw, known, "")


def convert(obj: Any) -> None:
    """Convert every field of the dataclass instance ``obj`` in place by its type hint (see the
    module's docstring, with no :class:`Rules`), for the ``__post_init__`` of a dataclass built
    from keywords, not from a file (a frozen one too); :class:`FieldError` naming the field."""
    hints = _hints(type(obj))
    for f in dataclasses.fields(obj):
        if f.init:
            object.__setattr__(obj, f.name, _convert(hints[f.name], getattr(obj, f.name), f.name, Rules()))


@contextlib.contextmanager
def _in(where: str) -> Iterator[None]:
    """Prefix the message of a :class:`FieldError` raised inside with ``where``."""
    try:
        yield
    except FieldError as e:
        if not where:
            raise
        raise FieldError(f"{where}: {e}", e.path) from None


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    """``cls``'s resolved field annotations (computed once per class)."""
    return typing.get_type_hints(cls)


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def _check_keys(raw: Mapping, known: Set, path: str) -> None:
    for key in raw:
        if key not in known:
            name = label(key)
            close = difflib.get_close_matches(name, sorted(known), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise FieldError(f"unknown field {excerpt(_join(path, name))}{hint}; known fields: {sorted(known)}",
                             _join(path, name))


def _build(cls: type, raw: Any, path: str, rules: Rules) -> Any:
    """:func:`build` without the ``where`` prefix."""
    if not isinstance(raw, Mapping):
        raise _Mismatch(path, "a mapping", raw)
    init = [f for f in dataclasses.fields(cls) if f.init]
    _check_keys(raw, {f.name for f in init}, path)
    for f in init:
        if f.name not in raw and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise FieldError(f"missing required field {excerpt(_join(path, f.name))}", _join(path, f.name))
    hints = _hints(cls)
    kwargs = {k: _convert(hints[k], v, _join(path, k), rules) for k, v in raw.items()}
    try:
        return cls(**kwargs)
    except ValueError as e:
        raise _located(str(e), path) from None


def _located(message: str, path: str) -> FieldError:
    """The error of a ``__post_init__`` check on the dataclass at ``path``: ``field 'x' ...`` as
    ``field '<path>.x' ...``, any other message prefixed with the dataclass's path."""
    if len(message) > MAX_MESSAGE:
        message = message[:MAX_MESSAGE - 3] + "..."
    if message.startswith("field '"):
        name, _, rest = message[len("field '"):].partition("'")
        return FieldError(f"field {excerpt(_join(path, name))}{rest}", _join(path, name))
    return FieldError(f"field {excerpt(path)}: {message}" if path else message, path)


_WORDS = {bool: "true or false", str: "a string", type(None): "None"}
"""What the plain hints take, in words (int and float: see :func:`_convert`)."""


def _convert(t: Any, v: Any, path: str, rules: Rules) -> Any:  # noqa: C901 (one branch per kind of hint)
    """``v`` converted by the hint ``t`` (see the module's docstring), else :class:`FieldError` at ``path``."""
    origin, args = typing.get_origin(t), typing.get_args(t)
    if t is Any:
        return v
    if dataclasses.is_dataclass(t):
        return v if isinstance(v, t) else _build(t, v, path, rules)
    if origin is typing.Union or origin is types.UnionType:
        return _convert_union(args, v, path, rules)
    if origin is tuple:
        return _convert_tuple(args, v, path, rules)
    if origin in (Mapping, dict):
        return _convert_mapping(args, v, path, rules)
    if t is bool:
        if not isinstance(v, (bool, np.bool_)):
            raise _Mismatch(path, _WORDS[bool], v)
        return bool(v)
    if t is int:
        lo, hi = rules.int_range or (-math.inf, math.inf)
        if not (isinstance(v, numbers.Integral) and not isinstance(v, bool) and lo <= v <= hi):
            raise _Mismatch(path, "an integer" + (f" in [{lo}, {hi}]" if rules.int_range else ""), v)
        return int(v)
    if t is float:
        x = float(v) if rules.number_strings and isinstance(v, str) and reads_as_float(v) else v
        if not (is_number(x) and math.isfinite(x)):
            raise _Mismatch(path, "a finite number", v)
        return float(x)
    if t in _WORDS:
        if not isinstance(v, t):
            raise _Mismatch(path, _WORDS[t], v)
        return v
    if isinstance(t, type):
        if not isinstance(v, t):
            raise _Mismatch(path, f"a {t.__name__}", v)
        return v
    raise TypeError(f"field {path!r}: unsupported type hint {t!r}")


def _convert_union(args: tuple[Any, ...], v: Any, path: str, rules: Rules) -> Any:
    """The first option of ``args`` that converts ``v``. When none does: the error of the first
    option whose shape ``v`` has (for a tuple, a list with a bad entry; for a dataclass, a mapping
    with a bad field), else one that lists every option in words."""
    errors = []
    for option in args:
        try:
            return _convert(option, v, path, rules)
        except FieldError as e:
            errors.append(e)
    for e in errors:
        if not (isinstance(e, _Mismatch) and e.path == path):
            raise e
    raise _Mismatch(path, " or ".join(dict.fromkeys(e.what for e in errors)), v)


def _convert_tuple(args: tuple[Any, ...], v: Any, path: str, rules: Rules) -> tuple:
    """:func:`_convert` for ``tuple[X, ...]`` (at most ``rules.max_list`` entries) or a fixed-length ``tuple[X, Y]``."""
    if not (isinstance(v, (list, tuple)) or (isinstance(v, np.ndarray) and v.ndim == 1)):
        raise _Mismatch(path, "a list", v)
    if len(args) == 2 and args[1] is Ellipsis:
        if rules.max_list is not None and len(v) > rules.max_list:
            raise _Mismatch(path, f"a list of at most {rules.max_list} entries", v)
        args = (args[0],) * len(v)
    elif len(v) != len(args):
        raise _Mismatch(path, f"a list of {len(args)} values", v)
    return tuple(_convert(a, x, f"{path}[{i}]", rules) for i, (a, x) in enumerate(zip(args, v)))


def _convert_mapping(args: tuple[Any, ...], v: Any, path: str, rules: Rules) -> dict:
    """:func:`_convert` for ``Mapping[K, V]`` or ``dict[K, V]``: a dict, keys by ``K``, values by ``V``."""
    if not isinstance(v, Mapping):
        raise _Mismatch(path, "a mapping", v)
    key_t, value_t = args or (Any, Any)
    out = {}
    for key, value in v.items():
        try:
            key = _convert(key_t, key, path, rules)
        except _Mismatch as e:
            raise _Mismatch(path, f"a mapping whose keys are each {e.what}", v) from None
        out[key] = _convert(value_t, value, _join(path, label(key)), rules)
    return out
