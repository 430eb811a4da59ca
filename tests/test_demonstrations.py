"""DQfD's pieces: the large-margin loss against a hand computation, the teacher that drives and marks its steps, the
replay that keeps the marks, and a tiny navigator run that learns from a teacher and resumes."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf
from torchrl.envs import TransformedEnv

from cleannav.d3qn.demonstrations import TEACHERS, Teacher, margin_loss
from cleannav.d3qn.factories import RandomWarmup, make_loss, perceiving, replay_from_config, replay_keys, store
from cleannav.d3qn.training import set_drivers, train_d3qn
from cleannav.navigation.view_seeker import ViewSeeker
from cleannav.perception import Perception
from envs import Camera, CleaningEnv, DirtReward, Rules
from tests.conftest import model_of
from tests.test_d3qn import config

CAMERA = ("image.width=80", "image.height=64")
"""The camera of `seeing_env`: the map view's rays need a camera of some size."""
DEMOS = OmegaConf.create({"teacher": "seeker_explore", "episodes": 1, "margin": 0.8, "weight": 0.5, "td_weight": 1.0})


def seeing_env(world, views=("depth", "dirt")) -> TransformedEnv:
    """The ground-truth chain of `views` with the step counter, as training builds it."""
    camera = Camera(80, 64, depth_gt=True, dirt_gt=True)
    env = CleaningEnv(world, camera, Rules(max_steps=50), DirtReward())
    return perceiving(env, Perception("ground_truth", views=tuple(views)), camera)


def test_the_margin_loss_is_the_best_margined_value_less_the_teachers():
    q = torch.tensor([[1.0, 2.0, 0.5], [1.0, 2.0, 0.5], [3.0, 0.0, 2.5]])
    teacher = torch.tensor([0, 1, 0])
    # row 0: max(1, 2.8, 1.3) - 1; row 1: max(1.8, 2, 1.3) - 2; row 2: max(3, 0.8, 3.3) - 3
    assert margin_loss(q, teacher, 0.8).tolist() == pytest.approx([1.8, 0.0, 0.3])


def depth_batch(world):
    """A depth-view run's config, env and actor, and a batch of 6 steps of it, the 1st, 3rd and 4th labelled."""
    cfg = config("perception=ground_truth", "model.views=[depth]", *CAMERA)
    env = seeing_env(world, ("depth",))
    actor = model_of(cfg, env)
    actor(env.reset())
    torch.manual_seed(0)
    batch = env.rollout(6, break_when_any_done=False)
    batch["demo"] = torch.tensor([True, False, True, True, False, False])
    return cfg, env, actor, batch


def test_dqfd_adds_the_margin_of_demonstration_steps_only_and_trains_the_online_network(tiny_path):
    cfg, env, actor, batch = depth_batch(tiny_path)
    dqfd, _ = make_loss(actor, env, cfg.gamma, cfg.loss.function, cfg.target, DEMOS)
    td_only = dqfd.dqn(batch.clone())["loss"]
    out = dqfd(batch.clone())
    with torch.no_grad():
        q = actor[0].module(batch["depth_stack"])
    margins = margin_loss(q, batch["action"], 0.8) * batch["demo"].float()
    assert out["loss"].item() == pytest.approx(td_only.item() + 0.5 * margins.mean().item(), rel=1e-5)
    assert out["loss_margin"].item() == pytest.approx(margins.mean().item(), rel=1e-5)
    batch["expert_action"] = (batch["action"] + 1) % 7  # a teacher that rode along: its own choice, not the taken one
    relabelled = margin_loss(q, batch["expert_action"], 0.8) * batch["demo"].float()
    assert dqfd(batch.clone())["loss_margin"].item() == pytest.approx(relabelled.mean().item(), rel=1e-5)
    batch["demo"] = torch.zeros(6, dtype=torch.bool)
    assert dqfd(batch.clone())["loss"].item() == pytest.approx(td_only.item(), rel=1e-6)
    batch["demo"] = torch.ones(6, dtype=torch.bool)
    dqfd(batch.clone())["loss"].backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in actor[0].module.parameters())


