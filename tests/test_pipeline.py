"""The paper pipeline behind `make reproduce`, on a tiny budget, and `make demo` on a tiny shipped robot."""

import shutil
from pathlib import Path

from cleannav.d3qn.policy_file import export_policy
from cleannav.files import read_png
from cleannav.report.document import screenshot
from tests.recipe_runner import run_here

ROOT = Path(__file__).resolve().parents[1]


def test_reproduce_pipeline_end_to_end_and_rerun(tiny_path, tmp_path):
    args = [
        f"out={tmp_path}",
        "dataset.frames=24",
        "+dataset.width=80",  # a quarter of the camera's pixels: the pipeline's every stage at a fraction of its cost
        "+dataset.height=64",
        "+dataset.label_width=80",
        "+dataset.label_height=64",
        "+fcrno2.fcrn.input_size=[64,80]",
        "+d3qn.image.width=80",
        "+d3qn.image.height=64",
        f"+dataset.train_world={tiny_path}",
        f"+dataset.test_world={tiny_path}",
        "+dataset.trajectory_steps=8",
        "fcrno2.optim.epochs=1",
        "+fcrno2.logger.backend=csv",
        "+fcrno2.optim.batch_size=8",
        "experiments=[table1_2]",
        "d3qn.episodes=2",
        "+d3qn.random_episodes=1",
        "+d3qn.eval.every=1",
        "+d3qn.checkpoint.every=1",
        "+d3qn.logger.backend=csv",
        "+d3qn.replay.storage=memory",
        "+d3qn.max_episode_steps=30",
        f"evaluate.world={tiny_path}",
        "evaluate.runs=1",
        "evaluate.max_steps=40",
    ]
    first = run_here("reproduce_paper", *args)
    assert first.returncode == 0, first.stderr[-3000:]
    report = (tmp_path / "evaluation" / "report.md").read_text()
    for name in ("random", "table1_2"):
        assert f"| {name} |" in report
    assert "coverage.png" in report and "routes/table1_2_run1.png" in report and "paper avg. steps" in report
    assert "<table>" in (tmp_path / "evaluation" / "report.html").read_text()
    again = run_here("reproduce_paper", *args)
    assert again.returncode == 0, again.stderr[-3000:]


def test_demo_shows_a_shipped_robot(trained_run, tmp_path):
    policy = export_policy(trained_run / "d3qn", tmp_path / "robot.pt")
    done = run_here(
        "demo",
        f"policy={policy}",
        f"out={tmp_path / 'demo'}",
        f"evaluate.world={trained_run / 'tiny.yaml'}",
        "evaluate.runs=1",
        "evaluate.max_steps=30",
        "+evaluate.progress_bars=false",
        "video.steps=6",
        "unseen.rooms=1",
        "unseen.max_steps=30",
    )
    assert done.returncode == 0, done.stderr[-3000:]
    out = tmp_path / "demo"
    for name in ("cleannav reflex=explore", "dirt_seeker reflex=explore", "random", "bump_turn", "oracle"):
        assert f"| {name} |" in done.stdout
    assert "| slide |" in done.stdout  # the contact model the shipped robot trained under
    page = (out / "report.html").read_text()
    for picture in (
        "video.gif",
        "reward.png",
        "coverage.png",
        "routes/cleannav_reflex=explore_run1.png",
        "unseen/route_maps_robot_reflex=explore.png",
        "unseen/route_maps_oracle.png",
    ):
        assert (out / picture).is_file() and f'src="{picture}"' in page
    report = (out / "report.md").read_text()
    assert "<table>" in page and "2 training episodes" in report
    assert "its network greedy, with the scripted reflexes explore (a map of its own" in report
    assert "every robot under the `slide`" in report
    assert "1 room it has never seen" in page and "(seeds 1000000)" in page  # the unseen suite's first room
    from PIL import Image

    assert Image.open(out / "video.gif").n_frames == 3  # steps 1, 3, 5 of 6
    if shutil.which("chromium"):  # .ci/run installs Debian's chromium: the page as a real browser draws it
        shot = screenshot(out / "report.html", tmp_path / "page.png", (1000, 1400))
        image = read_png(shot)
        assert image.shape == (1400, 1000, 3) and (image < 200).any(axis=-1).mean() > 0.02  # text, tables, pictures
