"""The reward of Eq. 5-10 against worked numbers."""

import math

import pytest

from envs import DirtReward, DriveReward, make_reward
from envs.reward import drive_reward

R_FAST = 0.4 * 1.0 * 0.2 - 0.01  # v = 0.4, w = 0: 0.07, the paper's maximum
R_TURN = 0.2 * math.cos(math.pi / 6) * 0.2 - 0.01  # v = 0.2, w = pi/6: 0.024641...


def test_drive_reward_eq5():
    assert drive_reward(0.4, 0.0) == pytest.approx(0.07)
    assert drive_reward(0.2, math.pi / 6) == pytest.approx(0.0246410161)


def test_scenario_1_closer_multiplies_by_k_c():
    assert DirtReward()(0.4, 0.0, d_prev=2.0, d_now=1.92, visited=0, bumped=False) == pytest.approx(0.14)


def test_scenario_2_visit_adds_k_f():
    assert DirtReward()(0.4, 0.0, d_prev=0.55, d_now=3.0, visited=1, bumped=False) == pytest.approx(1.07)
    assert DirtReward(k_f=1.0)(0.4, 0.0, 0.55, 3.0, visited=2, bumped=False) == pytest.approx(2.07)


def test_scenario_3_away_multiplies_by_k_a():
    assert DirtReward()(0.4, 0.0, 1.0, 1.08, 0, False) == pytest.approx(-0.07)
    assert DirtReward(k_a=-2.0)(0.2, math.pi / 6, 1.0, 1.04, 0, False) == pytest.approx(-2 * R_TURN)
    assert DirtReward(k_a=0.5)(0.2, math.pi / 6, 1.0, 1.04, 0, False) == pytest.approx(0.0123205081)


def test_bump_is_minus_ten_eq6():
    assert DirtReward()(0.4, 0.0, 2.0, 1.9, 1, True) == -10.0


def test_open_cases_m_zero_and_no_dirt_left():
    assert DirtReward()(0.4, 0.0, 1.5, 1.5, 0, False) == pytest.approx(R_FAST)
    assert DirtReward()(0.4, 0.0, math.inf, math.inf, 0, False) == pytest.approx(R_FAST)


def test_drive_reward_ignores_dirt():
    assert DriveReward()(0.4, 0.0, 2.0, 1.9, 1, False) == pytest.approx(R_FAST)
    assert DriveReward()(0.4, 0.0, 2.0, 1.9, 0, True) == -10.0


def test_make_reward_by_name_and_errors():
    assert make_reward("paper", k_a=-2) == DirtReward(k_a=-2.0)
    with pytest.raises(ValueError, match="reward.name: unknown reward 'shaped'"):
        make_reward("shaped")
    with pytest.raises(ValueError, match="reward.k_x: not a parameter"):
        make_reward("paper", k_x=1)
