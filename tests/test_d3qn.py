"""D3QNI2: the perception stack's specs, crop and stacks; the dueling head; the double-DQN target;
priorities; view presets; a training smoke run with resume; a bad preset's error."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.envs import StepCounter, TransformedEnv
from torchrl.envs.utils import check_env_specs

from cleannav.checkpoints import CheckpointError, save_checkpoint
from cleannav.d3qn.factories import env_from_config, make_loss, replay_from_config, replay_keys, store
from cleannav.d3qn.policy_file import load_robot, training_record
from cleannav.d3qn.training import train_d3qn, training_summary, with_machine
from cleannav.device import describe_machine
from cleannav.fcrno2.network import load_fcrno2, model_config_dict
from cleannav.perception import perception_transforms
from envs import Camera, CleaningEnv, Rules
from modules.d3qn import D3QNI2
from modules.fcrn import make_fcrn
from tests.conftest import FORKSERVER, TINY_CAMERA, model_of
from tests.recipe_runner import run_here

ROOT = Path(__file__).resolve().parents[1]
CONFIG_DIR = str(ROOT / "recipes" / "config")


SMALL_IMAGES = ("image.width=32", "image.height=24")
"""A camera of 32 x 24 pixels: what a test of the training loop's bookkeeping needs, at a fraction of the renders."""


def config(*overrides: str):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        return compose("train_d3qn", overrides=list(overrides))


def gt_env(world) -> TransformedEnv:
    return TransformedEnv(
        CleaningEnv(world, Camera(depth_gt=True, dirt_gt=True)), perception_transforms("ground_truth")
    )


@pytest.fixture(scope="module")
def fcrno2_checkpoint(tmp_path_factory) -> Path:
    model = make_fcrn("cpu")
    path = tmp_path_factory.mktemp("fcrno2") / "checkpoint.pt"
    return save_checkpoint(
        path, {"kind": "fcrno2", "model_config": model_config_dict(model), "model": model.state_dict()}
    )


def test_specs_through_the_ground_truth_stack(tiny_path):
    env = gt_env(tiny_path)
    check_env_specs(env, seed=0)
    td = env.reset()
    assert td["depth_stack"].shape == (4, 128, 160) and td["depth_stack"].dtype == torch.uint8
    assert td["dirt_stack"].shape == (4, 77, 160) and td["dirt_stack"].dtype == torch.uint8


def test_specs_through_the_fcrno2_stack(tiny_path, fcrno2_checkpoint):
    env = TransformedEnv(CleaningEnv(tiny_path), perception_transforms("fcrno2", load_fcrno2(fcrno2_checkpoint)))
    check_env_specs(env, seed=0)
    td = env.reset()
    assert td["depth_stack"].shape == (4, 128, 160) and td["dirt_stack"].shape == (4, 77, 160)


def test_fcrno2_runs_once_for_all_parallel_workers(tiny_path, fcrno2_checkpoint):
    import functools

    from torchrl.envs import ParallelEnv

    model = load_fcrno2(fcrno2_checkpoint)
    calls = []
    forward = model.forward
    model.forward = lambda rgb: calls.append(rgb.shape[0]) or forward(rgb)
    env = TransformedEnv(
        ParallelEnv(2, functools.partial(CleaningEnv, tiny_path), mp_start_method=FORKSERVER),
        perception_transforms("fcrno2", model),
    )
    try:
        out = env.rollout(3, break_when_any_done=False)
        assert out["next", "depth_stack"].shape == (2, 3, 4, 128, 160)
        assert set(calls) == {2}  # one forward of both workers' frames, on reset and every step
    finally:
        env.close()


def test_crop_keeps_the_bottom_77_rows_and_depth_is_xies(write_world, tiny_raw):
    tiny_raw["dirt"] = [[1.25, 0.25]]
    env = gt_env(write_world(tiny_raw))
    td = env.reset()
    truth = env.base_env.reset()
    dirt = (truth["dirt_gt"][0] * 255).round().clamp(0, 255).to(torch.uint8)
    assert torch.equal(env.reset()["dirt_stack"][-1], dirt[51:])
    assert dirt[51:].float().sum() == dirt.float().sum()  # nothing was above the crop
    depth = truth["depth_gt"][0]
    expected = torch.where(depth < 0.4, torch.zeros_like(depth), depth) / 5 * 85
    assert (td["depth_stack"][-1].float() - expected.round().clamp(0, 255)).abs().max() <= 1


def test_stack_order_and_repetition_at_reset(tiny_path):
    env = gt_env(tiny_path)
    td = env.reset()
    first = td["depth_stack"][-1].clone()
    assert all(torch.equal(td["depth_stack"][k], first) for k in range(4))
    td = env.step(td.set("action", torch.tensor(2)))["next"]
    assert torch.equal(td["depth_stack"][:3], first.expand(3, *first.shape))
    assert torch.equal(td["depth_stack"][-1], td["depth"][0])  # the newest frame is last
    assert not torch.equal(td["depth_stack"][-1], first)


