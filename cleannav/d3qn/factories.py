"""Factories for D3QNI2 training (TorchRL's dqn recipe layout): `make_env`, `make_model`, `make_exploration`,
`make_loss`, `make_replay` and `make_collector`, each taking explicit arguments; `env_from_config` and
`collector_envs` read the recipe config (recipes/config/train_d3qn.yaml) for the env and the collector's envs."""

from __future__ import annotations

import dataclasses
import functools
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase, TensorDictSequential
from torchrl.collectors import AsyncCollector, Collector
from torchrl.data import (
    LazyMemmapStorage,
    LazyTensorStorage,
    RandomSampler,
    TensorDictPrioritizedReplayBuffer,
    TensorDictReplayBuffer,
)
from torchrl.envs import EnvBase, ExplorationType, ParallelEnv, RewardSum, StepCounter, TransformedEnv
from torchrl.modules import EGreedyModule, QValueModule
from torchrl.objectives import DQNLoss, HardUpdate, SoftUpdate
from torchrl.weight_update import SharedMemWeightSyncScheme

from cleannav.d3qn.demonstrations import DEMO_KEY, EXPERT_KEY, DQfDLoss, Teacher
from cleannav.d3qn.replay import FrameStackReplay, time_major
from cleannav.navigation.map_view import CoverageReward, OwnMapView
from cleannav.navigation.reflexes import BumperTurn
from cleannav.perception import BYTE_SCALES, Perception, load_perception_model, perception_size
from cleannav.processes import leave_interrupts_to_parent, worker_context
from envs import Camera, CleaningEnv, LayoutSchedule, Rules, World, make_reward
from envs.reward import StepRecord
from envs.stuck import StuckRule
from modules.d3qn import D3QNI2, IMAGE_SIZE, VIEWS

REPLAY_KEYS = ["action", ("next", "reward"), ("next", "done"), ("next", "terminated"), ("next", "truncated")]


WORKER_SEED_STRIDE = 1_000_003
"""Worker i's env is seeded `seed + i * WORKER_SEED_STRIDE` (worker 0: `seed`, as one env is)."""


def make_env(
    world: str | World,
    camera: Camera,
    rules: Rules,
    reward: Callable[[StepRecord], float],
    perception: Perception,
    layout: LayoutSchedule | None = None,
    seed: int = 0,
    workers: int = 1,
    worker: int = 0,
    coverage: float = 0.0,
) -> TransformedEnv:
    """The CleaningEnv of `world`, `camera`, `rules` and `reward` with `perception`'s chain on top (and with
    `coverage` > 0 its `CoverageReward`), then TorchRL's `RewardSum` and `StepCounter` for the per-episode reward
    and length.

    `workers` > 1: TorchRL's `ParallelEnv` of that many CleaningEnvs, one process each (their renders run side
    by side, each with its own copy of `layout` and worker i seeded `seed + i * WORKER_SEED_STRIDE`); the chain
    runs here on the batch of all workers, so FCRNO2 and the Q-network see one batch a step. One env is worker
    `worker` (a remote collector's).
    """

    def cleaning_env(i: int) -> CleaningEnv:
        return CleaningEnv(world, camera, rules, reward, layout, seed + i * WORKER_SEED_STRIDE, worker=i)

    def worker_env(i: int) -> CleaningEnv:  # in a ParallelEnv worker: Ctrl-C stops the run from this process
        leave_interrupts_to_parent()
        return cleaning_env(i)

    # ParallelEnv would drop this process to max(1, threads - workers) torch threads; FCRNO2 and the gradient
    # step run here, so it keeps its own
    base = (
        cleaning_env(worker)
        if workers == 1
        else ParallelEnv(
            workers,
            [functools.partial(worker_env, i) for i in range(workers)],
            num_threads=torch.get_num_threads(),
            mp_start_method=worker_context(__name__).get_start_method(),
        )
    )
    return perceiving(base, perception, camera, coverage)


def perceiving(base: EnvBase, perception: Perception, camera: Camera, coverage: float = 0.0) -> TransformedEnv:
    """`base` (one CleaningEnv or a batch of them) under `perception`'s chain for `camera`, the `map` view's own
    map where its views have it (and `coverage` > 0: the reward for the floor it newly explores), then TorchRL's
    `RewardSum` and `StepCounter`: per-episode statistics, kept per env (the env counts bumps and dirt)."""
    chain = perception.transforms((camera.height, camera.width))
    if "map" in perception.views:
        chain.append(OwnMapView((camera.height, camera.width)))
    if coverage:
        if "map" not in perception.views:
            raise ValueError("coverage: the coverage reward reads the robot's own map; model.views has no 'map'")
        chain.append(CoverageReward(coverage))
    chain.append(RewardSum())
    chain.append(StepCounter())
    return TransformedEnv(base, chain)


