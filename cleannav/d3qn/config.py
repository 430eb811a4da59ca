"""The schemas of `recipes/config/train_d3qn.yaml` and of its swappable components, each a hydra config
group chosen by name: `reward` (paper, drive), `model` (the Q-network's views and head), `perception`
(fcrno2, ground_truth), `replay` (prioritized, uniform) and `target` (soft, hard).

The values are in the YAML files; here are their types and allowed ranges (`cleannav.configs`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Optional

from omegaconf import MISSING

from cleannav.configs import COUNT, POSITIVE, RunConfig, one_of, ranged, register
from cleannav.d3qn.demonstrations import LABELS, TEACHERS
from cleannav.d3qn.factories import BACKENDS
from cleannav.fcrno2.network import PRECISIONS
from cleannav.navigation.registry import TRAINING_REFLEXES
from cleannav.policy_format import ENCODINGS
from envs.cleaning_env import CONTACT_MODELS
from envs.layouts import KINDS as LAYOUT_KINDS
from envs.reward import REWARDS
from modules.d3qn import HEADS, VIEWS

SOURCE = "recipes/config/train_d3qn.yaml (with its overrides)"
EXPORT_SOURCE = "recipes/config/export.yaml (with its overrides)"
FRACTION = dict(low=0, high=1)


def reward_schema(name: str, reward: type) -> type:
    """`reward=<name>`'s schema, read off the reward's own dataclass (`envs.reward.REWARDS`): its name, then each of
    its parameters as a float with the range its field's `range` metadata gives (values in the option's YAML)."""
    fields = [("name", str, one_of(name))]
    for f in dataclasses.fields(reward):
        check = ranged(**f.metadata["range"]) if "range" in f.metadata else dataclasses.field(default=MISSING)
        fields.append((f.name, float, check))
    schema = dataclasses.make_dataclass(f"{reward.__name__}Config", fields)
    schema.__module__, schema.__doc__ = __name__, f"`reward={name}`: {reward.__doc__.splitlines()[0]}"
    globals()[schema.__name__] = schema  # importable by name, as pickling a config's type needs
    return schema


REWARD_SCHEMAS = {name: reward_schema(name, reward) for name, reward in REWARDS.items()}


@dataclass
class QNetConfig:
    """`model=...`: D3QNI2's views (one CNN each, Section III-E) and its head (`modules.d3qn.D3QNI2`)."""

    views: list[str] = one_of(*VIEWS)
    head: str = one_of(*HEADS)


@dataclass
class FCRNO2PerceptionConfig:
    """`perception=fcrno2`: the paper's pipeline, a trained FCRNO2 on the camera's RGB."""

    name: str = one_of("fcrno2")
    checkpoint: str = MISSING
    precision: str = one_of(*PRECISIONS)


@dataclass
class GroundTruthPerceptionConfig:
    """`perception=ground_truth`: the simulator's depth and dirt truth through the same chain."""

    name: str = one_of("ground_truth")


@dataclass
class PrioritizedReplayConfig:
    """`replay=prioritized` (the design card): TorchRL's prioritized replay, alpha and beta."""

    name: str = one_of("prioritized")
    capacity: int = ranged(**COUNT)
    store: str = one_of("frames", "stacks")
    storage: str = one_of("memmap", "memory")
    alpha: float = ranged(0)
    beta: float = ranged(**FRACTION)


@dataclass
class UniformReplayConfig:
    """`replay=uniform` (the paper and Xie et al.): transitions drawn uniformly."""

    name: str = one_of("uniform")
    capacity: int = ranged(**COUNT)
    store: str = one_of("frames", "stacks")
    storage: str = one_of("memmap", "memory")


@dataclass
class SoftTargetConfig:
    """`target=soft`: Polyak averaging, target <- tau online + (1 - tau) target every update."""

    name: str = one_of("soft")
    tau: float = ranged(0, 1, open_low=True)


@dataclass
class HardTargetConfig:
    """`target=hard`: the target copies the online network every `interval` updates."""

    name: str = one_of("hard")
    interval: int = ranged(**COUNT)


@dataclass
class ImageConfig:
    width: int = ranged(8, integer=True)
    height: int = ranged(8, integer=True)


@dataclass
class LayoutConfig:
    """Which dirt layout or room each training episode uses (`envs.LayoutSchedule`)."""

    kind: str = one_of(*LAYOUT_KINDS)
    warmup: int = ranged(0, integer=True)
    every: int = ranged(**COUNT)
    n_min: int = ranged(**COUNT)
    n_max: int = ranged(**COUNT)
    curriculum: int = ranged(0, integer=True)


@dataclass
class StuckConfig:
    """`stuck:` the stuck rule in training (`envs.StuckRule`; steps 0: off): an episode in which the robot stays
    within `distance` m of one point for `steps` steps with no dirt visited ends with the collision penalty."""

    steps: int = ranged(0, integer=True)
    distance: float = ranged(0)


@dataclass
class OptimConfig:
    """Adam's `lr`, the sampled `batch_size`, gradient steps a collected batch, and `mirror`: each sampled
    transition seen left-right mirrored with probability 1/2 (`cleannav.d3qn.augment`)."""

    lr: float = ranged(**POSITIVE)
    batch_size: int = ranged(**COUNT)
    updates_per_batch: int = ranged(**COUNT)
    mirror: bool = MISSING


