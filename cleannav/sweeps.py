"""Hydra multiruns (`-m`): each job writes into its own folder under the sweep's one parent folder.

The recipes' YAML sets `hydra.sweep.dir` (the parent; `runs/sweeps/<date>_<time>` unless overridden) and
`hydra.sweep.subdir` (`folder_name`: the job's values of the swept settings, `reward.k_a=-2__seed=1`, with `/`
written `%` so a path stays one folder; the swept settings are read from the sweep's `multirun.yaml`, which
hydra's sweeper writes before the first job); `job_out` points the job's `out` there. The launcher is hydra's:
the local one by default, `hydra/launcher=submitit_slurm` (SLURM) or `submitit_local` with the `distributed`
extra.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import yaml
from omegaconf import DictConfig, OmegaConf, open_dict

ITEM_SEP = "__"
"""Between a job folder's settings."""


MAX_NAME = 200
"""A folder name longer than this (file systems allow 255 bytes) keeps its start and a hash of the whole."""


def swept_keys(sweep_dir: str | Path) -> set[str] | None:
    """The settings a multirun sweeps (`seed=0,1,2`, `range(...)`, ...), from its `multirun.yaml`; None when
    the sweeper wrote none."""
    saved = Path(sweep_dir) / "multirun.yaml"
    if not saved.is_file():
        return None
    from hydra.core.override_parser.overrides_parser import OverridesParser

    overrides = (yaml.safe_load(saved.read_text()) or {}).get("hydra", {}).get("overrides", {}).get("task", [])
    return {o.key_or_group for o in OverridesParser.create().parse_overrides(overrides) if o.is_sweep_override()}


def folder_name(sweep_dir: str, overrides: list[str]) -> str:
    """A job's folder: its swept settings as `key=value` joined by `ITEM_SEP` (every override when the swept ones
    are unknown), `/` as `%`; `defaults` for none."""
    swept = swept_keys(sweep_dir)
    items = sorted(o for o in overrides if swept is None or o.split("=", 1)[0].lstrip("+~") in swept)
    name = ITEM_SEP.join(items).replace("/", "%") or "defaults"
    if len(name) > MAX_NAME:
        name = f"{name[: MAX_NAME - 11]}-{hashlib.sha1(name.encode()).hexdigest()[:10]}"
    return name


OmegaConf.register_new_resolver(
    "folder_name", lambda sweep_dir, overrides: folder_name(sweep_dir, list(overrides)), replace=True
)


def job_out(cfg: DictConfig) -> DictConfig:
    """In a hydra multirun, set `out` to the job's own folder (`hydra.sweep.dir` / its overrides) and name its
    logger run after that folder (`table1_2-experiment=table1_2__seed=0`); a single run keeps both."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN:
        out = Path(HydraConfig.get().runtime.output_dir)
        with open_dict(cfg):
            cfg.out = str(out)
            cfg.logger.name = f"{cfg.logger.name}-{out.name}"
    return cfg


def job_settings(folder: str) -> dict[str, str] | None:
    """A job folder's name back as its overrides, {key: value} (`%` read as `/`); None for a folder whose name is
    not a job's (an item without `key=value`)."""
    if folder == "defaults":
        return {}
    items = [item.split("=", 1) for item in folder.split(ITEM_SEP)]
    if any(len(item) != 2 or not item[0] for item in items):
        return None
    return {key: value.replace("%", "/") for key, value in items}
