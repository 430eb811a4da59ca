"""The D3QNI2 training loop (Sections III-G, IV-D): collect a frame, store it, take a double-DQN step.

Readable top to bottom in `train_d3qn`; the parts come from `cleannav.d3qn_setup`.
"""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from torchrl.collectors import Collector
from torchrl.envs import ExplorationType, TransformedEnv, set_exploration_type
from tqdm import tqdm

from cleannav.checkpoint import load_checkpoint, refuse_overwrite, save_checkpoint
from cleannav.config_ranges import Range, check_ranges
from cleannav.d3qn_setup import make_env, make_exploration, make_loss, make_model, make_replay, replay_keys
from cleannav.fcrn_training import pick_device
from cleannav.io import atomic_write
from cleannav.loggers import log_image, log_video_file, make_logger
from cleannav.perception import load_perception_model
from cleannav.route_map import draw_route_map, route_from_rollout

CHECKPOINT_KIND = "d3qni2"
CONFIG_SOURCE = "recipes/config/train_d3qn.yaml (with its overrides)"
COUNT, POSITIVE, FRACTION = Range(1, integer=True), Range(0, open_low=True), Range(0, 1)
RANGES = {"episodes": COUNT, "max_frames": Range(1, integer=True, optional=True),
          "max_minutes": Range(0, open_low=True, optional=True), "random_episodes": Range(0, integer=True),
          "learn_after_episodes": Range(0, integer=True), "max_episode_steps": COUNT,
          "gamma": Range(0, 1, open_low=True), "optim.lr": POSITIVE, "optim.batch_size": COUNT,
          "optim.updates_per_batch": COUNT, "collector.frames_per_batch": COUNT, "replay.capacity": COUNT,
          "replay.alpha": Range(0), "replay.beta": FRACTION, "exploration.eps_init": FRACTION,
          "exploration.eps_end": FRACTION, "exploration.annealing_steps": COUNT,
          "target.tau": Range(0, 1, open_low=True), "target.hard_interval": COUNT,
          "eval.every": Range(0, integer=True), "checkpoint.every": COUNT}


def episode_video(rollout: TensorDictBase) -> np.ndarray:
    """Frames (T, H, 3W, 3) uint8 of RGB | depth | dirt (the dirt crop sits at the bottom, as seen)."""
    rgb = rollout["next", "pixels"].numpy()
    t, h, w, _ = rgb.shape
    depth = rollout["next", "depth"][:, 0].numpy()
    depth = cv2.applyColorMap(depth.reshape(-1, depth.shape[-1]), cv2.COLORMAP_VIRIDIS)[..., ::-1]
    depth = depth.reshape(t, *rollout["next", "depth"].shape[-2:], 3)
    depth = np.stack([cv2.resize(d, (w, h), interpolation=cv2.INTER_NEAREST) for d in depth])
    dirt = np.zeros((t, h, w, 3), np.uint8)
    crop = rollout["next", "dirt"][:, 0].numpy()
    dirt[:, h - crop.shape[1]:, :, :] = np.stack([cv2.resize(c, (w, crop.shape[1])) for c in crop])[..., None]
    return np.concatenate([rgb, depth, dirt], axis=2)


def save_video(path: Path, frames: np.ndarray, fps: int = 5) -> Path:
    """Write RGB frames as an MP4 (OpenCV's mp4v), atomically."""
    def write(tmp: Path) -> None:
        target = tmp.with_name(tmp.name + ".mp4")  # OpenCV picks the container by the extension
        writer = cv2.VideoWriter(str(target), cv2.VideoWriter_fourcc(*"mp4v"), fps, frames.shape[2:0:-1])
        for frame in frames:
            writer.write(np.ascontiguousarray(frame[..., ::-1]))
        writer.release()
        target.replace(tmp)
    return atomic_write(path, write)


