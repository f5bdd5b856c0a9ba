"""The direct band (issue 16): the filter, the backbone with it and its hold, HumanoidBalance-v3 and -v4.

The band's claims (``docs/reproduction.md`` §8): at DC the banded estimate is the estimator's
own (a held load stays felt; a common scale on both sensors still cancels), inside the band
it follows the readings as measured (direct compensation), and the compiled tick equals the
readable path; a sole tilted beyond the hold keeps the band from forgetting. v4 registers the
band with its hold as the default, v3 the band alone; v2 stays as it was.
"""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import propgc_env  # noqa: F401  (registers the env ids)
from propgc_env import robots, sim
from propgc_env.controller import Backbone
from propgc_env.standing import settle
from propgc_env.envs import HUMANOID_BALANCE_ID, HUMANOID_BALANCE_V2_ID, HUMANOID_BALANCE_V3_ID, make_version
from propgc_env.faults import Scale
from propgc_env.filters import band_pass, band_pass_coefficients
from propgc_env.robots.base import DEFAULT_DIRECT_BAND_HZ as DIRECT_BAND_HZ

pytestmark = pytest.mark.kernels      # also run under NUMBA_BOUNDSCHECK=1 (.ci/run)

RATE = 200.0


def _sine(f_hz: float, seconds: float = 20.0) -> np.ndarray:
    t = np.arange(int(seconds * RATE)) / RATE
    return np.sin(2 * math.pi * f_hz * t)


def test_the_band_pass_stops_dc_and_passes_the_band():
    lo, hi = DIRECT_BAND_HZ
    np.testing.assert_array_equal(band_pass(np.full((50, 3), 7.0), lo, hi, RATE), 0.0)   # primed: no start jump
    tail = slice(int(10 * RATE), None)                                                     # after the transient
    mid = band_pass(_sine(math.sqrt(lo * hi)), lo, hi, RATE)[tail]
    assert 0.9 < np.abs(mid).max() <= 1.0
    assert np.abs(band_pass(_sine(0.01, 200.0), lo, hi, RATE)[int(100 * RATE):]).max() < 0.05
    assert np.abs(band_pass(_sine(95.0), lo, hi, RATE)[tail]).max() < 0.5


@pytest.mark.parametrize("low, high, rate, match", [
    (0.0, 30.0, 200.0, "low_hz"), (30.0, 20.0, 200.0, "band"), (1.0, 100.0, 200.0, "band"),
    (float("nan"), 30.0, 200.0, "low_hz"), (1.0, 30.0, float("inf"), "rate_hz"), (1.0, 30.0, -1.0, "rate_hz")])
def test_bad_band_arguments_are_errors_naming_them(low, high, rate, match):
    with pytest.raises(ValueError, match=match):
        band_pass_coefficients(low, high, rate)


@pytest.fixture(scope="module")
def standing():
    robot = robots.load("hrp4_class")
    return robot, settle(robot, 1.0)


def test_backbone_band_arguments_are_checked(standing):
    robot, _ = standing
    with pytest.raises(ValueError, match="rate_hz"):
        Backbone(robot, "proportional_blend", direct_band_hz=(0.25, 30.0))
    with pytest.raises(ValueError, match="direct_band_hz"):
        Backbone(robot, "proportional_blend", direct_band_hz=0.25, rate_hz=RATE)
    with pytest.raises(ValueError, match="band"):
        Backbone(robot, "proportional_blend", direct_band_hz=(0.25, 150.0), rate_hz=RATE)
    for name in ("direct", "none"):                 # the identity / nothing to band: no band kept
        assert Backbone(robot, name, direct_band_hz=(0.25, 30.0), rate_hz=RATE).direct_band_hz is None


def _ticks(standing, band, readings, faults=None):
    """tau_gc of a backbone fed ``readings(k, F, T) -> (F, T)`` at a fixed, settled state."""
    robot, settled = standing
    bb = Backbone(robot, "proportional_blend", faults=faults, direct_band_hz=band, rate_hz=RATE)
    bb.reset(np.random.default_rng(0), settled)
    r = sim.read(robot.model, settled, bb.idx)
    out, direct = [], []
    for k in range(len(readings)):
        F, T = readings[k](r.F_s.copy(), r.T_s.copy())
        F, T = bb.faults.apply(F, T, bb._rng)
        est = bb.apply_direct_band(r, bb.estimate(r, F, T, in_contact=np.ones(2, bool)))
        out.append(est.tau_gc)
        direct.append(bb.estimate(r, F, T, estimator="direct", in_contact=np.ones(2, bool)).tau_gc)
    return np.array(out), np.array(direct), robot