def test_dueling_identity():
    net = D3QNI2(["depth"])
    x = torch.randint(0, 255, (3, 4, 128, 160), dtype=torch.uint8)
    features = net.cnns[0](x)
    value, advantage = net.head.value(features), net.head.advantage(features)
    q = net(x)
    assert torch.allclose(q, value + advantage - advantage.mean(-1, keepdim=True), atol=1e-6)
    assert torch.allclose(q.mean(-1, keepdim=True), value, atol=1e-6)


@pytest.mark.parametrize("head,learns", [("dueling", False), ("dueling_leaky", True)])
def test_an_advantage_unit_off_on_every_state_learns_only_in_the_leaky_head(head, learns):
    net = D3QNI2(["depth"], head)
    with torch.no_grad():
        net.head.advantage[0].bias[0] = -1e6  # unit 0's input is negative whatever the state
    x = torch.randint(0, 255, (3, 4, 128, 160), dtype=torch.uint8)
    net(x)[:, 2].sum().backward()
    assert bool(net.head.advantage[0].weight.grad[0].abs().sum() > 0) is learns
    assert net.head.advantage[0].weight.grad[1:].abs().sum() > 0  # the other units learn in both


@pytest.mark.parametrize("views,flat", [(["depth", "dirt"], 5120 + 3200), (["dirt"], 3200), (["depth"], 5120)])
def test_each_view_preset(views, flat):
    net = D3QNI2(views)
    assert sum(c.features for c in net.cnns) == flat
    stacks = [
        torch.zeros(2, 4, 128, 160, dtype=torch.uint8)
        if v == "depth"
        else torch.zeros(2, 4, 77, 160, dtype=torch.uint8)
        for v in views
    ]
    assert net(*stacks).shape == (2, 7)
    first = net.cnns[0].net[0](torch.zeros(1, 4, *((128, 160) if views[0] == "depth" else (77, 160))))
    assert first.shape[-2:] == ((16, 20) if views[0] == "depth" else (10, 20))
    with pytest.raises(ValueError, match="model.views"):
        D3QNI2(["sonar"])


def test_the_bumper_view_is_the_last_4_contact_flags_fed_to_the_head(tiny_path):
    env = TransformedEnv(
        CleaningEnv(tiny_path, Camera(depth_gt=True, dirt_gt=True), Rules(mode="eval")),
        perception_transforms("ground_truth", views=("depth", "bumper")),
    )
    td = env.reset()
    assert td["bumper_stack"].shape == (4, 1, 1) and td["bumper_stack"].dtype == torch.uint8
    flags = []
    for _ in range(25):  # straight into the east wall: contact from the 23rd step on
        td = env.step(td.set("action", torch.tensor(4)))["next"]
        flags.append(td["bumper_stack"].flatten().tolist())
    assert flags[21] == [0, 0, 0, 0] and flags[22] == [0, 0, 0, 1] and flags[24] == [0, 1, 1, 1]
    net = D3QNI2(["depth", "bumper"])
    assert net.cnns[1].features == 4 and net.head.value[0].in_features == 5120 + 4
    assert net(td["depth_stack"][None], td["bumper_stack"][None]).shape == (1, 7)
    with pytest.raises(ValueError, match=r"model.views: needs a camera view \(depth, dirt\)"):
        D3QNI2(["bumper"])


def test_the_motion_view_is_the_last_4_wheel_commands_as_action_flags(tiny_path):
    env = TransformedEnv(
        CleaningEnv(tiny_path, Camera(depth_gt=True, dirt_gt=True), Rules(mode="eval")),
        perception_transforms("ground_truth", views=("depth", "motion")),
    )
    td = env.reset()
    assert td["motion_stack"].shape == (4, 1, 7) and td["motion_stack"].dtype == torch.uint8
    assert td["motion_stack"][-1, 0].tolist() == [1, 0, 0, 0, 1, 0, 0]  # the start: v = 0.4, w = 0
    frames = []
    for action in (2, 1, 6):  # LEFT (w = pi/6), SLOW (v = 0.2, w kept), RIGHT (w = -pi/6, v kept)
        td = env.step(td.set("action", torch.tensor(action)))["next"]
        frames.append(td["motion_stack"][-1, 0].tolist())
    assert frames == [[1, 0, 1, 0, 0, 0, 0], [0, 1, 1, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0, 1]]
    assert td["motion_stack"][:, 0].tolist() == [[1, 0, 0, 0, 1, 0, 0], *frames]
    net = D3QNI2(["depth", "motion"])
    assert net.cnns[1].features == 28 and net(td["depth_stack"][None], td["motion_stack"][None]).shape == (1, 7)


def test_table1_presets_pick_layout_reward_and_views():
    cfg = config("experiment=table1_8")
    assert list(cfg.model.views) == ["dirt"] and cfg.layout.kind == "static" and cfg.reward.k_a == -1
    cfg = config("experiment=table1_6", "reward.k_a=-3")
    assert cfg.layout.kind == "random" and cfg.reward.k_a == -3 and list(cfg.model.views) == ["depth", "dirt"]


def tiny_batch(env: TransformedEnv) -> TensorDict:
    """Six transitions with random actions."""
    torch.manual_seed(0)
    return env.rollout(6, break_when_any_done=False)


