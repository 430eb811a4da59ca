"""Apartments: every home of many seeds valid by search and within its spec, one home per seed, the oracle finishing
every home of the apartments suite, training in apartments (and in both families) and resuming it."""

from __future__ import annotations

import numpy as np
import pytest

from cleannav.evaluation.suite import ApartmentSuite
from envs import CleaningEnv, LayoutSchedule, Rules
from envs.apartments import NEAR_WALL, WALL_HEIGHT, ApartmentSpec, generate_apartment
from envs.geometry import FreeSpace, signed_distance
from envs.layouts import TRAINING_ROOM_SEEDS
from envs.procedural import PASSAGE
from envs.world import ROBOT_RADIUS, VISIT_RADIUS, Box, Cylinder, Prism, parse_world, world_to_dict
from tests.conftest import TINY, oracle_run


def _walls(home) -> list[Box]:
    return [o for o in home.obstacles if isinstance(o, Box) and o.height == WALL_HEIGHT]


def _doorways(home) -> list[float]:
    """Each interior wall's gap: the two boxes of one wall line (the same axis and offset) leave it open."""
    lines: dict[tuple, list[tuple[float, float]]] = {}
    for wall in _walls(home):
        vertical = abs(wall.yaw) > 1.0
        at, centre = (wall.x, wall.y) if vertical else (wall.y, wall.x)
        lines.setdefault((vertical, round(at, 3)), []).append((centre - wall.size[0] / 2, centre + wall.size[0] / 2))
    gaps = []
    for spans in lines.values():
        spans.sort()
        gaps += [b[0] - a[1] for a, b in zip(spans, spans[1:]) if b[0] - a[1] > 0.05]
    return gaps


def test_every_home_of_60_seeds_is_valid_by_search_and_within_its_spec():
    spec, shapes = ApartmentSpec(), set()
    for seed in range(60):
        home = generate_apartment(seed)
        assert spec.size[0] <= home.size <= spec.size[1] and home.size / home.tile == round(home.size / home.tile)
        walls = _walls(home)
        assert all(spec.wall[0] <= round(w.size[1], 3) <= spec.wall[1] for w in walls), seed
        doors = _doorways(home)
        rooms = len(doors) + 1  # one doorway in each interior wall: a wall splits one room in two
        assert spec.rooms[0] <= rooms <= spec.rooms[1], seed
        assert all(spec.door[0] - 1e-3 <= d <= spec.door[1] + 1e-3 for d in doors), (seed, doors)
        assert spec.dirt[0] <= len(home.dirt) <= spec.dirt[1]
        furniture = [o for o in home.obstacles if o not in walls]
        shapes |= {type(o) for o in furniture}
        wide = FreeSpace(home, PASSAGE / 2)  # through passages PASSAGE wide, from the start
        assert all(wide.can_reach(x, y) for x, y in home.dirt_centers), seed
        robot = FreeSpace(home, ROBOT_RADIUS)
        assert all(robot.can_visit(x, y, VISIT_RADIUS) for x, y in home.dirt_centers), seed
        parse_world(world_to_dict(home), source=f"apartment {seed}")
    assert shapes == {Box, Cylinder, Prism}


def _along_a_wall(home, points: np.ndarray) -> np.ndarray:
    """Whether each point lies within `NEAR_WALL` of the outline or of an interior wall."""
    distance = home.size / 2 - np.abs(points).max(axis=1)
    for wall in _walls(home):
        distance = np.minimum(distance, signed_distance(points, wall))
    return distance < NEAR_WALL


