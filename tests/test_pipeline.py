"""The pipeline behind `make demo` and the paper reproduction, on a tiny budget."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_demo_pipeline_end_to_end_and_rerun(tiny_path, tmp_path):
    args = [sys.executable, "recipes/demo.py", f"out={tmp_path}", "dataset.frames=24",
            f"+dataset.train_world={tiny_path}", f"+dataset.test_world={tiny_path}", "+dataset.trajectory_steps=8", "fcrno2.optim.epochs=1", "fcrno2.logger.backend=csv",
            "+fcrno2.optim.batch_size=8", "d3qn.episodes=2", "+d3qn.random_episodes=1", "d3qn.eval.every=1",
            "d3qn.checkpoint.every=1", "+d3qn.logger.backend=csv", "+d3qn.replay.storage=memory",
            "+d3qn.max_episode_steps=30", f"evaluate.world={tiny_path}", "evaluate.runs=1",
            "evaluate.max_steps=40"]
    first = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stderr[-3000:]
    report = (tmp_path / "evaluation" / "report.md").read_text()
    for name in ("cleannav_demo", "random", "bump_turn", "oracle"):
        assert f"| {name} |" in report
    assert "coverage.png" in report and "routes/oracle_run1.png" in report
    assert "report:" in first.stdout
    again = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr[-3000:]
