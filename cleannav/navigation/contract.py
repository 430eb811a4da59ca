"""The navigation contract. An `ActionSource` sees every step's tensordict and returns an action while it holds the
wheels, else None; a `Guard` sees the action chosen for the step and returns it or one in its place. A `ReflexSet`
is one robot's scripted aids: its sources, in the order they take the wheels, and its guards, which have the last
say over whatever chose the action (a source or the network)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from tensordict import TensorDictBase


class ActionSource(Protocol):
    """Takes the wheels or passes: an action (0-6) while it drives, None otherwise; it keeps its own state."""

    def __call__(self, td: TensorDictBase) -> int | None: ...


class Guard(Protocol):
    """May replace the step's action: `action`, or another in its place."""

    def veto(self, td: TensorDictBase, action: int) -> int: ...


@dataclass
class ReflexSet:
    """A robot's scripted sources and guards, as `cleannav.navigation.registry.make_reflexes` builds them."""

    sources: list[ActionSource] = field(default_factory=list)
    guards: list[Guard] = field(default_factory=list)
    driver: str | None = None
    """The class name of the source that acted on the last `act`, or of the guard that replaced the action on the
    last `guard`; None where none did."""

    def act(self, td: TensorDictBase) -> int | None:
        """The first source's action that acts, or None; every source sees the step (each keeps its own state)."""
        actions = [source(td) for source in self.sources]
        acted = next((i for i, action in enumerate(actions) if action is not None), None)
        self.driver = None if acted is None else type(self.sources[acted]).__name__
        return None if acted is None else actions[acted]

    def guard(self, td: TensorDictBase, action: int) -> int:
        """`action` after every guard's say, in order."""
        self.driver = None
        for guard in self.guards:
            chosen, action = action, guard.veto(td, action)
            self.driver = type(guard).__name__ if action != chosen else self.driver
        return action

    def drive(self, td: TensorDictBase, choose: Callable[[TensorDictBase], tuple[int, str]]) -> tuple[int, str]:
        """The step's action and who chose it: the first source that acts, else the policy's own `choose` (its
        action and its name), then every guard's say."""
        action = self.act(td)
        driver = self.driver
        if action is None:
            action, driver = choose(td)
        action = self.guard(td, action)
        return action, self.driver or driver