class EpisodeTracker:
    """Sums reward and length over collector batches; `add` returns a record per episode that ended."""

    def __init__(self) -> None:
        self.reward, self.length, self.dirt_start = 0.0, 0, None

    def add(self, batch: TensorDictBase) -> list[dict]:
        flat = batch.reshape(-1)
        columns = zip(*(flat.get(key).reshape(-1).tolist() for key in
                        (("next", "reward"), ("next", "done"), "dirt_left", ("next", "dirt_left"), ("next", "bumps"))))
        ended = []
        for reward, done, dirt_left, dirt_next, bumps in columns:
            self.reward, self.length = self.reward + reward, self.length + 1
            self.dirt_start = dirt_left if self.dirt_start is None else self.dirt_start
            if done:
                ended.append({"reward": self.reward, "length": self.length,
                              "dirt_visited": self.dirt_start - dirt_next, "bumps": bumps})
                self.reward, self.length, self.dirt_start = 0.0, 0, None
        return ended


@torch.no_grad()
def greedy_episode(env: TransformedEnv, actor) -> TensorDictBase:
    """One greedy episode (the env's rules end it)."""
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        return env.rollout(env.base_env.max_steps, actor)


def _log_evaluation(logger, out: Path, env: TransformedEnv, actor, episode: int, frames: int) -> dict:
    rollout = greedy_episode(env, actor)
    poses, bumps = route_from_rollout(rollout)
    last = rollout[-1]["next"]
    stats = {"eval/reward": float(rollout["next", "reward"].sum()), "eval/length": len(rollout),
             "eval/dirt_visited": len(env.base_env.world.dirt) - int(last["dirt_left"])}
    log_image(logger, out, "eval/route", draw_route_map(env.base_env.world, poses, bumps)[..., ::-1], frames)
    video = save_video(out / "videos" / f"eval_{episode:05d}.mp4", episode_video(rollout))
    if logger is not None:
        logger.log_metrics(stats, step=frames)
    log_video_file(logger, "eval/video", video, frames)
    return stats


