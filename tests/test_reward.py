"""The reward of Eq. 5-10 against worked numbers, each reading one step record."""

import math

import numpy as np
import pytest

from envs import DirtReward, DriveReward, StepRecord, make_reward
from envs.reward import drive_reward

R_FAST = 0.4 * 1.0 * 0.2 - 0.01  # v = 0.4, w = 0: 0.07, the paper's maximum
R_TURN = 0.2 * math.cos(math.pi / 6) * 0.2 - 0.01  # v = 0.2, w = pi/6: 0.024641...


def step(v, w, d_prev, d_now, visited=0, bumped=False, stuck=False):
    """A step record with the poses left at the origin (the paper's rewards do not read them)."""
    return StepRecord(np.zeros(3), np.zeros(3), v, w, d_prev, d_now, visited, bumped, stuck)


def test_drive_reward_eq5():
    assert drive_reward(0.4, 0.0) == pytest.approx(0.07)
    assert drive_reward(0.2, math.pi / 6) == pytest.approx(0.0246410161)


def test_scenario_1_closer_multiplies_by_k_c():
    assert DirtReward()(step(0.4, 0.0, d_prev=2.0, d_now=1.92, visited=0, bumped=False)) == pytest.approx(0.14)


def test_scenario_2_visit_adds_k_f():
    assert DirtReward()(step(0.4, 0.0, d_prev=0.55, d_now=3.0, visited=1, bumped=False)) == pytest.approx(1.07)
    assert DirtReward(k_f=1.0)(step(0.4, 0.0, 0.55, 3.0, visited=2, bumped=False)) == pytest.approx(2.07)


def test_scenario_3_away_multiplies_by_k_a():
    assert DirtReward()(step(0.4, 0.0, 1.0, 1.08, 0, False)) == pytest.approx(-0.07)
    assert DirtReward(k_a=-2.0)(step(0.2, math.pi / 6, 1.0, 1.04, 0, False)) == pytest.approx(-2 * R_TURN)
    assert DirtReward(k_a=0.5)(step(0.2, math.pi / 6, 1.0, 1.04, 0, False)) == pytest.approx(0.0123205081)


def test_bump_is_minus_ten_eq6_and_so_is_a_step_the_stuck_rule_ends():
    assert DirtReward()(step(0.4, 0.0, 2.0, 1.9, 1, True)) == -10.0
    assert DirtReward()(step(0.4, 0.0, 2.0, 1.9, 0, stuck=True)) == -10.0
    assert DriveReward(collision=-5.0)(step(0.4, 0.0, 2.0, 1.9, stuck=True)) == -5.0


def test_a_new_reward_is_one_class_and_its_schema_comes_from_its_fields(monkeypatch):
    """A reward that pays each metre driven, with a range on its one parameter: registered, it builds by name, and
    the training recipe's schema for it is read off its dataclass (name, the parameter, its range)."""
    import dataclasses

    from cleannav.configs import Range
    from cleannav.d3qn.config import reward_schema
    from envs import reward

    @dataclasses.dataclass(frozen=True)
    class Distance:
        """Pays `per_metre` for every metre the robot's centre moved."""

        per_metre: float = dataclasses.field(default=1.0, metadata={"range": {"low": 0}})

        def __call__(self, s: StepRecord) -> float:
            return self.per_metre * float(np.hypot(*(s.pose[:2] - s.pose_before[:2])))

    monkeypatch.setitem(reward.REWARDS, "distance", Distance)
    moved = StepRecord(np.zeros(3), np.array([0.06, 0.08, 0.0]), 0.4, 0.0, 1.0, 1.0)
    assert make_reward("distance", per_metre=2)(moved) == pytest.approx(0.2)
    schema = reward_schema("distance", Distance)
    fields = {f.name: f for f in dataclasses.fields(schema)}
    assert list(fields) == ["name", "per_metre"] and fields["per_metre"].metadata["check"] == Range(0, None)
    assert schema.__doc__ == "`reward=distance`: Pays `per_metre` for every metre the robot's centre moved."


def test_open_cases_m_zero_and_no_dirt_left():
    assert DirtReward()(step(0.4, 0.0, 1.5, 1.5, 0, False)) == pytest.approx(R_FAST)
    assert DirtReward()(step(0.4, 0.0, math.inf, math.inf, 0, False)) == pytest.approx(R_FAST)


def test_drive_reward_ignores_dirt():
    assert DriveReward()(step(0.4, 0.0, 2.0, 1.9, 1, False)) == pytest.approx(R_FAST)
    assert DriveReward()(step(0.4, 0.0, 2.0, 1.9, 0, True)) == -10.0


def test_make_reward_by_name_and_errors():
    assert make_reward("paper", k_a=-2) == DirtReward(k_a=-2.0)
    with pytest.raises(ValueError, match="reward.name: unknown reward 'shaped'"):
        make_reward("shaped")
    with pytest.raises(ValueError, match="reward.k_x: not a parameter"):
        make_reward("paper", k_x=1)
