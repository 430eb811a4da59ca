"""Learning from demonstrations (DQfD, Hester et al. 2018): a scripted teacher drives a share of the training
episodes and its steps enter the replay marked `demo`; the large-margin supervised loss
`max_a [Q(s, a) + l(a_E, a)] - Q(s, a_E)` on those steps joins the double-DQN loss. With `label="every"` the
teacher also rides along where the network drives and labels each step with the action it would have taken (DAgger,
Ross et al. 2011: supervision on the states the learner itself reaches, where a taught episode never goes). The
teacher is a training aid only: an evaluated robot never runs it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.objectives import DQNLoss

from cleannav.d3qn.replay import DEMO_KEY, EXPERT_KEY, TAUGHT_KEY
from cleannav.navigation.contract import ReflexSet
from cleannav.navigation.registry import make_reflexes
from cleannav.navigation.seeker import DirtSeeker
from cleannav.navigation.view_seeker import ViewSeeker


@dataclass
class Driver:
    """One env's teacher: its reflexes (sources and guards) and its own choice where none acts."""

    reflexes: ReflexSet
    choose: Callable[[TensorDictBase], tuple[int, str]]

    def __call__(self, td: TensorDictBase) -> int:
        return self.reflexes.drive(td, self.choose)[0]


def _seeker_with(reflex: str) -> Callable[[np.random.Generator, tuple[int, int]], Driver]:
    def build(rng: np.random.Generator, camera: tuple[int, int]) -> Driver:
        seeker = DirtSeeker()
        return Driver(make_reflexes(reflex, rng, camera), lambda td: (seeker(td), "dirt_seeker"))

    return build


def _view_seeker(rng: np.random.Generator, camera: tuple[int, int]) -> Driver:
    seeker = ViewSeeker()
    return Driver(ReflexSet(), lambda td: (seeker(td), "view_seeker"))


TEACHERS: dict[str, Callable[[np.random.Generator, tuple[int, int]], Driver]] = {
    "seeker_explore": _seeker_with("explore"),
    "seeker_plan": _seeker_with("plan"),
    "view_seeker": _view_seeker,
}
"""Teachers by name, each a `dirt_seeker reflex=...` of the evaluations, so each chooses from what the robot
perceives and remembers, as the network must: `seeker_explore` (steer at the dirt it sees; EscapeTurn,
FrontierExplorer and MapGuard on its own map) and `seeker_plan` (the frontier explorer at every step, replanning
each, under MapGuard: a choice its map, pose and wheel command determine, so the `map` and `motion` views hold what
it decides by); `view_seeker` (`ViewSeeker`: its choice a function of the `map`, `bumper` and `motion` views
alone, which the Q-network must then see)."""
TEACHER_VIEWS = {"view_seeker": ("map", "bumper", "motion")}
"""The Q-network views a teacher decides by, where it reads the step's views rather than keeping its own map."""


LABELS = ("taught", "every")
"""Which steps the teacher labels: those it drives (DQfD), or every step of every episode (DAgger)."""


