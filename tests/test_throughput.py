"""Issue 12's fast paths against the plain ones: env workers (specs, per-worker episodes, resume), bf16
perception, the compiled gradient step and the single-frame replay."""

from __future__ import annotations

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from torchrl.envs.utils import check_env_specs

import cleannav.d3qn.config  # noqa: F401  (registers the schemas)
from cleannav.d3qn.factories import collector_from_config, env_from_config
from cleannav.d3qn.training import env_states, train_d3qn
from modules.d3qn import D3QNI2, SameConv
from tests.conftest import exploration_of, model_of
from tests.test_d3qn import CONFIG_DIR

WORKERS = [
    "perception=ground_truth",
    "collector.workers=2",
    "collector.frames_per_batch=4",
    "image.width=32",
    "image.height=24",
    "logger.backend=csv",
    "eval.every=0",
    "replay.storage=memory",
    "replay.capacity=400",
    "random_episodes=1",
    "max_episode_steps=20",
    "optim.batch_size=4",
]


def config(*overrides: str):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        cfg = compose("train_d3qn", overrides=list(overrides))
    OmegaConf.set_struct(cfg, False)
    cfg.device_resolved = "cpu"
    return cfg


@pytest.fixture
def random_yaw_world(write_world, tiny_raw):
    tiny_raw["start"]["yaw"] = "random"
    return write_world(tiny_raw)


def test_two_workers_have_batched_specs_and_their_own_seeds(random_yaw_world):
    env = env_from_config(config(*WORKERS, f"world={random_yaw_world}"), None, workers=2)
    try:
        check_env_specs(env)
        assert env.batch_size == torch.Size([2]) and env.observation_spec["depth_stack"].shape == (2, 4, 24, 32)
        yaws = env.reset()["pose"][:, 2]
        assert yaws[0] != yaws[1]
    finally:
        env.close()


def test_workers_share_the_layout_warmup(tiny_path):
    """A warm-up of 4 episodes over 2 workers is 2 of each worker's own: their third resets draw new layouts
    (4-6 spots; the tiny world has 2), where each counting 4 of its own would still use the world's."""
    cfg = config(
        *WORKERS,
        f"world={tiny_path}",
        "layout.kind=random",
        "layout.warmup=4",
        "layout.every=1",
        "layout.n_min=4",
        "layout.n_max=6",
    )
    env = env_from_config(cfg, None, workers=2)
    try:
        counts = [env.reset()["dirt_left"].reshape(-1).tolist() for _ in range(3)]
    finally:
        env.close()
    assert counts[0] == counts[1] == [2, 2]
    assert all(4 <= n <= 6 for n in counts[2])


def test_a_resume_gives_each_worker_its_own_state(random_yaw_world):
    """Each worker's state replays its own last reset; handing the states over swapped swaps the starts."""
    cfg = config(*WORKERS, f"world={random_yaw_world}")
    env = env_from_config(cfg, None, workers=2)
    try:
        env.reset()
        env.rollout(3, break_when_any_done=False)
        poses = env.reset()["pose"]
        states = env_states(env)
    finally:
        env.close()
    assert len(states) == 2
    for order in ([0, 1], [1, 0]):
        fresh = env_from_config(cfg, None, workers=2)
        try:
            fresh.reset()
            fresh.base_env.load_resume_state([states[i] for i in order])
            assert torch.equal(fresh.reset()["pose"], poses[order])
        finally:
            fresh.close()


def test_two_workers_train_and_resume(tiny_path, tmp_path):
    common = [*WORKERS, f"world={tiny_path}", f"out={tmp_path}", "checkpoint.every=2"]
    first = train_d3qn(config(*common, "episodes=4"))
    assert [h["episode"] for h in first["history"]] == [1, 2, 3, 4]
    assert {h["worker"] for h in first["history"]} == {0, 1}
    saved = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    assert len(saved["rng"]["env"]) == 2
    second = train_d3qn(config(*common, "episodes=6", "resume=true"))
    assert [h["episode"] for h in second["history"]] == [1, 2, 3, 4, 5, 6]
    assert second["frames"] > first["frames"]


