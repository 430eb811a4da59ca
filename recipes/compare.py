"""Compare two rows of finished suites (their folders, or their digests under results/digests/suites/) run for run
over the same rooms and seeds: the median per-run ratio of their steps and the median difference of their bump
events, each with a 95 % bootstrap interval over rooms, and the rooms where each row is better; writes compare.json
and compare.md."""

from __future__ import annotations

import json
from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.configs import check_config
from cleannav.evaluation.compare import compare_markdown, compare_rows, suite_rows
from cleannav.evaluation.config import COMPARE_SOURCE
from cleannav.files import atomic_write_bytes


@hydra.main(config_path="config", config_name="compare", version_base=None)
def main(cfg: DictConfig) -> None:
    check_config(cfg, COMPARE_SOURCE)
    if not cfg.out and Path(cfg.suite).suffix == ".json":
        raise ValueError(f"out: suite={cfg.suite} is a digest, not a folder to write into; give out=")
    rooms_a, seed_a = suite_rows(Path(cfg.suite), "suite")
    rooms_b, seed_b = suite_rows(Path(cfg.b_suite), "b_suite") if cfg.b_suite else (rooms_a, seed_a)
    if seed_a != seed_b:
        raise ValueError(f"b_suite: its runs are seeded from {seed_b}, suite's from {seed_a}; their runs do not pair")
    result = compare_rows(rooms_a, cfg.a, rooms_b, cfg.b)
    out = Path(cfg.out) if cfg.out else Path(cfg.suite) / "compare"
    text = compare_markdown(result)
    atomic_write_bytes(out / "compare.json", json.dumps(result, indent=2).encode())
    atomic_write_bytes(out / "compare.md", text.encode())
    print(text)
    print(f"written: {out / 'compare.json'}, {out / 'compare.md'}")


if __name__ == "__main__":
    main()
