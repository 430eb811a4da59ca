"""The D3QNI2 training loop (Sections III-G, IV-D): collect a frame, store it, take a double-DQN step.

Readable top to bottom in `train_d3qn`; the parts come from `cleannav.d3qn.factories`.
"""

from __future__ import annotations

import math
import secrets
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from tensordict.nn import TensorDictSequential
from torchrl.envs import ExplorationType, TransformedEnv, set_exploration_type
from tqdm import tqdm

from cleannav.checkpoints import CheckpointError, check_same_config, load_checkpoint, refuse_overwrite, save_checkpoint
from cleannav.configs import check_config
from cleannav.d3qn.augment import mirror_half
from cleannav.d3qn.config import SOURCE
from cleannav.d3qn.demonstrations import TEACHER_VIEWS, Teacher
from cleannav.d3qn.factories import (
    RandomWarmup,
    collector_from_config,
    env_from_config,
    make_exploration,
    make_loss,
    make_model,
    model_image_size,
    ray_collector_class,
    replay_from_config,
    replay_keys,
    store,
    update_weights,
)
from cleannav.d3qn.policy_file import CHECKPOINT_KIND, load_robot, reward_ends
from cleannav.d3qn.replay import TAUGHT_KEY, by_worker, time_major
from cleannav.device import describe_machine, pick_device, set_threads
from cleannav.files import atomic_write, atomic_write_dir
from cleannav.loggers import log_image, log_video_file, make_logger
from cleannav.perception import DEPTH_M_PER_BYTE, load_perception_model
from cleannav.processes import interruptible
from cleannav.report.route_map import draw_route_map, route_from_rollout
from cleannav.report.video import episode_video, save_video
from cleannav.seeding import rng_states, seed_everything, set_rng_states
from modules.d3qn import D3QNI2

EPISODE_KEYS = {"reward": "episode_reward", "length": "step_count", "dirt_visited": "dirt_visited", "bumps": "bumps"}
"""Each episode record's field and the `next` key it is read from on the episode's last step."""


def episode_records(batch: TensorDictBase) -> list[dict]:
    """A record per episode that ended in a collector batch, read from its last step, in the order they
    ended, with the `worker` that ran it (RewardSum, StepCounter and the env's counts are per worker) and, with a
    teacher, whether it drove the episode (`taught`)."""
    batch = by_worker(batch)
    steps = time_major(batch)  # episodes in the order they ended
    ended = steps["next", "done"].reshape(-1)
    last = steps[ended]
    columns = {field: last["next", key].reshape(-1).tolist() for field, key in EPISODE_KEYS.items()}
    if TAUGHT_KEY in last.keys():
        columns[TAUGHT_KEY] = last[TAUGHT_KEY].reshape(-1).tolist()
    workers = torch.arange(batch.shape[0]).repeat(batch.shape[1])  # time-major: 0, 1, ..., N-1, 0, 1, ...
    columns["worker"] = workers[ended].tolist()
    return [{field: values[i] for field, values in columns.items()} for i in range(int(ended.sum()))]


def env_states(env: TransformedEnv | None) -> list[dict] | None:
    """Every env worker's `resume_state()` (one for a single env); None for remote collectors' envs."""
    if env is None:
        return None
    states = env.base_env.resume_state()
    return states if isinstance(states, list) else [states]


def check_collector(cfg: DictConfig) -> None:
    """Each worker steps frames_per_batch / workers times a batch; `backend=ray` needs Ray installed (checked
    before any env, model or log is made)."""
    if cfg.collector.frames_per_batch % cfg.collector.workers:
        raise ValueError(
            f"{SOURCE}: collector.frames_per_batch ({cfg.collector.frames_per_batch}) must be a "
            f"multiple of collector.workers ({cfg.collector.workers})"
        )
    if cfg.collector.backend == "ray":
        ray_collector_class()


