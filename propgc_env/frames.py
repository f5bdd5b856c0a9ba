"""Frame changes and loads shared by the compiled kernels (pure numpy; no MuJoCo).

Conventions: ``R`` (3, 3) is a body's orientation, world <- body (MuJoCo's ``xmat`` reshaped);
a vector in the body (base) frame is ``R^T`` times the world vector. ``gravity`` is the gravity
acceleration vector (m/s², ``[0, 0, -9.81]`` in the world) in whichever frame the force is.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy")
def to_base(R, v, out):  # pragma: no cover - compiled
    """``out = R^T v`` (3,): the world vector ``v`` in the frame of ``R``; returns ``out``."""
    for k in range(3):
        out[k] = R[0, k] * v[0] + R[1, k] * v[1] + R[2, k] * v[2]
    return out


@njit(cache=True, error_model="numpy")
def up_load(f, gravity):  # pragma: no cover - compiled
    """The load, N, a force ``f`` (3,) carries against ``gravity`` (3,, the same frame):
    ``-f . g / |g|``; NaN for zero gravity (the callers check gravity first)."""
    gn = math.sqrt(gravity[0] ** 2 + gravity[1] ** 2 + gravity[2] ** 2)
    return -(f[0] * gravity[0] + f[1] * gravity[1] + f[2] * gravity[2]) / gn
