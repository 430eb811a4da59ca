"""World files: the shipped worlds load, and every kind of bad input names the file and the key."""

from __future__ import annotations

import pytest

from envs import WorldError, load_world, parse_world
from envs.geometry import FreeSpace, signed_distance
from envs.world import ROBOT_RADIUS, Box, Cylinder, Prism


def test_shipped_worlds_load():
    train, test = load_world("train"), load_world("test")
    assert (train.size, test.size) == (10.0, 10.0)
    assert len(test.dirt) == 11
    for world in (train, test):
        kinds = {type(o) for o in world.obstacles}
        assert kinds == {Box, Cylinder, Prism}
        assert world.start.yaw is None


@pytest.mark.parametrize("name", ["train", "test"])
def test_every_shipped_dirt_spot_is_reachable(name):
    world = load_world(name)
    space = FreeSpace(world, ROBOT_RADIUS)
    assert all(space.can_visit(x, y, 0.5) for x, y in world.dirt_centers)


def test_defaults_and_name_from_stem(write_world, tiny_raw):
    for key in ("name", "size", "tile"):
        del tiny_raw[key]
    tiny_raw["obstacles"] = []
    world = load_world(write_world(tiny_raw, "kitchen.yaml"))
    assert (world.name, world.size, world.tile) == ("kitchen", 10.0, 0.5)
    assert world.obstacles == ()


def test_obstacle_defaults(tiny_path):
    box = load_world(tiny_path).obstacles[0]
    assert box.height == 0.5 and len(box.color) == 3


def edit(raw: dict, path: str, value) -> dict:
    """Set (or, with value=DELETE, remove) a nested key given as 'a.b[2].c'."""
    import re

    parts = [int(p) if p.isdigit() else p for p in re.findall(r"[^.\[\]]+", path)]
    node = raw
    for part in parts[:-1]:
        node = node[part]
    if value is DELETE:
        del node[parts[-1]]
    else:
        node[parts[-1]] = value
    return raw


DELETE = object()

BAD_CASES = [
    ("missing key", "start", DELETE, "start: missing required key"),
    ("missing obstacle key", "obstacles[1].radius", DELETE, "obstacles[1].radius: missing required key"),
    ("unknown key", "colour", 3, "colour: unknown key"),
    ("unknown obstacle key", "obstacles[0].radius", 1.0, "obstacles[0].radius: unknown key"),
    ("unknown shape", "obstacles[2].shape", "sphere", "obstacles[2].shape: unknown shape 'sphere'"),
    ("wrong type", "obstacles[1].radius", "big", "obstacles[1].radius: expected a finite number"),
    ("wrong type of list", "dirt", {"a": 1}, "dirt: expected a list"),
    ("wrong type of point", "dirt[1]", [1.0], "dirt[1]: expected [x, y]"),
    ("non-positive size", "obstacles[0].size[1]", 0.0, "obstacles[0].size[1]: must be positive"),
    ("non-positive radius", "obstacles[1].radius", -0.3, "obstacles[1].radius: must be positive"),
    ("non-positive room", "size", 0, "size: must be positive"),
    ("tile not dividing room", "tile", 0.3, "tile: 0.3 does not divide"),
    ("obstacle outside", "obstacles[1].x", -1.9, "obstacles[1]: the cylinder at (-1.9, 1.0) reaches outside"),
    ("dirt outside", "dirt[0]", [2.5, 0.0], "dirt[0]: (2.5, 0.0) is outside the room"),
    ("start outside", "start.x", 5.0, "start: the robot"),
    ("dirt inside obstacle", "dirt[0]", [1.0, 1.0], "dirt[0]: (1.0, 1.0) is inside obstacles[0]"),
    ("start inside obstacle", "start", {"x": -1.0, "y": 1.0, "yaw": 0.0}, "would be inside an obstacle"),
    ("two dirt on one tile", "dirt[1]", [1.4, -0.6], "dirt[1]: (1.4, -0.6) is on the same tile as dirt[0]"),
    ("bad yaw", "start.yaw", "north", "start.yaw: expected a finite number"),
    ("bad colour", "obstacles[0].color", [1.0, 2.0, 0.0], "obstacles[0].color: colour components"),
]


@pytest.mark.parametrize("label,key,value,message", BAD_CASES, ids=[c[0] for c in BAD_CASES])
def test_bad_world_names_file_and_key(write_world, tiny_raw, label, key, value, message):
    path = write_world(edit(tiny_raw, key, value))
    with pytest.raises(WorldError) as err:
        load_world(path)
    assert str(path) in str(err.value)
    assert message in str(err.value)


def test_world_error_is_a_value_error():
    assert issubclass(WorldError, ValueError)