def test_at_dc_the_banded_estimate_is_the_blends(standing):
    """A held reading: the band adds nothing once primed."""
    same = [lambda F, T: (F, T)] * 20
    banded, _, _ = _ticks(standing, DIRECT_BAND_HZ, same)
    plain, _, _ = _ticks(standing, None, same)
    np.testing.assert_allclose(banded, plain, rtol=0, atol=1e-9)


def test_a_common_scale_on_both_sensors_cancels_at_every_frequency(standing):
    """The paper's special property, for the banded estimate: x1.2 on both sensors leaves
    tau_gc unchanged sample by sample through a 3 Hz sway of the readings (the band's input
    has the readings' common scale removed), where direct's moves by 20 %."""
    def swing(k):
        return lambda F, T: (F * (1.0 + 0.05 * math.sin(k / 10.0)), T + np.array([0.0, 8.0, 0.0]) * math.sin(k / 10.0))

    feed = [swing(k) for k in range(200)]
    plain, direct, robot = _ticks(standing, DIRECT_BAND_HZ, feed)
    scaled, direct_scaled, _ = _ticks(standing, DIRECT_BAND_HZ, feed, faults=Scale(1.2))
    np.testing.assert_allclose(scaled, plain, rtol=1e-9, atol=1e-9)
    knee = robot.joints.index("R_KNEE_P")
    np.testing.assert_allclose(direct_scaled[:, knee], 1.2 * direct[:, knee], rtol=0.05)


def test_in_the_band_the_estimate_follows_the_readings_as_direct_does(standing):
    """A 3 Hz swing of the measured moment on both feet (a sway the model cannot see): the
    banded knee torque swings with direct's, to within 5 %; the blend's stays put."""
    f = 3.0

    def swing(k):
        return lambda F, T: (F, T + np.array([0.0, 8.0, 0.0]) * math.sin(2 * math.pi * f * k / RATE))

    feed = [swing(k) for k in range(int(6 * RATE))]
    banded, direct, robot = _ticks(standing, DIRECT_BAND_HZ, feed)
    plain, _, _ = _ticks(standing, None, feed)
    ankle = robot.joints.index("R_ANKLE_P")
    tail = slice(int(3 * RATE), None)
    amp = (lambda x: np.ptp(x[tail, ankle]))
    assert amp(direct) > 5.0
    assert abs(amp(banded) / amp(direct) - 1.0) < 0.05
    assert amp(plain) < 0.6 * amp(direct)


def test_a_nan_reading_holds_and_the_band_stays_finite(standing):
    robot, settled = standing
    data = mujoco.MjData(robot.model)
    mujoco.mj_copyData(data, robot.model, settled)
    bb = Backbone(robot, "proportional_blend", direct_band_hz=DIRECT_BAND_HZ, rate_hz=RATE)
    bb.reset(np.random.default_rng(0), data)
    bb.update(data)
    data.sensordata[:] = np.nan                   # every sensor lost: the last finite reading is held
    for _ in range(5):
        assert np.isfinite(bb.update(data)).all()
    assert np.isfinite(bb.band_state).all()
    bb.reset(np.random.default_rng(0), data)
    np.testing.assert_array_equal(bb.band_state, 0.0)


