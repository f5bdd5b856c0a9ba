"""What the env's rendered frames draw on top of the robot (numpy; MuJoCo for its geom types and
its rotation helpers; no model or data).

Each function returns marker dicts for ``gymnasium``'s MuJoCo viewers (``viewer.add_marker``:
``type``, ``pos``, ``mat``, ``size``, ``rgba``), all in the world frame:

* a push as a red arrow pointing along the force into the pushed body (its tip
  :data:`PUSH_GAP` short of the body's centre of mass), while it acts;
* each hung load as a grey sphere at its body, whose volume grows with the mass;
* each foot's contact force as two arrows beside its F/T sensor (moved :data:`FOOT_OFFSET`
  outwards, away from the feet's midpoint, so that the leg does not hide them): the reading as
  the backbone received it (faulted, held; blue) and the backbone's estimate (green, a further
  :data:`PAIR_GAP` out), both the force the supported part receives (pointing up for a foot
  standing on the floor).

Scales (:data:`FORCE_SCALE`, :data:`PUSH_SCALE`, :data:`LOAD_RADIUS`) are per newton and per
kilogram; an arrow shorter than :data:`MIN_LENGTH` is left out.
"""

from __future__ import annotations

import mujoco
import numpy as np

ARROW = int(mujoco.mjtGeom.mjGEOM_ARROW)
SPHERE = int(mujoco.mjtGeom.mjGEOM_SPHERE)

FORCE_SCALE = 2.0e-3
"""Foot-force arrow length, m per N (half of hrp4_class's weight on a foot: about 0.4 m)."""
PUSH_SCALE = 4.0e-3
"""Push arrow length, m per N (100 N: 0.4 m)."""
LOAD_RADIUS = 0.03
"""Radius of a 1 kg load's sphere, m (the radius grows with the cube root of the mass)."""
MIN_LENGTH = 1.0e-3
"""Arrows shorter than this, m, are not drawn."""
WIDTH = 0.015
"""Arrow shaft width, m."""
PUSH_GAP = 0.15
"""Distance from the push arrow's tip to the pushed body's centre of mass, m (outside the torso)."""
FOOT_OFFSET = 0.12
"""Sideways distance of a foot's reading arrow from its sensor, m."""
PAIR_GAP = 0.04
"""Distance between a foot's reading and estimate arrows, m."""

PUSH_RGBA = np.array([0.9, 0.1, 0.1, 0.9])
LOAD_RGBA = np.array([0.35, 0.35, 0.35, 0.9])
READING_RGBA = np.array([0.1, 0.35, 0.95, 0.8])
ESTIMATE_RGBA = np.array([0.1, 0.8, 0.2, 0.8])


def arrow_frame(v: np.ndarray) -> np.ndarray:
    """(9,) row-major rotation whose z axis is along ``v`` (3,, non-zero): MuJoCo's arrows point
    along their frame's z axis (``mju_quatZ2Vec``, then ``mju_quat2Mat``)."""
    quat, mat = np.zeros(4), np.zeros(9)
    mujoco.mju_quatZ2Vec(quat, np.asarray(v, dtype=float))
    mujoco.mju_quat2Mat(mat, quat)
    return mat


def arrow(origin: np.ndarray, vector: np.ndarray, scale: float, rgba: np.ndarray) -> dict | None:
    """An arrow marker from ``origin`` (3,, m) along ``vector`` (3,) times ``scale`` (m per unit);
    None when it would be shorter than :data:`MIN_LENGTH` or is not finite."""
    length = float(np.linalg.norm(vector)) * scale
    if not (np.isfinite(length) and np.isfinite(origin).all()) or length < MIN_LENGTH:
        return None
    return {"type": ARROW, "pos": np.asarray(origin, dtype=float), "mat": arrow_frame(vector),
            "size": np.array([WIDTH, WIDTH, length]), "rgba": rgba}


def push_markers(body_pos: np.ndarray, force: np.ndarray) -> list[dict]:
    """The push (``force``, (3,), N, world) on the body whose centre of mass is at ``body_pos``
    (3,, m): an arrow along the force whose tip stops :data:`PUSH_GAP` short of it."""
    n = float(np.linalg.norm(force))
    if not n > 0:
        return []
    u = np.asarray(force, dtype=float) / n
    m = arrow(np.asarray(body_pos, dtype=float) - u * (n * PUSH_SCALE + PUSH_GAP), force, PUSH_SCALE, PUSH_RGBA)
    return [] if m is None else [m]


def load_markers(body_pos: np.ndarray, masses: np.ndarray) -> list[dict]:
    """A sphere per hung load: ``masses`` (k,), kg, at ``body_pos`` (k, 3), m; none for 0 kg."""
    out = []
    for p, kg in zip(np.asarray(body_pos, dtype=float), np.asarray(masses, dtype=float)):
        if kg > 0 and np.isfinite(kg):
            r = LOAD_RADIUS * kg ** (1.0 / 3.0)
            out.append({"type": SPHERE, "pos": p, "mat": np.eye(3).ravel(), "size": np.array([r, r, r]),
                        "rgba": LOAD_RGBA})
    return out


def foot_markers(sensor_pos: np.ndarray, reading: np.ndarray, estimate: np.ndarray) -> list[dict]:
    """Per foot, beside its sensor (rows of ``sensor_pos``, (m, 3), m; moved outwards, away from
    the sensors' mean, horizontally): the force the backbone read (``reading``, (m, 3), N, world)
    and the one it estimated (``estimate``, (m, 3), N, world)."""
    sensor_pos = np.asarray(sensor_pos, dtype=float)
    out = []
    for p, f_read, f_est in zip(sensor_pos, reading, estimate):
        side = p - sensor_pos.mean(axis=0)
        side[2] = 0.0
        norm = float(np.linalg.norm(side))
        side = side / norm if norm > 1e-9 else np.zeros(3)
        for m in (arrow(p + FOOT_OFFSET * side, f_read, FORCE_SCALE, READING_RGBA),
                  arrow(p + (FOOT_OFFSET + PAIR_GAP) * side, f_est, FORCE_SCALE, ESTIMATE_RGBA)):
            if m is not None:
                out.append(m)
    return out