def test_double_dqn_target_by_hand(tiny_path):
    cfg = config("perception=ground_truth", "model.views=[depth]")
    env = gt_env(tiny_path)
    actor = model_of(cfg, env)
    actor(env.reset())
    loss_module, _ = make_loss(actor, env, cfg.gamma, cfg.loss.function, cfg.target)
    with torch.no_grad():
        for p in loss_module.target_value_network_params.values(True, True):
            p.add_(torch.randn_like(p) * 0.05)
    batch = tiny_batch(env)
    out = loss_module(batch.clone())
    q_sa, target = double_dqn_by_hand(loss_module, actor, batch, 0.99)
    assert out["loss"].item() == pytest.approx(((q_sa - target) ** 2).mean().item(), rel=1e-4)


def double_dqn_by_hand(loss_module, actor, batch, discount) -> tuple[torch.Tensor, torch.Tensor]:
    """Q(s, a) and the double-DQN target r + discount x not-done x Q_target(s', argmax_a Q_online(s', a)), from
    the depth-only network's own forward passes."""
    net = actor[0].module
    with torch.no_grad():
        q_s = net(batch["depth_stack"])
        q_next_online = net(batch["next", "depth_stack"])
        with loss_module.target_value_network_params.to_module(actor):
            q_next_target = net(batch["next", "depth_stack"])
    a_star = q_next_online.argmax(-1, keepdim=True)
    not_done = (~batch["next", "terminated"]).float()
    target = batch["next", "reward"] + discount * not_done * q_next_target.gather(-1, a_star)
    return q_s.gather(-1, batch["action"].unsqueeze(-1)), target


@pytest.mark.parametrize("store_as", ["frames", "stacks"])
def test_priorities_are_updated_after_a_step(tiny_path, tmp_path, store_as):
    cfg = config(
        "perception=ground_truth",
        "model.views=[depth]",
        "replay.storage=memory",
        "replay.capacity=16",
        "optim.batch_size=4",
        f"replay.store={store_as}",
    )
    env = gt_env(tiny_path)
    env.append_transform(StepCounter())
    actor = model_of(cfg, env)
    actor(env.reset())
    loss_module, _ = make_loss(actor, env, cfg.gamma, cfg.loss.function, cfg.target)
    replay = replay_from_config(cfg, tmp_path)
    store(replay, tiny_batch(env), replay_keys(cfg.model.views))
    buffer = replay.buffer if store_as == "frames" else replay
    sample = replay.sample()
    before = [buffer.sampler._sum_tree[int(i)] for i in sample["index"]]
    loss_module(sample)
    replay.update_tensordict_priority(sample)
    after = [buffer.sampler._sum_tree[int(i)] for i in sample["index"]]
    assert before != after
    assert after == pytest.approx([(float(e) + 1e-8) ** 0.6 for e in sample["td_error"]], rel=1e-3)


def test_training_smoke_run_and_resume(tiny_path, tmp_path):
    common = [
        "perception=ground_truth",
        *SMALL_IMAGES,
        f"world={tiny_path}",
        f"out={tmp_path}",
        "logger.backend=csv",
        "replay.storage=memmap",
        "replay.capacity=400",
        "random_episodes=2",
        "eval.every=3",
        "checkpoint.every=3",
        "max_episode_steps=60",
    ]
    first = train_d3qn(config(*common, "episodes=3"))
    saved_seconds = torch.load(tmp_path / "checkpoint.pt", weights_only=True)["counters"]["seconds"]
    assert first["episodes"] == 3 and first["frames"] > 0
    assert all(h["updates"] >= 0 for h in first["history"]) and first["history"][-1]["updates"] > 0
    assert list((tmp_path / "videos").glob("eval_*.mp4")) and list((tmp_path / "images").glob("eval_route_*.png"))
    with pytest.raises(FileExistsError, match="pass resume=true"):
        train_d3qn(config(*common, "episodes=5"))
    second = train_d3qn(config(*common, "episodes=5", "resume=true"))
    assert second["episodes"] == 5 and [h["episode"] for h in second["history"]] == [1, 2, 3, 4, 5]
    assert second["history"][3]["frames"] > first["frames"]
    assert second["history"][3]["updates"] > first["history"][-1]["updates"]
    assert second["total_seconds"] > first["total_seconds"] > 0
    assert second["history"][3]["minutes"] * 60 > saved_seconds > 0  # the clock goes on from the checkpoint's
    assert training_summary(second)["training_minutes_total"] == pytest.approx(second["total_seconds"] / 60)
    machine = describe_machine(torch.device("cpu"))  # the same machine twice: named once, from episode 0
    assert load_robot(tmp_path / "checkpoint.pt", with_fcrno2=False).training["summary"]["machine"] == machine


