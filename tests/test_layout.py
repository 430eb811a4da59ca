"""The direction of imports, read from the code: envs and modules at the bottom, the shared pieces of
cleannav below its stages, the navigation package below training and evaluation, no training loop under evaluation,
perception or the report, and recipes on top."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("cleannav", "envs", "modules")
TRAINING_LOOPS = {"cleannav.fcrno2.training", "cleannav.d3qn.training"}
SHARED = (
    "cleannav.files",
    "cleannav.checkpoints",
    "cleannav.loggers",
    "cleannav.configs",
    "cleannav.device",
    "cleannav.seeding",
    "cleannav.policy_format",
    "cleannav.sweeps",
    "cleannav.measures",
)


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def project_imports(path: Path) -> set[str]:
    """The project modules a file imports (`from a.b import c` counts a.b, and a.b.c when it is a module)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
        found |= {n for n in names if n.split(".")[0] in PACKAGES and n in MODULES}
    return found


MODULES = {module_name(p): p for package in PACKAGES for p in (ROOT / package).rglob("*.py")}
GRAPH = {name: project_imports(path) for name, path in MODULES.items()}


def reachable(name: str) -> set[str]:
    seen, todo = set(), [name]
    while todo:
        for child in GRAPH.get(todo.pop(), ()):
            if child not in seen:
                seen.add(child)
                todo.append(child)
    return seen


def test_the_graph_is_read():
    assert "cleannav.d3qn.training" in reachable("cleannav.pipeline")
    assert "envs.world" in reachable("cleannav.evaluation.protocol")


@pytest.mark.parametrize("package, forbidden", [("envs", ("cleannav", "modules")), ("modules", ("cleannav",))])
def test_envs_and_modules_are_at_the_bottom(package, forbidden):
    for name in (n for n in MODULES if n.split(".")[0] == package):
        bad = sorted(m for m in reachable(name) if m.split(".")[0] in forbidden)
        assert not bad, f"{name} imports {bad}"


def test_shared_pieces_import_no_stage():
    for name in SHARED:
        bad = sorted(m for m in reachable(name) if m.startswith("cleannav.") and m not in SHARED)
        assert not bad, f"{name} imports {bad}"


@pytest.mark.parametrize("stage", ["cleannav.evaluation", "cleannav.perception", "cleannav.report"])
def test_no_training_loop_under_evaluation_perception_or_report(stage):
    for name in (n for n in MODULES if n == stage or n.startswith(stage + ".")):
        bad = sorted(reachable(name) & TRAINING_LOOPS)
        assert not bad, f"{name} imports the training loop {bad}"


NAVIGATION_MAY_USE = (
    "envs.",
    "modules.",
    "cleannav.navigation",
    "cleannav.perception",
    "cleannav.fcrno2.network",
    *SHARED,
)


def test_the_navigation_package_imports_no_stage_above_it():
    assert "cleannav.navigation.own_map" in reachable("cleannav.navigation.registry")
    for name in (n for n in MODULES if n.startswith("cleannav.navigation")):
        bad = sorted(m for m in reachable(name) if m.startswith("cleannav.") and not m.startswith(NAVIGATION_MAY_USE))
        assert not bad, f"{name} imports {bad}"


def test_recipes_and_benches_import_only_the_packages():
    for path in [*(ROOT / "recipes").glob("*.py"), *(ROOT / "bench").glob("*.py")]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                pytest.fail(f"{path.name}: a relative import")
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            for n in names:
                assert n.split(".")[0] not in ("recipes", "bench", "tests"), f"{path.name} imports {n}"