def env_from_config(
    cfg: DictConfig,
    fcrno2: torch.nn.Module | None,
    mode: str = "train",
    world: str | World | None = None,
    max_steps: int | None = None,
    workers: int = 1,
    worker: int = 0,
    contact: str | None = None,
    layout_workers: int | None = None,
) -> TransformedEnv:
    """`make_env` for the recipe config (recipes/config/train_d3qn.yaml) in `mode` (`env_settings`)."""
    settings = env_settings(cfg, fcrno2, mode, world, max_steps, contact, layout_workers or workers)
    return make_env(**settings, workers=workers, worker=worker)


def env_settings(
    cfg: DictConfig,
    fcrno2: torch.nn.Module | None,
    mode: str = "train",
    world: str | World | None = None,
    max_steps: int | None = None,
    contact: str | None = None,
    layout_workers: int = 1,
) -> dict:
    """`make_env`'s arguments from the recipe config in `mode`: training's step cap, bump rule, random starts, stuck
    rule and layout schedule (its warm-up shared by `layout_workers` envs, `LayoutSchedule.shared_by`), or an
    evaluation's (`max_steps`, `contact`, the config's world unless `world` is given, no schedule)."""
    ground_truth = cfg.perception.name == "ground_truth"
    rules = Rules(
        mode, max_steps or (cfg.max_episode_steps if mode == "train" else None), contact=contact or cfg.contact
    )
    layout = None
    if mode == "train":
        rules = dataclasses.replace(rules, bump=cfg.bump, random_starts=cfg.random_starts, stuck=StuckRule(**cfg.stuck))
        layout = LayoutSchedule(**cfg.layout).shared_by(layout_workers)
    perception = Perception(
        cfg.perception.name,
        fcrno2,
        cfg.device_resolved,
        cfg.perception.get("precision", "fp32"),
        tuple(cfg.model.views),
    )
    return {
        "world": world or cfg.world,
        "camera": Camera(cfg.image.width, cfg.image.height, depth_gt=ground_truth, dirt_gt=ground_truth),
        "rules": rules,
        "reward": make_reward(**cfg.reward),
        "perception": perception,
        "layout": layout,
        "seed": cfg.seed,
        "coverage": cfg.coverage if mode == "train" else 0.0,
    }


def model_image_size(cfg: DictConfig, fcrno2: torch.nn.Module | None) -> tuple[int, int]:
    """(H, W) of the images the config's perception hands the Q-network: FCRNO2's output size, or the camera's."""
    return perception_size(cfg.perception.name, fcrno2, (cfg.image.height, cfg.image.width))


def make_model(
    env: TransformedEnv, views: list[str], head: str = "dueling", image_size: tuple[int, int] = IMAGE_SIZE
) -> TensorDictSequential:
    """D3QNI2 for `views` and `head` over perception images of (H, W) `image_size` (`model_image_size`), reading
    the views' bytes as perception encodes them, wrapped to write `action_value` and the greedy `action`."""
    qnet = D3QNI2(list(views), head, tuple(image_size), BYTE_SCALES)
    module = TensorDictModule(qnet, in_keys=qnet.in_keys, out_keys=["action_value"])
    return TensorDictSequential(module, QValueModule(spec=env.action_spec_unbatched, action_space="categorical"))


class RandomWarmup(TensorDictModuleBase):
    """Acts uniformly at random while `active` (the paper's first 10 episodes), else runs `policy`.

    `active` is a buffer, so remote collectors receive it with the weights (`collector.backend=ray`).
    """

    def __init__(self, policy: TensorDictModuleBase, spec) -> None:
        super().__init__()
        self.policy, self.action_spec = policy, spec
        self.register_buffer("active", torch.tensor(True))
        self.in_keys, self.out_keys = policy.in_keys, policy.out_keys

    def set_active(self, active: bool) -> None:
        self.active.fill_(active)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        if self.active:
            return td.set("action", self.action_spec.rand(td.batch_size))
        return self.policy(td)


