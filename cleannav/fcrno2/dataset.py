"""The FCRNO2 dataset (paper Section IV-A): RGB frames with their metric depth and dirt truth.

On disk a dataset is a folder with `meta.json` (the config that made it and the frame counts) and
one tensordict memmap per split (`train`, `val` from the training world, `test` from the test
world; splits never share a trajectory). Keys: `rgb` (N, H, W, 3) uint8, `depth` (N, 1, H, W)
float16 metres (0 = invalid), `dirt` (N, 1, H, W) uint8 (the dirt truth x 255), `trajectory`.

Collection writes into `<out>.partial/` and records its progress after every trajectory; each
trajectory is seeded by its own index, so a killed run resumes into the same dataset it would have
made. Only a finished collection is renamed to `<out>`: a folder there is always complete.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import time
from pathlib import Path
from typing import Iterator

import numpy as np
import torch
import torch.nn.functional as F
from omegaconf import MISSING
from tensordict import TensorDict
from tqdm import tqdm

from cleannav.configs import COUNT, check_config, ranged, register
from cleannav.files import atomic_write_bytes, atomic_write_dir, disk_full, free_bytes
from envs import Camera, CleaningEnv, LayoutSchedule, Rules, load_world
from envs.geometry import FreeSpace
from envs.layouts import TRAINING_ROOM_SEEDS
from envs.procedural import generate_room
from envs.robot import LEFT, N_ACTIONS, RIGHT, STRAIGHT
from envs.world import ROBOT_RADIUS, World

SPLITS = ("train", "val", "test")
UNSEEN = "unseen"
"""`test_world: unseen`: the test split from the unseen suite's rooms."""
FORMAT = "cleannav-fcrn-dataset/1"


@dataclasses.dataclass
class CollectConfig:
    """What to collect (the schema of recipes/config/collect_dataset.yaml, which holds the values):
    frame counts, image size, worlds, trajectory shape and the seed.

    `procedural_rooms`: the share of train and val trajectories in a procedural training room (seeds below
    `TRAINING_ROOM_SEEDS`, a new room each) instead of `train_world`; `test_world: unseen` takes the test
    trajectories in the first `unseen_rooms` rooms of the unseen suite, in turn, so FCRNO2 can be measured on
    rooms it never saw."""

    frames: int = ranged(3, integer=True)
    width: int = ranged(8, integer=True)
    height: int = ranged(8, integer=True)
    label_width: int = ranged(8, integer=True)
    label_height: int = ranged(8, integer=True)
    train_world: str = MISSING
    test_world: str = MISSING
    val_fraction: float = ranged(0, 0.45)
    test_fraction: float = ranged(0, 0.45)
    trajectory_steps: int = ranged(**COUNT)
    every: int = ranged(**COUNT)
    random_layouts: float = ranged(0, 1)
    procedural_rooms: float = ranged(0, 1)
    unseen_rooms: int = ranged(**COUNT)
    seed: int = ranged(0, integer=True)

    def counts(self) -> dict[str, int]:
        test = max(1, round(self.frames * self.test_fraction))
        val = max(1, round(self.frames * self.val_fraction))
        return {"train": self.frames - val - test, "val": val, "test": test}


@dataclasses.dataclass
class CollectRecipeConfig(CollectConfig):
    """recipes/config/collect_dataset.yaml: the dataset's settings, where to write it, a progress bar."""

    out: str = MISSING
    progress: bool = MISSING


SOURCE = "recipes/config/collect_dataset.yaml (with its overrides)"


def dataset_settings(cfg) -> CollectConfig:
    """The `CollectConfig` part of a composed collect_dataset config."""
    return CollectConfig(**{f.name: cfg[f.name] for f in dataclasses.fields(CollectConfig)})


register(CollectRecipeConfig, "collect_dataset_schema")


class DatasetError(ValueError):
    """A dataset folder that cannot be used; the message names the file and the field."""


def _layout_envs(world: World, cfg: CollectConfig, random_layouts: bool = True) -> list[CleaningEnv]:
    """The world with its own dirt layout, and the same world with a new random layout each episode (or, without
    `random_layouts`, the one env twice: a procedural room's layout is already random)."""
    camera, rules = Camera(cfg.width, cfg.height, depth_gt=True, dirt_gt=True), Rules(mode="eval")
    own = CleaningEnv(world, camera, rules)
    shuffled = CleaningEnv(world, camera, rules, layout=LayoutSchedule("random", warmup=0, every=1))
    return [own, shuffled if random_layouts else own]


