"""The recipes run from the command line with hydra overrides."""

from tests.recipe_runner import run_here


def test_random_episode_recipe(tmp_path, tiny_path):
    out = run_here("random_episode", f"world={tiny_path}", "max_steps=200", f"out={tmp_path}")
    assert out.returncode == 0, out.stderr
    assert "bumps" in out.stdout and "dirt visited" in out.stdout
    assert (tmp_path / "route_random.png").stat().st_size > 0


def test_random_episode_recipe_bad_world_is_clear(tmp_path):
    out = run_here("random_episode", f"world={tmp_path / 'missing.yaml'}", f"out={tmp_path}")
    assert out.returncode != 0
    assert "missing.yaml: cannot read world file" in out.stderr
