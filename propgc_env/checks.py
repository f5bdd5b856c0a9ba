"""Checks of scalar parameters, shared by every module that takes them from users or YAML.

Each returns the value as a float (or a pair of floats) or raises ``ValueError`` whose message
starts with ``name``, so the caller says which argument or field is wrong.
"""

from __future__ import annotations

import math
from typing import Any


def finite(name: str, value: Any) -> float:
    """``value`` as a finite float."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


def non_negative(name: str, value: Any) -> float:
    """``value`` as a finite float >= 0."""
    value = float(value)
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be finite and >= 0, got {value}")
    return value


def positive(name: str, value: Any) -> float:
    """``value`` as a finite float > 0."""
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return value


def probability(name: str, value: Any) -> float:
    """``value`` as a float in [0, 1]."""
    value = float(value)
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{name} must be in [0, 1], got {value}")
    return value


def interval(name: str, value: Any, low: float = -math.inf) -> tuple[float, float]:
    """``value`` as a finite ``(lo, hi)`` with ``low <= lo <= hi``."""
    lo, hi = (float(v) for v in value)
    if not (math.isfinite(lo) and math.isfinite(hi) and low <= lo <= hi):
        raise ValueError(f"{name} must be a finite [lo, hi] with {low} <= lo <= hi, got {list(value)}")
    return lo, hi


def indices(name: str, values: Any, nonempty: bool = False) -> tuple[int, ...]:
    """``values`` as a tuple of distinct non-negative ints (at least one if ``nonempty``)."""
    ids = tuple(int(v) for v in values)
    if (nonempty and not ids) or any(i < 0 for i in ids) or len(set(ids)) != len(ids):
        raise ValueError(f"{name} must be {'a non-empty list of ' if nonempty else ''}distinct "
                         f"non-negative indices, got {values!r}")
    return ids
