"""The capture-point bound of a push on a standing robot: how close a push comes to what no
ankle strategy can stop without a step.

The linear inverted pendulum (a point mass ``M`` at a constant height ``z`` over a flat floor,
natural frequency ``omega = sqrt(g / z)``) comes to rest over its support only if its
instantaneous capture point ``x + v / omega`` (Pratt et al., "Capture Point: A Step toward
Humanoid Push Recovery", Humanoids 2006) lies inside the support polygon, with the centre of
pressure placed at the polygon's edge at once. A short horizontal push of impulse ``J`` (N·s) on
a robot at rest gives ``v = J / M``, so the push is beyond that bound when ``|v| / omega`` exceeds
the distance ``d`` from the COM's ground projection to the polygon's edge, along ``v``.

:func:`capture_ratio` is ``(|v| / omega) / d``: 0 for no push, 1 at the bound. It is an
optimistic bound for a standing robot: it treats the push as instantaneous, ignores the
rotation a push above the COM adds and the time the centre of pressure takes to reach the
edge, and credits nothing to a hip strategy (which can add a little). Pure numpy, no MuJoCo;
the support polygon's points come from :func:`propgc_env.sim.floor_contact_points`.

:func:`load_shift_ratio` is the same kind of figure for a load hung on the robot: how far the
load moves the combined COM's ground projection, over the distance to the polygon's edge along
that shift. It is static and rigid (the robot as reset, the load at rest): it leaves out the
joints' yield under the new weight, which on a compliant robot carries the COM further the same
way, and the transient of a load hung at once.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from . import checks


def support_polygon(points: np.ndarray) -> np.ndarray:
    """Half-planes of the convex hull of ground contact points.

    Args:
        points: (k, 2) horizontal contact positions, world, m (k >= 3, not all on one line).

    Returns:
        (h, 3) rows ``[n_x, n_y, c]`` with unit outward normals ``n``: a point ``p`` is inside
        when ``n . p + c <= 0`` for every row (scipy's ``ConvexHull.equations``).

    Raises:
        ValueError: fewer than 3 finite points, or all on one line (no area: lost contact).
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or not np.isfinite(p).all():
        raise ValueError(f"points must be a finite (k, 2) array, got shape {p.shape}")
    if len(p) < 3:
        raise ValueError(f"points: a support polygon needs >= 3 contact points, got {len(p)} (lost contact?)")
    try:
        return ConvexHull(p).equations
    except QhullError:
        raise ValueError("points: the contact points enclose no area (all on one line)") from None


def edge_distance(polygon: np.ndarray, point: np.ndarray, direction: np.ndarray) -> float:
    """Distance (m) from ``point`` (2,) along ``direction`` (2,, any length > 0) to the edge of
    ``polygon`` (:func:`support_polygon`'s half-planes); 0 when ``point`` is outside it."""
    H = np.asarray(polygon, dtype=float)
    if H.ndim != 2 or H.shape[1] != 3 or len(H) < 3 or not np.isfinite(H).all():
        raise ValueError(f"polygon must be support_polygon's finite (h >= 3, 3) half-planes, got shape {H.shape}")
    p = np.asarray(point, dtype=float)
    if p.shape != (2,) or not np.isfinite(p).all():
        raise ValueError(f"point must be a finite (2,) array, got {point!r}")
    u = np.asarray(direction, dtype=float)
    n = float(np.hypot(*u))
    if not n > 0 or not np.isfinite(n):
        raise ValueError(f"direction must be finite and non-zero, got {direction!r}")
    u = u / n
    slack = -(H[:, :2] @ p + H[:, 2])                       # >= 0 inside, per half-plane
    if (slack < 0).any():
        return 0.0
    rate = H[:, :2] @ u                               # approach speed to each edge line
    ahead = rate > 0
    return float(np.min(slack[ahead] / rate[ahead]))       # a bounded polygon has an edge ahead


def capture_ratio(impulse: np.ndarray, mass: float, com: np.ndarray, polygon: np.ndarray,
                  gravity: float = 9.81) -> float:
    """The push's capture-point offset over the distance to the support edge (see the module).

    Args:
        impulse: (2,) horizontal push impulse, world, N·s (force x duration).
        mass: total mass moved, kg (the robot and what it carries).
        com: (3,) COM, world, m; its height above the floor (z = 0) is the pendulum's length.
        polygon: the support polygon (:func:`support_polygon`).
        gravity: |g|, m/s^2.

    Returns:
        0 for a zero impulse; ``inf`` when the COM is already outside the polygon.
    """
    J = np.asarray(impulse, dtype=float)
    c = np.asarray(com, dtype=float)
    if J.shape != (2,) or not np.isfinite(J).all():
        raise ValueError(f"impulse must be a finite (2,) array, got {impulse!r}")
    if c.shape != (3,) or not np.isfinite(c).all() or not c[2] > 0:
        raise ValueError(f"com must be a finite (3,) array above the floor (z > 0), got {com!r}")
    checks.positive("mass", mass)
    checks.positive("gravity", gravity)
    speed = float(np.hypot(*J)) / mass
    if speed == 0.0:
        return 0.0
    d = edge_distance(polygon, c[:2], J)
    offset = speed / np.sqrt(gravity / c[2])
    return float("inf") if d == 0.0 else offset / d


def loaded_com(mass: float, com: np.ndarray, load_mass: float, load_at: np.ndarray) -> np.ndarray:
    """(3,) the COM of a robot of ``mass`` (kg) with COM ``com`` (3,) carrying ``load_mass`` (kg)
    whose weight acts at ``load_at`` (3,), world, m: the lever rule; ``com`` itself for no load.
    Arrays as given (the callers check them)."""
    return com if load_mass == 0.0 else (mass * com + load_mass * load_at) / (mass + load_mass)


def load_shift_ratio(load_mass: float, load_at: np.ndarray, mass: float, com: np.ndarray,
                     polygon: np.ndarray) -> float:
    """The static COM shift of a hung load over the distance to the support edge (see the module).

    Args:
        load_mass: the hung mass, kg (>= 0).
        load_at: (3,) where its weight acts, world, m (the mean of its bodies' COMs for a load
            split equally over several bodies).
        mass: the robot's mass without the load, kg.
        com: (3,) the robot's COM without the load, world, m.
        polygon: the support polygon (:func:`support_polygon`).

    Returns:
        ``|c' - c| / d``: ``c'`` the combined COM's ground projection, ``c`` the robot's, ``d`` the
        distance from ``c`` to the polygon's edge along ``c' - c``; 0 for no load or a load
        straight above or below the COM; ``inf`` when ``c`` is already outside the polygon.
    """
    a = np.asarray(load_at, dtype=float)
    c = np.asarray(com, dtype=float)
    if a.shape != (3,) or not np.isfinite(a).all():
        raise ValueError(f"load_at must be a finite (3,) array, got {load_at!r}")
    if c.shape != (3,) or not np.isfinite(c).all():
        raise ValueError(f"com must be a finite (3,) array, got {com!r}")
    checks.non_negative("load_mass", load_mass)
    checks.positive("mass", mass)
    shift = loaded_com(mass, c, load_mass, a)[:2] - c[:2]
    size = float(np.hypot(*shift))
    if size == 0.0:
        return 0.0
    d = edge_distance(polygon, c[:2], shift)
    return float("inf") if d == 0.0 else size / d