def check_demonstrations(cfg: DictConfig) -> None:
    """The teacher drives local envs only and sees the views it decides by, pre-training needs its own episodes to
    train on, and a TD loss weighed other than 1 needs a margin loss beside it (checked before anything is
    written)."""
    d = cfg.demonstrations
    if d.td_weight != 1.0 and (d.teacher == "none" or not d.weight):
        raise ValueError(
            f"{SOURCE}: demonstrations.td_weight ({d.td_weight}) weighs the TD loss against the margin loss, but "
            f"demonstrations.teacher is {d.teacher} and demonstrations.weight {d.weight}"
        )
    if d.teacher != "none" and cfg.collector.backend != "local":
        raise ValueError(
            f"{SOURCE}: demonstrations.teacher ({d.teacher}) drives local envs only, but "
            f"collector.backend is {cfg.collector.backend}"
        )
    missing = [view for view in TEACHER_VIEWS.get(d.teacher, ()) if view not in cfg.model.views]
    if missing:
        raise ValueError(
            f"{SOURCE}: demonstrations.teacher ({d.teacher}) decides by the {missing[0]} view, but model.views is "
            f"{list(cfg.model.views)}"
        )
    if d.pretrain and (d.teacher == "none" or not d.episodes):
        raise ValueError(
            f"{SOURCE}: demonstrations.pretrain ({d.pretrain}) trains on the teacher's own episodes, but "
            f"demonstrations.teacher is {d.teacher} and demonstrations.episodes {d.episodes}"
        )


def check_coverage(cfg: DictConfig) -> None:
    """The coverage reward reads the robot's own map, which only the `map` view builds (checked before anything is
    written)."""
    if cfg.coverage and "map" not in cfg.model.views:
        raise ValueError(f"{SOURCE}: coverage ({cfg.coverage}) reads the robot's own map, but model.views has no 'map'")


@torch.no_grad()
def greedy_episode(env: TransformedEnv, actor) -> TensorDictBase:
    """One greedy episode (the env's rules end it)."""
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        return env.rollout(env.base_env.max_steps, actor)


def _log_evaluation(logger, out: Path, env: TransformedEnv, actor, episode: int, frames: int) -> dict:
    rollout = greedy_episode(env, actor)
    poses, bumps = route_from_rollout(rollout)
    last = rollout[-1]["next"]
    stats = {
        "eval/reward": float(rollout["next", "reward"].sum()),
        "eval/length": len(rollout),
        "eval/dirt_visited": len(env.base_env.world.dirt) - int(last["dirt_left"]),
    }
    log_image(logger, out, "eval/route", draw_route_map(env.base_env.world, poses, bumps), frames)
    video = save_video(out / "videos" / f"eval_{episode:05d}.mp4", episode_video(rollout, DEPTH_M_PER_BYTE))
    if logger is not None:
        logger.log_metrics(stats, step=frames)
    log_video_file(logger, "eval/video", video, frames)
    return stats


INIT_FIELDS = ("image.width", "image.height")
"""What a run started from another robot's weights (`init_from`) must share with it: the image size its views'
shapes follow (its views may be fewer: they grow into this run's; its head's parameters must fit this run's, a
ReLU head's those of a leaky one)."""


def init_weights(cfg: DictConfig, actor: TensorDictSequential) -> None:
    """Start `actor`'s Q-network from the robot `init_from` names (a training checkpoint or a policy file),
    checked against this run's image size and head parameters; a robot of fewer views grows into this run's (the
    new views' inputs start at zero weight, `D3QNI2.load_grown`). The optimizer, replay and counters start afresh."""
    robot = load_robot(cfg.init_from, with_fcrno2=False)  # its perception is this run's own business
    theirs_all = OmegaConf.create(robot.config)
    for key in INIT_FIELDS:
        theirs, mine = OmegaConf.select(theirs_all, key), OmegaConf.select(cfg, key)
        if theirs != mine:
            raise CheckpointError(
                f"{cfg.init_from}: field 'config.{key}' is {theirs!r}, but this run's {key} is "
                f"{mine!r}: init_from needs a robot of the same Q-network shapes"
            )
    views, mine = list(theirs_all.model.views), list(cfg.model.views)
    if not set(views) <= set(mine):
        raise CheckpointError(
            f"{cfg.init_from}: field 'config.model.views' is {views}, but this run's model.views "
            f"is {mine}: init_from needs a robot whose views this run's include"
        )
    name, qnet = next((n, m) for n, m in actor.named_modules() if isinstance(m, D3QNI2))
    try:
        qnet.load_grown({k[len(name) + 1 :]: v for k, v in robot.actor.items() if k.startswith(f"{name}.")}, views)
    except (RuntimeError, KeyError) as err:
        raise CheckpointError(f"{cfg.init_from}: field 'actor' does not fit this run's Q-network ({err})") from err


