"""The JSON files agents/ writes (``run.json``, ``eval*.json``): strict JSON, numpy values as plain Python.

``json.dumps`` would write NaN as the bare token ``NaN`` (not JSON: strict parsers reject the
file) and cannot encode numpy scalars or arrays; :func:`jsonable` fixes both, and an object it
does not know is a ``TypeError`` rather than a silently stringified value. Files are written
atomically (:mod:`propgc_env.atomic`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from propgc_env.atomic import write_text


def jsonable(obj: Any) -> Any:
    """``obj`` as plain JSON data: numpy scalars/arrays to Python numbers/lists, NaN and ±inf to
    ``None`` (JSON ``null``), tuples to lists; ``TypeError`` naming anything else that is not JSON."""
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}  # json.dumps itself rejects a non-scalar key
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    raise TypeError(f"cannot write {type(obj).__name__} {obj!r} to JSON")


def write_json(path: str | Path, data: Any) -> Path:
    """Write ``jsonable(data)`` to ``path`` atomically (indented, newline-terminated); returns the path."""
    return write_text(Path(path), json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n")