def train_d3qn(cfg: DictConfig) -> dict:
    """Train D3QNI2 by `cfg`; returns the per-episode history and the wall time.

    Every `checkpoint.every` episodes an atomic checkpoint holds the networks (online and target),
    optimizer, counters, epsilon, RNG states and logger run (and the replay buffer when
    `checkpoint.replay`); `resume=true` continues from it.
    """
    check_ranges(cfg, CONFIG_SOURCE, RANGES)
    out = Path(cfg.out)
    path = out / "checkpoint.pt"
    refuse_overwrite(path, cfg.resume)
    device = pick_device(cfg.device)
    OmegaConf.set_struct(cfg, False)
    cfg.device_resolved = str(device)
    torch.manual_seed(cfg.seed)
    fcrno2 = load_perception_model(cfg.perception, cfg.fcrno2_checkpoint, device)
    env = make_env(cfg, fcrno2)
    actor = make_model(cfg, env).to(device)
    actor(env.reset().to(device))
    explore, egreedy = make_exploration(cfg, actor, env)
    loss_module, target = make_loss(cfg, actor, env)
    optimizer = torch.optim.Adam(loss_module.parameters(), lr=cfg.optim.lr, fused=True)
    replay = make_replay(cfg, out)
    keys = replay_keys(cfg)
    episodes, frames, updates, seconds, history, logger_state = 0, 0, 0, 0.0, [], None
    if cfg.resume:
        state = load_checkpoint(path, CHECKPOINT_KIND, ("loss", "optimizer", "egreedy", "counters", "rng", "history"))
        loss_module.load_state_dict(state["loss"])
        optimizer.load_state_dict(state["optimizer"])
        egreedy.load_state_dict(state["egreedy"])
        episodes, frames, updates = (state["counters"][k] for k in ("episodes", "frames", "updates"))
        seconds = state["counters"].get("seconds", 0.0)
        history, logger_state = list(state["history"]), state.get("logger")
        torch.set_rng_state(state["rng"]["torch"])
        env.base_env.set_rng_state(state["rng"]["env"], episodes)
        if state.get("replay_saved") and (out / "replay_state").exists():
            replay.loads(str(out / "replay_state"))
    logger = make_logger(cfg.logger.backend, out, cfg.logger.name, cfg.logger.project, cfg.logger.mode,
                         state=logger_state, config=OmegaConf.to_container(cfg, resolve=True))
    eval_env = make_env(cfg, fcrno2, world=cfg.world)
    total = cfg.max_frames - frames if cfg.max_frames else -1
    collector = Collector(env, explore, frames_per_batch=cfg.collector.frames_per_batch, total_frames=total,
                          device=device, exploration_type=ExplorationType.RANDOM,
                          auto_register_policy_transforms=True)
    bar = tqdm(total=cfg.episodes, initial=episodes, desc="episodes", unit="ep")
    began, start_frames, losses, tracker = time.perf_counter(), frames, [], EpisodeTracker()

    def trained_seconds() -> float:
        return seconds + time.perf_counter() - began

    def save() -> None:
        _checkpoint(cfg, out, actor, loss_module, optimizer, egreedy, env, replay, logger, history,
                    {"episodes": episodes, "frames": frames, "updates": updates, "seconds": trained_seconds()})

    explore.active = episodes < cfg.random_episodes
    for batch in collector:
        replay.extend(batch.select(*keys).reshape(-1).cpu())
        frames += batch.numel()
        egreedy.step(batch.numel())
        if len(replay) >= cfg.optim.batch_size and episodes >= cfg.learn_after_episodes:
            for _ in range(cfg.optim.updates_per_batch):
                sample = replay.sample().to(device)
                loss = loss_module(sample)["loss"]
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                optimizer.step()
                replay.update_tensordict_priority(sample)
                target.step()
                updates += 1
                losses.append(float(loss.detach()))
        for record in tracker.add(batch):
            episodes += 1
            record.update(episode=episodes, frames=frames, epsilon=float(egreedy.eps), updates=updates,
                          loss=float(np.mean(losses)) if losses else float("nan"),
                          steps_per_second=(frames - start_frames) / (time.perf_counter() - began),
                          minutes=trained_seconds() / 60)
            history.append(record)
            losses = []
            explore.active = episodes < cfg.random_episodes
            bar.update(1)
            bar.set_postfix(reward=f"{record['reward']:.2f}", dirt=record["dirt_visited"])
            if logger is not None:
                logger.log_metrics({f"train/{k}": v for k, v in record.items() if k != "frames"}, step=frames)
            if cfg.eval.every and episodes % cfg.eval.every == 0:
                _log_evaluation(logger, out, eval_env, actor, episodes, frames)
            if episodes % cfg.checkpoint.every == 0 or episodes >= cfg.episodes:
                save()
        if episodes >= cfg.episodes:
            break
        if cfg.max_minutes and time.perf_counter() - began > 60 * cfg.max_minutes:
            save()
            break
    collector.shutdown()
    bar.close()
    wall = time.perf_counter() - began
    if logger is not None:
        logger.close()
    return {"history": history, "wall_seconds": wall, "total_seconds": seconds + wall, "episodes": episodes,
            "frames": frames}


def summarize(result: dict) -> dict:
    """Episodes, frames, wall time and the reward curve's start and end (mean of the first/last 50 episodes)."""
    rewards = [h["reward"] for h in result["history"]]
    return {"episodes": result["episodes"], "frames": result["frames"],
            "wall_minutes_this_run": result["wall_seconds"] / 60,
            "training_minutes_total": result["total_seconds"] / 60,
            "reward_first_50": float(np.mean(rewards[:50])) if rewards else float("nan"),
            "reward_last_50": float(np.mean(rewards[-50:])) if rewards else float("nan")}


def _checkpoint(cfg: DictConfig, out: Path, actor, loss_module, optimizer, egreedy, env, replay, logger, history,
                counters: dict) -> None:
    if cfg.checkpoint.replay:
        replay.dumps(str(out / "replay_state"))
    save_checkpoint(out / "checkpoint.pt", {
        "kind": CHECKPOINT_KIND, "config": OmegaConf.to_container(cfg, resolve=True),
        "actor": actor.state_dict(), "loss": loss_module.state_dict(),
        "optimizer": optimizer.state_dict(), "egreedy": egreedy.state_dict(), "counters": counters,
        "rng": {"torch": torch.get_rng_state(), "env": env.base_env.rng_state()},
        "logger": logger.state_dict() if logger is not None else None, "history": history,
        "replay_saved": bool(cfg.checkpoint.replay),
    })