def test_ctrl_c_stops_training_at_a_checkpoint_that_resumes(tiny_path, tmp_path):
    """The terminal sends Ctrl-C to the recipe and its env workers alike (one process group): the recipe saves a
    checkpoint at the end of its batch, says how to go on and exits 0; the workers leave the stop to it."""
    args = ["perception=ground_truth", *SMALL_IMAGES, f"world={tiny_path}", f"out={tmp_path}", "logger.backend=none"]
    args += ["replay.storage=memory", "replay.capacity=400", "random_episodes=1", "max_episode_steps=30"]
    args += ["collector.workers=2", "collector.frames_per_batch=2", "checkpoint.every=1", "eval.every=0"]
    command = [sys.executable, str(ROOT / "recipes" / "train_d3qn.py"), *args, "episodes=100000"]
    run = subprocess.Popen(
        command, cwd=ROOT, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "OMP_NUM_THREADS": "1"},
    )  # fmt: skip
    deadline = time.monotonic() + 300
    while not (tmp_path / "checkpoint.pt").exists():
        assert run.poll() is None and time.monotonic() < deadline, run.communicate()[1][-2000:]
        time.sleep(0.2)
    os.killpg(run.pid, signal.SIGINT)
    stdout, stderr = run.communicate(timeout=180)
    assert run.returncode == 0, stderr[-2000:]
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr
    assert "Ctrl-C: stopping at the end of this batch" in stderr and "resume=true" in stdout
    saved = torch.load(tmp_path / "checkpoint.pt", weights_only=True)["counters"]["episodes"]
    assert saved >= 1
    resumed = train_d3qn(config(*args, f"episodes={saved + 1}", "resume=true"))
    assert resumed["episodes"] == saved + 1 and not resumed["interrupted"]


def test_a_budget_of_training_minutes_counts_every_start_and_a_spent_run_trains_no_more(tiny_path, tmp_path):
    common = ["perception=ground_truth", *SMALL_IMAGES, f"world={tiny_path}", f"out={tmp_path}", "logger.backend=csv"]
    common += ["replay.storage=memory", "replay.capacity=400", "random_episodes=1", "max_episode_steps=30"]
    first = train_d3qn(config(*common, "episodes=50", "budget_minutes=0.0001"))  # 6 ms: spent in the first batch
    assert first["episodes"] < 50 and first["frames"] > 0
    again = train_d3qn(config(*common, "episodes=50", "budget_minutes=0.0001", "resume=true"))
    assert again["frames"] == first["frames"] and again["wall_seconds"] < first["wall_seconds"]
    raised = train_d3qn(config(*common, "episodes=2", "budget_minutes=5", "resume=true"))
    assert raised["episodes"] == 2 and raised["frames"] > first["frames"]
    assert raised["total_seconds"] > first["total_seconds"]


def test_a_resume_on_another_machine_names_both():
    one = with_machine([], "CPU A", 0)
    assert with_machine(one, "CPU A", 25) == one == [{"machine": "CPU A", "from_episode": 0}]
    assert with_machine(one, "GPU B", 25) == [*one, {"machine": "GPU B", "from_episode": 25}]
    record = training_record(
        [{"reward": 1.0, "frames": 9, "updates": 1, "minutes": 2.0}], {"seed": 0}, with_machine(one, "GPU B", 25)
    )
    assert record["summary"]["machine"] == "CPU A + GPU B"
    assert training_record([], {}, None)["summary"]["machine"] is None  # a run older than the record


@pytest.mark.parametrize(
    "override, field",
    [
        ("collector.frames_per_batch=0", "collector.frames_per_batch"),
        ("optim.batch_size=-1", "optim.batch_size"),
        ("gamma=1.5", "gamma"),
        ("optim.lr=0", "optim.lr"),
        ("exploration.eps_init=2", "exploration.eps_init"),
        ("max_minutes=-3", "max_minutes"),
        ("budget_minutes=0", "budget_minutes"),
        ("replay.beta=1.5", "replay.beta"),
        ("target.interval=0", "target.interval"),
        ("reward.k_c=-1", "reward.k_c"),
        ("model.views=[sonar]", "model.views"),
        ("layout.kind=shuffled", "layout.kind"),
        ("demonstrations.teacher=oracle", "demonstrations.teacher"),
        ("demonstrations.margin=-0.1", "demonstrations.margin"),
        ("demonstrations.label=sometimes", "demonstrations.label"),
    ],
)
def test_out_of_range_training_values_name_file_and_field(tmp_path, override, field):
    overrides = ["perception=ground_truth", f"out={tmp_path}", "logger.backend=none", override]
    if override.startswith("target.interval"):
        overrides.insert(-1, "target=hard")
    with pytest.raises(ValueError, match=rf"train_d3qn\.yaml \(with its overrides\): {re.escape(field)} must be"):
        train_d3qn(config(*overrides))
    assert not (tmp_path / "checkpoint.pt").exists()


@pytest.mark.parametrize(
    "override, field",
    [
        ("episodes=2.5", "episodes"),
        ("checkpoint.every=abc", "checkpoint.every"),
        ("reward=drive reward.k_a=-1", "reward.k_a"),
        ("colour=red", "colour"),
    ],
)
def test_wrong_types_and_unknown_keys_are_refused_while_composing(override, field):
    from hydra.errors import ConfigCompositionException

    with pytest.raises(ConfigCompositionException, match=re.escape(field)):
        config(*override.split())