def test_the_async_collector_trains_two_workers_in_its_own_process_and_resumes(tiny_path, tmp_path):
    """`collector.backend=async`: the same episodes' records (both workers), and a resume restores the learner
    (the collector's envs live in its process and start again from their seeds)."""
    common = [*WORKERS, f"world={tiny_path}", f"out={tmp_path}", "checkpoint.every=2", "collector.backend=async"]
    first = train_d3qn(config(*common, "episodes=4"))
    assert [h["episode"] for h in first["history"]] == [1, 2, 3, 4]
    assert {h["worker"] for h in first["history"]} == {0, 1} and first["history"][-1]["updates"] > 0
    assert torch.load(tmp_path / "checkpoint.pt", weights_only=True)["rng"]["env"] is None
    second = train_d3qn(config(*common, "episodes=6", "resume=true", "collector.sub_threads=2"))
    assert [h["episode"] for h in second["history"]] == [1, 2, 3, 4, 5, 6]
    assert second["frames"] > first["frames"]


def _prefer(actor, action: int) -> None:
    """Make the Q-network's advantage pick `action` whatever it sees."""
    last = next(m for m in actor.modules() if isinstance(m, D3QNI2)).head.advantage[-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.nn.functional.one_hot(torch.tensor(action), last.out_features) * 10.0)


def test_the_async_collector_acts_with_the_learners_weights_and_warmup_flag_a_batch_later(tiny_path, tmp_path):
    cfg = config(
        *WORKERS,
        f"world={tiny_path}",
        f"out={tmp_path}",
        "collector.backend=async",
        "exploration.eps_init=0",
        "exploration.eps_end=0",
    )
    specs = env_from_config(cfg, None)
    actor = model_of(cfg, specs)
    actor(specs.reset())
    explore, _ = exploration_of(cfg, actor, specs)
    explore.set_active(False)
    _prefer(actor, 3)
    collector = collector_from_config(cfg, None, explore, torch.device("cpu"))
    try:
        actions = []
        for i, batch in enumerate(collector):
            action = batch["action"]
            actions.append(set((action.argmax(-1) if action.ndim > batch.ndim else action).reshape(-1).tolist()))
            if i == 1:
                _prefer(actor, 5)  # seen from the batch after next (the next one is under way)
            if i == 4:
                explore.set_active(True)  # the random warm-up: any action
            if i == 7:
                break
    finally:
        collector.shutdown()
        specs.close()
    assert actions[:3] == [{3}] * 3 and actions[3:6] == [{5}] * 3 and len(set().union(*actions[6:])) > 1


def test_frames_per_batch_must_split_over_the_workers(tiny_path, tmp_path):
    with pytest.raises(
        ValueError, match=r"collector.frames_per_batch \(3\) must be a multiple of collector.workers \(2\)"
    ):
        train_d3qn(config(*WORKERS, f"world={tiny_path}", f"out={tmp_path}", "collector.frames_per_batch=3"))