def test_a_td_weight_scales_the_td_part_and_zero_leaves_the_margin_loss_alone(tiny_path):
    cfg, env, actor, batch = depth_batch(tiny_path)
    parts = {}
    for td_weight in (1.0, 0.25, 0.0):
        dqfd, _ = make_loss(
            actor, env, cfg.gamma, cfg.loss.function, cfg.target, OmegaConf.merge(DEMOS, {"td_weight": td_weight})
        )
        out = dqfd(batch.clone())
        parts[td_weight] = (out["loss"].item(), out["loss_td"].item(), out["loss_margin"].item())
    (full, td, margin), (quarter, td_q, _), (alone, td_0, _) = parts[1.0], parts[0.25], parts[0.0]
    assert td_q == pytest.approx(td) and td_0 == pytest.approx(td)  # the TD loss is recorded before its weight
    assert full == pytest.approx(td + 0.5 * margin, rel=1e-5)
    assert quarter == pytest.approx(0.25 * td + 0.5 * margin, rel=1e-5)
    assert alone == pytest.approx(0.5 * margin, rel=1e-5)


def test_the_teacher_drives_while_active_and_marks_its_steps(tiny_path):
    env = seeing_env(tiny_path)
    cfg = config("perception=ground_truth", *CAMERA)
    actor = model_of(cfg, env)
    teacher = Teacher(actor, "seeker_explore", (64, 80), seed=3)
    assert cfg.demonstrations.teacher == "none"
    network = env.rollout(5, teacher)  # share 0: no episode is taught
    assert not network["demo"].any()
    assert torch.equal(network["action"], actor(network.exclude("action", "action_value"))["action"])
    teacher.set_share(1.0)
    taught = env.rollout(25, teacher)
    assert taught["demo"].all()
    driver = TEACHERS["seeker_explore"](np.random.default_rng(3), (64, 80))
    assert [driver(taught[i]) for i in range(len(taught))] == taught["action"].tolist()


def test_a_teacher_labelling_every_step_leaves_the_wheels_to_the_policy_and_records_its_own_choice(tiny_path):
    env = seeing_env(tiny_path)
    actor = model_of(config("perception=ground_truth", *CAMERA), env)
    steps = env.rollout(25, Teacher(actor, "seeker_plan", (64, 80), seed=3, label="every"))  # share 0
    assert steps["demo"].all()
    assert torch.equal(steps["action"], actor(steps.exclude("action", "action_value"))["action"])
    driver = TEACHERS["seeker_plan"](np.random.default_rng(3), (64, 80))
    assert [driver(steps[i]) for i in range(len(steps))] == steps["expert_action"].tolist()
    assert not torch.equal(steps["expert_action"], steps["action"])


def test_a_label_the_teacher_does_not_know_is_refused(tiny_path):
    env = seeing_env(tiny_path)
    with pytest.raises(ValueError, match="demonstrations.label"):
        Teacher(model_of(config("perception=ground_truth", *CAMERA), env), "seeker_plan", (64, 80), 0, "sometimes")


def test_the_plan_teacher_chooses_from_its_map_pose_and_wheels_and_holds_no_path(tiny_path):
    env = seeing_env(tiny_path)
    teacher = Teacher(model_of(config("perception=ground_truth", *CAMERA), env), "seeker_plan", (64, 80), seed=5)
    teacher.set_share(1.0)
    taught = env.rollout(30, teacher)
    driver = TEACHERS["seeker_plan"](np.random.default_rng(5), (64, 80))
    explorer = driver.reflexes.sources[0]
    planned = 0
    for i in range(len(taught)):
        forgetful = copy.deepcopy(driver)  # the same map, its held path and counters dropped
        forgetful.reflexes.sources[0].path, forgetful.reflexes.sources[0].since_plan = np.zeros((0, 2)), 0
        assert forgetful(taught[i]) == driver(taught[i]) == taught["action"][i].item()
        planned += explorer.goal != ""
    assert planned == len(taught)  # a goal on every step: the explorer, not the seeker, drove


