"""n-step returns: the frame-store replay's n-step transitions and TorchRL's DQN target over them, by hand."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, RandomSampler, TensorDictReplayBuffer

from cleannav.d3qn.factories import make_loss
from cleannav.d3qn.replay import FrameStackReplay
from tests.conftest import model_of
from tests.test_d3qn import config, double_dqn_by_hand, gt_env, tiny_batch

TERMINAL = 100
"""The value of the frame after a terminated step (an observation no later step starts from)."""


def episodes_batch(starts: list[int], steps: int, terminated: set[int]) -> TensorDict:
    """One worker's `steps` steps as a collector hands them: episodes starting at `starts`, frame t filled with t,
    step t's reward t + 1, each step in `terminated` ending its episode (its next frame `TERMINAL` + t)."""
    frames = []
    for t in range(steps):
        start = max(s for s in starts if s <= t)
        frames.append([max(start, t - k) for k in (3, 2, 1, 0)])
    stack = torch.tensor(frames, dtype=torch.uint8)[:, :, None, None].expand(steps, 4, 2, 3).clone()
    after = [TERMINAL + t if t in terminated else t + 1 for t in range(steps)]
    next_stack = torch.cat(
        [stack[:, 1:], torch.tensor(after, dtype=torch.uint8)[:, None, None, None].expand(-1, 1, 2, 3)], 1
    )
    ended = torch.tensor([t in terminated for t in range(steps)])[:, None]
    return TensorDict(
        {
            "depth_stack": stack,
            "action": torch.zeros(steps, dtype=torch.long),
            "step_count": torch.tensor([t - max(s for s in starts if s <= t) for t in range(steps)])[:, None],
            "next": {
                "depth_stack": next_stack,
                "reward": torch.arange(1.0, steps + 1)[:, None],
                "done": ended,
                "terminated": ended,
                "truncated": torch.zeros(steps, 1, dtype=torch.bool),
            },
        },
        [steps],
    )


def test_an_n_step_transition_sums_the_discounted_rewards_ahead_and_stops_at_the_episode_end():
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(32), sampler=RandomSampler(), batch_size=64)
    replay = FrameStackReplay(buffer, ["depth_stack"], 32, 64, 1, 20, n_steps=3, gamma=0.5)
    replay.extend(episodes_batch([0, 5], 10, terminated={4}))  # steps 0-4 end terminated, 5-9 go on
    torch.manual_seed(0)
    sample = replay.sample()
    by_row = {int(i): sample[k] for k, i in enumerate(sample["index"])}
    expected = {  # row: (reward, steps, newest next frame, terminated)
        0: (1 + 0.5 * 2 + 0.25 * 3, 3, 3, False),
        3: (4 + 0.5 * 5, 2, TERMINAL + 4, True),
        4: (5, 1, TERMINAL + 4, True),
        7: (8 + 0.5 * 9 + 0.25 * 10, 3, 10, False),
        8: (9 + 0.5 * 10, 2, 10, False),  # step 9 is the newest written: its next frame waits beside the rows
    }
    for row, (reward, steps, newest, terminated) in expected.items():
        if row in by_row:
            got = by_row[row]
            assert float(got["next", "reward"]) == pytest.approx(reward)
            assert int(got["steps_to_next_obs"]) == steps
            assert bool(got["next", "terminated"]) == terminated
            if not terminated:
                assert got["next", "depth_stack"][-1].unique().tolist() == [newest]
            assert got["depth_stack"][-1].unique().tolist() == [row]
    assert {0, 3, 7, 8} <= set(by_row)


def test_the_dqn_target_discounts_the_bootstrap_by_gamma_to_the_steps_taken(tiny_path):
    cfg = config("perception=ground_truth", "model.views=[depth]")
    env = gt_env(tiny_path)
    actor = model_of(cfg, env)
    actor(env.reset())
    loss_module, _ = make_loss(actor, env, cfg.gamma, cfg.loss.function, cfg.target)
    batch = tiny_batch(env)
    batch["steps_to_next_obs"] = torch.tensor([1, 2, 3, 4, 5, 10])[:, None]
    out = loss_module(batch.clone())
    q_sa, target = double_dqn_by_hand(loss_module, actor, batch, 0.99 ** batch["steps_to_next_obs"].float())
    assert out["loss"].item() == pytest.approx(((q_sa - target) ** 2).mean().item(), rel=1e-4)


def test_n_step_returns_with_the_stacked_store_are_refused(tmp_path):
    from cleannav.d3qn.factories import replay_from_config

    with pytest.raises(ValueError, match="n_steps: 3-step returns need replay.store=frames"):
        replay_from_config(config("n_steps=3", "replay.store=stacks", "replay.storage=memory"), tmp_path)
