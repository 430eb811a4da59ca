"""What an evaluation's results depend on, as digests: a policy by the bytes of its file, a world by its contents,
the code by the project's version and the sources that decide a run. A resumed suite or a sweep's aggregate reuses
saved results only while every digest still matches."""

from __future__ import annotations

import hashlib
import json
from importlib import metadata
from pathlib import Path

from envs.world import World, world_to_dict

ROOT = Path(__file__).resolve().parents[1]
RUN_SOURCES = ("envs", "modules", "cleannav/perception.py", "cleannav/navigation", "cleannav/evaluation/policies.py",
               "cleannav/evaluation/protocol.py", "cleannav/fcrno2/network.py", "cleannav/policy_format.py",
               "cleannav/d3qn/policy_file.py", "cleannav/d3qn/factories.py")  # fmt: skip
"""The sources that decide what a run does: the env, the networks, perception, the scripted stack, the policies,
the protocol, and how a policy file is read and turned into an env."""


def file_digest(path: str | Path) -> str:
    """sha256 of a file's bytes (a policy file, a checkpoint)."""
    digest = hashlib.sha256()
    with Path(path).open("rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def world_digest(world: World) -> str:
    """sha256 of a world's contents (its world file's mapping, whatever file it came from)."""
    return hashlib.sha256(json.dumps(world_to_dict(world), sort_keys=True).encode()).hexdigest()


def spec_digest(spec: str) -> str | None:
    """A policy spec's file digest (its name or path first, before any pinned settings); None for a built-in name."""
    path = Path(str(spec).split()[0])
    return file_digest(path) if path.is_file() else None


def code_stamp() -> dict:
    """The project's version and a digest of `RUN_SOURCES` (every .py file under them, by path and bytes)."""
    digest = hashlib.sha256()
    for source in RUN_SOURCES:
        path = ROOT / source
        for file in sorted(path.rglob("*.py")) if path.is_dir() else [path]:
            digest.update(str(file.relative_to(ROOT)).encode())
            digest.update(file.read_bytes())
    try:
        version = metadata.version("cleannav")
    except metadata.PackageNotFoundError:
        version = "unknown"
    return {"version": version, "sources": digest.hexdigest()}