def keep_snapshot(out: Path, episodes: int) -> Path:
    """A copy of the run's checkpoint as `snapshots/checkpoint_<episodes>.pt`, written atomically."""
    path = out / "snapshots" / f"checkpoint_{episodes:05d}.pt"
    path.parent.mkdir(exist_ok=True)
    return atomic_write(path, lambda tmp: shutil.copyfile(out / "checkpoint.pt", tmp))


def set_drivers(explore: RandomWarmup | Teacher, cfg: DictConfig, episodes: int) -> None:
    """Who drives the training envs after `episodes` episodes: random actions for the first `random_episodes`, then
    the teacher (if any) in every episode of the next `demonstrations.episodes` and in a `demonstrations.share` of
    the rest, the epsilon-greedy network in the others."""
    teaching = isinstance(explore, Teacher)
    warmup = explore.policy if teaching else explore
    warmup.set_active(episodes < cfg.random_episodes)
    if teaching:
        d, taught = cfg.demonstrations, episodes - cfg.random_episodes
        explore.set_share(0.0 if taught < 0 else 1.0 if taught < d.episodes else d.share)


def mean_losses(losses: list[dict]) -> dict:
    """The mean of each loss part over a batch's updates; `loss` NaN when there were none yet."""
    if not losses:
        return {"loss": float("nan")}
    return {key: float(np.mean([step[key] for step in losses])) for key in losses[0]}


def gradient_step(
    replay, loss_module, optimizer: torch.optim.Optimizer, target, device: torch.device, mirror: bool = False
) -> dict:
    """One double-DQN update on a sampled batch (half of it mirrored with `mirror`): loss, Adam step, new priorities
    (prioritized replay), target update; returns the loss and, with demonstrations, its margin part
    (`loss_margin`)."""
    sample = replay.sample()
    sample = (mirror_half(sample) if mirror else sample).to(device)
    out = loss_module(sample)
    loss = out["loss"]
    optimizer.zero_grad(set_to_none=True)
    loss.backward()
    optimizer.step()
    replay.update_tensordict_priority(sample)  # a uniform buffer ignores it
    target.step()
    return {key: float(out[key].detach()) for key in ("loss", "loss_margin") if key in out.keys()}


def pretrain(
    replay, loss_module, optimizer: torch.optim.Optimizer, target, device: torch.device, steps: int, mirror: bool
) -> dict:
    """DQfD's pre-training phase (Hester et al. 2018, Sec. 3): `steps` updates on the replay, then holding the
    teacher's episodes (and any random ones before them), before the network drives; their mean loss parts, under
    `pretrain_` names, and their number."""
    losses = [
        gradient_step(replay, loss_module, optimizer, target, device, mirror)
        for _ in tqdm(range(steps), desc="pre-training on the teacher's episodes", unit="update", leave=False)
    ]
    return {"pretrain_updates": steps, **{f"pretrain_{k}": v for k, v in mean_losses(losses).items()}}


def train_d3qn(cfg: DictConfig) -> dict:
    """Train D3QNI2 by `cfg`; returns the per-episode history and the wall time.

    Every `checkpoint.every` episodes an atomic checkpoint holds the networks (online and target),
    optimizer, counters, epsilon, every RNG state and the logger run (and, when `checkpoint.replay`,
    names the replay buffer saved beside it); `resume=true` continues from it, and with the replay
    saved and one collector frame per batch a killed and resumed run repeats an uninterrupted one. With
    `collector.backend=ray` or `async` the envs live in the collectors' processes: a resume restores the learner
    (networks, optimizer, counters, RNGs) and those envs start again from their seeds.
    """
    check_config(cfg, SOURCE)
    check_collector(cfg)
    check_demonstrations(cfg)
    check_coverage(cfg)
    out = Path(cfg.out)
    path = out / "checkpoint.pt"
    refuse_overwrite(path, cfg.resume)
    device = pick_device(cfg.device)
    set_threads(cfg.threads)
    OmegaConf.set_struct(cfg, False)
    cfg.device_resolved = str(device)
    state = _load_resume(path, cfg) if cfg.resume else None
    seed_everything(cfg.seed)
    fcrno2 = load_perception_model(cfg.perception, device)
    env = env_from_config(cfg, fcrno2, workers=cfg.collector.workers) if cfg.collector.backend == "local" else None
    eval_env = env_from_config(cfg, fcrno2, world=cfg.world)
    try:
        with interruptible("stopping at the end of this batch, with a checkpoint") as interrupted:
            return _train(cfg, out, state, device, env, eval_env, model_image_size(cfg, fcrno2), interrupted)
    finally:
        for opened in (env, eval_env):
            if opened is not None:
                opened.close(raise_if_closed=False)


