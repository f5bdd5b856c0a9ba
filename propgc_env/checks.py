"""Checks of parameters, shared by every module that takes them from users or YAML.

Each returns the value as a float (or a pair of floats, or the array it checked) or raises
``ValueError`` whose message starts with ``name``, so the caller says which argument or field
is wrong. The array checks (:func:`as_float`, :func:`array`, :func:`vector`, :func:`mask`, and
the compiled :func:`within` that the kernels' own input checks call) are the one home of input
validation for the estimators, the compensation, the impedance, the optimisation baseline, the
MuJoCo reader and the backbone.

The physical bounds below keep every product the method forms finite (the largest,
``LENGTH * FORCE``, is 1e12): inputs beyond them are refused with the bound in the message
instead of overflowing to inf or NaN inside a compiled kernel.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit


class Bound(NamedTuple):
    """A physical bound on magnitudes: ``|x| <= limit``, in ``unit``."""

    limit: float
    unit: str

    def __str__(self) -> str:
        return f"{self.limit:g} {self.unit}".rstrip()


MASS = Bound(1e6, "kg")
"""Any mass, supported or per body (a humanoid: about 1e2 kg)."""
GRAVITY = Bound(1e3, "m/s²")
"""Any entry of a gravity vector (Earth: 9.81 m/s²)."""
LENGTH = Bound(1e3, "m")
"""Any position entry (world or base frame) or lever arm."""
FORCE = Bound(MASS.limit * GRAVITY.limit, "N")
"""Any force entry, read or estimated: the weight of the largest mass in the strongest gravity."""
TORQUE = Bound(LENGTH.limit * FORCE.limit, "N·m")
"""Any torque entry, read or estimated: the largest force on the longest lever arm."""
UNIT = Bound(1.0 + 1e-6, "")
"""Entries of unit vectors and rotation matrices (with room for rounding)."""


def _number(name: str, value: Any) -> float:
    """``value`` as a float; ValueError naming ``name`` when it is not a number."""
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r:.80}") from None


def finite(name: str, value: Any) -> float:
    """``value`` as a finite float."""
    value = _number(name, value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


def integer(name: str, value: Any, minimum: int | None = None) -> int:
    """``value`` as an int (a Python or numpy integer, not a bool), at least ``minimum`` if given."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or (minimum is not None and value < minimum):
        bound = "" if minimum is None else f" >= {minimum}"
        raise ValueError(f"{name} must be an integer{bound}, got {value!r}")
    return int(value)


def non_negative(name: str, value: Any) -> float:
    """``value`` as a finite float >= 0."""
    value = _number(name, value)
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(f"{name} must be finite and >= 0, got {value}")
    return value


def positive(name: str, value: Any) -> float:
    """``value`` as a finite float > 0."""
    value = _number(name, value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value}")
    return value


def probability(name: str, value: Any) -> float:
    """``value`` as a float in [0, 1]."""
    value = _number(name, value)
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{name} must be in [0, 1], got {value}")
    return value


def interval(name: str, value: Any, low: float = -math.inf, bound: Bound | None = None) -> tuple[float, float]:
    """``value`` as a finite ``(lo, hi)`` with ``low <= lo <= hi`` (and ``hi <= bound.limit``
    with a physical ``bound``)."""
    lo, hi = (float(v) for v in value)
    if not (math.isfinite(lo) and math.isfinite(hi) and low <= lo <= hi):
        raise ValueError(f"{name} must be a finite [lo, hi] with {low} <= lo <= hi, got {list(value)}")
    if bound is not None and hi > bound.limit:
        raise ValueError(f"{name} must stay within {bound}, got {list(value)}")
    return lo, hi


def indices(name: str, values: Any, nonempty: bool = False) -> tuple[int, ...]:
    """``values`` as a tuple of distinct non-negative ints (at least one if ``nonempty``)."""
    ids = tuple(int(v) for v in values)
    if (nonempty and not ids) or any(i < 0 for i in ids) or len(set(ids)) != len(ids):
        raise ValueError(f"{name} must be {'a non-empty list of ' if nonempty else ''}distinct "
                         f"non-negative indices, got {values!r}")
    return ids


