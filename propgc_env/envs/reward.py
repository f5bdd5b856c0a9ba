"""The reward terms of ``HumanoidBalance`` (every version), in one compiled call per env step.

The formulas are the manual's Reward table (the class docstring of
:class:`~propgc_env.envs.humanoid_balance.HumanoidBalanceEnv`); ``tests/test_envs.py`` holds
them against a plain numpy restatement. The kernel also gives the true contact state and the
sole centres that the next step's slip term compares against.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..frames import to_base, up_load

SIGMA_POSTURE = 0.2     # rad, RMS set-point error of the action joints (the default of the env's posture_sigma)
SIGMA_TILT = 0.2        # rad, torso tilt from vertical
SIGMA_COM = 0.05        # m, horizontal COM distance from the support centre
SIGMA_FOOT_TILT = 0.1   # rad, sole tilt from the floor
SIGMA_SLIP = 0.05       # m/s, horizontal sole speed while in contact


class RewardTerm(NamedTuple):
    """One reward term: its ``name`` (``info["reward_terms"]``'s key; the env keyword
    ``<name>_weight``), its default ``weight`` and its ``formula`` for the manual (markdown; the
    widths written in from the ``SIGMA_*`` constants)."""

    name: str
    weight: float
    formula: str


REWARD_TABLE = (
    RewardTerm("posture", 0.5, r"$w \exp(-\overline{(q - q_{nom})^2}/\sigma_q^2)$ over the action joints, "
               rf"$\sigma_q$ = `posture_sigma` ({SIGMA_POSTURE:g} rad)"),
    RewardTerm("upright", 1.0, rf"$w \exp(-(\theta_{{torso}}/{SIGMA_TILT:g})^2)$, torso tilt from vertical (rad)"),
    RewardTerm("com", 1.0, rf"$w \exp(-(d/{SIGMA_COM:g})^2)$, $d$ = horizontal distance (m) of the COM from the "
               "support centre (mean of the in-contact soles)"),
    RewardTerm("feet", 0.5, r"$-w \cdot \frac1m \sum_j c_j (1 - \exp(-(\theta_j/"
               rf"{SIGMA_FOOT_TILT:g})^2 - (v_j/{SIGMA_SLIP:g})^2))$, sole tilt $\theta_j$ (rad) and horizontal "
               "speed $v_j$ (m/s) of the feet in contact ($c_j$)"),
    RewardTerm("torque", 0.1, r"$-w \cdot \overline{(\tau/\tau_{max})^2}$, motor torques at the end of the step"),
    RewardTerm("action_rate", 0.1, r"$-w \cdot \overline{((a_t - a_{t-1})/2)^2}$"),
)
"""The reward's terms, one definition: their order is the kernel's output's and
``info["reward_terms"]``'s; :data:`REWARD_TERMS`, :data:`REWARD_WEIGHTS`, the env keywords'
defaults and the manual's Rewards table (:func:`rewards_markdown`) are read off it."""

REWARD_TERMS = tuple(t.name for t in REWARD_TABLE)
"""The terms' names, in :data:`REWARD_TABLE`'s order."""

REWARD_WEIGHTS = {t.name: t.weight for t in REWARD_TABLE}
"""Term -> default weight (the env keyword ``<term>_weight``'s default)."""

POSTURE, UPRIGHT, COM, FEET, TORQUE, ACTION_RATE = (REWARD_TERMS.index(t) for t in (
    "posture", "upright", "com", "feet", "torque", "action_rate"))
"""Each term's index in :data:`REWARD_TERMS` (the kernel's ``weights`` and ``out``)."""


def rewards_markdown(table: tuple[RewardTerm, ...] = REWARD_TABLE) -> str:
    """The manual's Rewards table: one row per term of ``table``, its formula and its weight
    keyword with the default."""
    rows = ["| Term | Formula | Weight kwarg (default) |", "| --- | --- | --- |"]
    rows += [f"| `{t.name}` | {t.formula} | `{t.name}_weight` ({t.weight!r}) |" for t in table]
    return "\n".join(rows)


def weight_vector(weights: dict[str, float], table: tuple[RewardTerm, ...] = REWARD_TABLE) -> np.ndarray:
    """The kernel's ``weights`` (len(table),) in ``table``'s order from term -> weight;
    ``ValueError`` naming a term that has no weight."""
    missing = [t.name for t in table if t.name not in weights]
    if missing:
        raise ValueError(f"no weight for the reward term(s) {missing}")
    return np.array([float(weights[t.name]) for t in table])


CONTACT_FRACTION = 0.05
"""A foot is (truly) in contact when its sensor carries more than this fraction of the weight."""


