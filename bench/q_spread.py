"""How far a run's Q-network still tells its actions apart, checkpoint by checkpoint: on one fixed sample of a
replay's steps, the spread of the action values (max - min over the 7 actions, its median and 90th percentile),
the share of steps whose greedy action is the teacher's, and the share of the dueling head's hidden units active
(above 0) on a step, in each stream. A stream whose units are all off on every state (dormant units, Sokar et al.
2023) gives every action the same value, and the greedy action is noise. The replay comes from any run of the same
views whose checkpoint saved it; each checkpoint is read with its own head:

    python bench/q_spread.py --replay RUN CHECKPOINT.pt [CHECKPOINT.pt ...] [--init] [--rows 1024] [--json]

`--init` also scores the replay run's `init_from` (the weights its training started from).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch
from omegaconf import OmegaConf
from teacher_fit import head_hidden, load_run, q_values, taught_actions

from cleannav.checkpoints import load_checkpoint
from cleannav.d3qn.policy_file import CHECKPOINT_KIND
from cleannav.d3qn.training import init_weights
from cleannav.device import set_threads


def sample_rows(replay, rows: int, seed: int):
    """`rows` transitions drawn once from the replay's complete stacks, and the teacher's action of each."""
    stored = replay.buffer.storage[torch.arange(len(replay))]
    ids = torch.arange(len(replay))[replay.stackable(stored)]
    picked = ids[torch.randperm(len(ids), generator=torch.Generator().manual_seed(seed))[:rows]]
    sample = replay.transitions(replay.buffer.storage[picked])
    return sample, taught_actions(sample)


def spread(actor, sample, taught: torch.Tensor) -> dict[str, float]:
    """The action values' spread, the greedy action's agreement with the teacher and each stream's active units."""
    with torch.no_grad(), head_hidden(actor) as hidden:
        values = q_values(actor, sample)
    gap = values.max(-1).values - values.min(-1).values
    record = {"spread_median": float(gap.median()), "spread_p90": float(gap.quantile(0.9))}
    record["greedy_is_teacher"] = float((values.argmax(-1) == taught).float().mean())
    record.update({f"{s}_active": float((out > 0).float().mean()) for s, out in hidden.items()})
    return record


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replay", type=Path, required=True, help="a train_d3qn folder with its replay saved")
    parser.add_argument("checkpoints", type=Path, nargs="*", help="training checkpoints (e.g. snapshots/*.pt)")
    parser.add_argument("--init", action="store_true", help="also score the replay run's init_from")
    parser.add_argument("--rows", type=int, default=1024)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    set_threads(1)
    cfg, actor, *_, replay = load_run(args.replay, None, scratch=True)
    sample, taught = sample_rows(replay, args.rows, args.seed)
    actors, scored = {cfg.model.head: actor}, []  # one Q-network a head, the run and its replay loaded once each
    if args.init:
        init_weights(cfg, actor)
        scored.append({"checkpoint": str(cfg.init_from), **spread(actor, sample, taught)})
    for path in args.checkpoints:
        state = load_checkpoint(path, CHECKPOINT_KIND, ("config", "actor"))
        head = OmegaConf.create(state["config"]).model.head
        if head not in actors:
            actors[head] = load_run(args.replay, None, scratch=True, head=head)[1]
        actors[head].load_state_dict(state["actor"])
        scored.append({"checkpoint": str(path), **spread(actors[head], sample, taught)})
    for record in scored:
        print(json.dumps(record) if args.json else record)


if __name__ == "__main__":
    main()