def test_every_component_is_chosen_by_name():
    cfg = config("reward=drive", "replay=uniform", "target=hard", "perception=ground_truth", "model=depth_only")
    assert dict(cfg.reward) == {"name": "drive", "collision": -10.0}
    assert cfg.replay.name == "uniform" and "alpha" not in cfg.replay and cfg.target.interval == 1000
    assert list(cfg.model.views) == ["depth"] and cfg.perception.name == "ground_truth"


def test_drive_reward_and_uniform_replay_train(tiny_path, tmp_path):
    result = train_d3qn(
        config(
            "reward=drive",
            "replay=uniform",
            "target=hard",
            "target.interval=5",
            "perception=ground_truth",
            f"world={tiny_path}",
            f"out={tmp_path}",
            "logger.backend=none",
            "replay.storage=memory",
            "episodes=2",
            "random_episodes=1",
            "eval.every=0",
            "max_episode_steps=20",
            "optim.batch_size=4",
        )
    )
    assert result["episodes"] == 2 and result["history"][-1]["updates"] > 0
    state = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    assert state["config"]["reward"] == {"name": "drive", "collision": -10.0}


def test_bump_continue_and_random_starts_train(tiny_path, tmp_path):
    result = train_d3qn(
        config(
            "perception=ground_truth",
            *SMALL_IMAGES,
            f"world={tiny_path}",
            f"out={tmp_path}",
            "bump=continue",
            "random_starts=0.5",
            "logger.backend=none",
            "replay.storage=memory",
            "episodes=2",
            "random_episodes=1",
            "eval.every=0",
            "max_episode_steps=40",
            "optim.batch_size=4",
        )
    )
    # episodes go on after a contact, so only the step cap (or all dirt) ends them
    assert all(h["length"] == 40 or h["dirt_visited"] == 2 for h in result["history"])
    state = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    assert (state["config"]["bump"], state["config"]["random_starts"]) == ("continue", 0.5)


def test_the_stuck_rule_ends_training_episodes(tiny_path, tmp_path):
    """The untrained greedy network (no exploration) presses or circles: with `bump=continue` its episodes run
    to the 40-step cap, and `stuck.steps=10` ends each of them early."""
    common = (
        "perception=ground_truth",
        *SMALL_IMAGES,
        f"world={tiny_path}",
        "bump=continue",
        "logger.backend=none",
        "replay.storage=memory",
        "episodes=2",
        "random_episodes=0",
        "eval.every=0",
        "max_episode_steps=40",
        "optim.batch_size=4",
        "exploration.eps_init=0",
        "exploration.eps_end=0",
        "stuck.distance=1.0",
    )
    free = train_d3qn(config(*common, f"out={tmp_path / 'free'}"))
    assert [h["length"] for h in free["history"]] == [40, 40]
    stuck = train_d3qn(config(*common, f"out={tmp_path / 'stuck'}", "stuck.steps=10"))
    assert all(h["length"] < 40 for h in stuck["history"])


def test_a_robot_with_a_bumper_trains_and_resumes(tiny_path, tmp_path):
    base = (
        "perception=ground_truth",
        *SMALL_IMAGES,
        f"world={tiny_path}",
        f"out={tmp_path}",
        "bump=continue",
        "model.views=[depth,dirt,bumper]",
        "logger.backend=none",
        "random_episodes=1",
        "eval.every=0",
        "max_episode_steps=40",
        "optim.batch_size=4",
        "checkpoint.every=1",
        "collector.workers=2",
        "collector.frames_per_batch=2",
    )
    train_d3qn(config(*base, "episodes=2"))
    result = train_d3qn(config(*base, "episodes=3", "resume=true"))
    assert result["episodes"] == 3 and result["history"][-1]["updates"] > 0


def test_episode_records_are_per_worker(tiny_path):
    """Two workers whose episodes last 3 and 5 steps: each record is its own worker's episode."""
    import functools

    from torchrl.envs import ParallelEnv, RewardSum, StepCounter

    from cleannav.d3qn.training import episode_records

    makers = [
        functools.partial(CleaningEnv, tiny_path, Camera(rgb=False), Rules(mode="eval", max_steps=n)) for n in (3, 5)
    ]
    env = TransformedEnv(ParallelEnv(2, makers, mp_start_method=FORKSERVER), RewardSum())
    env.append_transform(StepCounter())
    try:
        torch.manual_seed(0)
        batch = env.rollout(10, break_when_any_done=False)
    finally:
        env.close()
    records = episode_records(batch)
    assert sorted(r["length"] for r in records) == [3, 3, 3, 5, 5]
    for worker, length in ((0, 3), (1, 5)):
        rewards = batch["next", "reward"][worker, :, 0]
        sums = [float(rewards[k : k + length].sum()) for k in range(0, 10 - length + 1, length)]
        mine = [r["reward"] for r in records if r["length"] == length]
        assert mine == pytest.approx(sums, abs=1e-5)
        bumps = batch["next", "bumps"][worker, :, 0]
        assert sorted(r["bumps"] for r in records if r["length"] == length) == sorted(
            int(bumps[k + length - 1]) for k in range(0, 10 - length + 1, length)
        )


