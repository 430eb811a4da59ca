"""How much of a teacher's choice a memory could add to what the views show: a recurrent core's held-out accuracy
against a feed-forward one's, both on the same frozen features of the same teacher steps.

Behaviour cloning first fits D3QNI2 to the teacher's actions (cross-entropy over its Q-values, as
`teacher_fit.py --loss ce`) on the first env worker's steps. Its dueling head's hidden units (both streams, 1,024
a step) are then each step's features, frozen. Two small heads learn the teacher's action from them, on the same
fitted steps: `mlp`, from the step's features alone, and `lstm`, an LSTM over the episode's steps so far
(R2D2-style: windows of `--chunk` steps from a zero state, the loss on those after the first `--burn-in`). Both
are scored on the fitted and the held-out workers' episodes (other rooms), read in windows as training reads them.
Where the LSTM scores above the MLP, the teacher's choice depends on the past in a way the views do not show (the
explorer's held goal and path, the escape turn's phase), and a recurrent core could learn it. Read a run that
saved its replay (`teacher_fit.py`'s collection command):

    python bench/memory_fit.py --run OUT [--cnn-updates 1000] [--updates 2000] [--json]
"""

from __future__ import annotations

import argparse
import functools
import json
import time
from pathlib import Path

import torch
import torch.nn.functional as F
from teacher_fit import head_hidden, load_run, q_values, taught_actions, taught_rows
from torch import nn

from cleannav.d3qn.augment import mirror_half
from cleannav.device import set_threads
from cleannav.files import atomic_write
from envs.robot import N_ACTIONS

EVAL_BATCH = 64


def fit_cnn(actor, replay, fit: torch.Tensor, updates: int, lr: float, batch_size: int) -> None:
    """Behaviour cloning of the teacher's actions on the rows `fit`: cross-entropy over the Q-values as logits,
    each transition mirrored with probability 1/2 (the fit `teacher_fit.py` found best held out)."""
    optimizer = torch.optim.Adam(actor.parameters(), lr=lr)
    for _ in range(updates):
        sample = mirror_half(replay.transitions(replay.buffer.storage[fit[torch.randint(len(fit), (batch_size,))]]))
        loss = F.cross_entropy(q_values(actor, sample), taught_actions(sample))
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()


