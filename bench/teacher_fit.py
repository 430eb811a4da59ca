"""How far D3QNI2 can fit a teacher's choices: the share of held-out teacher steps whose action is the Q-network's
argmax, after N updates on the others by DQfD's loss (`dqfd`: the run's double-DQN loss plus the large-margin
loss), the margin loss alone (`margin`) or cross-entropy over the Q-values as logits (`ce`, plain behaviour
cloning: an upper reference, not a training mode). It reads a run whose checkpoint saved its replay and scores the
steps the teacher labelled (those it drove, or every step with `demonstrations.label=every`); the first env
worker's steps train, the others' (other rooms) are held out:

    python recipes/train_d3qn.py experiment=navigator out=OUT episodes=8 demonstrations.episodes=8 \\
        demonstrations.pretrain=0 learn_after_episodes=8 collector.workers=2 checkpoint.replay=true \\
        checkpoint.every=8 logger.backend=none eval.every=0
    python bench/teacher_fit.py --run OUT --loss dqfd --updates 400 [--views depth,dirt] [--scratch] [--lr 1e-3] \\
        [--mirror]

Add `demonstrations.teacher=seeker_plan` and `'model.views=[depth,dirt,map,motion]'` to the first command for the
teacher that replans at every step and the wheel command's view.

Prints the teacher's action shares (the majority share is the accuracy of always choosing its commonest action)
and, every quarter of the updates, on both parts: the accuracy, the share of steps whose greedy action leaves the
same wheel command as the teacher's (with the `motion` view stored: an action already in force changes nothing, so
two such actions drive alike) and the mean margin loss; on the held-out part also the share of the advantage
stream's hidden units active on a step (`--head dueling_leaky` for the head whose units cannot die).
"""

from __future__ import annotations

import argparse
import json
import time
from collections import Counter
from contextlib import contextmanager
from pathlib import Path

import torch
import torch.nn.functional as F
from omegaconf import OmegaConf

from cleannav.checkpoints import load_checkpoint
from cleannav.d3qn.augment import mirror_half
from cleannav.d3qn.demonstrations import action_indices, margin_loss
from cleannav.d3qn.factories import env_from_config, make_loss, make_model, model_image_size, replay_from_config
from cleannav.d3qn.policy_file import CHECKPOINT_KIND
from cleannav.d3qn.replay import DEMO_KEY, EXPERT_KEY
from cleannav.d3qn.training import ADDED, init_weights, load_replay
from cleannav.device import set_threads
from modules.d3qn import DuelingHead

EVAL_BATCH = 64


def load_run(run: Path, views: list[str] | None, scratch: bool, head: str | None = None):
    """The run's config, its Q-network (from its `init_from` unless `scratch`; `head` in place of its
    `model.head`), loss, target and replay."""
    path = run / "checkpoint.pt"
    state = load_checkpoint(path, CHECKPOINT_KIND, ("config", "replay"))
    cfg = OmegaConf.merge(ADDED, state["config"])  # a run older than a setting reads that setting's old value
    if state["replay"] is None:
        raise SystemExit(f"{path}: field 'replay' is empty: train with checkpoint.replay=true")
    if cfg.collector.workers < 2:
        raise SystemExit(f"{path}: field 'config.collector.workers' is 1: a held-out worker needs at least 2")
    if views:
        cfg.model.views = views
    if head:
        cfg.model.head = head
    env = env_from_config(cfg, None, world=cfg.world)
    actor = make_model(env, list(cfg.model.views), cfg.model.head, model_image_size(cfg, None))
    actor(env.reset())
    if cfg.init_from and not scratch:
        init_weights(cfg, actor)
    loss_module, target = make_loss(actor, env, cfg.gamma, cfg.loss.function, cfg.target, cfg.demonstrations)
    replay = replay_from_config(cfg, run)
    load_replay(replay, run, path, state["replay"])
    env.close()
    return cfg, actor, loss_module, target, replay


def scores(actor, replay, ids: torch.Tensor, actions: torch.Tensor, margin: float) -> tuple[float, ...]:
    """Over the rows `ids`: the accuracy of the greedy action, the share whose greedy action leaves the same wheel
    command as the teacher's (`same_command`; NaN where the replay holds no `motion` view), the mean margin
    loss and the share of the advantage stream's hidden units active (above 0) on a row, the mean over rows."""
    hits = same = 0
    loss, active, motion = 0.0, 0.0, True
    with torch.no_grad(), head_hidden(actor) as hidden:
        for start in range(0, len(ids), EVAL_BATCH):
            batch = ids[start : start + EVAL_BATCH]
            sample = replay.transitions(replay.buffer.storage[batch])
            values = q_values(actor, sample)
            chosen = values.argmax(-1)
            hits += int((chosen == actions[batch]).sum())
            motion = "motion_stack" in sample.keys()
            same += int(same_command(sample, chosen, actions[batch]).sum()) if motion else 0
            loss += float(margin_loss(values, actions[batch], margin).sum())
            active += float((hidden["advantage"] > 0).float().mean(-1).sum())
    return hits / len(ids), same / len(ids) if motion else float("nan"), loss / len(ids), active / len(ids)


