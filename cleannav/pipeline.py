"""The whole pipeline, stage by stage (collect, FCRNO2, D3QNI2, evaluate, report), for `make demo`
and the paper reproduction. A stage whose output is already there is reused (or resumed), so a run
that was stopped picks up where it was; each stage's config is the recipe's own YAML plus overrides.
"""

from __future__ import annotations

import json
from pathlib import Path

from hydra import compose
from omegaconf import DictConfig, OmegaConf

from cleannav.d3qn_training import summarize, train_d3qn
from cleannav.dataset import CollectConfig, collect
from cleannav.evaluation import evaluate, table
from cleannav.fcrn_training import train_fcrno2
from cleannav.io import atomic_write_bytes
from envs import load_world

PAPER_TABLE_II = {
    "random": (8410, 211, "28m 35s"), "table1_2": (9891, 190, "29m 24s"), "table1_3": (15245, 293, "49m 26s"),
    "table1_4": (32533, 615, "1h 42m 52s"), "table1_5": (14685, 461, "44m 37s"), "table1_6": (None, None, None),
    "table1_7": (66768, 455, "3h 01m 15s"), "table1_8": (12085, 160, "29m 31s"),
}
"""The paper's Table II (avg. steps, bumps, test time; #6 never finished), from anchors.md."""


def _overrides(values: dict, prefix: str = "") -> list[str]:
    """Nested settings as hydra override strings: {"optim": {"epochs": 4}} -> ["optim.epochs=4"]."""
    out = []
    for key, value in values.items():
        if isinstance(value, dict) and key != "experiment":
            out += _overrides(value, f"{prefix}{key}.")
        else:
            out.append(f"{prefix}{key}={value if isinstance(value, str) else json.dumps(value)}")
    return out


def ensure_dataset(settings: dict | DictConfig, out: Path) -> Path:
    """The stage's dataset: collected, or reused when a finished one is there."""
    if (out / "meta.json").exists():
        return out
    return collect(CollectConfig(**_plain(settings, {})), out)


def _plain(settings: dict | DictConfig, extra: dict) -> dict:
    base = OmegaConf.to_container(settings, resolve=True) if isinstance(settings, DictConfig) else dict(settings)
    return {**base, **extra}


def ensure_fcrno2(settings: dict | DictConfig, **extra) -> tuple[Path, dict]:
    """Train (or resume, or reuse) an FCRNO2; returns its checkpoint and metrics."""
    cfg = compose("train_fcrno2", overrides=_overrides(_plain(settings, extra)))
    out = Path(cfg.out)
    if (out / "metrics.json").exists():
        return out / "checkpoint.pt", json.loads((out / "metrics.json").read_text())
    cfg.resume = (out / "checkpoint.pt").exists()
    return out / "checkpoint.pt", train_fcrno2(cfg)


def ensure_d3qn(settings: dict | DictConfig, **extra) -> Path:
    """Train (or resume) a D3QNI2 to its episode count; returns its checkpoint."""
    cfg = compose("train_d3qn", overrides=_overrides(_plain(settings, extra)))
    out = Path(cfg.out)
    done = out / "training.json"
    if not done.exists():
        cfg.resume = (out / "checkpoint.pt").exists()
        summary = summarize(train_d3qn(cfg))
        atomic_write_bytes(done, json.dumps(summary, indent=2).encode())
    return out / "checkpoint.pt"


def evaluate_and_report(world: str, policies: dict[str, str], runs: int, max_steps: int, out: Path,
                        title: str, notes: str, with_paper: bool = False) -> Path:
    """Evaluate the named policies (name: spec) and write `out/report.md`."""
    results = evaluate(load_world(world), list(policies.values()), runs, out, max_steps)
    named = dict(zip(policies, results.values()))
    lines = [f"# {title}", "", notes, "", "## Test protocol (Table II columns)", "", table(named).rstrip(), ""]
    if with_paper:
        lines += ["## Beside the paper's Table II (Gazebo)", "", "| policy | paper avg. steps | paper avg. bumps | "
                  "paper test time | ours avg. steps | ours avg. bumps |", "|---|---|---|---|---|---|"]
        for name, result in named.items():
            steps, bumps, time_ = PAPER_TABLE_II.get(name, (None, None, None))
            a = result["averages"]
            ours = f"{a['steps']:,.0f}" if a["steps"] is not None else "did not finish"
            lines.append(f"| {name} | {steps if steps else '-'} | {bumps if bumps else '-'} | {time_ or '-'} | "
                         f"{ours} | {a['bumps']:,.0f} |")
        lines.append("")
    lines += ["## Dirt visited over steps", "", "![coverage](coverage.png)", "", "## Route maps", ""]
    for name, result in named.items():
        lines += [f"![{name} run {k + 1}]({Path(r['route_map']).relative_to(out)})" for k, r in enumerate(result["runs"])]
    report = atomic_write_bytes(out / "report.md", ("\n".join(lines) + "\n").encode())
    print(table(named))
    return report