def _train(
    cfg: DictConfig,
    out: Path,
    state: dict | None,
    device: torch.device,
    env: TransformedEnv | None,
    eval_env: TransformedEnv,
    image_size: tuple[int, int],
    interrupted: Callable[[], bool],
) -> dict:
    # --- components: the Q-network, exploration, loss, target updates, optimizer
    specs = env if env is not None else eval_env  # remote collectors' envs have the eval env's specs
    actor = make_model(specs, cfg.model.views, cfg.model.head, image_size).to(device)
    actor(specs.reset().to(device))
    if cfg.init_from and state is None:
        init_weights(cfg, actor)  # before make_loss: the target network starts as a copy
    e, demos = cfg.exploration, cfg.demonstrations
    camera = (cfg.image.height, cfg.image.width)
    explore, egreedy = make_exploration(
        actor, specs, e.eps_init, e.eps_end, e.annealing_steps, cfg.reflex, cfg.seed, demos.teacher, camera, demos.label
    )
    loss_module, target = make_loss(actor, specs, cfg.gamma, cfg.loss.function, cfg.target, demos)
    optimizer = torch.optim.Adam(loss_module.parameters(), lr=cfg.optim.lr, fused=True)

    # --- replay, and a resumed run's state restored into all of the above
    replay = replay_from_config(cfg, out)
    keys = replay_keys(cfg.model.views, demos.teacher != "none")
    progress = Progress()
    if state is not None:
        progress = _restore(state, out, loss_module, optimizer, egreedy, (env, eval_env), replay)
    episodes, frames, updates, seconds = progress.episodes, progress.frames, progress.updates, progress.seconds
    history, machines = progress.history, progress.machines

    # --- logger and collector
    logger = make_logger(
        cfg.logger.backend,
        out,
        cfg.logger.name,
        cfg.logger.project,
        cfg.logger.mode,
        state=progress.logger_state,
        config=OmegaConf.to_container(cfg, resolve=True),
        resume_step=frames if state is not None else None,
    )
    collector = collector_from_config(
        cfg, env, explore, device
    )  # endless: the loop stops it (episodes, frames, minutes)
    if state is not None:  # after the collector's start-up reset, which replays the saved episode start
        set_rng_states(state["rng"])
    machines = with_machine(machines, describe_machine(device), episodes)
    bar = tqdm(total=cfg.episodes, initial=episodes, desc="episodes", unit="ep")
    began, start_frames, losses = time.perf_counter(), frames, []

    # --- checkpoints: everything a resume needs, atomically

    def trained_seconds() -> float:
        return seconds + time.perf_counter() - began

    def budget_spent() -> bool:  # `budget_minutes` over all the run's starts; a resume past it trains no more
        return bool(cfg.budget_minutes) and trained_seconds() >= 60 * cfg.budget_minutes

    def save() -> None:
        _checkpoint(
            cfg,
            out,
            actor,
            loss_module,
            optimizer,
            egreedy,
            (env, eval_env),
            replay,
            logger,
            history,
            {
                "episodes": episodes,
                "frames": frames,
                "updates": updates,
                "seconds": trained_seconds(),
                "machines": machines,
            },
        )

    # --- the loop: collect, store, learn, record each ended episode, evaluate and checkpoint on schedule
    set_drivers(explore, cfg, episodes)
    for batches, batch in enumerate(() if budget_spent() else collector, start=1):
        store(replay, batch, keys)
        frames += batch.numel()
        egreedy.step(batch.numel())
        if len(replay) >= cfg.optim.batch_size and episodes >= cfg.learn_after_episodes:
            for _ in range(cfg.optim.updates_per_batch):
                losses.append(gradient_step(replay, loss_module, optimizer, target, device, cfg.optim.mirror))
                updates += 1
        update_weights(collector, explore, batches, cfg.collector.backend, cfg.collector.weight_update_interval)
        ended = episode_records(batch)[: cfg.episodes - episodes]
        for record in ended:  # episodes that end in one batch share its updates' mean loss (NaN: none yet)
            episodes += 1
            record.update(
                episode=episodes,
                frames=frames,
                epsilon=float(egreedy.eps),
                updates=updates,
                **mean_losses(losses),
                steps_per_second=(frames - start_frames) / (time.perf_counter() - began),
                minutes=trained_seconds() / 60,
            )
            if demos.pretrain and episodes == cfg.random_episodes + demos.episodes:
                record.update(
                    pretrain(replay, loss_module, optimizer, target, device, demos.pretrain, cfg.optim.mirror)
                )
                updates += demos.pretrain
            history.append(record)
            set_drivers(explore, cfg, episodes)
            bar.update(1)
            bar.set_postfix(reward=f"{record['reward']:.2f}", dirt=record["dirt_visited"])
            if logger is not None:
                logger.log_metrics(
                    {
                        f"train/{k}": v
                        for k, v in record.items()
                        if k != "frames" and not (k == "loss" and math.isnan(v))
                    },
                    step=frames,
                )
            if cfg.eval.every and episodes % cfg.eval.every == 0:
                _log_evaluation(logger, out, eval_env, actor, episodes, frames)
            kept = cfg.checkpoint.keep and episodes % cfg.checkpoint.keep == 0
            if kept or episodes % cfg.checkpoint.every == 0 or episodes == cfg.episodes:
                save()
            if kept:
                keep_snapshot(out, episodes)
        if ended:
            losses = []
        if episodes >= cfg.episodes:
            break
        out_of_time = cfg.max_minutes and time.perf_counter() - began > 60 * cfg.max_minutes
        # a budget or Ctrl-C ends it: a last checkpoint
        if interrupted() or out_of_time or budget_spent() or (cfg.max_frames and frames >= cfg.max_frames):
            save()
            break
    wall = time.perf_counter() - began
    collector.shutdown()
    bar.close()
    if logger is not None:
        logger.close()
    return {
        "history": history,
        "wall_seconds": wall,
        "total_seconds": seconds + wall,
        "episodes": episodes,
        "frames": frames,
        "interrupted": interrupted(),
    }


