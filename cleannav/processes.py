"""How the project starts its worker processes (env workers, evaluation pools, the async collector): Python's
forkserver. Its server imports torch and the caller's modules once; each worker after that is a fork of the server,
ready in under a second, where a spawned worker imports torch, TorchRL and pybullet anew (about 8 s each on a
2-core machine). The server has imported but never run anything, so its forks start as clean as spawned workers
(no threads, no CUDA context), which a fork of a busy parent would not."""

from __future__ import annotations

import multiprocessing
from multiprocessing.context import BaseContext

START_METHOD = "forkserver"


def worker_context(*preload: str) -> BaseContext:
    """The forkserver context, its server importing torch and the modules `preload` when it first starts (later
    calls find it running). Libraries that choose their own context (TorchRL's `AsyncCollector`) take the
    global start method: it becomes the forkserver where none was set."""
    multiprocessing.set_forkserver_preload(["torch", *preload])
    if multiprocessing.get_start_method(allow_none=True) is None:
        multiprocessing.set_start_method(START_METHOD)
    return multiprocessing.get_context(START_METHOD)