def test_single_frame_replay_rebuilds_the_stored_stacks(write_world, tiny_raw, tmp_path):
    """Two workers, episodes ended by bumps and by a 7-step cap, batches of 3 steps and a buffer that wraps:
    every transition re-stacked from single frames equals the one the stacked buffer stored (its next stack
    too, but after a termination, whose next stack no target uses); the map view, one picture a step, kept
    whole."""
    from torchrl.collectors import Collector

    from cleannav.d3qn.factories import replay_from_config, replay_keys, stack_keys, store

    tiny_raw["start"] = {"x": 1.8, "y": 0.0, "yaw": "random"}  # near a wall: some episodes end on a bump
    world = write_world(tiny_raw)
    common = [*WORKERS, f"world={world}", "max_episode_steps=7", "replay.capacity=40", "collector.frames_per_batch=6"]
    common.append("model.views=[depth,dirt,map]")  # the camera's stacks, and the map kept whole
    frames = replay_from_config(config(*common, "replay.store=frames"), tmp_path / "frames")
    stacks = replay_from_config(config(*common, "replay.store=stacks"), tmp_path / "stacks")
    views = config(*common).model.views
    env = env_from_config(config(*common), None, workers=2)
    torch.manual_seed(0)
    collector = Collector(env, None, frames_per_batch=6, total_frames=90)
    ends = []
    try:
        for batch in collector:
            ends.append(batch["next"].select("terminated", "truncated").reshape(-1))
            for replay in (frames, stacks):
                store(replay, batch, replay_keys(views))
            rows = frames.buffer.storage[torch.arange(len(frames))]
            stored = frames._stored(frames._history(rows["row"], rows["step_count"])).all(-1)
            assert (~stored).sum() <= 3 * 2
            rebuilt, truth = frames.restack(rows[stored]), stacks.storage[torch.arange(len(stacks))][stored]
            for key in stack_keys(views):
                assert torch.equal(rebuilt[key], truth[key])
                live = ~truth["next", "terminated"].reshape(-1)
                assert torch.equal(rebuilt["next", key][live], truth["next", key][live])
    finally:
        collector.shutdown()
        env.close(raise_if_closed=False)
    ends = torch.cat(ends)
    assert ends["terminated"].any() and (ends["truncated"] & ~ends["terminated"]).any()
    assert frames.written == 90 > 40 == len(frames)
    sample = frames.sample()
    assert sample.shape == (4,) and sample["next", "depth_stack"].shape == (4, 4, 24, 32)


@pytest.mark.parametrize(
    "size, kernel, stride",
    [
        ((128, 160), (10, 14), (8, 8)),  # depth: even totals
        ((77, 160), (10, 14), (8, 8)),  # dirt: 5 rows, one more below
        ((10, 20), (4, 4), (2, 2)),
        ((5, 10), (3, 3), (1, 1)),
    ],
)
def test_same_conv_is_the_padded_conv_forward_and_backward(size, kernel, stride):
    """The faster SAME conv (the conv's own padding, one extra row or column padded only when the total is odd)
    gives the explicitly padded conv's outputs and gradients (TensorFlow: the odd pixel at the bottom/right)."""
    torch.manual_seed(0)
    conv = SameConv(4, 8, kernel, stride)
    x = torch.rand(3, 4, *size, requires_grad=True)
    pads = []
    for n, k, s in zip(size[::-1], kernel[::-1], stride[::-1]):
        total = max((-(-n // s) - 1) * s + k - n, 0)
        pads += [total // 2, total - total // 2]
    reference = torch.nn.functional.conv2d(torch.nn.functional.pad(x, pads), conv.weight, conv.bias, stride)
    out = conv(x)
    assert out.shape[-2:] == tuple(-(-n // s) for n, s in zip(size, stride))
    torch.testing.assert_close(out, reference)
    grads = torch.autograd.grad(out.square().sum(), (x, conv.weight, conv.bias))
    ref_grads = torch.autograd.grad(reference.square().sum(), (x, conv.weight, conv.bias))
    for grad, ref in zip(grads, ref_grads):
        torch.testing.assert_close(grad, ref)


def test_a_run_its_frame_budget_ends_writes_its_last_checkpoint(tiny_path, tmp_path):
    cfg = config(
        *WORKERS, f"world={tiny_path}", f"out={tmp_path}", "episodes=1000", "max_frames=48", "checkpoint.every=1000"
    )
    result = train_d3qn(cfg)
    state = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    assert result["frames"] == 48 and state["counters"]["frames"] == 48 and len(state["rng"]["env"]) == 2