def test_bad_preset_name_is_clear():
    out = run_here("train_d3qn", "experiment=table1_9")
    assert out.returncode != 0
    assert "table1_9" in out.stderr and "table1_2" in out.stderr


RESUME = [
    "perception=ground_truth",
    *SMALL_IMAGES,
    "replay.storage=memmap",
    "replay.capacity=400",
    "random_episodes=1",
    "eval.every=0",
    "checkpoint.every=2",
    "checkpoint.replay=true",
    "max_episode_steps=25",
    "optim.batch_size=4",
    "logger.backend=csv",
    "episodes=4",
]
DETERMINISTIC = ("episode", "frames", "reward", "length", "dirt_visited", "bumps", "updates", "epsilon", "loss")


def _curve(result: dict) -> list[tuple]:
    return [tuple(h[k] for k in DETERMINISTIC) for h in result["history"]]


def test_a_kill_during_a_save_then_resume_repeats_the_uninterrupted_run(write_world, tiny_raw, tmp_path, monkeypatch):
    """The run is killed while it writes its second checkpoint, after its replay buffer is already on
    disk: the resume finds the first checkpoint with the buffer saved beside it, and goes on exactly as
    a run that was never stopped (same rewards, lengths, losses), logging each episode once. Random start
    yaws and a random layout kept over 3 episodes make the env's own state part of what must resume."""
    import cleannav.d3qn.training as training

    tiny_raw["start"]["yaw"] = "random"
    tiny_path = write_world(tiny_raw)
    common = [
        *RESUME,
        f"world={tiny_path}",
        "layout.kind=random",
        "layout.warmup=1",
        "layout.every=3",
        "layout.n_min=2",
        "layout.n_max=4",
    ]
    whole = train_d3qn(config(*common, f"out={tmp_path / 'whole'}"))
    assert len(whole["history"]) == 4 and whole["frames"] >= 8

    saves, real_save = [], training.save_checkpoint

    def killed_on_the_second_save(path, state):
        saves.append(state["replay"])
        if len(saves) == 2:
            raise KeyboardInterrupt  # the kill: the new replay folder is written, the checkpoint is not
        return real_save(path, state)

    out = tmp_path / "killed"
    monkeypatch.setattr(training, "save_checkpoint", killed_on_the_second_save)
    with pytest.raises(KeyboardInterrupt):
        train_d3qn(config(*common, f"out={out}"))
    monkeypatch.undo()
    assert (out / saves[1]["dir"]).is_dir() and saves[1]["length"] > saves[0]["length"]
    state = torch.load(out / "checkpoint.pt", weights_only=True)
    assert state["counters"]["episodes"] == 2 and state["replay"] == saves[0]
    resumed = train_d3qn(config(*common, f"out={out}", "resume=true"))
    assert _curve(resumed) == _curve(whole)
    assert [p.name for p in out.glob("*replay_state*")] == [
        torch.load(out / "checkpoint.pt", weights_only=True)["replay"]["dir"]
    ]
    rows = (next(out.rglob("scalars/train/reward.csv"))).read_text().splitlines()
    assert [int(r.split(",")[0]) for r in rows] == [h["frames"] for h in whole["history"]]


def test_a_mismatched_replay_or_config_is_refused_on_resume(tiny_path, tmp_path):
    common = [*RESUME, f"world={tiny_path}", f"out={tmp_path}"]
    train_d3qn(config(*common, "episodes=2"))
    path = tmp_path / "checkpoint.pt"
    with pytest.raises(
        CheckpointError,
        match=r"checkpoint\.pt: config\.model\.views is \['depth', 'dirt'\] in the "
        r"checkpoint but \['dirt'\] now",
    ):
        train_d3qn(config(*common, "resume=true", "model.views=[dirt]"))
    state = torch.load(path, weights_only=True)
    state["replay"]["length"] += 40
    save_checkpoint(path, state)
    with pytest.raises(
        CheckpointError,
        match=rf"holds {state['replay']['length'] - 40} transitions, but .*checkpoint"
        r"\.pt field 'replay\.length' says",
    ):
        train_d3qn(config(*common, "resume=true"))
    del state["counters"]["frames"]
    save_checkpoint(path, state)
    with pytest.raises(CheckpointError, match=r"checkpoint\.pt: field 'counters\.frames' is missing"):
        train_d3qn(config(*common, "resume=true"))


def test_a_checkpoint_older_than_a_new_setting_resumes_at_its_old_value(tiny_path, tmp_path):
    common = [*RESUME, f"world={tiny_path}", f"out={tmp_path}"]
    train_d3qn(config(*common, "episodes=2"))
    path = tmp_path / "checkpoint.pt"
    state = torch.load(path, weights_only=True)
    del state["config"]["init_from"], state["config"]["stuck"]  # written before init_from and stuck existed
    save_checkpoint(path, state)
    assert train_d3qn(config(*common, "episodes=3", "resume=true"))["episodes"] == 3
    with pytest.raises(CheckpointError, match=r"config\.init_from is None in the checkpoint but '.*' now"):
        train_d3qn(config(*common, "episodes=4", "resume=true", f"init_from={path}"))
    with pytest.raises(CheckpointError, match=r"config\.stuck\.steps is 0 in the checkpoint but 50 now"):
        train_d3qn(config(*common, "episodes=4", "resume=true", "stuck.steps=50"))


