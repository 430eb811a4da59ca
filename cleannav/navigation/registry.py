"""The reflex sets a robot may run besides its network, registered by name: each entry holds its words, its builder
and the Q-network views it reads, and every check of a reflex setting reads this one table."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from cleannav.navigation.contract import ReflexSet
from cleannav.navigation.explorer import FrontierExplorer
from cleannav.navigation.guard import MapGuard
from cleannav.navigation.reflexes import BumperTurn, DepthShield, EscapeTurn, Wander

CameraSize = tuple[int, int]
"""The camera's (H, W)."""


@dataclass(frozen=True)
class Reflex:
    """One reflex setting: what it does in words, its builder (a run's rng and camera to a fresh `ReflexSet`), the
    views it reads from the robot's perception (`modules.d3qn.VIEWS` names), and whether training runs it (the
    batched bumper turn, `BumperTurn.actions`)."""

    words: str
    build: Callable[[np.random.Generator, CameraSize], ReflexSet]
    views: tuple[str, ...] = ()
    trains: bool = False


def _explore(rng: np.random.Generator, camera: CameraSize) -> ReflexSet:
    explorer = FrontierExplorer(camera)
    escape = EscapeTurn(explorer)
    return ReflexSet([escape, explorer], [MapGuard(explorer.map, escape)])


def _plan(rng: np.random.Generator, camera: CameraSize) -> ReflexSet:
    """explore's map and guard with the frontier explorer at the wheel on every step, replanning each step and no
    escape turn: its choice follows from its map, pose and wheel command alone (no counters, no held path), which
    the `map` and `motion` views show a Q-network."""
    explorer = FrontierExplorer(camera, patience=0, stall=0, replan=1)
    return ReflexSet([explorer], [MapGuard(explorer.map)])


REFLEXES = {
    "none": Reflex("its network alone", lambda rng, camera: ReflexSet(), trains=True),
    "turn": Reflex(
        "on a bumper press, a random turn away (BumperTurn)",
        lambda rng, camera: ReflexSet([BumperTurn(rng)]),
        trains=True,
    ),
    "walk": Reflex(
        "turn, and a straight walk after 150 steps without dirt (Wander)",
        lambda rng, camera: ReflexSet([BumperTurn(rng), Wander()]),
    ),
    "shield": Reflex(
        "turn, then a turn from what its depth shows close ahead (DepthShield), then walk",
        lambda rng, camera: ReflexSet([BumperTurn(rng), DepthShield(camera), Wander()]),
        ("depth",),
    ),
    "explore": Reflex(
        "a map of its own from its depth and dirt views: on a press it turns to face the way out "
        "(EscapeTurn), when no dirt shows it drives to the nearest remembered spot or unexplored floor "
        "(FrontierExplorer), and its map vetoes any action that runs into an obstacle (MapGuard)",
        _explore,
        ("depth",),
    ),
    "plan": Reflex(
        "explore's own map and guard, its frontier explorer driving on every step to the nearest remembered spot "
        "or unexplored floor and replanning at each (no escape turn; its policy drives only where it has no goal)",
        _plan,
        ("depth",),
    ),
}
"""What a trained robot may do besides its network, all scripted (not learned), by name."""

TRAINING_REFLEXES = tuple(name for name, reflex in REFLEXES.items() if reflex.trains)


def make_reflexes(name: str, rng: np.random.Generator, camera: CameraSize) -> ReflexSet:
    """The sources and guards of reflex setting `name` (one of `REFLEXES`) for one run."""
    return REFLEXES[name].build(rng, camera)


def check_views(name: str, views: tuple[str, ...] | list[str], owner: str) -> None:
    """A clear error naming `reflexes` when reflex `name` reads a view that `owner` (in words: "x.pt's Q-network")
    does not see."""
    missing = [view for view in REFLEXES[name].views if view not in views]
    if missing:
        raise ValueError(
            f"reflexes: {name} reads the {missing[0]} view, which {owner} does not see (its views: {', '.join(views)})"
        )