class BumperReflex(TensorDictModuleBase):
    """`policy`, with `BumperTurn` taking the wheels of each robot in the batch from its bumper press until its
    turn is done (`reflex: turn` in training): the action it sets is the one the env executes and the replay
    stores, so the off-policy DQN learns its Q-values as any other (the robot learns what follows a turn).
    Its own generator, seeded from the run's seed, draws the turns."""

    def __init__(self, policy: TensorDictModuleBase, seed: int) -> None:
        super().__init__()
        self.policy, self.turn = policy, BumperTurn(np.random.default_rng(seed))
        self.in_keys, self.out_keys = [*policy.in_keys, "contact_steps", "velocity"], policy.out_keys

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        td = self.policy(td)
        actions = torch.from_numpy(
            self.turn.actions(
                td["contact_steps"].reshape(-1).cpu().numpy(), td["velocity"].reshape(-1, 2).cpu().numpy()
            )
        )
        action = td["action"]
        turning = (actions >= 0).reshape(action.shape).to(action.device)
        return td.set("action", torch.where(turning, actions.reshape(action.shape).to(action), action))


def make_exploration(
    actor: TensorDictSequential,
    env: TransformedEnv,
    eps_init: float,
    eps_end: float,
    annealing_steps: int,
    reflex: str = "none",
    seed: int = 0,
    teacher: str = "none",
    camera: tuple[int, int] = IMAGE_SIZE,
    label: str = "taught",
) -> tuple[RandomWarmup | Teacher, EGreedyModule]:
    """Random warm-up episodes, then epsilon-greedy annealed linearly from `eps_init` to `eps_end` over
    `annealing_steps` (Xie: 0.1 -> 0.0001 over 20,000), with `reflex="turn"` the bumper turn over the epsilon-greedy
    policy (`BumperReflex`, its turns drawn from `seed`; warm-up stays random). A `teacher` (`TEACHERS`, for a
    camera of (H, W) `camera`) overrules all of them while it is active (`Teacher`, seeded from `seed`), and labels
    the steps `label` says."""
    greedy = EGreedyModule(
        env.action_spec_unbatched, eps_init=eps_init, eps_end=eps_end, annealing_num_steps=annealing_steps
    )
    explore = TensorDictSequential(actor, greedy)
    if reflex == "turn":
        explore = BumperReflex(explore, seed)
    warmup = RandomWarmup(explore, env.action_spec_unbatched)
    return (warmup if teacher == "none" else Teacher(warmup, teacher, camera, seed, label)), greedy


def make_loss(
    actor: TensorDictSequential,
    env: TransformedEnv,
    gamma: float,
    loss_function: str,
    target: DictConfig,
    demonstrations: DictConfig | None = None,
) -> tuple[DQNLoss | DQfDLoss, object]:
    """Double DQN loss (`loss_function`, discount `gamma`) with a delayed target, and the `target` group's updater:
    soft (its `tau`) or hard (every `interval` updates). With a teacher in `demonstrations`, DQfD's margin loss on
    its steps joins it (`DQfDLoss`, its `margin`, `weight` and `td_weight`)."""
    loss = DQNLoss(
        actor, loss_function=loss_function, delay_value=True, double_dqn=True, action_space=env.action_spec_unbatched
    )
    loss.make_value_estimator(gamma=gamma)
    if target.name == "soft":
        updater = SoftUpdate(loss, eps=1.0 - target.tau)
    elif target.name == "hard":
        updater = HardUpdate(loss, value_network_update_interval=target.interval)
    else:
        raise ValueError(f"target.name: expected 'soft' or 'hard', got {target.name!r}")
    if demonstrations is not None and demonstrations.teacher != "none":
        return DQfDLoss(loss, demonstrations.margin, demonstrations.weight, demonstrations.td_weight), updater
    return loss, updater


BACKENDS = ("local", "async", "ray")
RAY_EXTRA = "pip install -e '.[distributed]'"