@dataclass
class Progress:
    """A run's counters and records so far: none for a new run, a checkpoint's for a resumed one."""

    episodes: int = 0
    frames: int = 0
    updates: int = 0
    seconds: float = 0.0
    history: list = field(default_factory=list)
    logger_state: dict | None = None
    machines: list = field(default_factory=list)


def _restore(state: dict, out: Path, loss_module, optimizer, egreedy, envs: tuple, replay) -> Progress:
    """Load a resumed run's checkpoint `state` into its loss (online and target networks), optimizer, exploration,
    envs (training, a list of every worker's, and evaluation) and replay; its counters and records."""
    loss_module.load_state_dict(state["loss"])
    optimizer.load_state_dict(state["optimizer"])
    egreedy.load_state_dict(state["egreedy"])
    env, eval_env = envs
    if env is not None:
        env.base_env.load_resume_state(state["rng"]["env"])  # a list: each worker takes its own
    eval_env.base_env.load_resume_state(state["rng"]["eval_env"])
    load_replay(replay, out, out / "checkpoint.pt", state.get("replay"))
    counters = state["counters"]
    return Progress(
        counters["episodes"],
        counters["frames"],
        counters["updates"],
        counters.get("seconds", 0.0),
        list(state["history"]),
        state.get("logger"),
        list(counters.get("machines", [])),
    )


def with_machine(machines: list[dict], machine: str, episodes: int) -> list[dict]:
    """The machines a run trained on, each with the episode count it started from: this start's appended
    unless the run was last on the same machine (a resume elsewhere adds one, so mixed minutes are named)."""
    if machines and machines[-1]["machine"] == machine:
        return machines
    return [*machines, {"machine": machine, "from_episode": episodes}]


