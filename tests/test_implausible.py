"""Implausible readings (a dead, saturated or overloaded sensor) fall back to the model's split
for that limb instead of driving the estimate."""

import numpy as np
import pytest

from propgc_env import contacts
from propgc_env.envs.humanoid_balance import HumanoidBalanceEnv
from propgc_env.faults import Dropout, Saturation

W = 380.0


def test_implausible_flags_zero_saturated_and_overloaded_limbs_only():
    F = np.array([[1.0, 2.0, 190.0], [0.0, 0.0, 0.0], [0.0, 0.0, 100.0], [0.0, 0.0, 900.0]])
    T = np.array([[0.1, 0.2, 0.0], [0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    flags = contacts.implausible(F, T, W, force_limit=[1e3, 1e3, 100.0, 1e3])
    assert flags.tolist() == [False, True, True, True]
    lifted = np.array([[0.0, 0.0, -7.0], [0.0, 0.0, 380.0]])     # a lifted foot reads what hangs below
    assert not contacts.implausible(lifted, np.zeros((2, 3)), W).any()
    with pytest.raises(ValueError, match="weight"):
        contacts.implausible(F, T, 0.0)


@pytest.mark.parametrize("fault", [Dropout(probability=1.0, value="zero", sensors=(0,)),
                                   Saturation(force_limit=120.0, torque_limit=1e3, sensors=(1,))])
@pytest.mark.parametrize("backbone", ["proportional_blend", "proportional", "direct"])
def test_a_dead_or_saturated_sensor_no_longer_makes_the_zero_action_fall(fault, backbone):
    env = HumanoidBalanceEnv(backbone=backbone)
    env.reset(seed=0)
    env.backbone.faults = fault
    if isinstance(fault, Saturation):
        env.backbone.set_sensor_limits(np.inf, np.inf)
        env.backbone.set_sensor_limits([np.inf, 120.0], np.inf)      # what the env sets from the fault
    a = np.zeros(env.action_space.shape)
    for _ in range(150):
        _, _, term, _, info = env.step(a)
        assert not term
    assert info["implausible"].tolist() == ([True, False] if isinstance(fault, Dropout) else [False, True])


@pytest.mark.parametrize("value", ["abc", [1.0, 2.0, 3.0], float("nan"), -1.0, 0.0])
def test_sensor_ranges_are_checked_naming_the_argument(value):
    with pytest.raises(ValueError, match="force_limit must be > 0"):
        contacts.sensor_limits(value, 2, "force_limit")


@pytest.mark.parametrize("kwargs, name", [({"blend_weight": "x"}, "blend_weight"), ({"blend_weight": 1.5}, "blend_weight"),
                                          ({"overload": float("nan")}, "overload"),
                                          ({"force_limit": [1.0, 2.0, 3.0]}, "force_limit")])
def test_backbone_refuses_bad_plausibility_and_blend_settings(kwargs, name):
    from propgc_env import robots
    from propgc_env.controller import Backbone
    with pytest.raises(ValueError, match=name):
        Backbone(robots.load("hrp4_class"), **kwargs)
