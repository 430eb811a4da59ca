"""Runs recipe command lines as `python recipes/<recipe>.py <args>` would (its hydra main, its argument parsing,
its error report and exit code) in the test's own process, so that a test of a command line pays no imports."""

from __future__ import annotations

import contextlib
import io
import os
import runpy
import subprocess
import sys
from pathlib import Path

import torch

ROOT = Path(__file__).resolve().parents[1]


def run_here(recipe: str, *args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """One command line run in this process from the folder `cwd`, as its own process would run it: its exit code
    (0 when the main returned), stdout and stderr. The process's argv, sys.path, working folder and torch threads
    are as before afterwards."""
    argv, path, here, threads = sys.argv, list(sys.path), os.getcwd(), torch.get_num_threads()
    stdout, stderr, code = io.StringIO(), io.StringIO(), 0
    sys.argv = [str(ROOT / "recipes" / f"{recipe}.py"), *args]
    sys.path.insert(0, str(ROOT / "recipes"))
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            runpy.run_path(sys.argv[0], run_name="__main__")
    except SystemExit as done:
        code = done.code if isinstance(done.code, int) else 1
    finally:
        sys.argv, sys.path[:] = argv, path
        os.chdir(here)
        torch.set_num_threads(threads)
    return subprocess.CompletedProcess([recipe, *args], code, stdout.getvalue(), stderr.getvalue())


def run_recipes(cases: list[tuple[str, list[str]]]) -> list[dict]:
    """Each (recipe, args) command line's exit code, stdout and stderr, run one after another in this process."""
    return [vars(run_here(recipe, *args)) for recipe, args in cases]
