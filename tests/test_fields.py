"""Dataclasses from mappings (``propgc_env.fields``): the one check of types, unknown keys and
field paths behind the scenario, env, agent and study configs."""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
import pytest

from propgc_env import fields
from propgc_env.fields import FieldError, Rules, build, check_keys, convert


@dataclass(frozen=True)
class Inner:
    rate: float = 1.0
    count: int = 1

    def __post_init__(self) -> None:
        if self.rate > 10.0:
            raise ValueError(f"field 'rate' must be <= 10, got {self.rate}")


@dataclass(frozen=True)
class Outer:
    name: str
    flag: bool = False
    pair: tuple[float, float] = (0.0, 1.0)
    names: tuple[str, ...] = ()
    choice: str | tuple[int, ...] = "all"
    limit: float | None = None
    inner: Inner = Inner()
    inners: tuple[Inner, ...] = ()
    extra: Mapping[str, Any] = field(default_factory=dict)


def message(raw: Any, where: str = "f.yml", rules: Rules = Rules()) -> str:
    with pytest.raises(FieldError) as info:
        build(Outer, raw, where, rules=rules)
    return str(info.value)


def test_a_good_mapping_builds_with_lists_as_tuples_and_nested_dataclasses():
    out = build(Outer, {"name": "a", "flag": True, "pair": [1, 2.5], "names": ["x", "y"], "choice": [3, 4],
                        "inner": {"rate": 2}, "inners": [{"count": 2}, {}], "extra": {"k": [1]}})
    assert out == Outer("a", True, (1.0, 2.5), ("x", "y"), (3, 4), None, Inner(2.0), (Inner(count=2), Inner()), {"k": [1]})
    assert type(out.pair[0]) is float and type(out.inner.rate) is float
    assert build(Outer, {"name": "a", "inner": Inner(3.0)}).inner == Inner(3.0)     # an instance as it is


def test_an_unknown_key_is_named_with_the_closest_and_the_known_ones():
    msg = message({"name": "a", "flg": True})
    assert msg.startswith("f.yml: unknown field 'flg' (did you mean 'flag'?); known fields: ")
    assert str(sorted(f.name for f in dataclasses.fields(Outer))) in msg
    nested = message({"name": "a", "inner": {"rat": 1.0}})
    assert "unknown field 'inner.rat' (did you mean 'rate'?); known fields: ['count', 'rate']" in nested
    with pytest.raises(FieldError, match=r"^g: unknown field 'zz'; known fields: \['a', 'b'\]$"):
        check_keys({"a": 1, "zz": 2}, {"a", "b"}, "g")


@pytest.mark.parametrize("raw, expected", [
    ({"name": 3}, "field 'name' must be a string, got 3"),
    ({"name": "a", "pair": [0.0]}, "field 'pair' must be a list of 2 values, got [0.0]"),
    ({"name": "a", "pair": [0.0, "x"]}, "field 'pair[1]' must be a finite number, got 'x'"),
    ({"name": "a", "names": "xy"}, "field 'names' must be a list, got 'xy'"),
    ({"name": "a", "choice": 5}, "field 'choice' must be a string or a list, got 5"),
    ({"name": "a", "choice": [1, 2.5]}, "field 'choice[1]' must be an integer, got 2.5"),
    ({"name": "a", "limit": "low"}, "field 'limit' must be a finite number or None, got 'low'"),
    ({"name": "a", "inner": 3}, "field 'inner' must be a mapping, got 3"),
    ({"name": "a", "extra": {1: 2}}, "field 'extra' must be a mapping whose keys are each a string, got {1: 2}"),
    ({}, "missing required field 'name'"),
    ([1, 2], "expected a mapping, got [1, 2]"),
])
def test_a_wrong_type_is_named_with_its_path_and_the_file(raw, expected):
    assert message(raw) == f"f.yml: {expected}"


def test_a_nested_dataclass_field_is_named_by_its_path():
    assert message({"name": "a", "inner": {"count": "two"}}) == "f.yml: field 'inner.count' must be an integer, got 'two'"
    assert message({"name": "a", "inners": [{}, {"rate": None}]}) == (
        "f.yml: field 'inners[1].rate' must be a finite number, got None")
    # a __post_init__ check's "field 'x'" gets the full path
    assert message({"name": "a", "inners": [{"rate": 11}]}) == "f.yml: field 'inners[0].rate' must be <= 10, got 11.0"


@pytest.mark.parametrize("hint_field, value", [("inner", {"count": True}), ("inner", {"rate": False}), ("flag", 1),
                                               ("pair", [True, 1.0])])
def test_bool_is_not_a_number_and_a_number_is_not_a_bool(hint_field, value):
    with pytest.raises(FieldError, match=re.escape(hint_field)):
        build(Outer, {"name": "a", hint_field: value})


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf"), 10 ** 400])
def test_a_non_finite_float_is_refused(value):
    assert message({"name": "a", "pair": [0.0, value]}).startswith("f.yml: field 'pair[1]' must be a finite number, got ")


def test_the_rules_bound_integers_and_lists_and_read_number_strings():
    strict = Rules(int_range=(0, 5), max_list=2, number_strings=True)
    assert "field 'inner.count' must be an integer in [0, 5], got 6" in message({"name": "a", "inner": {"count": 6}},
                                                                                   rules=strict)
    assert "field 'names' must be a list of at most 2 entries" in message({"name": "a", "names": ["x"] * 3}, rules=strict)
    assert build(Outer, {"name": "a", "limit": "3e-4"}, rules=strict).limit == 3e-4
    assert "field 'limit' must be a finite number or None, got 'nan'" in message({"name": "a", "limit": "nan"}, rules=strict)
    assert "field 'limit' must be a finite number or None, got '3e-4'" in message({"name": "a", "limit": "3e-4"})


def test_the_file_name_starts_the_message_and_a_long_key_is_cut():
    assert message({"name": 1}, where="study file /x/s.yml").startswith("study file /x/s.yml: field 'name'")
    assert message({"name": 1}, where="") == "field 'name' must be a string, got 1"
    msg = message({"name": "a", "k" * 5000: 1})
    assert len(msg) < 400 and "unknown field 'kkk" in msg


def test_convert_checks_and_normalises_the_fields_of_a_keyword_dataclass():
    @dataclass(frozen=True)
    class Keywords:
        n: int = 1
        x: float = 0.0
        on: bool = False
        groups: tuple[str, ...] = ()

        def __post_init__(self) -> None:
            convert(self)

    k = Keywords(n=np.int64(3), x=2, on=np.bool_(True), groups=["a"])
    assert (k.n, k.x, k.on, k.groups) == (3, 2.0, True, ("a",)) and type(k.n) is int and type(k.x) is float
    with pytest.raises(FieldError, match=r"^field 'groups\[0\]' must be a string, got 1$"):
        Keywords(groups=[1])


def test_is_number_and_label():
    assert fields.is_number(np.float32(1.5)) and fields.is_number(3) and not fields.is_number(True)
    assert not fields.is_number(10 ** 400) and not fields.is_number("1")
    assert fields.label("x" * 100) == "x" * 57 + "..." and fields.label(3) == "3"