def test_v4_is_the_default_with_the_band_and_its_hold_and_v3_v2_are_unchanged():
    v4 = gym.make(HUMANOID_BALANCE_ID).unwrapped
    assert HUMANOID_BALANCE_ID.endswith("-v4")
    assert v4.config.direct_band_hz == "robot" and v4.backbone.direct_band_hz == DIRECT_BAND_HZ
    assert v4.backbone.band_hold_tilt == pytest.approx(math.radians(3.0))
    v3 = make_version(HUMANOID_BALANCE_V3_ID).unwrapped
    assert v3.backbone.direct_band_hz == DIRECT_BAND_HZ and v3.backbone.band_hold_tilt is None
    v2 = make_version(HUMANOID_BALANCE_V2_ID).unwrapped
    assert v2.config.direct_band_hz is None and v2.backbone.direct_band_hz is None
    direct = gym.make(HUMANOID_BALANCE_ID, backbone="direct").unwrapped   # the default band does not block it
    assert direct.backbone.direct_band_hz is None
    with pytest.raises(ValueError, match="direct_band_hz"):
        gym.make(HUMANOID_BALANCE_ID, direct_band_hz=(0.25, 150.0))


def test_v3_reset_is_deterministic_and_the_diagnostics_show_the_unbanded_blend():
    env = gym.make(HUMANOID_BALANCE_ID, diagnostics=True)
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=3)
        taus = [env.step(np.zeros(env.action_space.shape, np.float32))[4] for _ in range(20)]
        runs.append(np.array([i["tau_gc"] for i in taus]))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert "proportional_blend" in taus[-1]["diagnostics"]


def _tilted(r, deg: float):
    """``r`` with both soles pitched by ``deg`` about their y axis (heels up)."""
    import dataclasses
    a = math.radians(deg)
    Ry = np.array([[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]])
    return dataclasses.replace(r, sole_rotation=r.sole_rotation @ Ry)


@pytest.mark.parametrize("hold", [None, math.radians(3.0)])
def test_a_tilted_sole_holds_the_band_until_it_is_flat_again(standing, hold):
    """Issue 16's heel-off stance: a shift of the readings' split that starts as the soles tilt
    (5°) is passed whole for as long as they stay tilted (2 s, three of the band's 0.64 s time
    constants) when the hold is on, forgotten without it; flat again, it decays as before."""
    robot, settled = standing
    bb = Backbone(robot, "proportional_blend", direct_band_hz=DIRECT_BAND_HZ, rate_hz=RATE, band_hold_tilt=hold)
    bb.reset(np.random.default_rng(0), settled)
    flat = sim.read(robot.model, settled, bb.idx)
    tilted = _tilted(flat, 5.0)
    contact = np.ones(2, bool)
    shift = np.array([0.0, 0.0, 30.0])                # N moved from sensor 1 to sensor 0 (base frame)

    def added(k: int, r) -> float:
        F, T = flat.F_s.copy(), flat.T_s.copy()
        if k >= 10:
            F[0] += shift
            F[1] -= shift
        est = bb.estimate(r, F, T, in_contact=contact)
        return float(np.linalg.norm(bb.apply_direct_band(r, est).F[0] - est.F[0]))

    out = [added(k, flat if k < 10 else tilted) for k in range(10 + int(2 * RATE))]
    assert bb.band_hold.all() == (hold is not None)
    first, last = max(out[10:20]), out[-1]
    if hold is None:
        assert last < 0.1 * first                     # exp(-2 / 0.64) = 0.04: forgotten
    else:
        assert last == pytest.approx(first, rel=0.02)  # held: still the whole shift
        flat_again = [added(10 + int(2 * RATE) + k, flat) for k in range(int(2 * RATE))]
        assert not bb.band_hold.any() and flat_again[-1] < 0.1 * first


def test_band_hold_arguments_are_checked(standing):
    robot, _ = standing
    for bad in (0.0, -0.1, math.pi / 2, float("nan")):
        with pytest.raises(ValueError, match="band_hold_tilt"):
            Backbone(robot, "proportional_blend", direct_band_hz=DIRECT_BAND_HZ, rate_hz=RATE, band_hold_tilt=bad)
    for bad in (0.0, 90.0, float("inf"), "3"):
        with pytest.raises(ValueError, match="direct_band_hold_deg"):
            gym.make(HUMANOID_BALANCE_ID, direct_band_hold_deg=bad)
    bb = Backbone(robot, "proportional_blend", direct_band_hz=DIRECT_BAND_HZ, rate_hz=RATE, band_hold_tilt=0.05)
    r = sim.read(robot.model, standing[1], bb.idx, soles=False)
    with pytest.raises(ValueError, match="sole frames"):
        bb.apply_direct_band(r, bb.estimate(r, r.F_s, r.T_s))
