"""The main job (`make demo`): the shipped robot cleaning the test world, beside the learned navigator alone,
dirt_seeker, random, bump_turn and the oracle, then in rooms it has never seen, as tables and a report page
(`outputs/demo/report.html`). Trains nothing: `make reproduce` does."""

from __future__ import annotations

import dataclasses
import functools
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import hydra
from omegaconf import DictConfig

from cleannav.d3qn.policy_file import load_robot
from cleannav.evaluation.protocol import Protocol, Variants, file_stem, run_pool
from cleannav.evaluation.rows import checked_rows
from cleannav.evaluation.suite import UnseenSuite, evaluate_suite, summary_table
from cleannav.files import save_png
from cleannav.navigation.registry import REFLEXES
from cleannav.perception import DEPTH_M_PER_BYTE
from cleannav.pipeline import check_stages, evaluate_and_report, stage_config
from cleannav.report.charts import reward_chart
from cleannav.report.video import episode_video, save_gif, with_route
from envs import load_world

SOURCE = "recipes/config/demo.yaml (with its overrides)"


class GifRecorder:
    """The demo's video: the first recorded run (the shipped robot's first test run, as the protocol ran it),
    one frame in `every` of its first `steps` steps, with its route from above."""

    def __init__(self, path: Path, world, video: DictConfig) -> None:
        self.path, self.world, self.video, self.steps, self.written = path, world, video, video.steps, False

    def __call__(self, name: str, rollout) -> None:
        if not self.written:
            rollout = rollout[:: self.video.every]
            save_gif(
                self.path,
                with_route(episode_video(rollout, DEPTH_M_PER_BYTE), rollout, self.world),
                self.video.fps,
                self.video.scale,
            )
            self.written = True


BASELINES = {"dirt_seeker": "dirt_seeker", "random": "random reflex=none", "bump_turn": "bump_turn"}
"""The scripted rows beside the shipped robot in the test world and the unseen rooms, name: policy spec."""


def unseen_section(cfg: DictConfig, policy: str, evaluation: DictConfig, out: Path, pool) -> str:
    """The robot in the first rooms of the unseen suite beside the baselines and the oracle, as Markdown; the
    navigator's row stays in the test world (its runs there cost as much as all of these)."""
    rooms = UnseenSuite(rooms=cfg.unseen.rooms, with_test=False).worlds()
    protocol = dataclasses.replace(
        Protocol.from_config(evaluation), runs=cfg.unseen.runs, max_steps=cfg.unseen.max_steps
    )
    summary = evaluate_suite(
        rooms,
        [policy, *BASELINES.values()],
        out / "unseen",
        protocol,
        Variants.from_config(evaluation),
        pool=pool,
    )
    print(summary_table(summary))
    grids = "\n\n".join(
        f"![{name}: route grid of every room](unseen/route_maps_{file_stem(name)}.png)" for name in summary["policies"]
    )
    return (
        f"\n## {len(rooms)} room{'s' * (len(rooms) != 1)} it has never seen\n\n"
        "Procedural rooms of the unseen suite (seeds "
        f"{', '.join(w.name.removeprefix('unseen_') for w in rooms)}), never used in training; the median of steps / "
        f"the oracle's steps counts a run that did not finish as infinitely long.\n\n{summary_table(summary)}\n"
        f"{grids}\n"
    )


def how_it_runs(evaluation: DictConfig) -> str:
    """The robot's variants and contact model in words, for the page's opening sentence."""
    rates = [f"with an evaluation epsilon of {e:g}" for e in evaluation.epsilons if e > 0]
    words = " and ".join((["greedy"] if 0 in evaluation.epsilons else []) + rates)
    reflexes = [r for r in evaluation.reflexes if r != "none"]
    if reflexes:
        words += ", with the scripted reflexes " + "; ".join(f"{r} ({REFLEXES[r].words})" for r in reflexes)
    return f"its network {words}, every robot under the `{evaluation.contact}` contact model"


def demo_rows(policy: str, navigator: str | None) -> dict[str, str]:
    """The test world's rows, name: policy spec: the shipped robot as the evaluate stage runs it, the navigator
    pinned to no reflex (every action its network's), the baselines and the oracle."""
    alone = {"navigator": f"{Path(navigator).expanduser()} reflex=none"} if navigator else {}
    return {"cleannav": policy} | alone | BASELINES | {"oracle": "oracle"}


@hydra.main(config_path="config", config_name="demo", version_base=None)
def main(cfg: DictConfig) -> None:
    check_stages(cfg, SOURCE)
    out, began, policy = Path(cfg.out), time.perf_counter(), str(Path(cfg.policy).expanduser())
    training = load_robot(policy).training
    evaluation = stage_config("evaluate", cfg.evaluate)
    world = load_world(evaluation.world)
    rows = demo_rows(policy, cfg.navigator)
    checked_rows(list(rows.values()), Variants.from_config(evaluation), Protocol.from_config(evaluation).eyes)
    save_png(out / "reward.png", reward_chart(training["rewards"], "the shipped robot's training reward"))
    s = training["summary"]
    notes = (
        f"The shipped robot `{cfg.policy}` ({s['experiment']}, seed {s['seed']}: {s['episodes']} training "
        f"episodes, {s['frames']:,} frames, {s['minutes']:.0f} min; mean reward of the last 50 episodes "
        f"{s['reward_last_50']:+.2f}) in the `{evaluation.world}` world, "
        f"{evaluation.runs} run{'s' * (evaluation.runs != 1)} capped at "
        f"{evaluation.max_steps:,} steps, {how_it_runs(evaluation)}; `pretrained/README.md` is its model card."
    ) + (
        f" The `navigator` row is `{cfg.navigator}` alone: every action its network's greedy choice."
        if cfg.navigator
        else ""
    )
    sections = (
        "## The robot's first test run\n\nRGB | FCRNO2 depth | FCRNO2 dirt (bottom 60 %) | route from above, "
        f"one frame in {cfg.video.every} of its first {cfg.video.steps} steps.\n\n"
        "![video of the first run](video.gif)\n\n"
        "## Its training\n\n![reward chart](reward.png)\n"
    )
    with run_pool(evaluation.workers) as pool, ThreadPoolExecutor(1) as side:
        unseen = None
        if cfg.unseen.rooms and pool is not None:  # the unseen rooms' runs share the pool with the test world's
            unseen = side.submit(unseen_section, cfg, policy, evaluation, out, pool).result
        elif cfg.unseen.rooms:
            unseen = functools.partial(unseen_section, cfg, policy, evaluation, out, None)
        page = evaluate_and_report(
            cfg.evaluate,
            rows,
            out,
            "CleanNav demo",
            notes,
            sections=lambda: sections + (unseen() if unseen else ""),
            recorder=GifRecorder(out / "video.gif", world, cfg.video),
            pool=pool,
        )
    print(f"report: {page} and {out / 'report.md'}  (demo {time.perf_counter() - began:.0f} s)")


if __name__ == "__main__":
    main()