def test_unreadable_file(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(WorldError, match="nope.yaml: cannot read world file"):
        load_world(missing)


def test_non_yaml_file(write_world):
    path = write_world("start: [unclosed\n  obstacles: {", "broken.yaml")
    with pytest.raises(WorldError, match="broken.yaml: not valid YAML"):
        load_world(path)


def test_yaml_that_is_not_a_mapping(write_world):
    path = write_world("- just\n- a list\n", "list.yaml")
    with pytest.raises(WorldError, match="list.yaml: <top level>: expected a mapping"):
        load_world(path)


def test_signed_distance_of_each_shape():
    box = Box(0.0, 0.0, (2.0, 1.0))
    assert signed_distance([[0.0, 0.0]], box)[0] == pytest.approx(-0.5)
    assert signed_distance([[2.0, 0.0]], box)[0] == pytest.approx(1.0)
    assert signed_distance([[2.0, 1.5]], box)[0] == pytest.approx((1.0**2 + 1.0**2) ** 0.5)
    assert signed_distance([[0.0, 3.0]], Cylinder(0.0, 0.0, 1.0))[0] == pytest.approx(2.0)
    prism = Prism(0.0, 0.0, 3**0.5)  # circumradius 1, a corner on +x
    assert signed_distance([[2.0, 0.0]], prism)[0] == pytest.approx(1.0)
    assert signed_distance([[0.0, 0.0]], prism)[0] == pytest.approx(-0.5)


def test_walled_in_dirt_is_refused(write_world, tiny_raw):
    """A spot in the south-east corner behind two boxes that close it off: no free path comes within 0.5 m."""
    tiny_raw["obstacles"] += [
        {"shape": "box", "x": 1.3, "y": -1.56, "size": [0.1, 0.88]},
        {"shape": "box", "x": 1.625, "y": -1.1, "size": [0.74, 0.1]},
    ]
    open_world = load_world(write_world(tiny_raw, "open.yaml"))  # the two boxes alone are fine
    assert len(open_world.obstacles) == 5
    tiny_raw["dirt"].append([1.75, -1.75])
    path = write_world(tiny_raw)
    with pytest.raises(WorldError, match=r"world\.yaml: dirt\[2\]: the robot .* cannot come within 0\.5 m"):
        load_world(path)


def test_binary_file_is_not_a_world(tmp_path):
    path = tmp_path / "photo.yaml"
    path.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(WorldError, match="photo.yaml: not a text"):
        load_world(path)


def test_oversized_file_is_refused_before_parsing(tmp_path):
    path = tmp_path / "huge.yaml"
    path.write_text("# padding\n" * 200_000)
    with pytest.raises(WorldError, match=r"huge\.yaml: the file has 2,000,000 bytes; a world file has at most"):
        load_world(path)


@pytest.mark.parametrize(
    "key,value,message",
    [
        ("size", 1.0e308, "size: 1e+308 m is larger than the largest room"),
        ("size", 1000000, "size: 1000000.0 m is larger than the largest room"),
        ("tile", 0.002, "tile: 0.002 m makes 2000 tiles a side; at most 200"),
        (
            "obstacles",
            [{"shape": "cylinder", "x": 0.0, "y": 1.5, "radius": 0.1}] * 101,
            "obstacles: 101 entries; at most 100",
        ),
        (
            "start",
            {"x": 1.9, "y": 0.0, "yaw": 0.0},
            "start: the robot (radius 0.18 m) at (1.9, 0.0) would be touching a wall",
        ),
    ],
)
def test_out_of_bounds_worlds(write_world, tiny_raw, key, value, message):
    tiny_raw[key] = value
    path = write_world(tiny_raw)
    with pytest.raises(WorldError) as err:
        load_world(path)
    assert str(path) in str(err.value) and message in str(err.value)


@pytest.mark.parametrize("name", ["../../x", "/abs/path", "", ".hidden", "a/b", "x" * 101, "nul\x00byte"])
def test_a_world_name_that_is_not_a_plain_file_name_is_refused(tiny_raw, name):
    with pytest.raises(WorldError, match=r"name: .* is not a world name: letters, digits"):
        parse_world({**tiny_raw, "name": name}, source="w.yaml")
    assert parse_world({**tiny_raw, "name": "room-1_b.2"}, source="w.yaml").name == "room-1_b.2"
    unnamed = {k: v for k, v in tiny_raw.items() if k != "name"}
    assert parse_world(unnamed, source="my room.yaml").name == "my_room"  # a file's stem made a name
    assert parse_world(unnamed, source="<world>").name == "_world_"


def test_a_pipe_or_a_device_is_refused_without_reading_it(tmp_path):
    import os

    fifo = tmp_path / "x.yaml"
    os.mkfifo(fifo)
    with pytest.raises(WorldError, match=r"x\.yaml: not a regular file"):
        load_world(fifo)  # opening a FIFO would wait for a writer forever
    link = tmp_path / "zero.yaml"
    link.symlink_to("/dev/zero")
    with pytest.raises(WorldError, match=r"zero\.yaml: not a regular file"):
        load_world(link)