def training_summary(result: dict) -> dict:
    """Episodes, frames, wall time and the reward curve's start and end (mean of the first/last 50 episodes)."""
    return {
        "episodes": result["episodes"],
        "frames": result["frames"],
        "wall_minutes_this_run": result["wall_seconds"] / 60,
        "training_minutes_total": result["total_seconds"] / 60,
        **reward_ends(result["history"]),
    }


REQUIRED = (
    "config",
    "loss",
    "optimizer",
    "egreedy",
    "history",
    "counters.episodes",
    "counters.frames",
    "counters.updates",
    "rng.torch",
    "rng.numpy",
    "rng.python",
    "rng.env",
    "rng.eval_env",
)
MAY_CHANGE = (
    "episodes",
    "max_frames",
    "max_minutes",
    "budget_minutes",
    "eval",
    "checkpoint.every",
    "checkpoint.keep",
    "logger",
    "device",
    "device_resolved",
    "resume",
    "out",
    "threads",
    "collector.sub_threads",
    "ray",
)
"""Settings a resume may set anew; every other one must be the run's own (shapes, rewards, schedules)."""
ADDED = {
    "init_from": None,
    "budget_minutes": None,
    "stuck": {"steps": 0, "distance": 1.0},
    "collector": {"sub_threads": 1},
    "checkpoint": {"keep": 0},
    "n_steps": 1,
    "demonstrations": {
        "teacher": "none",
        "episodes": 0,
        "share": 0.0,
        "margin": 0.8,
        "weight": 1.0,
        "td_weight": 1.0,
        "pretrain": 0,
        "label": "taught",
    },
}
"""Settings newer than some checkpoints, at the value those runs had (they resume with it)."""


def _load_resume(path: Path, cfg: DictConfig) -> dict:
    """The checkpoint to resume, checked field by field and against the settings asked for now."""
    state = load_checkpoint(path, CHECKPOINT_KIND, REQUIRED)
    check_same_config(path, state["config"], OmegaConf.to_container(cfg, resolve=True), MAY_CHANGE, ADDED)
    return state


def load_replay(replay, out: Path, path: Path, saved: dict | None) -> None:
    """Load the replay buffer the checkpoint names, and check that it is the one saved with it."""
    if saved is None:
        return
    folder = out / saved["dir"]
    if not folder.is_dir():
        raise CheckpointError(
            f"{path}: field 'replay.dir' names {folder}, which is missing; restore that folder "
            f"or start a new run in another out"
        )
    try:
        replay.loads(str(folder))
    except Exception as err:
        raise CheckpointError(f"{folder}: cannot load the replay buffer saved with {path} ({err})") from err
    if len(replay) != saved["length"]:
        raise CheckpointError(
            f"{folder}: holds {len(replay)} transitions, but {path} field 'replay.length' says "
            f"{saved['length']}: the two were not saved together"
        )


def _save_replay(replay, out: Path) -> dict:
    """Dump the replay buffer into a new folder of its own (a temp name, then a rename)."""
    folder = atomic_write_dir(out / f"replay_state-{secrets.token_hex(4)}", lambda tmp: replay.dumps(str(tmp)))
    return {"dir": folder.name, "length": len(replay)}


def _checkpoint(
    cfg: DictConfig, out: Path, actor, loss_module, optimizer, egreedy, envs, replay, logger, history, counters: dict
) -> None:
    """Write the replay buffer (when asked) and then the checkpoint that names it; only then remove the
    older buffers. A kill at any moment leaves a checkpoint and the buffer saved with it."""
    saved = _save_replay(replay, out) if cfg.checkpoint.replay else None
    env, eval_env = envs
    save_checkpoint(
        out / "checkpoint.pt",
        {
            "kind": CHECKPOINT_KIND,
            "config": OmegaConf.to_container(cfg, resolve=True),
            "actor": actor.state_dict(),
            "loss": loss_module.state_dict(),
            "optimizer": optimizer.state_dict(),
            "egreedy": egreedy.state_dict(),
            "counters": counters,
            "rng": {**rng_states(), "env": env_states(env), "eval_env": eval_env.base_env.resume_state()},
            "logger": logger.state_dict() if logger is not None else None,
            "history": history,
            "replay": saved,
        },
    )
    for old in out.glob("*replay_state*"):
        if saved is None or old.name != saved["dir"]:
            shutil.rmtree(old, ignore_errors=True)
