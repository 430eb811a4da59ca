"""The navigator's ablation (`recipes/ablate_navigator.py`): each variant removes the ingredient it names from the
navigator preset and nothing else; a tiny ablation trains (each variant under the ablation's budget of minutes),
exports and evaluates every variant alone, then resumes without training again; bad settings are refused before
any write."""

from __future__ import annotations

import pytest
import torch
import yaml
from hydra import initialize_config_dir
from omegaconf import OmegaConf

from cleannav.pipeline import stage_config
from tests.conftest import TINY_CAMERA
from tests.recipe_runner import ROOT, run_here

CONFIG = yaml.safe_load((ROOT / "recipes" / "config" / "ablate_navigator.yaml").read_text())
ABLATED = sorted(name for name in CONFIG["variants"] if name != "navigator")


def leaves(tree: dict, prefix: str = "") -> dict:
    """A nested config as {dotted key: value}."""
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict) and value:
            out.update(leaves(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def navigator_leaves(*overrides: dict) -> dict:
    """The navigator preset's config with `overrides`, as the ablation composes a variant's."""
    with initialize_config_dir(config_dir=str(ROOT / "recipes" / "config"), version_base=None):
        cfg = stage_config("train_d3qn", {"experiment": "navigator"}, *overrides)
    return leaves(OmegaConf.to_container(cfg, resolve=True))


@pytest.mark.parametrize("name", ABLATED)
def test_each_variant_changes_exactly_the_settings_it_names_of_the_navigator_preset(name):
    preset, variant = navigator_leaves(), navigator_leaves(CONFIG["variants"][name])
    changed = {key for key in preset if preset[key] != variant[key]}
    assert changed == set(leaves(CONFIG["variants"][name]))  # each named setting differs, and nothing else


TINY = [
    *(f"+train.{o}" for o in TINY_CAMERA),
    "+train.init_from=null",
    "+train.collector.workers=1",
    "+train.collector.frames_per_batch=5",
    "+train.replay.storage=memory",
    "+train.replay.capacity=500",
    "+train.episodes=2",
    "+train.max_episode_steps=10",
    "+train.demonstrations.episodes=1",
    "+train.demonstrations.pretrain=2",
    "+train.optim.batch_size=4",
    "+train.checkpoint.every=1",
    "+train.checkpoint.keep=0",
    "+train.eval.every=0",
    "+train.logger.backend=none",
    "+train.layout.curriculum=2",
    "+evaluate.unseen.rooms=1",
    "+evaluate.unseen.with_test=false",
    "evaluate.max_steps=12",
    "evaluate.workers=1",
]
"""A tiny ablation: two episodes a variant in the smallest generated rooms, one unseen room of 12 steps."""


def test_a_tiny_ablation_trains_exports_and_evaluates_each_variant_alone_then_resumes(trained_run, tmp_path):
    two = ["~variants." + name for name in ABLATED if name != "no_map"]
    args = [*TINY, *two, f"eyes={trained_run / 'fcrno2' / 'checkpoint.pt'}", f"out={tmp_path}"]
    first = run_here("ablate_navigator", *args)
    assert first.returncode == 0, first.stderr[-2000:]
    table = (tmp_path / "table.md").read_text()
    assert "navigator 2 episodes in" in table and "no_map 2 episodes in" in table
    for name in ("navigator", "no_map"):
        assert (tmp_path / name / "training.json").is_file() and (tmp_path / "robots" / f"{name}.pt").is_file()
        row = next(line for line in table.splitlines() if line.startswith(f"| {name} "))
        assert "network 100%" in row  # reflexes=[none]: the network chose every action
        saved = torch.load(tmp_path / name / "checkpoint.pt", weights_only=True)["config"]
        assert saved["budget_minutes"] == CONFIG["budget_minutes"]  # train_d3qn counts it over the variant's starts
    trained = {n: (tmp_path / n / "checkpoint.pt").stat().st_mtime for n in ("navigator", "no_map")}
    again = run_here("ablate_navigator", *args)
    assert again.returncode == 0, again.stderr[-2000:]
    assert {n: (tmp_path / n / "checkpoint.pt").stat().st_mtime for n in trained} == trained
    assert (tmp_path / "table.md").read_text() == table


@pytest.mark.parametrize(
    "override, message",
    [
        ("eyes=/nonexistent/eyes.pt", "eyes: /nonexistent/eyes.pt is not a file"),
        ("evaluate.suite=null", "evaluate.suite: the ablation runs on a suite"),
    ],
)
def test_missing_eyes_or_no_suite_is_refused_before_anything_is_written(override, message, tmp_path):
    done = run_here("ablate_navigator", override, f"out={tmp_path / 'out'}")
    assert done.returncode != 0 and message in done.stderr, done.stderr[-1500:]
    assert not (tmp_path / "out").exists()
