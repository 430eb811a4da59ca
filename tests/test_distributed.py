"""Beyond one machine: collection on Ray (TorchRL's RayCollector, the `distributed` extra), multirun sweeps with
a folder per job, and their aggregation."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
import torch

from cleannav.d3qn.factories import (
    collector_from_config,
    env_from_config,
    replay_from_config,
    store,
    update_weights,
)
from cleannav.d3qn.training import train_d3qn
from tests.conftest import exploration_of, model_of
from tests.recipe_runner import run_here
from tests.test_throughput import config

ROOT = Path(__file__).resolve().parents[1]
TINY_RUN = [
    "perception=ground_truth",
    "image.width=32",
    "image.height=24",
    "logger.backend=csv",
    "replay.storage=memory",
    "replay.capacity=400",
    "random_episodes=1",
    "eval.every=0",
    "max_episode_steps=20",
    "optim.batch_size=4",
    "threads=1",
]
RAY = [
    "collector.backend=ray",
    "collector.workers=2",
    "collector.frames_per_batch=4",
    "ray.num_cpus=2",
    "ray.memory_gb=0.5",
]


def remote_weights(collector) -> dict[str, torch.Tensor]:
    import ray

    state = ray.get(collector.remote_collectors[0].state_dict.remote())["policy_state_dict"]
    return {k: v.clone() for k, v in state.items()}


def test_ray_collectors_feed_the_replay_and_act_with_the_weights_sent(tiny_path, tmp_path):
    pytest.importorskip("ray", reason="the distributed extra: pip install -e '.[distributed]'")
    cfg = config(*TINY_RUN, *RAY, f"world={tiny_path}", f"out={tmp_path / 'run'}")
    specs = env_from_config(cfg, None, world=cfg.world)
    actor = model_of(cfg, specs)
    actor(specs.reset())
    explore, _ = exploration_of(cfg, actor, specs)
    collector = collector_from_config(cfg, None, explore, torch.device("cpu"))
    try:
        replay = replay_from_config(cfg, tmp_path / "run")
        batches = iter(collector)
        for _ in range(3):
            batch = next(batches)
            assert batch.shape == (2, 2)  # (remote collectors, steps): 4 frames a batch
            store(replay, batch, [])
        rows = replay.buffer.storage[: len(replay)]
        assert len(replay) == 12 and set((rows["row"] % 2).tolist()) == {0, 1}  # both workers' frames
        first, second = rows["depth_stack"][0::2], rows["depth_stack"][1::2]
        assert not torch.equal(first, second)  # two envs, two seeds
        before = remote_weights(collector)
        assert before["active"].item() is True
        with torch.no_grad():
            for p in actor.parameters():
                p.add_(0.5)
        explore.set_active(False)
        update_weights(collector, explore, 1, cfg.collector.backend, cfg.collector.weight_update_interval)
        after = remote_weights(collector)
        local = explore.state_dict()
        changed = [k for k in after if not torch.equal(after[k], before[k])]
        assert changed and all(torch.equal(after[k], local[k]) for k in after)
        assert after["active"].item() is False
        next(batches)  # the remote collectors go on with the new weights
    finally:
        collector.shutdown()
        specs.close()


def test_training_with_ray_collectors(tiny_path, tmp_path):
    pytest.importorskip("ray", reason="the distributed extra: pip install -e '.[distributed]'")
    cfg = config(*TINY_RUN, *RAY, f"world={tiny_path}", f"out={tmp_path / 'run'}", "episodes=1000", "max_frames=240")
    result = train_d3qn(cfg)
    assert result["frames"] >= 240 and {h["worker"] for h in result["history"]} == {0, 1}
    state = torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=True)
    assert state["counters"]["frames"] == result["frames"] and state["counters"]["updates"] > 0


def test_without_ray_training_names_the_extra_before_it_builds_or_writes_anything(tiny_path, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray fails
    cfg = config(*TINY_RUN, *RAY, f"world={tiny_path}", f"out={tmp_path / 'run'}")
    with pytest.raises(ImportError, match=r"collector.backend=ray needs Ray: pip install -e '\.\[distributed\]'"):
        train_d3qn(cfg)
    assert not (tmp_path / "run").exists()


def test_a_two_by_two_sweep_gets_a_folder_per_job_and_aggregates(tiny_path, tmp_path):
    sweep = tmp_path / "sweep"
    done = run_here(
        "train_d3qn",
        "-m",
        *TINY_RUN,
        f"world={tiny_path}",
        "episodes=2",
        "seed=0,1",
        "reward.k_a=-1,-2",
        f"hydra.sweep.dir={sweep}",
    )
    assert done.returncode == 0, done.stderr[-3000:]
    jobs = sorted(p.parent.name for p in sweep.glob("*/checkpoint.pt"))
    assert len(jobs) == 4 and all("reward.k_a=" in j and "__seed=" in j for j in jobs)  # named by overrides
    done = run_here("aggregate", f"sweep={sweep}", f"world={tiny_path}", "runs=2", "max_steps=30")
    assert done.returncode == 0, done.stderr[-3000:]
    summary = json.loads((sweep / "aggregate" / "aggregate.json").read_text())
    stats = summary["configurations"]
    assert sorted(stats) == ["reward.k_a=-1", "reward.k_a=-2"]
    for s in stats.values():
        assert sorted(s["seeds"]) == [0, 1] and s["runs"] == 4 and s["reward_last_50"]["n"] == 2
    assert (sweep / "aggregate" / "rewards.png").stat().st_size > 0
    assert "| reward.k_a=-1 | 2 |" in (sweep / "aggregate" / "aggregate.md").read_text()
    for job in sweep.glob("*/checkpoint.pt"):  # each job evaluated into its own folder
        assert (job.parent / "eval" / "results.json").is_file()


def test_aggregating_a_folder_with_no_runs_is_clear(tmp_path):
    from cleannav.evaluation.aggregate import sweep_jobs

    with pytest.raises(ValueError, match=r"sweep: .*empty holds no training run"):
        sweep_jobs(tmp_path / "empty" if (tmp_path / "empty").mkdir() is None else None)
    with pytest.raises(ValueError, match=r"sweep: .*missing is not a folder"):
        sweep_jobs(tmp_path / "missing")


def test_a_cluster_launcher_is_a_config_choice():
    """hydra's submitit launchers (the distributed extra): SLURM by `hydra/launcher=submitit_slurm`, each job
    still in its own folder under the sweep's."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher", reason="the distributed extra")
    from hydra import compose, initialize_config_dir

    from tests.test_d3qn import CONFIG_DIR

    with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        cfg = compose(
            "train_d3qn",
            overrides=["hydra/launcher=submitit_slurm", "hydra.launcher.partition=gpu"],
            return_hydra_config=True,
        )
    assert cfg.hydra.launcher._target_.endswith("SlurmLauncher") and cfg.hydra.launcher.partition == "gpu"
    import cleannav.sweeps  # noqa: F401  (registers the folder_name resolver, as the recipes do)

    assert cfg.hydra.sweep.subdir == "defaults"  # the job's overrides name its folder; hydra's own do not
