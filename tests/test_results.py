"""`results/` from run outputs (`recipes/report_results.py`): Table I's figures over seeds against hand
computation, Table II's rows merged from evaluations, the ablation's table and loss curves, the unseen-room
suites side by side, and clear errors before anything is written."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from cleannav.checkpoints import save_checkpoint
from cleannav.evaluation.compare import compare_rows, suite_rows
from cleannav.files import read_png, save_png
from cleannav.report.tables import paper_table, table
from cleannav.results import pick_figures, read_evaluations, table1, table1_markdown, write_results
from tests.recipe_runner import run_here

ROOT = Path(__file__).resolve().parents[1]
CAPTIONS = {
    "table1": "training caption",
    "table2": "protocol caption",
    "ablation": "ablation caption",
    "suite": "suite caption",
    "heldout": "heldout caption",
    "apartments": "apartments caption",
}


def _run(source: str, minutes: float, last: float, machine: str | None = "CPU A", replay: str | None = None) -> dict:
    summary = {
        "episodes": 400,
        "frames": 1000,
        "updates": 60,
        "minutes": minutes,
        "reward_first_50": -5.0,
        "reward_last_50": last,
        "machine": machine,
    }
    setting = {"layout": "static", "k_a": -1, "views": "depth+dirt", "perception": "fcrno2"}
    if replay:  # a digest recovered from an old table has no replay
        setting["replay"] = replay
    return {"source": source, "setting": setting, "summary": summary, "rewards": [0.0] * 400}


def test_table1_mean_and_spread_over_seeds_by_hand():
    rows = table1(
        {
            "#2": [_run("a", 30.0, 10.0, replay="uniform"), _run("b", 20.0, 16.0)],
            "#8": [_run("c", 12.5, -1.0, None), _run("d", 12.5, -1.0, "CPU B"), _run("e", 12.5, -1.0)],
        }
    )
    assert rows["#2"]["minutes"] == {"mean": 25.0, "min": 20.0, "max": 30.0}
    assert rows["#2"]["machine"] == "CPU A" and rows["#8"]["machine"] == "not recorded; CPU B; CPU A"
    assert rows["#2"]["reward_last_50"]["mean"] == 13.0 and [r["source"] for r in rows["#2"]["runs"]] == ["a", "b"]
    text = table1_markdown(rows, "caption")
    assert (
        "| #2 | static | -1 | depth+dirt | fcrno2 | uniform | 2 | 400 | 1,000 | 60 | 25.0 (20.0 to 30.0) | CPU A | "
        "-5.00 | +13.00 (+10.00 to +16.00) |"
    ) in text
    assert (
        "| #8 | static | -1 | depth+dirt | fcrno2 | - | 3 | 400 | 1,000 | 60 | 12.5 | not recorded; CPU B; CPU A | "
        "-5.00 | -1.00 |"
    ) in text
    assert text.startswith("caption\n")


def test_reward_figures_one_of_all_unless_named_and_an_unknown_configuration_names_the_picture():
    assert pick_figures(None, ["#2", "#8"]) == {
        "fig10_rewards": {"title": "paper Fig. 10", "configurations": ["#2", "#8"]}
    }
    named = {"fig10_rewards": {"title": "t", "configurations": ["#8"]}}
    assert pick_figures(named, ["#2", "#8"]) == named
    with pytest.raises(ValueError, match=r"figures.recipe.configurations: \['#3'\] not among training's #2, #8"):
        pick_figures({"recipe": {"title": "t", "configurations": ["#3"]}}, ["#2", "#8"])


def _evaluation(folder: Path, rows: list[str], contact: str | None = None) -> Path:
    folder.mkdir(parents=True)
    run = {"steps": 500, "finished": True, "outcome": "finished", "dirt_total": 11}
    averages = {
        "finished": 1,
        "runs": 1,
        "stuck": 0,
        "steps": 500.0,
        "bumps": 2.0,
        "contact_steps": 3.0,
        "sim_seconds": 100.0,
        "dirt_visited": 11.0,
        "wall_seconds": 1.0,
    }
    model = {"contact": contact} if contact else {}
    (folder / "results.json").write_text(json.dumps({r: {"runs": [run], "averages": averages, **model} for r in rows}))
    return folder


def test_table2_rows_merge_in_order_and_a_row_twice_names_both_files(tmp_path):
    a, b = _evaluation(tmp_path / "a", ["random", "oracle"]), _evaluation(tmp_path / "b", ["table1_2"])
    rows, kept = read_evaluations([str(a), str(b)], tmp_path / "digests")
    assert list(rows) == ["random", "oracle", "table1_2"] and list(kept) == ["a", "b"]
    with pytest.raises(ValueError, match=r"evaluations\[1\]: .*a/results.json: row 'random' is already in .*a/results"):
        read_evaluations([str(a), str(a)], tmp_path / "digests")
    (tmp_path / "other" / "a").mkdir(parents=True)
    with pytest.raises(ValueError, match=r"evaluations\[1\]: .*other/a and .*/a share the digest name 'a'"):
        read_evaluations([str(a), str(tmp_path / "other" / "a")], tmp_path / "digests")
    (tmp_path / "broken").mkdir()
    with pytest.raises(ValueError, match=r"evaluations\[0\]: .*broken/results.json: not a readable results.json"):
        read_evaluations([str(tmp_path / "broken")], tmp_path / "digests")


def test_table2_names_a_row_by_its_contact_model_so_one_robot_under_both_is_two_rows(tmp_path):
    stop, slide = _evaluation(tmp_path / "stop", ["table1_2"]), _evaluation(tmp_path / "slide", ["table1_2"], "slide")
    rows, _ = read_evaluations([str(stop), str(slide)], tmp_path / "digests")
    assert list(rows) == ["table1_2", "table1_2 contact=slide"]
    lines = table(rows).splitlines()
    assert lines[2].startswith("| 1 | table1_2 | - | - | stop | 1/1 |")
    assert lines[3].startswith("| 2 | table1_2 contact=slide | - | - | slide | 1/1 |")


def test_the_paper_row_beside_ours_by_name_or_by_paper_rows(tmp_path):
    rows, _ = read_evaluations(
        [str(_evaluation(tmp_path / "e", ["table1_8", "t1_3_s0", "t1_4_s0", "t1_6_s0"]))], tmp_path
    )
    lines = paper_table(rows, {"t1_3_s0": "table1_3", "t1_6_s0": "table1_6"}).splitlines()
    assert "| table1_8 | 12085 | 160 | 29m 31s | 1/1 | 500 | 2 |" in lines
    assert "| t1_3_s0 | 15245 | 293 | 49m 26s | 1/1 | 500 | 2 |" in lines
    assert "| t1_4_s0 | - | - | - | 1/1 | 500 | 2 |" in lines
    assert "| t1_6_s0 | did not finish (circled for hours, Section IV-G) | - | - | 1/1 | 500 | 2 |" in lines


def _ablation(folder: Path) -> Path:
    metrics = {
        "L2": {"test": {"depth/delta1": 0.9, "dirt/f1": 0.8}, "epochs": 4, "train_minutes": 6.25},
        "dirt_only": {"test": {"dirt/f1": 0.7}},
    }
    (folder).mkdir(parents=True)
    (folder / "results.json").write_text(json.dumps(metrics))
    for name, tasks in (("L2", ("depth", "dirt")), ("dirt_only", ("dirt",))):
        history = [{"step": s, **{f"val/{t}/loss": 1.0 / s for t in tasks}} for s in (1, 2, 3)]
        save_checkpoint(
            folder / name / "checkpoint.pt",
            {"kind": "fcrno2", "history": history, "config": {"optim": {"batch_size": 8}}},
        )
    return folder


def test_write_results_from_every_kind_of_run(tmp_path, trained_run):
    out = tmp_path / "results"
    ablation = _ablation(tmp_path / "ablation")
    samples = save_png(ablation / "samples.png", np.full((4, 6, 3), 7, np.uint8))
    written = write_results(
        out,
        {"#2": [str(trained_run / "d3qn")]},
        [str(_evaluation(tmp_path / "e", ["random"]))],
        str(ablation),
        50,
        CAPTIONS,
    )
    assert {str(p.relative_to(out)) for p in written} == {
        "table1.json",
        "table1.md",
        "fig10_rewards.png",
        "table2.json",
        "table2.md",
        "fcrno2_ablation.json",
        "fcrno2_ablation.md",
        "fcrno2_loss_depth.png",
        "fcrno2_loss_dirt.png",
        "fcrno2_samples.png",
        "digests/training/d3qn.json",
        "digests/evaluations/e.json",
        "digests/ablation/ablation.json",
    }
    assert (read_png(out / "fcrno2_samples.png") == read_png(samples)).all()  # Fig. 8 as the ablation drew it
    assert json.loads((out / "table1.json").read_text())["#2"]["episodes"]["mean"] == 2  # the tiny run's 2 episodes
    assert "| 1 | random | - | - | stop | 1/1 | 0 | 500 | 2 |" in (out / "table2.md").read_text()
    assert (out / "table2.md").read_text().startswith("protocol caption\n")
    ablation = (out / "fcrno2_ablation.md").read_text()
    assert "| L2 | - | - | 0.900 |" in ablation and "| dirt_only | - | - | - | - | - | - | - | 0.700 |" in ablation
    assert (
        ablation.startswith("ablation caption\n") and "| - | 4 | 6.2 |" in ablation and ablation.endswith("| - | - |\n")
    )


def test_a_bad_input_fails_naming_it_before_anything_is_written(tmp_path, trained_run):
    out = tmp_path / "results"
    done = run_here(
        "report_results",
        f"out={out}",
        "~training",
        "~figures",
        "+figures={f: {title: t, configurations: [table1_2]}}",
        f"+training={{table1_2: ['{trained_run / 'd3qn'}', '{tmp_path / 'gone'}']}}",
    )
    assert done.returncode != 0 and "training.table1_2: " in done.stderr and "gone" in done.stderr
    assert not out.exists()
    with pytest.raises(ValueError, match="ablation: .*results.json: not a readable ablation result"):
        write_results(out, {}, [], str(tmp_path), 50, CAPTIONS)
    with pytest.raises(ValueError, match=r"paper_rows.t1_3_s0: 't1_3_s0' must be a Table II row and 'table1_33'"):
        write_results(
            out, {}, [str(_evaluation(tmp_path / "e", ["t1_3_s0"]))], None, 50, CAPTIONS, {"t1_3_s0": "table1_33"}
        )
    with pytest.raises(ValueError, match="nothing to report"):
        write_results(out, {}, [], None, 50, CAPTIONS)
    state = torch.load(trained_run / "d3qn" / "checkpoint.pt", weights_only=True)
    del state["config"]["replay"]
    save_checkpoint(tmp_path / "old" / "checkpoint.pt", state)
    with pytest.raises(ValueError, match=r"training.#2: .*old/checkpoint.pt: field 'config.replay.name' is missing"):
        write_results(out, {"#2": [str(tmp_path / "old")]}, [], None, 50, CAPTIONS, figures={})
    (_ablation(tmp_path / "abl") / "samples.png").write_bytes(b"\x89PNG cut short")  # Fig. 8 truncated
    with pytest.raises(ValueError, match=r"ablation: .*abl/samples.png: not a readable image"):
        write_results(out, {"#2": [str(trained_run / "d3qn")]}, [], str(tmp_path / "abl"), 50, CAPTIONS, figures={})
    assert not out.exists()


def test_a_run_folder_gone_is_read_from_its_digest_and_every_table_comes_out_the_same(tmp_path, trained_run):
    run, out = tmp_path / "t1_2_s0", tmp_path / "results"
    shutil.copytree(trained_run / "d3qn", run)
    save_png(_ablation(tmp_path / "abl") / "samples.png", np.zeros((4, 6, 3), np.uint8))
    inputs = ({"#2": [str(run)]}, [str(_evaluation(tmp_path / "e", ["random"]))], str(tmp_path / "abl"), 50, CAPTIONS)
    write_results(out, *inputs)
    before = {
        p: (out / p).read_bytes()
        for p in (
            "table1.json",
            "table2.md",
            "fcrno2_ablation.md",
            "fcrno2_loss_dirt.png",
            "fig10_rewards.png",
            "fcrno2_samples.png",
        )
    }
    for gone in (run, tmp_path / "e", tmp_path / "abl"):
        shutil.rmtree(gone)
    write_results(out, *inputs)
    assert {p: (out / p).read_bytes() for p in before} == before
    digest = json.loads((out / "digests/training/t1_2_s0.json").read_text())
    assert digest["source"] == str(run) and len(digest["rewards"]) == digest["summary"]["episodes"] == 2


def test_a_digest_without_curves_reports_its_row_but_draws_no_picture(tmp_path):
    out = tmp_path / "results"
    (out / "digests/training").mkdir(parents=True)
    kept = {**_run(str(tmp_path / "t1_3_s0"), 61.5, 22.2), "rewards": None}
    (out / "digests/training/t1_3_s0.json").write_text(json.dumps(kept))
    write_results(out, {"#3": [kept["source"]]}, [], None, 50, CAPTIONS, figures={})
    assert json.loads((out / "table1.json").read_text())["#3"]["minutes"]["mean"] == 61.5
    with pytest.raises(ValueError, match=r"figures.fig10_rewards: no per-episode rewards for .*t1_3_s0"):
        write_results(out, {"#3": [kept["source"]]}, [], None, 50, CAPTIONS, figures=None)
    with pytest.raises(
        ValueError, match=r"training.#4: .*t1_4_s0 does not exist and there is no digest .*t1_4_s0.json"
    ):
        write_results(out, {"#4": [str(tmp_path / "t1_4_s0")]}, [], None, 50, CAPTIONS)
    with pytest.raises(ValueError, match=r"training.#3: .*b/t1_3_s0 and .*t1_3_s0 share the digest name 't1_3_s0'"):
        write_results(out, {"#3": [kept["source"], str(tmp_path / "b/t1_3_s0")]}, [], None, 50, CAPTIONS)
    (out / "digests/training/t1_3_s0.json").write_text(json.dumps({"source": kept["source"]}))
    with pytest.raises(ValueError, match=r"training.#3: .*t1_3_s0.json: the digest lacks setting, summary, rewards"):
        write_results(out, {"#3": [kept["source"]]}, [], None, 50, CAPTIONS)


def test_a_picture_draws_the_seeds_that_kept_their_curves_and_says_so(tmp_path, monkeypatch):
    import cleannav.results as results

    out = tmp_path / "results"
    (out / "digests/training").mkdir(parents=True)
    lost = {**_run(str(tmp_path / "t1_8_s0"), 31.7, 2.3), "rewards": None}
    kept = {**_run(str(tmp_path / "t1_8_s1"), 50.0, 4.0), "rewards": [1.0, 3.0]}
    for run in (lost, kept):
        (out / f"digests/training/{Path(run['source']).name}.json").write_text(json.dumps(run))
    drawn = {}
    real = results.seeds_chart
    monkeypatch.setattr(
        results, "seeds_chart", lambda groups, window, title: drawn.update(groups) or real(groups, window, title)
    )
    write_results(out, {"#8": [lost["source"], kept["source"]]}, [], None, 1, CAPTIONS, figures=None)
    assert drawn == {"#8 (1 of 2 seeds' curves)": [[1.0, 3.0]]} and (out / "fig10_rewards.png").exists()
    assert json.loads((out / "table1.json").read_text())["#8"]["minutes"] == {"mean": 40.85, "min": 31.7, "max": 50.0}


def _suite(
    folder: Path, tiny_path: Path, policies: list[str], contact: str = "stop", max_steps: int = 120, second="test"
) -> Path:
    """A real suite of two rooms (the tiny world, and the same room named `second`), one run each."""
    from cleannav.evaluation.protocol import Protocol, StuckRule
    from cleannav.evaluation.suite import evaluate_suite
    from envs.world import load_world, parse_world, world_to_dict

    tiny = load_world(tiny_path)
    evaluate_suite(
        [tiny, parse_world({**world_to_dict(tiny), "name": second})],
        policies,
        folder,
        Protocol(1, max_steps, stuck=StuckRule(), contact=contact),
    )
    return folder


def test_suites_side_by_side_with_the_oracle_once_and_the_test_world_then_from_their_digests(
    tmp_path, tiny_path, trained_run
):
    a = _suite(tmp_path / "a", tiny_path, [str(trained_run / "d3qn" / "checkpoint.pt"), "random"])
    b = _suite(tmp_path / "b", tiny_path, ["bump_turn"], "slide")
    out = tmp_path / "results"
    write_results(out, {}, [], None, 50, CAPTIONS, suites=[str(a), str(b)])
    rows = json.loads((out / "unseen_suite.json").read_text())
    assert list(rows) == ["d3qn", "random", "oracle", "bump_turn contact=slide"]  # b's oracle: the same rooms, once
    summary = json.loads((b / "summary.json").read_text())["policies"]["bump_turn"]
    assert {k: rows["bump_turn contact=slide"][k] for k in summary} == summary
    rooms = json.loads((a / "rooms.json").read_text())
    assert rows["oracle"]["test_world"] == next(r for r in rooms if r["room"] == "test" and r["policy"] == "oracle")
    text = (out / "unseen_suite.md").read_text()
    oracle = rows["oracle"]["test_world"]["steps"]
    oracle_row = (
        f"| oracle | stop | 100% [100%, 100%] of 2 | 1.00 [1.00, 1.00] | 0 [0, 0] | oracle 100% | 1/1 | {oracle:,.0f} |"
    )
    assert text.startswith("suite caption\n") and oracle_row in text
    assert "| random | stop | 0% [0%, 0%] of 2 | did not finish [inf, inf] |" in text
    assert "| bump_turn contact=slide | slide |" in text
    assert [p.name for p in (out / "unseen_maps").iterdir()] == ["d3qn.png"]  # the trained robot's only
    shutil.rmtree(a), shutil.rmtree(b)
    again = tmp_path / "again"
    shutil.copytree(out / "digests", again / "digests")
    write_results(again, {}, [], None, 50, CAPTIONS, suites=[str(a), str(b)])
    assert (again / "unseen_suite.md").read_text() == text and not (again / "unseen_maps").exists()


def test_a_suites_digest_keeps_each_run_so_a_lost_folder_still_pairs_and_an_older_digest_is_refused(
    tmp_path, tiny_path
):
    a = _suite(tmp_path / "a", tiny_path, ["random", "bump_turn"])
    out = tmp_path / "results"
    write_results(out, {}, [], None, 50, CAPTIONS, suites=[str(a)])
    folder_rooms = suite_rows(a, "suite")[0]
    from_folder = compare_rows(folder_rooms, "random", folder_rooms, "bump_turn")
    digest = out / "digests" / "suites" / "a.json"
    kept = json.loads(digest.read_text())
    room = json.loads((a / "rooms" / "test" / "results.json").read_text())["random"]["runs"][0]
    assert kept["runs"]["test"]["random"] == [{k: room[k] for k in ("steps", "finished", "bumps")}]
    shutil.rmtree(a)
    rooms, seed = suite_rows(digest, "suite")
    assert seed == 0 and compare_rows(rooms, "random", rooms, "bump_turn") == from_folder
    del kept["runs"]
    digest.write_text(json.dumps(kept))
    with pytest.raises(ValueError, match=r"suite: .*a\.json: no field 'runs' \(a digest written before"):
        suite_rows(digest, "suite")


def test_a_suite_of_another_step_cap_is_a_clear_error_before_anything_is_written(tmp_path, tiny_path):
    a, c = _suite(tmp_path / "a", tiny_path, ["random"]), _suite(tmp_path / "c", tiny_path, ["random"], max_steps=121)
    out = tmp_path / "results"
    with pytest.raises(ValueError, match=r"suites\[1\]: .*c ran other rooms, runs or step cap than .*a;"):
        write_results(out, {}, [], None, 50, CAPTIONS, suites=[str(a), str(c)])
    with pytest.raises(ValueError, match=r"suites\[0\]: .*gone does not exist and there is no digest"):
        write_results(out, {}, [], None, 50, CAPTIONS, suites=[str(tmp_path / "gone")])
    assert not out.exists()


def test_a_heldout_suite_of_other_rooms_gets_its_own_table_and_maps_folder(tmp_path, tiny_path, trained_run):
    a = _suite(tmp_path / "a", tiny_path, ["random"])
    h = _suite(tmp_path / "h", tiny_path, [str(trained_run / "d3qn" / "checkpoint.pt")], max_steps=121)
    out = tmp_path / "results"
    with pytest.raises(ValueError, match=r"suites, heldout_suites: both hold a folder of the digest name 'a'"):
        write_results(out, {}, [], None, 50, CAPTIONS, suites=[str(a)], heldout_suites=[str(a)])
    assert not out.exists()
    write_results(out, {}, [], None, 50, CAPTIONS, suites=[str(a)], heldout_suites=[str(h)])
    assert list(json.loads((out / "unseen_suite.json").read_text())) == ["random", "oracle"]
    assert list(json.loads((out / "unseen_suite_heldout.json").read_text())) == ["d3qn", "oracle"]
    assert (out / "unseen_suite_heldout.md").read_text().startswith("heldout caption\n\n| policy |")
    assert [p.name for p in (out / "unseen_maps_heldout").iterdir()] == ["d3qn.png"]
    assert not (out / "unseen_maps").exists() and (out / "digests" / "suites" / "h.json").is_file()


def test_an_apartments_suite_gets_its_own_table_without_the_test_world_columns(tmp_path, tiny_path):
    a = _suite(tmp_path / "a", tiny_path, ["random"])
    homes = _suite(tmp_path / "homes", tiny_path, ["bump_turn"], second="home")
    out = tmp_path / "results"
    write_results(out, {}, [], None, 50, CAPTIONS, suites=[str(a)], apartments_suites=[str(homes)])
    assert list(json.loads((out / "apartments_suite.json").read_text())) == ["bump_turn", "oracle"]
    text = (out / "apartments_suite.md").read_text()
    headings = "| policy | contact | finished [95 %] | median steps / oracle [95 %] | median bump events a run [95 %] |"
    assert text.startswith(f"apartments caption\n\n{headings} who drove |\n") and "test world" not in text
    assert "| test world: finished |" in (out / "unseen_suite.md").read_text()
