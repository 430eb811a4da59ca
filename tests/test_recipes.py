"""The recipes run from the command line with hydra overrides."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_random_episode_recipe(tmp_path, tiny_path):
    out = run("recipes/random_episode.py", f"world={tiny_path}", "max_steps=200", f"out={tmp_path}")
    assert out.returncode == 0, out.stderr
    assert "bumps" in out.stdout and "dirt visited" in out.stdout
    assert (tmp_path / "route_random.png").stat().st_size > 0


def test_random_episode_recipe_bad_world_is_clear(tmp_path):
    out = run("recipes/random_episode.py", f"world={tmp_path / 'missing.yaml'}", f"out={tmp_path}")
    assert out.returncode != 0
    assert "missing.yaml: cannot read world file" in out.stderr