def at_least(name: str, value: Any, low: float) -> float:
    """``value`` as a finite float ``>= low``; else ``ValueError`` naming ``name``."""
    v = finite(name, value)
    if not v >= low:
        raise ValueError(f"{name} must be >= {low:g}, got {v}")
    return v


def at_most(name: str, value: Any, bound: Bound, low: float = 0.0) -> float:
    """``value`` as a finite float in ``[low, bound.limit]``."""
    value = _number(name, value)
    if not (math.isfinite(value) and low <= value <= bound.limit):
        raise ValueError(f"{name} must be finite and in [{low:g}, {bound}], got {value}")
    return value


def out_buffer(name: str, out: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``out`` if it is a writeable, C-contiguous float64 array of ``shape`` (a compiled kernel
    or a ufunc writes into it: another dtype would truncate, another shape overrun)."""
    if not (isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == shape
            and out.flags.c_contiguous and out.flags.writeable):
        got = (f"{out.dtype} array of shape {out.shape}" + ("" if out.flags.c_contiguous else ", not contiguous")
               + ("" if out.flags.writeable else ", read-only")) if isinstance(out, np.ndarray) else type(out).__name__
        raise ValueError(f"{name} must be a writeable, C-contiguous float64 array of shape {shape}, got {got}")
    return out

FLOAT_MAX = float(np.finfo(np.float64).max)
"""The largest float64: the bound of an array check without a physical bound."""


def as_float(x, name: str) -> np.ndarray:
    """``x`` as a float64 array (no copy when it is one), else ValueError naming it."""
    try:
        return np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {type(x).__name__}") from None


def array(x: np.ndarray, shape: tuple[int, ...], name: str, bound: Bound | None = None) -> np.ndarray:
    """``x`` as a float64 array of ``shape``, finite (and at most ``bound`` in magnitude)."""
    x = as_float(x, name)
    if x.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {x.shape}")
    limit = FLOAT_MAX if bound is None else bound.limit
    if not within(x, -limit, limit):
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise ValueError(f"{name} has non-finite entries (NaN or inf): {x.flat[bad[0]]} at flat index "
                             f"{bad[0]} ({bad.size} of {x.size})")
        raise ValueError(f"{name} must have entries of magnitude <= {bound}, got {np.abs(x).max():g}")
    return x


@njit(cache=True)
def within(x, low, high):  # pragma: no cover - compiled
    """Every entry of ``x`` in ``[low, high]`` (NaN fails the comparison)."""
    for v in x.flat:
        if not low <= v <= high:
            return False
    return True


def vector(v: np.ndarray, name: str, bound: Bound | None = None) -> np.ndarray:
    v = array(v, (3,), name, bound)
    if not np.linalg.norm(v) > 0.0:
        raise ValueError(f"{name} must be a non-zero vector")
    return v


def mask(in_contact: np.ndarray | None, m: int, optional: bool = True) -> np.ndarray:
    """(m,) bool mask; None means every limb when ``optional``, else it is an error."""
    if in_contact is None:
        if not optional:
            raise ValueError(f"in_contact must be given, a ({m},) bool array")
        return np.ones(m, dtype=bool)
    try:
        mask = np.asarray(in_contact, dtype=bool)
    except (TypeError, ValueError):
        raise ValueError(f"in_contact must be a ({m},) bool array, got {type(in_contact).__name__}") from None
    if mask.shape != (m,):
        raise ValueError(f"in_contact must have shape ({m},), got {mask.shape}")
    return mask


def gravity(gravity: np.ndarray) -> np.ndarray:
    """(3,) gravity, m/s², finite, non-zero, entries at most :data:`GRAVITY`."""
    return vector(gravity, "gravity", GRAVITY)


def wrenches(F_s, T_s, in_contact) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(m, 3) readings within :data:`FORCE` / :data:`TORQUE`, and the (m,) mask."""
    F_s = as_float(F_s, "F_s")
    if F_s.ndim != 2 or F_s.shape[1] != 3 or F_s.shape[0] == 0:
        raise ValueError(f"F_s must have shape (m, 3) with m >= 1, got {F_s.shape}")
    F_s = array(F_s, F_s.shape, "F_s", FORCE)
    T_s = array(T_s, F_s.shape, "T_s", TORQUE)
    return F_s, T_s, mask(in_contact, len(F_s))
