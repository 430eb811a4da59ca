"""Random dirt layouts and the training layout schedule (Section IV-D)."""

import numpy as np
import pytest

from envs import LayoutSchedule, load_world, random_dirt_layout
from envs.geometry import FreeSpace
from envs.world import ROBOT_RADIUS


def test_random_layout_keeps_room_and_places_15_to_25_reachable_spots():
    world = load_world("train")
    space = FreeSpace(world, ROBOT_RADIUS)
    for seed in range(5):
        layout = random_dirt_layout(world, np.random.default_rng(seed))
        assert 15 <= len(layout.dirt) <= 25
        assert layout.obstacles == world.obstacles and layout.size == world.size
        assert len({world.tile_index(x, y) for x, y in layout.dirt}) == len(layout.dirt)
        assert all(space.can_reach(x, y) for x, y in layout.dirt)


def test_random_layout_is_seeded():
    world = load_world("train")
    a = random_dirt_layout(world, np.random.default_rng(7))
    b = random_dirt_layout(world, np.random.default_rng(7))
    c = random_dirt_layout(world, np.random.default_rng(8))
    assert a.dirt == b.dirt and a.dirt != c.dirt


def test_too_many_spots_for_the_room_is_a_clear_error(tiny_path):
    with pytest.raises(ValueError, match="free tiles for up to 200 dirt spots"):
        random_dirt_layout(load_world(tiny_path), np.random.default_rng(0), 150, 200)


def test_static_schedule_always_uses_the_base_world():
    world, rng = load_world("train"), np.random.default_rng(0)
    schedule = LayoutSchedule("static")
    assert all(schedule.layout(world, ep, rng) is world for ep in range(0, 300, 17))


def test_random_schedule_warmup_then_new_layout_every_n():
    world, rng = load_world("train"), np.random.default_rng(0)
    schedule = LayoutSchedule("random", warmup=3, every=2)
    layouts = [schedule.layout(world, ep, rng) for ep in range(9)]
    assert all(layout is world for layout in layouts[:3])
    assert layouts[3] is layouts[4] and layouts[5] is layouts[6] and layouts[7] is layouts[8]
    assert layouts[3] is not world and layouts[5].dirt != layouts[3].dirt


def test_a_schedule_shared_by_workers_splits_the_warmup():
    schedule = LayoutSchedule("random", warmup=100, every=5)
    assert schedule.shared_by(1) == schedule
    assert schedule.shared_by(8) == LayoutSchedule("random", warmup=13, every=5)  # ceil(100 / 8): 104 in all
    with pytest.raises(ValueError, match="workers >= 1"):
        schedule.shared_by(0)


def test_bad_schedule_values():
    with pytest.raises(ValueError, match="layout.kind"):
        LayoutSchedule("shuffled")
    with pytest.raises(ValueError, match="every >= 1"):
        LayoutSchedule("random", every=0)