def _wander(depth: np.ndarray, rng: np.random.Generator, turning: int) -> tuple[int, int]:
    """A scripted cover-the-room motion: straight ahead, turning away while something is close."""
    h, w = depth.shape
    ahead = depth[h // 2 :, w // 3 : 2 * w // 3]
    valid = ahead[ahead > 0]
    near = valid.size > 0 and float(valid.min()) < 0.9
    if near:
        turning = turning or (LEFT if rng.random() < 0.5 else RIGHT)
        return turning, turning
    if rng.random() < 0.15:
        return int(rng.integers(N_ACTIONS)), 0
    return STRAIGHT, 0


def _trajectory(
    envs: list[CleaningEnv], space: FreeSpace, cfg: CollectConfig, rng: np.random.Generator
) -> Iterator[TensorDict]:
    """One seeded trajectory from a random free pose; yields every `every`-th observation."""
    env = envs[int(rng.random() < cfg.random_layouts)]
    env.set_seed(int(rng.integers(2**31)))
    start = torch.tensor(space.random_pose(rng), dtype=torch.float64)
    td = env.reset(TensorDict({"start_pose": start}, []))
    scripted, turning = rng.random() < 0.6, 0
    for step in range(cfg.trajectory_steps):
        if step % cfg.every == 0:
            yield td
        if scripted:
            action, turning = _wander(td["depth_gt"][0].numpy(), rng, turning)
        else:
            action = int(rng.integers(N_ACTIONS))
        td = env.step(td.set("action", torch.tensor(action)))["next"]


def _frame(td: TensorDict, cfg: CollectConfig) -> dict[str, torch.Tensor]:
    """The stored frame: RGB at the camera's size, depth and dirt truth at the label size (nearest
    neighbour, which keeps invalid depth at 0 and dirt edges sharp)."""
    depth, dirt = td["depth_gt"], td["dirt_gt"]
    if (cfg.label_height, cfg.label_width) != tuple(depth.shape[-2:]):
        size = (cfg.label_height, cfg.label_width)
        depth, dirt = (F.interpolate(x[None], size=size, mode="nearest")[0] for x in (depth, dirt))
    return {"rgb": td["pixels"], "depth": depth.half(), "dirt": (dirt * 255).round().to(torch.uint8)}


def frame_bytes(cfg: CollectConfig) -> int:
    """Bytes one frame takes on disk: RGB uint8, depth float16 and dirt uint8 at the label size, the trajectory."""
    return cfg.height * cfg.width * 3 + cfg.label_height * cfg.label_width * (2 + 1) + 4


def _empty_split(path: Path, n: int, cfg: CollectConfig) -> TensorDict:
    """A split's memmaps with their disk blocks reserved (no sparse files: a full disk fails here, not with a
    SIGBUS mid-collection), built under a temp name and renamed, so a split folder is always whole."""
    h, w, lh, lw = cfg.height, cfg.width, cfg.label_height, cfg.label_width
    template = TensorDict(
        {
            "rgb": torch.zeros(1, h, w, 3, dtype=torch.uint8).expand(n, h, w, 3),
            "depth": torch.zeros(1, 1, lh, lw, dtype=torch.float16).expand(n, 1, lh, lw),
            "dirt": torch.zeros(1, 1, lh, lw, dtype=torch.uint8).expand(n, 1, lh, lw),
            "trajectory": torch.zeros(1, dtype=torch.int32).expand(n),
        },
        [n],
    )

    def reserve(tmp: Path) -> None:
        template.memmap_like(tmp)
        for file in tmp.rglob("*.memmap"):
            with open(file, "r+b") as f:
                os.posix_fallocate(f.fileno(), 0, file.stat().st_size)

    atomic_write_dir(path, reserve, needed=n * frame_bytes(cfg))
    return TensorDict.load_memmap(path)


def _check_room(out: Path, partial: Path, cfg: CollectConfig) -> None:
    """Refuse a collection the disk cannot hold, before anything is written."""
    needed = cfg.frames * frame_bytes(cfg)
    if partial.exists():
        needed -= sum(f.stat().st_blocks * 512 for f in partial.rglob("*.memmap"))
    if needed > free_bytes(out.parent):
        raise disk_full(out, needed)


def collect(cfg: CollectConfig, out: str | Path, progress: bool = True) -> Path:
    """Collect (or resume collecting) a dataset into `out`; returns `out`.

    Everything is checked before the first file is written (the worlds, the free disk space); a
    collection killed at any moment resumes, or says what to delete.
    """
    check_config(cfg, SOURCE)
    out = Path(out)
    partial = out.with_name(out.name + ".partial")
    if out.exists():
        raise FileExistsError(f"{out}: a finished dataset is already there; choose another `out` or delete it")
    worlds = {
        "train": load_world(cfg.train_world),
        "test": None if cfg.test_world == UNSEEN else load_world(cfg.test_world),
    }
    if (partial / "meta.json").exists():  # killed while it was being renamed: it is complete
        return _finish(partial, out)
    _check_room(out, partial, cfg)
    state = _open_progress(partial, cfg)
    counts = cfg.counts()
    splits = {s: _open_split(partial, s, counts[s], state, cfg) for s in SPLITS}
    began, new_frames = time.perf_counter(), 0
    bar = tqdm(
        total=cfg.frames, initial=sum(state["frames"].values()), desc="collect", unit="frame", disable=not progress
    )
    for split_id, split in enumerate(SPLITS):
        world = worlds["test" if split == "test" else "train"]  # None: every trajectory in its own unseen room
        envs, space = (_layout_envs(world, cfg), FreeSpace(world, ROBOT_RADIUS)) if world else ([], None)
        try:
            while state["frames"][split] < counts[split]:
                new_frames += _collect_trajectory(envs, space, cfg, splits[split], state, split, split_id, bar)
                _write_json(partial / "progress.json", state)
        finally:
            for env in envs:
                env.close()
    bar.close()
    elapsed = time.perf_counter() - began
    meta = {
        "format": FORMAT,
        "config": dataclasses.asdict(cfg),
        "counts": counts,
        "trajectories": state["trajectories"],
        "rooms": state.get("rooms"),
        "frames_per_second": new_frames / max(elapsed, 1e-9),
    }
    _write_json(partial / "meta.json", meta)
    return _finish(partial, out)


def unseen_name(k: int) -> str:
    """The name of the unseen suite's room k (`cleannav.evaluation.suite.UnseenSuite`)."""
    return f"unseen_{TRAINING_ROOM_SEEDS + k}"


def _room_of(cfg: CollectConfig, split: str, k: int, rng: np.random.Generator) -> int | None:
    """The procedural room (its seed) trajectory k of `split` runs in, or None for the split's world. No random
    number is drawn when `procedural_rooms` is 0, so such a dataset is the one collected before the option."""
    if split == "test":
        return TRAINING_ROOM_SEEDS + k % cfg.unseen_rooms if cfg.test_world == UNSEEN else None
    if cfg.procedural_rooms and rng.random() < cfg.procedural_rooms:
        return int(rng.integers(TRAINING_ROOM_SEEDS))
    return None


def _collect_trajectory(
    envs: list[CleaningEnv],
    space: FreeSpace,
    cfg: CollectConfig,
    data: TensorDict,
    state: dict,
    split: str,
    split_id: int,
    bar,
) -> int:
    """Write the next trajectory of `split` into `data`; returns its number of frames."""
    k = state["trajectories"][split]
    rng = np.random.default_rng([cfg.seed, split_id, k])
    room = _room_of(cfg, split, k, rng)
    state.setdefault("rooms", {s: [] for s in SPLITS})[split].append(room)
    if room is not None:
        world = generate_room(room, name=unseen_name(room - TRAINING_ROOM_SEEDS) if split == "test" else None)
        envs, space = _layout_envs(world, cfg, random_layouts=False), FreeSpace(world, ROBOT_RADIUS)
    try:
        written = _write_trajectory(envs, space, cfg, data, state, split, k, rng, bar)
    finally:
        if room is not None:
            envs[0].close()
    state["trajectories"][split] = k + 1
    return written


def _write_trajectory(
    envs: list[CleaningEnv],
    space: FreeSpace,
    cfg: CollectConfig,
    data: TensorDict,
    state: dict,
    split: str,
    k: int,
    rng: np.random.Generator,
    bar,
) -> int:
    """Write trajectory k's frames into `data` until the split is full; returns their number."""
    count, written = data.batch_size[0], 0
    for td in _trajectory(envs, space, cfg, rng):
        i = state["frames"][split]
        if i >= count:
            break
        data[i] = TensorDict({**_frame(td, cfg), "trajectory": torch.tensor(k, dtype=torch.int32)}, [])
        state["frames"][split] = i + 1
        written += 1
        bar.update(1)
    return written


def _finish(partial: Path, out: Path) -> Path:
    partial.rename(out)
    (out / "progress.json").unlink(missing_ok=True)
    return out


def _open_split(partial: Path, split: str, n: int, state: dict, cfg: CollectConfig) -> TensorDict:
    """A split's memmaps: those on disk, or new ones where none (or a half-made folder) is there."""
    path = partial / split
    if (path / "meta.json").exists():
        try:
            data = TensorDict.load_memmap(path)
        except Exception as err:
            raise DatasetError(
                f"{path}: cannot load the split being collected ({err}); delete {partial} to start the collection again"
            ) from err
        if (
            data.batch_size[0] == n
            and data["rgb"].shape[1:] == (cfg.height, cfg.width, 3)
            and data["depth"].shape[2:] == (cfg.label_height, cfg.label_width)
        ):
            return data
        if state["frames"][split] > 0:
            raise DatasetError(
                f"{path}: holds {tuple(data['rgb'].shape)} images, not {n} of {cfg.height} x "
                f"{cfg.width}; delete {partial} to start the collection again"
            )
    elif state["frames"][split] > 0:
        raise DatasetError(
            f"{path / 'meta.json'}: missing, but {partial / 'progress.json'} records "
            f"{state['frames'][split]} frames of it; delete {partial} to start the collection again"
        )
    shutil.rmtree(path, ignore_errors=True)
    return _empty_split(path, n, cfg)


def _open_progress(partial: Path, cfg: CollectConfig) -> dict:
    """The saved progress of an interrupted collection with the same config, or a fresh start (also when
    a kill came before the first progress file was written: no frame counts yet)."""
    wanted = dataclasses.asdict(cfg)
    path = partial / "progress.json"
    if not path.exists():
        partial.mkdir(parents=True, exist_ok=True)
        state = {"config": wanted, "frames": dict.fromkeys(SPLITS, 0), "trajectories": dict.fromkeys(SPLITS, 0)}
        _write_json(path, state)
        return state
    state = _read_json(path)
    for key, value in wanted.items():
        if state.get("config", {}).get(key) != value:
            raise DatasetError(
                f"{path}: config.{key} is {state.get('config', {}).get(key)!r} on disk but "
                f"{value!r} now; resume with the same settings or delete {partial}"
            )
    return state


def _write_json(path: Path, data: dict) -> None:
    atomic_write_bytes(path, json.dumps(data, indent=2).encode())


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError as err:
        raise DatasetError(f"{path}: missing") from err
    except (OSError, json.JSONDecodeError) as err:
        raise DatasetError(f"{path}: unreadable or not JSON ({err})") from err


def load_split(root: str | Path, split: str) -> TensorDict:
    """One split of a finished dataset, memory-mapped (nothing is read into RAM until indexed)."""
    root = Path(root)
    meta = _read_json(root / "meta.json")
    if meta.get("format") != FORMAT:
        raise DatasetError(f"{root / 'meta.json'}: format is {meta.get('format')!r}, not a CleanNav FCRN dataset")
    if split not in meta.get("counts", {}):
        raise DatasetError(f"{root / 'meta.json'}: counts has no split {split!r}")
    try:
        td = TensorDict.load_memmap(root / split)
    except Exception as err:
        raise DatasetError(f"{root / split}: cannot load the memmap split ({err})") from err
    missing = {"rgb", "depth", "dirt"} - set(td.keys())
    if missing or td.batch_size[0] != meta["counts"][split]:
        raise DatasetError(
            f"{root / split}: expected {meta['counts'][split]} frames with rgb, depth, dirt; "
            f"found {td.batch_size[0]} frames, missing {sorted(missing)}"
        )
    return td