def test_the_view_teacher_chooses_from_the_steps_views_alone_and_a_navigator_learns_from_it(tiny_path, tmp_path):
    views = "model.views=[depth,dirt,map,motion,bumper]"
    env = seeing_env(tiny_path, ("depth", "dirt", "map", "motion", "bumper"))
    teacher = Teacher(model_of(config("perception=ground_truth", *CAMERA, views), env), "view_seeker", (64, 80), 5)
    teacher.set_share(1.0)
    taught = env.rollout(30, teacher)
    assert [ViewSeeker()(taught[i]) for i in range(len(taught))] == taught["action"].reshape(-1).tolist()
    run = config(
        "perception=ground_truth",
        *CAMERA,
        views,
        f"out={tmp_path}",
        "logger.backend=none",
        "replay.storage=memory",
        "random_episodes=0",
        "demonstrations.teacher=view_seeker",
        "demonstrations.episodes=1",
        "demonstrations.label=every",
        "eval.every=0",
        "episodes=2",
        "max_episode_steps=12",
        "learn_after_episodes=1",
        "optim.batch_size=4",
    )
    history = train_d3qn(run)["history"]
    assert history[0]["taught"] and [h["loss_margin"] > 0 for h in history if h["updates"]] == [True]


@pytest.mark.parametrize("store_as", ["frames", "stacks"])
def test_the_replay_keeps_which_steps_the_teacher_labelled_and_its_actions(tiny_path, tmp_path, store_as):
    cfg = config(
        "perception=ground_truth",
        "model.views=[depth,map]",
        "replay.storage=memory",
        "replay.capacity=16",
        "optim.batch_size=32",
        f"replay.store={store_as}",
        "replay=uniform",
    )
    env = seeing_env(tiny_path, ("depth", "map"))
    batch = env.rollout(8, break_when_any_done=False)
    batch["demo"] = torch.arange(8) % 3 == 0
    batch["expert_action"] = (batch["action"] + 3) % 7
    replay = replay_from_config(cfg, tmp_path)
    store(replay, batch, replay_keys(cfg.model.views, demo=True))
    sample = replay.sample()
    assert sample["demo"].dtype == torch.bool
    assert torch.equal(sample["demo"], batch["demo"][sample["index"]])  # one env: row i is step i
    assert torch.equal(sample["expert_action"], batch["expert_action"][sample["index"]])


def test_a_navigator_learns_from_its_teacher_then_alone_and_resumes(tmp_path):
    """Every ingredient of the navigator preset at once: the map view, the teacher, pre-training on its episode and
    its margin loss, n-step returns, mirrored samples, and generated rooms of both families growing by the
    curriculum."""
    common = [
        "layout.kind=mixed",
        "layout.warmup=0",
        "layout.every=1",
        "layout.curriculum=2",
        "n_steps=3",
        "perception=ground_truth",
        *CAMERA,
        "model.views=[depth,dirt,map]",
        f"out={tmp_path}",
        "logger.backend=none",
        "replay.storage=memory",
        "random_episodes=0",
        "demonstrations.teacher=seeker_explore",
        "demonstrations.episodes=1",
        "demonstrations.pretrain=3",
        "eval.every=0",
        "checkpoint.every=1",
        "max_episode_steps=15",
        "optim.batch_size=4",
        "optim.mirror=true",
    ]
    first = train_d3qn(config(*common, "episodes=2", "checkpoint.keep=2"))
    assert [h["episode"] for h in first["history"]] == [1, 2] and first["history"][-1]["updates"] > 0
    assert first["history"][-1]["loss_margin"] >= 0.0  # the margin part of the loss, recorded beside it
    taught, alone = first["history"]
    assert taught["taught"] and not alone["taught"]  # who drove each episode, in its record
    assert taught["pretrain_updates"] == 3 and taught["pretrain_loss_margin"] >= 0.0
    assert alone["updates"] - taught["updates"] == 3 + alone["frames"] - taught["frames"]  # one update a frame
    kept = torch.load(tmp_path / "snapshots" / "checkpoint_00002.pt", weights_only=True)
    assert kept["counters"]["episodes"] == 2
    second = train_d3qn(config(*common, "episodes=3", "resume=true"))
    assert second["episodes"] == 3 and second["history"][-1]["frames"] > first["frames"]