def test_training_closes_its_envs(tiny_path, tmp_path):
    import pybullet as p

    before = sum(p.isConnected(i) for i in range(256))
    train_d3qn(
        config(
            "perception=ground_truth",
            f"world={tiny_path}",
            f"out={tmp_path}",
            "logger.backend=none",
            "replay.storage=memory",
            "episodes=1",
            "eval.every=0",
            "max_episode_steps=10",
        )
    )
    assert sum(p.isConnected(i) for i in range(256)) == before


def test_a_dirt_only_fcrn_is_the_perception_of_configuration_8(tiny_path, tmp_path):
    """#8 (views [dirt]) perceives with a dirt-only FCRN (the single-task network of the FCRNO2 ablation); a
    Q-network that also wants depth is refused before anything is written, naming the setting."""
    model = make_fcrn("cpu", tasks=("dirt",))
    dirt_only = save_checkpoint(
        tmp_path / "dirt_fcrn.pt",
        {"kind": "fcrno2", "model_config": model_config_dict(model), "model": model.state_dict()},
    )
    common = [
        f"perception.checkpoint={dirt_only}",
        f"world={tiny_path}",
        "logger.backend=none",
        "replay.storage=memory",
        "random_episodes=1",
        "eval.every=2",
        "checkpoint.every=2",
        "max_episode_steps=15",
    ]
    result = train_d3qn(config("experiment=table1_8", *common, "episodes=2", f"out={tmp_path / 'run8'}"))
    assert result["episodes"] == 2
    with pytest.raises(
        ValueError,
        match=r"perception.checkpoint: its FCRN predicts dirt only, but model.views "
        r"asks for depth",
    ):
        train_d3qn(config("experiment=table1_2", *common, "episodes=2", f"out={tmp_path / 'run2'}"))
    assert not (tmp_path / "run2" / "checkpoint.pt").exists()


def test_init_from_starts_from_another_robots_weights_and_refuses_other_shapes(tiny_path, tmp_path):
    common = [
        "perception=ground_truth",
        *SMALL_IMAGES,
        f"world={tiny_path}",
        "logger.backend=none",
        "replay.storage=memory",
        "eval.every=0",
        "max_episode_steps=20",
        "optim.batch_size=4",
    ]
    train_d3qn(config(*common, f"out={tmp_path / 'a'}", "episodes=2", "random_episodes=1"))
    first = torch.load(tmp_path / "a" / "checkpoint.pt", weights_only=True)
    # no gradient step in the second run: its weights are the first run's, where a fresh seed would differ
    train_d3qn(
        config(
            *common,
            f"out={tmp_path / 'b'}",
            "episodes=1",
            "random_episodes=0",
            "seed=5",
            "learn_after_episodes=5",
            f"init_from={tmp_path / 'a' / 'checkpoint.pt'}",
            "bump=continue",
        )
    )
    second = torch.load(tmp_path / "b" / "checkpoint.pt", weights_only=True)
    assert second["counters"]["updates"] == 0 and second["config"]["init_from"].endswith("checkpoint.pt")
    assert all(torch.equal(first["actor"][k], second["actor"][k]) for k in first["actor"])
    leaky = [f"out={tmp_path / 'd'}", "episodes=1", "learn_after_episodes=5", "model.head=dueling_leaky"]
    train_d3qn(config(*common, *leaky, f"init_from={tmp_path / 'a' / 'checkpoint.pt'}", "bump=continue"))
    third = torch.load(tmp_path / "d" / "checkpoint.pt", weights_only=True)  # a ReLU head's weights start a leaky one
    assert all(torch.equal(first["actor"][k], third["actor"][k]) for k in first["actor"])
    with pytest.raises(CheckpointError, match=r"checkpoint\.pt: field 'config\.model\.views' is \['depth', 'dirt'\]"):
        train_d3qn(
            config(
                *common,
                f"out={tmp_path / 'c'}",
                "episodes=1",
                "model=depth_only",
                f"init_from={tmp_path / 'a' / 'checkpoint.pt'}",
            )
        )
    assert not (tmp_path / "c").exists()