def test_dirt_gathers_along_the_walls():
    """Spots are three times as likely on a tile along a wall (six in a corner): over 40 homes, the share of spots
    along a wall is more than twice the share of reachable tiles along one (36 % against 14 % when measured)."""
    spots = tiles = 0.0
    for seed in range(40):
        home = generate_apartment(seed)
        wide = FreeSpace(home, PASSAGE / 2)
        centres = np.array(
            [home.tile_center(c, r) for c in range(home.tiles_per_side) for r in range(home.tiles_per_side)]
        )
        reachable = centres[[wide.can_reach(x, y) for x, y in centres]]
        spots += _along_a_wall(home, home.dirt_centers).mean() / 40
        tiles += _along_a_wall(home, reachable).mean() / 40
    assert spots > 2 * tiles


def test_one_home_per_seed_and_homes_differ():
    assert generate_apartment(5) == generate_apartment(5)
    assert generate_apartment(5).obstacles != generate_apartment(6).obstacles


@pytest.mark.parametrize(
    "field, value", [("size", (8.0, 40.0)), ("rooms", (3, 2)), ("door", (0.3, 1.0)), ("dirt", (0, 10))]
)
def test_an_apartment_setting_out_of_range_is_refused_naming_it(field, value):
    with pytest.raises(ValueError, match=rf"apartments\.{field}: .* is out of range"):
        ApartmentSpec(**{field: value})


def test_the_oracle_finishes_every_home_of_the_apartments_suite():
    suite = ApartmentSuite().worlds()
    assert [w.name for w in suite][:2] == ["apartment_2000000", "apartment_2000001"] and len(suite) == 20
    for home in suite:
        assert oracle_run(home, 20_000)["finished"], home.name


def test_the_apartments_suite_keeps_clear_of_training_seeds():
    with pytest.raises(ValueError, match="apartments.first_seed: 5 is a training apartment's seed"):
        ApartmentSuite(first_seed=5).worlds()


@pytest.mark.parametrize("kind", ["apartments", "mixed"])
def test_training_moves_to_a_new_home_every_k_episodes_and_resumes_it(kind):
    layout = dict(kind=kind, warmup=1, every=1)
    env = CleaningEnv("train", layout=LayoutSchedule(**layout), seed=3, rules=Rules(max_steps=5))
    try:
        names = []
        for _ in range(7):
            env.reset()
            names.append(env.world.name)
        state = env.resume_state()
        again = CleaningEnv("train", layout=LayoutSchedule(**layout), seed=99, rules=Rules(max_steps=5))
        again.load_resume_state(state)
        again.reset()
        assert again.world.name == names[-1] and again.world.dirt == env.world.dirt
        again.close()
    finally:
        env.close()
    families = {name.split("_")[0] for name in names[1:]}
    assert families == ({"apartment"} if kind == "apartments" else {"apartment", "room"}), names
    seeds = [int(name.split("_")[1]) for name in names[1:]]
    assert all(0 <= s < TRAINING_ROOM_SEEDS for s in seeds)


@pytest.mark.parametrize("family", ["procedural", "apartments"])
def test_a_curriculum_grows_the_rooms_from_the_smallest_to_the_largest(family):
    """Over 20 episodes after a warm-up of 2, a new room every 2 episodes: its side at most 6 + 6 (e - 2) / 20 m for
    a procedural room (10 + 6 (e - 2) / 20 m for an apartment): the smallest size first, larger ones after."""
    from envs.layouts import SIZES

    low, high = SIZES[family]
    schedule = LayoutSchedule(kind=family, warmup=2, every=2, curriculum=20)
    rng = np.random.default_rng(0)
    base = parse_world(TINY)
    sizes = {e: schedule.layout(base, e, rng).size for e in range(2, 30, 2)}
    assert sizes[2] == low and all(
        size <= low + (high - low) * min(1, (e - 2) / 20) + 1e-9 for e, size in sizes.items()
    )
    assert max(sizes.values()) > low + (high - low) / 2
    assert schedule.largest(family, 0) == low and schedule.largest(family, 40) == high
    assert LayoutSchedule(kind=family).largest(family, 0) == high  # no curriculum: every size from the start
    with pytest.raises(ValueError, match="curriculum >= 0"):
        LayoutSchedule(kind=family, curriculum=-1)
