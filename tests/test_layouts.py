"""The layouts with one definition each (issue 17): the reward's terms (``reward.REWARD_TABLE``)
and the faults' privileged columns (``faults.FAULT_ENCODING``). A test-only table with one more
reward term and one more fault kind is followed by everything read off the table: the weight
vector, the manual's tables, the fault columns and their values."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from propgc_env.envs import reward
from propgc_env.envs.humanoid_balance import HumanoidBalanceEnv, manual_tables
from propgc_env.faults import FAULT_ENCODING, FAULT_PARAMS, MULTIPLIED, Scale, SensorFault, encode_faults


def test_the_reward_names_weights_and_manual_are_read_off_the_table():
    assert reward.REWARD_TERMS == tuple(t.name for t in reward.REWARD_TABLE)
    assert reward.REWARD_WEIGHTS == {t.name: t.weight for t in reward.REWARD_TABLE}
    env = HumanoidBalanceEnv()
    assert env.config.weights == reward.REWARD_WEIGHTS                      # the keywords' defaults
    np.testing.assert_array_equal(env._const.weight_vec, [t.weight for t in reward.REWARD_TABLE])
    assert reward.rewards_markdown() in "\n".join(line.strip() for line in HumanoidBalanceEnv.__doc__.splitlines())
    table = reward.rewards_markdown()                                         # the widths are the constants'
    assert f"(d/{reward.SIGMA_COM:g})^2" in table and f"(v_j/{reward.SIGMA_SLIP:g})^2" in table


def test_a_reward_term_added_to_a_table_reaches_the_weights_and_the_manual():
    extra = reward.REWARD_TABLE + (reward.RewardTerm("stillness", 0.2, r"$-w \overline{\dot q^2}$"),)
    weights = {**reward.REWARD_WEIGHTS, "stillness": 0.3}
    vec = reward.weight_vector(weights, extra)
    assert vec.shape == (len(reward.REWARD_TABLE) + 1,) and vec[-1] == 0.3
    np.testing.assert_array_equal(vec[:-1], reward.weight_vector(reward.REWARD_WEIGHTS))
    with pytest.raises(ValueError, match="stillness"):
        reward.weight_vector(reward.REWARD_WEIGHTS, extra)
    doc = "Rewards:\n\n    <REWARDS_TABLE>\n\nEnd.\n"
    manual = manual_tables(doc, reward.rewards_markdown(extra))
    rows = [line for line in manual.splitlines() if line.startswith("    | `")]
    assert len(rows) == len(extra) and rows[-1].startswith("    | `stillness` |") and "`stillness_weight` (0.2)" in rows[-1]
    assert manual_tables("no markers\n") == "no markers\n"                     # a doc without them is left as it is


@dataclass(frozen=True, eq=False)
class _Creep(SensorFault):
    """A test-only fault kind: a force offset growing at ``rate`` N/s (only its encoding is used)."""

    rate: float = 0.0


def test_a_fault_kind_added_to_a_table_gets_its_columns_and_values():
    extra = FAULT_ENCODING + ((_Creep, (("creep_rate", lambda f, W, WL: f.rate / W),)),)
    W, WL, m = 400.0, 40.0, 2
    plain = encode_faults([Scale(1.25, sensors=(0,))], m, W, WL)
    v = encode_faults([Scale(1.25, sensors=(0,)), _Creep(rate=8.0, sensors=(1,))], m, W, WL, extra)
    assert plain.shape == (m, len(FAULT_PARAMS)) and v.shape == (m, len(FAULT_PARAMS) + 1)
    np.testing.assert_array_equal(v[:, :-1], plain)                          # the old columns as they were
    np.testing.assert_array_equal(v[:, -1], [0.0, 8.0 / W])
    v2 = encode_faults([_Creep(rate=8.0), _Creep(rate=8.0)], m, W, WL, extra, MULTIPLIED + ("creep_rate",))
    np.testing.assert_allclose(v2[:, -1], (8.0 / W) ** 2 - 1.0)             # a multiplied column composes by product
    doc = "| `faults` | <FAULT_COUNT> m | per sensor: `FAULT_PARAMS` (<FAULT_PARAMS>) |\n    <REWARDS_TABLE>\n"
    params = tuple(name for _, cols in extra for name, _ in cols)
    row = manual_tables(doc, fault_params=params).splitlines()[0]
    assert row.startswith(f"| `faults` | {len(FAULT_PARAMS) + 1} m |") and row.endswith("`creep_rate`) |")