def test_init_from_grows_a_robot_into_one_with_a_new_sensor(tiny_path, tmp_path):
    """A [depth, dirt] robot starts a [depth, dirt, motion] run: the same Q-values whatever the motion flags."""
    common = [
        "perception=ground_truth",
        f"world={tiny_path}",
        "logger.backend=none",
        "replay.storage=memory",
        "eval.every=0",
        "max_episode_steps=20",
        "optim.batch_size=4",
    ]
    train_d3qn(config(*common, f"out={tmp_path / 'a'}", "episodes=2", "random_episodes=1"))
    train_d3qn(
        config(
            *common,
            f"out={tmp_path / 'b'}",
            "episodes=1",
            "random_episodes=0",
            "learn_after_episodes=5",
            "model.views=[depth,motion,dirt]",
            f"init_from={tmp_path / 'a' / 'checkpoint.pt'}",
        )
    )
    old, new = D3QNI2(["depth", "dirt"]), D3QNI2(["depth", "motion", "dirt"])
    prefix = "module.0.module."
    for net, run in ((old, "a"), (new, "b")):
        actor = torch.load(tmp_path / run / "checkpoint.pt", weights_only=True)["actor"]
        net.load_state_dict({k[len(prefix) :]: v for k, v in actor.items()})
    depth = torch.randint(0, 256, (3, 4, 128, 160), dtype=torch.uint8)
    dirt = torch.randint(0, 256, (3, 4, 77, 160), dtype=torch.uint8)
    motion = torch.randint(0, 2, (3, 4, 1, 7), dtype=torch.uint8)
    assert torch.allclose(old(depth, dirt), new(depth, motion, dirt), atol=1e-5) and old(depth, dirt).abs().sum() > 0


def test_a_network_grows_new_views_at_zero_weight():
    torch.manual_seed(0)
    old = D3QNI2(["depth", "dirt"], image_size=(24, 32))
    for p in old.parameters():
        torch.nn.init.normal_(p)
    new = D3QNI2(["bumper", "dirt", "depth"], image_size=(24, 32))
    new.load_grown(old.state_dict(), ["depth", "dirt"])
    depth, dirt = torch.rand(2, 4, 24, 32), torch.rand(2, 4, 14, 32)  # floats: the views must not divide them in place
    assert torch.allclose(old(depth, dirt), new(torch.ones(2, 4, 1, 1), dirt, depth), rtol=1e-4)
    same = D3QNI2(["dirt", "depth"], image_size=(24, 32))  # the same views in another order: columns follow them
    same.load_grown(old.state_dict(), ["depth", "dirt"])
    assert torch.allclose(old(depth, dirt), same(dirt, depth), rtol=1e-4)
    with pytest.raises(ValueError, match=r"model.views: a network of views \['depth', 'bumper'\] cannot grow"):
        D3QNI2(["depth", "dirt"], image_size=(24, 32)).load_grown(new.state_dict(), ["depth", "bumper"])


def test_init_from_needs_only_the_q_network(trained_run, tiny_path, tmp_path):
    """A training checkpoint whose FCRNO2 file has gone still starts a run: init_from reads the Q-network alone."""
    from cleannav.d3qn.training import init_weights

    state = torch.load(trained_run / "d3qn" / "checkpoint.pt", weights_only=True)
    state["config"]["perception"]["checkpoint"] = str(tmp_path / "gone.pt")
    moved = save_checkpoint(tmp_path / "moved.pt", state)
    cfg = config("perception=ground_truth", *TINY_CAMERA, f"world={tiny_path}", f"init_from={moved}")
    OmegaConf.set_struct(cfg, False)
    cfg.device_resolved = "cpu"  # as train_d3qn sets it
    env = env_from_config(cfg, None)
    actor = model_of(cfg, env)
    init_weights(cfg, actor)
    env.close()
    weights = actor.state_dict()
    assert all(torch.equal(weights[k], state["actor"][k]) for k in state["actor"])


def test_episodes_that_end_in_one_batch_each_record_its_updates_loss(write_world, tiny_raw, tmp_path):
    """With 16 frames a batch and 5-step episodes, three episodes end in each batch: each records the mean
    loss of the updates since the last episode ended (its batch's), not NaN; NaN only before the first update."""
    result = train_d3qn(
        config(
            "perception=ground_truth",
            f"world={write_world(tiny_raw)}",
            "replay.capacity=400",
            "random_episodes=0",
            "eval.every=0",
            "checkpoint.every=100",
            "max_episode_steps=5",
            "collector.frames_per_batch=16",
            "optim.batch_size=4",
            "logger.backend=csv",
            "episodes=7",
            f"out={tmp_path}",
        )
    )
    history = result["history"]
    assert len(history) == 7 and len({h["frames"] for h in history}) < 7  # some share a batch
    assert all(torch.isfinite(torch.tensor(h["loss"])) for h in history if h["updates"] > 0)
    assert all(h["loss"] != h["loss"] for h in history if h["updates"] == 0)


def test_init_from_a_robot_whose_weights_do_not_fit_names_the_file_and_field(trained_run, tiny_path, tmp_path):
    from cleannav.checkpoints import CheckpointError
    from cleannav.d3qn.training import init_weights

    state = torch.load(trained_run / "d3qn" / "checkpoint.pt", weights_only=True)
    name = next(k for k, v in state["actor"].items() if v.ndim == 2)
    state["actor"][name] = state["actor"][name][:, :-1]  # one input short
    bad = save_checkpoint(tmp_path / "bad.pt", state)
    cfg = config("perception=ground_truth", *TINY_CAMERA, f"world={tiny_path}", f"init_from={bad}")
    OmegaConf.set_struct(cfg, False)
    cfg.device_resolved = "cpu"
    env = env_from_config(cfg, None)
    actor = model_of(cfg, env)
    with pytest.raises(CheckpointError, match=r"bad\.pt: field 'actor' does not fit this run's Q-network"):
        init_weights(cfg, actor)
    env.close()