@dataclass
class CollectorConfig:
    """Env steps per collected batch (over all workers) and env workers: local processes (`ParallelEnv` when
    > 1; `backend=async`: in a process of their own, collecting while the learner learns, with `sub_threads`
    torch threads there) or, with `backend=ray`, remote collectors whose policy weights are refreshed every
    `weight_update_interval` batches (`cleannav.d3qn.factories.make_collector`)."""

    frames_per_batch: int = ranged(**COUNT)
    workers: int = ranged(**COUNT)
    backend: str = one_of(*BACKENDS)
    weight_update_interval: int = ranged(**COUNT)
    sub_threads: int = ranged(**COUNT)


@dataclass
class RayConfig:
    """`ray:` for `collector.backend=ray`: a cluster's address (`auto`, or host:port) or, when null, a local
    Ray of `num_cpus` (null: every core); the memory each remote collector reserves."""

    address: Optional[str] = None
    num_cpus: Optional[int] = ranged(1, integer=True, optional=True)
    memory_gb: float = ranged(**POSITIVE)


@dataclass
class ExplorationConfig:
    eps_init: float = ranged(**FRACTION)
    eps_end: float = ranged(**FRACTION)
    annealing_steps: int = ranged(**COUNT)


@dataclass
class LossConfig:
    function: str = one_of("l2", "l1", "smooth_l1")


@dataclass
class DemonstrationConfig:
    """`demonstrations:`, DQfD (Hester et al. 2018): the scripted `teacher` (`cleannav.d3qn.demonstrations.TEACHERS`,
    or none) drives the `episodes` after the random warm-up and a `share` of the later ones, its steps entering the
    replay marked; the large-margin loss (`margin` l, times `weight`) on them joins the DQN loss, times `td_weight`,
    for the whole run (`td_weight` 0: imitation alone, the margin loss on the labelled steps and no RL).
    `pretrain` gradient steps on the replay as the teacher's own episodes end, before the network drives any (DQfD's
    pre-training phase; 0: none). `label`: the steps the margin loss counts, the teacher's own (`taught`) or every
    step, the teacher riding along where the network drives (`every`, DAgger's labels)."""

    teacher: str = one_of("none", *TEACHERS)
    episodes: int = ranged(0, integer=True)
    share: float = ranged(**FRACTION)
    margin: float = ranged(0)
    weight: float = ranged(0)
    td_weight: float = ranged(0)
    pretrain: int = ranged(0, integer=True)
    label: str = one_of(*LABELS)


@dataclass
class EvalConfig:
    every: int = ranged(0, integer=True)


@dataclass
class CheckpointConfig:
    """A checkpoint every `every` episodes (with the replay buffer when `replay`), and a copy of it kept under
    `snapshots/` every `keep` episodes (0: none), for a learning curve read afterwards."""

    every: int = ranged(**COUNT)
    replay: bool = MISSING
    keep: int = ranged(0, integer=True)


@dataclass
class TrainD3QNConfig(RunConfig):
    """`recipes/config/train_d3qn.yaml`."""

    world: str = MISSING
    perception: Any = MISSING
    image: ImageConfig = MISSING
    layout: LayoutConfig = MISSING
    reward: Any = MISSING
    model: QNetConfig = MISSING
    episodes: int = ranged(**COUNT)
    max_frames: Optional[int] = ranged(1, integer=True, optional=True)
    max_minutes: Optional[float] = ranged(0, open_low=True, optional=True)
    budget_minutes: Optional[float] = ranged(0, open_low=True, optional=True)
    random_episodes: int = ranged(0, integer=True)
    learn_after_episodes: int = ranged(0, integer=True)
    max_episode_steps: int = ranged(**COUNT)
    bump: str = one_of("end", "continue")
    random_starts: float = ranged(0, 1)
    contact: str = one_of(*CONTACT_MODELS)
    reflex: str = one_of(*TRAINING_REFLEXES)
    stuck: StuckConfig = MISSING
    gamma: float = ranged(0, 1, open_low=True)
    n_steps: int = ranged(**COUNT)
    coverage: float = ranged(0)
    optim: OptimConfig = MISSING
    collector: CollectorConfig = MISSING
    ray: RayConfig = MISSING
    replay: Any = MISSING
    exploration: ExplorationConfig = MISSING
    target: Any = MISSING
    loss: LossConfig = MISSING
    demonstrations: DemonstrationConfig = MISSING
    eval: EvalConfig = MISSING
    checkpoint: CheckpointConfig = MISSING
    init_from: Optional[str] = None


GROUPS = {
    "reward": REWARD_SCHEMAS,
    "model": {"qnet": QNetConfig},
    "perception": {"fcrno2": FCRNO2PerceptionConfig, "ground_truth": GroundTruthPerceptionConfig},
    "replay": {"prioritized": PrioritizedReplayConfig, "uniform": UniformReplayConfig},
    "target": {"soft": SoftTargetConfig, "hard": HardTargetConfig},
}
"""Each group's schemas by name; an option's YAML names its schema as `<name>_schema` in its defaults."""


@dataclass
class ExportConfig:
    """`recipes/config/export.yaml`: a training run (its folder or checkpoint) to one policy file."""

    run: str = MISSING
    out: str = MISSING
    encoding: str = one_of(*ENCODINGS)
    eyes: Optional[str] = None


register(TrainD3QNConfig, "train_d3qn_schema")
register(ExportConfig, "export_schema")
for group, schemas in GROUPS.items():
    for name, schema in schemas.items():
        register(schema, f"{name}_schema", group)