@contextmanager
def head_hidden(actor):
    """A dict that each forward of `actor` fills with its dueling head's hidden activations, by stream (`value`,
    `advantage`), for as long as the context lasts."""
    head = next(m for m in actor.modules() if isinstance(m, DuelingHead))
    hidden = {}
    hooks = [
        getattr(head, stream)[1].register_forward_hook(lambda _m, _i, out, s=stream: hidden.__setitem__(s, out))
        for stream in ("value", "advantage")
    ]
    try:
        yield hidden
    finally:
        for hook in hooks:
            hook.remove()


def same_command(sample, chosen: torch.Tensor, taught: torch.Tensor) -> torch.Tensor:
    """Where `chosen` and `taught` leave the same (v, w): the same action, or two actions both in force already
    (the newest `motion` frame's flags: FAST and STRAIGHT at (0.4, 0) both change nothing)."""
    in_force = sample["motion_stack"][:, -1].reshape(len(chosen), -1).bool()
    rows = torch.arange(len(chosen))
    return (chosen == taught) | (in_force[rows, chosen] & in_force[rows, taught])


def taught_actions(td) -> torch.Tensor:
    """The teacher's action of each stored row or sampled transition: `expert_action` where the replay keeps it,
    else the action taken."""
    return action_indices(td[EXPERT_KEY] if EXPERT_KEY in td.keys() else td["action"], td.shape[0])


def taught_rows(replay) -> tuple:
    """Every stored row of the replay, and the ids of those that can be stacked and that the teacher labelled."""
    rows = replay.buffer.storage[torch.arange(len(replay))]
    return rows, torch.arange(len(replay))[replay.stackable(rows) & rows[DEMO_KEY].reshape(-1)]


def q_values(actor, sample) -> torch.Tensor:
    qnet = actor[0]
    return qnet(sample.select(*qnet.in_keys).clone(False))["action_value"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, required=True, help="a train_d3qn folder with its replay saved")
    parser.add_argument("--loss", choices=("dqfd", "margin", "ce"), default="dqfd")
    parser.add_argument("--updates", type=int, default=400)
    parser.add_argument("--views", help="comma-separated views in place of the run's (e.g. depth,dirt)")
    parser.add_argument("--head", help="model.head in place of the run's (e.g. dueling_leaky)")
    parser.add_argument("--scratch", action="store_true", help="random initial weights, not the run's init_from")
    parser.add_argument("--eval-rows", type=int, default=2048, help="held-out and training rows scored")
    parser.add_argument("--lr", type=float, help="Adam's learning rate in place of the run's optim.lr")
    parser.add_argument("--mirror", action="store_true", help="mirror each fitted transition with probability 1/2")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    set_threads(1)
    torch.manual_seed(args.seed)
    views = args.views.split(",") if args.views else None
    cfg, actor, loss_module, target, replay = load_run(args.run, views, args.scratch, args.head)
    optimizer = torch.optim.Adam(loss_module.parameters(), lr=args.lr or cfg.optim.lr)
    rows, ids = taught_rows(replay)
    actions, margin = taught_actions(rows), cfg.demonstrations.margin
    worker = rows["row"][ids] % replay.workers
    fit, held = ids[worker == 0], ids[worker != 0]
    shares = {int(a): n / len(actions) for a, n in sorted(Counter(actions.tolist()).items())}
    record = {"rows": len(replay), "fit_rows": len(fit), "held_out_rows": len(held), "teacher_shares": shares}
    record["majority_share"] = max(shares.values())
    print(json.dumps(record) if args.json else record, flush=True)
    scored = (fit[: args.eval_rows], held[: args.eval_rows])
    began = time.perf_counter()
    for update in range(1, args.updates + 1):
        batch = fit[torch.randint(len(fit), (cfg.optim.batch_size,))]
        sample = replay.transitions(replay.buffer.storage[batch])
        sample = mirror_half(sample) if args.mirror else sample
        taught = taught_actions(sample)  # mirrored with the transition
        if args.loss == "dqfd":
            loss = loss_module(sample)["loss"]
        elif args.loss == "margin":
            loss = margin_loss(q_values(actor, sample), taught, margin).mean()
        else:
            loss = F.cross_entropy(q_values(actor, sample), taught)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        target.step()
        if update % max(args.updates // 4, 1) == 0 or update == args.updates:
            (fit_acc, fit_same, fit_margin, _), (held_acc, held_same, held_margin, active) = (
                scores(actor, replay, s, actions, margin) for s in scored
            )
            point = {"updates": update, "seconds": round(time.perf_counter() - began, 1), "fit_accuracy": fit_acc}
            point.update(fit_same_command=fit_same, fit_margin=fit_margin, held_out_accuracy=held_acc)
            point.update(held_out_same_command=held_same, held_out_margin=held_margin, advantage_active=active)
            print(json.dumps(point) if args.json else point, flush=True)


if __name__ == "__main__":
    main()