@njit(cache=True, error_model="numpy", nogil=True)
def true_contact(F_s, xmat, base, gravity, weight, contact):  # pragma: no cover - compiled
    """(m,) bool into ``contact``: the load each (unfaulted) sensor force ``F_s`` (m, 3, base
    frame, N) carries against gravity exceeds ``CONTACT_FRACTION`` of ``weight`` (N)."""
    g_base = to_base(xmat[base].reshape(3, 3), gravity, np.empty(3))
    for j in range(F_s.shape[0]):
        contact[j] = up_load(F_s[j], g_base) > CONTACT_FRACTION * weight


@njit(cache=True, error_model="numpy", nogil=True)
def sole_centres(xpos, xmat, sole_body, sole_center, out):  # pragma: no cover - compiled
    """(m, 3) world sole centres into ``out``: ``x_b + R_b c`` of each sole body ``b``, m."""
    for j in range(sole_body.shape[0]):
        b = sole_body[j]
        R = xmat[b].reshape(3, 3)
        for k in range(3):
            out[j, k] = xpos[b, k] + R[k, 0] * sole_center[j, 0] + R[k, 1] * sole_center[j, 1] + R[k, 2] * sole_center[j, 2]


@njit(cache=True, error_model="numpy", nogil=True)
def reward_terms(qpos, qpos_act, q_nom_act, xmat, torso, com, sole, sole_body, contact, sole_prev,
                 contact_prev, dt, actuator_force, torque_scale, action, prev_action, weights,
                 posture_sigma, out):  # pragma: no cover - compiled
    """The six terms of :data:`REWARD_TERMS` into ``out`` (6,), from the state at the end of a step.

    Args:
        qpos: MuJoCo's ``qpos``; ``qpos_act`` (n_a,) the action joints' addresses and
            ``q_nom_act`` their nominal positions, rad.
        xmat: MuJoCo's ``xmat``; ``torso``: the torso body id (its tilt is ``acos R[2, 2]``).
        com: (2,) horizontal whole-body COM, world, m.
        sole: (m, 3) sole centres now, world, m; ``sole_body`` (m,) their bodies (tilt).
        contact: (m,) true contact now; ``sole_prev``, ``contact_prev``: the same at the end of
            the previous step (the slip term needs contact then and now).
        dt: env step, s.
        actuator_force, torque_scale: MuJoCo's ``actuator_force`` and gear / torque limit.
        action, prev_action: (n_a,) this step's and the previous step's actions.
        weights: (6,) the term weights, in :data:`REWARD_TERMS` order.
        posture_sigma: the posture term's width, rad (RMS error at which it is ``exp(-1)``).
    """
    na = qpos_act.shape[0]
    e2 = 0.0
    for i in range(na):
        e = qpos[qpos_act[i]] - q_nom_act[i]
        e2 += e * e
    out[POSTURE] = weights[POSTURE] * math.exp(-e2 / na / posture_sigma ** 2)
    tilt = math.acos(min(1.0, max(-1.0, xmat[torso, 8])))
    out[UPRIGHT] = weights[UPRIGHT] * math.exp(-(tilt / SIGMA_TILT) ** 2)
    m = sole.shape[0]
    cx = cy = ax = ay = bad = 0.0
    n_on = 0
    for j in range(m):
        ax += sole[j, 0]
        ay += sole[j, 1]
        if not contact[j]:
            continue
        n_on += 1
        cx += sole[j, 0]
        cy += sole[j, 1]
        foot_tilt = math.acos(min(1.0, max(-1.0, xmat[sole_body[j], 8])))
        slip = 0.0
        if contact_prev[j]:
            slip = math.hypot(sole[j, 0] - sole_prev[j, 0], sole[j, 1] - sole_prev[j, 1]) / dt
        bad += 1.0 - math.exp(-(foot_tilt / SIGMA_FOOT_TILT) ** 2 - (slip / SIGMA_SLIP) ** 2)
    if n_on:
        cx, cy = cx / n_on, cy / n_on
    else:                                         # airborne: the centre of all soles
        cx, cy = ax / m, ay / m
    out[COM] = weights[COM] * math.exp(-((com[0] - cx) ** 2 + (com[1] - cy) ** 2) / SIGMA_COM ** 2)
    out[FEET] = -weights[FEET] * bad / m
    t2 = 0.0
    for i in range(actuator_force.shape[0]):
        t = actuator_force[i] * torque_scale[i]
        t2 += t * t
    out[TORQUE] = -weights[TORQUE] * t2 / actuator_force.shape[0]
    a2 = 0.0
    for i in range(na):
        da = (action[i] - prev_action[i]) * 0.5
        a2 += da * da
    out[ACTION_RATE] = -weights[ACTION_RATE] * a2 / na
