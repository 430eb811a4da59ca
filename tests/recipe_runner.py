"""Runs several recipe command lines in one Python process, each as `python recipes/<recipe>.py <args>` would (its
hydra main, its argument parsing and its error report), so that a test of many command lines pays the imports once.

Usage: python tests/recipe_runner.py '<json list of [recipe, [args...]]>'; prints one JSON line: each command's exit
code and stderr."""

from __future__ import annotations

import contextlib
import io
import json
import runpy
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(recipe: str, args: list[str]) -> dict:
    """One command line: its exit code (0 when the main returned) and what it wrote to stderr."""
    stderr, code = io.StringIO(), 0
    sys.argv = [str(ROOT / "recipes" / f"{recipe}.py"), *args]
    with contextlib.redirect_stderr(stderr):
        try:
            runpy.run_path(sys.argv[0], run_name="__main__")
        except SystemExit as done:
            code = done.code if isinstance(done.code, int) else 1
    return {"returncode": code, "stderr": stderr.getvalue()}


def run_recipes(cases: list[tuple[str, list[str]]], timeout: int = 600) -> list[dict]:
    """Each (recipe, args) command line's exit code and stderr, all run in one fresh process from the project root."""
    done = subprocess.run(
        [sys.executable, str(Path(__file__)), json.dumps(cases)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert done.returncode == 0, done.stderr[-1500:]
    return json.loads(done.stdout.strip().splitlines()[-1])


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "recipes"))
    print(json.dumps([run(recipe, args) for recipe, args in json.loads(sys.argv[1])]))
