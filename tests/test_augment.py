"""Left-right mirroring of sampled transitions against hand-made ones and against the base's own motion rules."""

from __future__ import annotations

import torch
from tensordict import TensorDict

from cleannav.d3qn.augment import MIRRORED, mirror, mirror_half
from cleannav.perception import motion_flags
from envs.robot import ACTIONS, HALF_LEFT, HALF_RIGHT, LEFT, N_ACTIONS, RIGHT, STRAIGHT, apply_action


def sample(batch: int = 2) -> TensorDict:
    """Transitions with 4-frame 2 x 3 depth and dirt stacks, a 5-layer 2 x 3 map, motion flags and both actions."""
    views = {
        "depth_stack": torch.arange(batch * 24).reshape(batch, 4, 2, 3).to(torch.uint8),
        "dirt_stack": torch.arange(batch * 24).reshape(batch, 4, 2, 3).to(torch.uint8) + 100,
        "map_stack": torch.arange(batch * 30).reshape(batch, 5, 2, 3).to(torch.uint8),
        "motion_stack": torch.eye(N_ACTIONS, dtype=torch.uint8)[[LEFT, HALF_RIGHT]][:batch].reshape(batch, 1, 1, 7),
        "bumper_stack": torch.ones(batch, 4, 1, 1, dtype=torch.uint8),
    }
    return TensorDict(
        {
            **views,
            "action": torch.nn.functional.one_hot(torch.tensor([LEFT, STRAIGHT])[:batch], N_ACTIONS),
            "expert_action": torch.tensor([HALF_LEFT, RIGHT])[:batch],
            "next": {**{k: v + 1 for k, v in views.items()}, "reward": torch.ones(batch, 1)},
        },
        [batch],
    )


def test_mirroring_flips_the_pictures_columns_and_swaps_the_turns_of_the_marked_transitions_only():
    before = sample()
    out = mirror(before, torch.tensor([True, False]))
    for key in ("depth_stack", "dirt_stack", "map_stack", ("next", "depth_stack"), ("next", "map_stack")):
        assert out[key][0].tolist() == before[key][0].flip(-1).tolist()  # columns right to left
        assert out[key][1].tolist() == before[key][1].tolist()
    assert out["bumper_stack"].tolist() == before["bumper_stack"].tolist()
    assert out["action"].argmax(-1).tolist() == [RIGHT, STRAIGHT]
    assert out["expert_action"].tolist() == [HALF_RIGHT, RIGHT]
    assert out["motion_stack"].reshape(2, 7).argmax(-1).tolist() == [RIGHT, HALF_RIGHT]
    assert out["next", "reward"].tolist() == [[1.0], [1.0]]
    assert before["action"].argmax(-1).tolist() == [LEFT, STRAIGHT]  # the sample itself is left as it was


def test_a_mirrored_action_sets_the_mirrored_command_and_its_flags_are_the_mirrored_commands_flags():
    for v, w in ((0.4, 0.0), (0.2, ACTIONS[LEFT]), (0.4, ACTIONS[HALF_RIGHT])):
        for action in range(N_ACTIONS):
            v1, w1 = apply_action(action, v, w)
            assert apply_action(int(MIRRORED[action]), v, -w) == (v1, -w1 + 0.0)
        flags = motion_flags(torch.tensor([v, w]))
        assert motion_flags(torch.tensor([v, -w])).tolist() == flags[..., MIRRORED].tolist()


def test_mirroring_twice_gives_the_transition_back_and_half_of_a_batch_is_mirrored():
    before = sample()
    twice = mirror(mirror(before, torch.tensor([True, True])), torch.tensor([True, True]))
    assert (twice == before).all()
    big = sample(1).expand(4000).clone()
    mirrored = mirror_half(big, torch.Generator().manual_seed(0))
    share = float((mirrored["expert_action"] != big["expert_action"]).float().mean())
    assert 0.47 < share < 0.53