def features(actor, replay, ids: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(len(ids), 1,024) the dueling head's hidden units of each row (value stream, then advantage), and the
    network's own greedy action of each."""
    parts, greedy = [], []
    with torch.no_grad(), head_hidden(actor) as hidden:
        for start in range(0, len(ids), EVAL_BATCH):
            sample = replay.transitions(replay.buffer.storage[ids[start : start + EVAL_BATCH]])
            greedy.append(q_values(actor, sample).argmax(-1))
            parts.append(torch.cat([hidden["value"], hidden["advantage"]], dim=-1))
    return torch.cat(parts), torch.cat(greedy)


def frozen_features(actor, replay, ids, fit, args, batch_size: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Every row's features and greedy action (zero where not in `ids`) after `fit_cnn`; read from `--features`
    where that file holds them for the same run and fit, else computed and written there."""
    key = {"run": str(Path(args.run).resolve()), "cnn_updates": args.cnn_updates, "lr": args.lr, "seed": args.seed}
    path = Path(args.features) if args.features else None
    if path is not None and path.exists():
        saved = torch.load(path, weights_only=True)
        if saved["key"] != key:
            raise SystemExit(f"{path}: field 'key' is {saved['key']}, not this fit's {key}")
        return saved["features"], saved["greedy"]
    fit_cnn(actor, replay, fit, args.cnn_updates, args.lr, batch_size)
    taught, chosen = features(actor, replay, ids)
    feats, greedy = taught.new_zeros(len(replay), taught.shape[1]), chosen.new_zeros(len(replay))
    feats[ids], greedy[ids] = taught, chosen
    if path is not None:
        atomic_write(path, lambda tmp: torch.save({"key": key, "features": feats, "greedy": greedy}, tmp))
    return feats, greedy


def episodes(rows, ids: torch.Tensor, workers: int) -> list[torch.Tensor]:
    """The row ids `ids` (sorted) split into episodes: each worker's rows in step order, a new episode where the
    step count restarts at 0."""
    out = []
    for worker in range(workers):
        mine = ids[rows["row"][ids] % workers == worker]
        starts = (rows["step_count"][mine] == 0).nonzero().reshape(-1).tolist()
        bounds = sorted({0, *starts, len(mine)})
        out += [mine[a:b] for a, b in zip(bounds, bounds[1:]) if b > a]
    return out


class MemoryHead(nn.Module):
    """Features, layer-normed -> 256 units -> (when `recurrent`, plus an LSTM of 256 over them: a residual, so the
    recurrent head can do at least what the feed-forward one does) -> the 7 action logits."""

    def __init__(self, features: int, actions: int, recurrent: bool, hidden: int = 256) -> None:
        super().__init__()
        self.inp = nn.Sequential(nn.LayerNorm(features), nn.Linear(features, hidden), nn.ReLU())
        self.lstm = nn.LSTM(hidden, hidden, batch_first=True) if recurrent else None
        self.out = nn.Linear(hidden, actions)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x (B, T, features) -> (B, T, actions); the LSTM starts each sequence from a zero state."""
        h = self.inp(x)
        return self.out(h + self.lstm(h)[0] if self.lstm is not None else h)


def chunks(seqs: list[torch.Tensor], length: int, count: int) -> torch.Tensor:
    """(count, length) positions into the concatenated sequences: random windows, each inside one episode (the
    episodes shorter than `length` are left out)."""
    offsets = torch.cumsum(torch.tensor([0] + [len(s) for s in seqs]), 0)
    long = [i for i, s in enumerate(seqs) if len(s) >= length]
    picks = torch.tensor(long)[torch.randint(len(long), (count,))]
    starts = [int(offsets[i]) + int(torch.randint(len(seqs[i]) - length + 1, ())) for i in picks.tolist()]
    return torch.tensor(starts)[:, None] + torch.arange(length)[None, :]


def accuracy(
    head: MemoryHead, feats: torch.Tensor, labels: torch.Tensor, seqs: list[torch.Tensor], chunk: int, burn_in: int
) -> float:
    """The share of steps whose argmax is the label, each episode read as training reads it: windows of `chunk`
    steps from a zero state, `chunk - burn_in` apart, each scoring its steps after the burn-in (the first window
    all of its steps, from the episode's start)."""
    hits = total = 0
    with torch.no_grad():
        for seq in seqs:
            for start in range(0, max(len(seq) - burn_in, 1), chunk - burn_in):
                window = seq[start : start + chunk]
                first = 0 if start == 0 else burn_in
                chosen = head(feats[window][None]).argmax(-1)[0][first:]
                hits += int((chosen == labels[window][first:]).sum())
                total += len(chosen)
    return hits / total


def train_head(head, feats, labels, fit_seqs, held_seqs, args, name: str) -> list[dict]:
    """`args.updates` Adam steps on windows of the fitted episodes; the scores every quarter."""
    optimizer = torch.optim.Adam(head.parameters(), lr=args.head_lr)
    points = []
    for update in range(1, args.updates + 1):
        windows = chunks(fit_seqs, args.chunk, args.batch)
        logits = head(feats[windows])[:, args.burn_in :]
        loss = F.cross_entropy(logits.reshape(-1, logits.shape[-1]), labels[windows][:, args.burn_in :].reshape(-1))
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        if update % max(args.updates // 4, 1) == 0:
            score = functools.partial(accuracy, head, feats, labels, chunk=args.chunk, burn_in=args.burn_in)
            point = {"head": name, "updates": update, "fit_accuracy": score(fit_seqs)}
            point["held_out_accuracy"] = score(held_seqs)
            points.append(point)
    return points


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="a train_d3qn folder with its replay saved")
    parser.add_argument("--cnn-updates", type=int, default=1000, help="behaviour-cloning updates of D3QNI2 first")
    parser.add_argument("--lr", type=float, default=1e-3, help="Adam's learning rate for D3QNI2's fit")
    parser.add_argument("--head", default="dueling_leaky", help="D3QNI2's model.head (the navigator's by default)")
    parser.add_argument("--updates", type=int, default=2000, help="updates of each small head")
    parser.add_argument("--head-lr", type=float, default=1e-3)
    parser.add_argument("--chunk", type=int, default=64, help="steps a training window (R2D2's sequence)")
    parser.add_argument("--burn-in", type=int, default=16, help="steps of a window that only warm the LSTM's state")
    parser.add_argument("--batch", type=int, default=16, help="windows an update")
    parser.add_argument("--features", help="a file keeping the fitted network's features, read on a rerun")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if not 0 <= args.burn_in < args.chunk:
        raise SystemExit(f"--burn-in: expected 0 <= burn-in < chunk ({args.chunk}), got {args.burn_in}")
    set_threads(1)
    torch.manual_seed(args.seed)
    show = (lambda r: print(json.dumps(r), flush=True)) if args.json else (lambda r: print(r, flush=True))
    cfg, actor, _loss, _target, replay = load_run(Path(args.run), None, True, args.head)
    rows, ids = taught_rows(replay)
    labels = taught_actions(rows)
    seqs = episodes(rows, ids, replay.workers)
    fit_seqs = [s for s in seqs if int(rows["row"][s[0]]) % replay.workers == 0]
    held_seqs = [s for s in seqs if int(rows["row"][s[0]]) % replay.workers != 0]
    fit = torch.cat(fit_seqs)
    began = time.perf_counter()
    feats, greedy = frozen_features(actor, replay, ids, fit, args, cfg.optim.batch_size)
    own = {"head": "d3qni2", "updates": args.cnn_updates, "seconds": round(time.perf_counter() - began, 1)}
    held = torch.cat(held_seqs)
    own["fit_accuracy"] = float((greedy[fit] == labels[fit]).float().mean())
    own["held_out_accuracy"] = float((greedy[held] == labels[held]).float().mean())
    show({"fit_episodes": len(fit_seqs), "held_out_episodes": len(held_seqs), "fit_steps": len(fit), **own})
    for name, recurrent in (("mlp", False), ("lstm", True)):
        torch.manual_seed(args.seed)
        head = MemoryHead(feats.shape[1], N_ACTIONS, recurrent)
        for point in train_head(head, feats, labels, fit_seqs, held_seqs, args, name):
            show(point)


if __name__ == "__main__":
    main()