class Teacher(TensorDictModuleBase):
    """`policy`, overruled by the teacher `name` (`TEACHERS`) in a `share` of the episodes: each env draws at its
    episode's first step (`step_count` 0) whether the teacher drives that episode; a taught step's action is the one
    the env executes and the replay stores. `label` "taught" marks those steps `demo`; "every" runs a teacher in
    every episode and marks every step, its action stored as `expert_action` wherever the policy drove; `taught`
    flags the steps the teacher drove. `share` is a buffer, as `RandomWarmup`'s `active` is; a share set
    mid-episode applies from each env's next episode."""

    def __init__(
        self, policy: TensorDictModuleBase, name: str, camera: tuple[int, int], seed: int, label: str = "taught"
    ) -> None:
        super().__init__()
        if label not in LABELS:
            raise ValueError(f"demonstrations.label: expected one of {', '.join(LABELS)}, got {label!r}")
        self.policy, self.build, self.camera, self.every = policy, TEACHERS[name], tuple(camera), label == "every"
        self.rng = np.random.default_rng(seed)
        self.drivers: list[Driver | None] = []
        self.driving: list[bool] = []
        self.register_buffer("share", torch.tensor(0.0))
        self.in_keys, self.out_keys = policy.in_keys, [*policy.out_keys, DEMO_KEY, EXPERT_KEY, TAUGHT_KEY]

    def set_share(self, share: float) -> None:
        self.share.fill_(share)

    def _start(self, i: int) -> None:
        """Env `i`'s new episode: whether the teacher drives it, and a fresh teacher where one drives or labels."""
        self.driving[i] = bool(self.rng.random() < float(self.share))
        self.drivers[i] = self.build(self.rng, self.camera) if self.driving[i] or self.every else None

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        td = self.policy(td)
        action = td["action"]
        flat = td.reshape(-1)
        if len(self.drivers) != flat.numel():
            self.drivers, self.driving = [None] * flat.numel(), [False] * flat.numel()
        chosen = action.reshape(-1).tolist()
        expert, labelled = list(chosen), [False] * flat.numel()
        for i in range(flat.numel()):
            step = flat[i].cpu()
            if int(step["step_count"]) == 0:
                self._start(i)
            if self.drivers[i] is not None:
                expert[i], labelled[i] = self.drivers[i](step), True
                if self.driving[i]:
                    chosen[i] = expert[i]
        shaped = {"dtype": action.dtype, "device": action.device}
        td.set("action", torch.tensor(chosen, **shaped).reshape(action.shape))
        td.set(EXPERT_KEY, torch.tensor(expert, **shaped).reshape(action.shape))
        td.set(TAUGHT_KEY, torch.tensor(self.driving, device=action.device).reshape(action.shape))
        return td.set(DEMO_KEY, torch.tensor(labelled, device=action.device).reshape(action.shape))


def action_indices(action: torch.Tensor, steps: int) -> torch.Tensor:
    """The (steps,) action indices of `steps` stored actions, indices or one-hot."""
    flat = action.reshape(-1).long()
    return flat if flat.shape[0] == steps else action.argmax(-1).reshape(-1)


def margin_loss(action_value: torch.Tensor, action: torch.Tensor, margin: float) -> torch.Tensor:
    """DQfD's large-margin supervised loss per step: `max_a [Q(s, a) + l(a_E, a)] - Q(s, a_E)`, l = `margin` for
    a != a_E and 0 for a_E. (B, A) action values, (B,) teacher actions."""
    chosen = action_value.gather(-1, action.unsqueeze(-1)).squeeze(-1)
    bonus = torch.full_like(action_value, margin).scatter(-1, action.unsqueeze(-1), 0.0)
    return (action_value + bonus).max(-1).values - chosen


class DQfDLoss(torch.nn.Module):
    """`td_weight` x TorchRL's double-DQN loss plus `weight` x DQfD's large-margin loss averaged over the batch,
    counting only the labelled steps (`demo`), the teacher's action `expert_action` (the stored action where a batch
    lacks it); writes `loss` (the sum), `loss_td` (the DQN loss before its weight) and `loss_margin`. The margin loss
    reads the online network's Q-values with the same parameters the DQN loss trains. `td_weight` 0 leaves imitation
    alone (DAgger's supervised learner with `label="every"`); the DQN loss still writes each sample's TD error, so a
    prioritized replay keeps its priorities."""

    def __init__(self, dqn: DQNLoss, margin: float = 0.8, weight: float = 1.0, td_weight: float = 1.0) -> None:
        super().__init__()
        self.dqn, self.margin, self.weight, self.td_weight = dqn, margin, weight, td_weight

    def forward(self, sample: TensorDictBase) -> TensorDictBase:
        out = self.dqn(sample)
        demo = sample[DEMO_KEY].reshape(-1).float()
        td = sample.select(*self.dqn.value_network.in_keys).clone(False)
        with self.dqn.value_network_params.to_module(self.dqn.value_network):
            values = self.dqn.value_network(td)["action_value"]
        expert = sample[EXPERT_KEY] if EXPERT_KEY in sample.keys() else sample["action"]
        action = action_indices(expert, values.shape[0])
        margins = margin_loss(values.reshape(action.shape[0], -1), action, self.margin)
        margin = (margins * demo).mean()
        out.set("loss_td", out["loss"].detach())
        out.set("loss_margin", margin.detach())
        return out.set("loss", self.td_weight * out["loss"] + self.weight * margin)