def make_collector(
    backend: str,
    envs: TransformedEnv | Callable[[], TransformedEnv] | list[Callable[[], TransformedEnv]],
    policy: TensorDictModuleBase,
    frames_per_batch: int,
    device: torch.device,
    sub_threads: int = 1,
    ray: DictConfig | None = None,
):
    """TorchRL's `Collector` over the local env `envs` (one, or a `ParallelEnv` of workers), or with `backend=ray`
    TorchRL's `RayCollector`: one remote collector per env maker in `envs` on a Ray cluster (`ray.address`: `auto`
    or an address joins one; null starts a local one of `ray.num_cpus`), acting with a copy of `policy` whose
    weights the learner sends with `update_weights`. Synchronous: a batch stacks one rollout per remote
    collector, (workers, steps) as a `ParallelEnv` gives it. Both collect until the caller stops (a collector that
    reaches its own frame total closes its envs before the last batch is checkpointed).

    `backend=async`: TorchRL's `AsyncCollector`, the local collector in a process of its own (its env built there
    by the maker `envs`, with `sub_threads` torch threads), so it collects the next batch while this process
    learns on the last one: each batch is collected by the weights of one batch before (`update_at_each_batch`).
    `collector_from_config` gives each backend its `envs` from the recipe config.
    """
    if backend == "local":
        return Collector(
            envs,
            policy,
            frames_per_batch=frames_per_batch,
            total_frames=-1,
            device=device,
            exploration_type=ExplorationType.RANDOM,
            auto_register_policy_transforms=True,
        )
    if backend == "async":
        worker_context(__name__)  # AsyncCollector takes the global start method: its process forks from the server
        return AsyncCollector(
            envs,
            policy,
            frames_per_batch=frames_per_batch,
            total_frames=-1,
            device=device,
            exploration_type=ExplorationType.RANDOM,
            update_at_each_batch=True,
            num_threads=torch.get_num_threads(),
            num_sub_threads=sub_threads,
            # atomic: the collector copies whole weights once a batch, never a half-updated mix
            weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)},
        )
    if backend != "ray":
        raise ValueError(f"collector.backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    RayCollector = ray_collector_class()
    init = {"address": ray.address} if ray.address else {"num_cpus": ray.num_cpus}
    collector = RayCollector(
        envs,
        policy,
        frames_per_batch=frames_per_batch,
        total_frames=float("inf"),  # RayCollector has no "-1: endless" as Collector does
        sync=True,
        collector_class=Collector,
        collector_kwargs={"exploration_type": ExplorationType.RANDOM},
        ray_init_config={**init, "ignore_reinit_error": True, "log_to_driver": False},
        remote_configs={"num_cpus": 1, "memory": ray.memory_gb * 1024**3},
    )
    collector.update_policy_weights_(policy)  # weight sync starts from the learner's policy
    return collector


def ray_collector_class():
    """TorchRL's `RayCollector`, or an ImportError naming the extra that installs Ray."""
    try:
        import ray  # noqa: F401  (RayCollector imports it only when it starts)
        from torchrl.collectors.distributed import RayCollector
    except ImportError as err:
        raise ImportError(f"collector.backend=ray needs Ray: {RAY_EXTRA} ({err})") from err
    return RayCollector


def collector_from_config(cfg: DictConfig, env: TransformedEnv | None, policy: TensorDictModuleBase, device):
    """`make_collector` for the recipe config's `collector` and `ray` groups. It collects from the local `env`;
    under `backend=async` from the training env of `collector.workers`, built in the collector's process; under
    `ray` from one env per remote collector (worker i seeded as the local worker i). Each of those loads its
    FCRNO2 where it runs."""
    c = cfg.collector
    envs = env
    if c.backend in ("async", "ray"):
        plain = _portable(OmegaConf.to_container(cfg, resolve=True))
        envs = (
            functools.partial(async_env, plain)
            if c.backend == "async"
            else [functools.partial(remote_env, plain, i) for i in range(c.workers)]
        )
    return make_collector(c.backend, envs, policy, c.frames_per_batch, device, c.sub_threads, cfg.ray)


def update_weights(collector, policy: TensorDictModuleBase, batches: int, backend: str, interval: int) -> None:
    """Send the learner's policy weights (and buffers: epsilon, the warm-up flag) to the remote collectors every
    `interval` batches under `backend=ray` (TorchRL's weight sync); a local collector shares them already."""
    if backend == "ray" and batches % interval == 0:
        collector.update_policy_weights_(policy)


def remote_env(plain: dict, worker: int) -> TransformedEnv:
    """A remote collector's env: worker `worker` of the config (plain data), its FCRNO2 loaded where it runs."""
    cfg = OmegaConf.create(plain)
    return env_from_config(
        cfg,
        load_perception_model(cfg.perception, cfg.device_resolved),
        worker=worker,
        layout_workers=cfg.collector.workers,
    )


def async_env(plain: dict) -> TransformedEnv:
    """The async collector's env: the config's training env of `collector.workers`, FCRNO2 loaded where it runs."""
    cfg = OmegaConf.create(plain)
    return env_from_config(
        cfg, load_perception_model(cfg.perception, cfg.device_resolved), workers=cfg.collector.workers
    )


def _portable(plain: dict) -> dict:
    """The config with the files it names made absolute, for processes that start in another folder."""
    checkpoint = plain["perception"].get("checkpoint")
    if checkpoint:
        plain["perception"]["checkpoint"] = str(Path(checkpoint).resolve())
    if Path(plain["world"]).is_file():
        plain["world"] = str(Path(plain["world"]).resolve())
    return plain


def make_replay(
    replay: DictConfig,
    out: Path,
    batch_size: int,
    stack_keys: list[str],
    workers: int = 1,
    episode_steps: int = 500,
    whole_keys: tuple[str, ...] = (),
    n_steps: int = 1,
    gamma: float = 0.99,
) -> FrameStackReplay | TensorDictReplayBuffer:
    """The `replay` group's buffer, sampling `batch_size` transitions: prioritized (alpha, beta) or uniform, in RAM
    or memory-mapped on disk under `out/replay`. `store=frames` keeps each frame of the `stack_keys` once and
    re-stacks at sampling (`FrameStackReplay`, over `workers` envs of episodes up to `episode_steps`; the views of
    `whole_keys`, one picture a step, kept whole; `n_steps`-step returns discounted by `gamma`),
    `store=stacks` keeps both uint8 stacks of every transition (TorchRL's buffer as it is; 1-step only).

    `out/replay` is scratch space, emptied here; a saved buffer lives in `out/replay_state-<id>`, the folder
    its checkpoint names.
    """
    if replay.storage == "memmap":
        shutil.rmtree(out / "replay", ignore_errors=True)
        storage = LazyMemmapStorage(replay.capacity, scratch_dir=str(out / "replay"))
    elif replay.storage == "memory":
        storage = LazyTensorStorage(replay.capacity)
    else:
        raise ValueError(f"replay.storage: expected 'memmap' or 'memory', got {replay.storage!r}")
    if replay.name == "prioritized":
        buffer = TensorDictPrioritizedReplayBuffer(
            alpha=replay.alpha, beta=replay.beta, storage=storage, batch_size=batch_size, priority_key="td_error"
        )
    elif replay.name == "uniform":
        buffer = TensorDictReplayBuffer(storage=storage, sampler=RandomSampler(), batch_size=batch_size)
    else:
        raise ValueError(f"replay.name: expected 'prioritized' or 'uniform', got {replay.name!r}")
    if replay.get("store", "stacks") == "stacks":
        if n_steps > 1:
            raise ValueError(f"n_steps: {n_steps}-step returns need replay.store=frames, which rebuilds them")
        return buffer
    return FrameStackReplay(
        buffer, list(stack_keys), replay.capacity, batch_size, workers, episode_steps, whole_keys, n_steps, gamma
    )


def replay_from_config(cfg: DictConfig, out: Path) -> FrameStackReplay | TensorDictReplayBuffer:
    """`make_replay` for the recipe config: its `replay` group, `optim.batch_size`, the `model.views`' stacks,
    `collector.workers`, `max_episode_steps`, `n_steps` and `gamma`."""
    views = list(cfg.model.views)
    whole = tuple(VIEWS[v].key for v in views if not VIEWS[v].stacked)
    return make_replay(
        cfg.replay,
        out,
        cfg.optim.batch_size,
        stack_keys(views),
        cfg.collector.workers,
        cfg.max_episode_steps,
        whole,
        cfg.n_steps,
        cfg.gamma,
    )


def stack_keys(views: list[str]) -> list[str]:
    """The replay keys of the `views`' stacks."""
    return [VIEWS[v].key for v in views]


def store(replay: FrameStackReplay | TensorDictReplayBuffer, batch: TensorDictBase, keys: list) -> None:
    """Add a collector batch to the replay: as it comes (single frames) or as flat stacked transitions."""
    if isinstance(replay, FrameStackReplay):
        replay.extend(batch)
    else:
        replay.extend(time_major(batch.select(*keys)).cpu())


def replay_keys(views: list[str], demo: bool = False) -> list:
    """What a transition keeps in the buffer: the `views`' stacks now and next, action, reward, flags, and with
    `demo` whether and how a teacher labelled the step."""
    stacks = stack_keys(views)
    return stacks + [("next", key) for key in stacks] + REPLAY_KEYS + ([DEMO_KEY, EXPERT_KEY] if demo else [])