@pytest.mark.parametrize("label, margin", [("taught", "zero"), ("every", "positive")])
def test_with_every_step_labelled_the_margin_loss_trains_where_the_teacher_never_drove(tmp_path, label, margin):
    run = config(
        "perception=ground_truth",
        *CAMERA,
        "model.views=[depth,dirt,map,motion]",
        f"out={tmp_path}",
        "logger.backend=none",
        "replay.storage=memory",
        "random_episodes=0",
        "demonstrations.teacher=seeker_plan",
        f"demonstrations.label={label}",
        "eval.every=0",
        "episodes=2",
        "max_episode_steps=12",
        "learn_after_episodes=1",
        "optim.batch_size=4",
    )
    losses = [h["loss_margin"] for h in train_d3qn(run)["history"] if "loss_margin" in h]
    assert losses and all((loss > 0) == (margin == "positive") for loss in losses)


def test_imitation_alone_trains_on_the_margin_of_every_labelled_step(tmp_path):
    """`td_weight=0`: DAgger's learner, the network driving after the teacher's episode, every step labelled and the
    loss its margin part alone."""
    run = config(
        "perception=ground_truth",
        *CAMERA,
        "model.views=[depth,dirt,map]",
        f"out={tmp_path}",
        "logger.backend=none",
        "replay.storage=memory",
        "random_episodes=0",
        "demonstrations.teacher=seeker_explore",
        "demonstrations.episodes=1",
        "demonstrations.label=every",
        "demonstrations.td_weight=0",
        "demonstrations.weight=2",
        "eval.every=0",
        "episodes=2",
        "max_episode_steps=12",
        "learn_after_episodes=1",
        "optim.batch_size=4",
    )
    trained = [h for h in train_d3qn(run)["history"] if h["updates"]]
    assert trained and all(h["loss"] == pytest.approx(2 * h["loss_margin"], rel=1e-5) for h in trained)


def test_a_teacher_on_remote_collectors_is_refused_before_anything_is_written(tiny_path, tmp_path):
    cfg = config(
        "perception=ground_truth",
        f"world={tiny_path}",
        f"out={tmp_path / 'run'}",
        "demonstrations.teacher=seeker_explore",
        "collector.backend=async",
    )
    with pytest.raises(ValueError, match="demonstrations.teacher"):
        train_d3qn(cfg)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    "field, demos",
    [
        ("pretrain", ["demonstrations.pretrain=5"]),
        (
            "pretrain",
            ["demonstrations.pretrain=5", "demonstrations.teacher=seeker_explore", "demonstrations.episodes=0"],
        ),
        ("td_weight", ["demonstrations.td_weight=0"]),
        ("teacher", ["demonstrations.teacher=view_seeker", "model.views=[depth,dirt,map,motion]"]),
        (
            "td_weight",
            ["demonstrations.td_weight=0", "demonstrations.teacher=seeker_explore", "demonstrations.weight=0"],
        ),
    ],
)
def test_a_demonstrations_setting_without_what_it_needs_is_refused_before_anything_is_written(
    tiny_path, tmp_path, field, demos
):
    """Pre-training without the teacher's episodes to train on; a TD weight without a margin loss beside it; a
    teacher that decides by a view the network does not see."""
    cfg = config("perception=ground_truth", f"world={tiny_path}", f"out={tmp_path / 'run'}", *demos)
    with pytest.raises(ValueError, match=f"demonstrations.{field}"):
        train_d3qn(cfg)
    assert not (tmp_path / "run").exists()


def test_the_teacher_drives_every_episode_of_its_own_then_a_share_of_the_rest(tiny_path):
    env = seeing_env(tiny_path)
    cfg = config(
        "perception=ground_truth",
        *CAMERA,
        "random_episodes=2",
        "demonstrations.teacher=seeker_explore",
        "demonstrations.episodes=3",
        "demonstrations.share=0.25",
    )
    teacher = Teacher(RandomWarmup(model_of(cfg, env), env.action_spec_unbatched), "seeker_explore", (64, 80), 0)
    schedule = []
    for episodes in range(7):
        set_drivers(teacher, cfg, episodes)
        schedule.append((bool(teacher.policy.active), float(teacher.share)))
    assert schedule == [
        (True, 0.0),
        (True, 0.0),
        (False, 1.0),
        (False, 1.0),
        (False, 1.0),
        (False, 0.25),
        (False, 0.25),
    ]
