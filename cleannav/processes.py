"""How the project starts its worker processes (env workers, evaluation pools, the async collector): Python's
forkserver. Its server imports torch and the caller's modules once; each worker after that is a fork of the server,
ready in under a second, where a spawned worker imports torch, TorchRL and pybullet anew (about 8 s each on a
2-core machine). The server has imported but never run anything, so its forks start as clean as spawned workers
(no threads, no CUDA context), which a fork of a busy parent would not. A pool's workers (`worker_pool`) also
exit when the process that made the pool dies, where Python's pool would leave a busy one running."""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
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


def worker_pool(
    workers: int, preload: tuple[str, ...] = (), initializer: Callable | None = None, initargs: tuple = ()
) -> ProcessPoolExecutor:
    """A pool of `workers` forkserver processes (`worker_context(*preload)`), each running `initializer(*initargs)`
    first, each exiting when the process that made the pool dies, even in the middle of a task."""
    return ProcessPoolExecutor(
        workers, mp_context=worker_context(*preload), initializer=_start, initargs=(initializer, initargs)
    )


def _start(initializer: Callable | None, initargs: tuple) -> None:
    threading.Thread(target=_exit_with_parent, daemon=True).start()
    if initializer is not None:
        initializer(*initargs)


def _exit_with_parent() -> None:
    """A pool worker busy with a long task outlives a parent killed by a signal (the pool only stops idle workers):
    it waits on its parent's sentinel (a pipe that the pool's process holds open while it lives; the forkserver,
    the worker's parent by pid, outlives it) and exits once the pipe closes."""
    multiprocessing.parent_process().join()
    os._exit(1)


def leave_interrupts_to_parent() -> None:
    """For a worker process: ignore Ctrl-C (SIGINT), which the terminal sends to every process of its group, so
    that the parent alone decides how to stop (`interruptible`) and asks its workers to close."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextmanager
def interruptible(what: str) -> Iterator[Callable[[], bool]]:
    """A flag that a first Ctrl-C sets, for a long loop to read between its steps and stop at a clean point (for
    training: a checkpoint) instead of in the middle of an update; a second Ctrl-C interrupts at once. Outside the
    main thread (where Python takes no signal handler) the flag never sets. `what`: the clean stop, for the
    message."""
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    hit = threading.Event()

    def handler(signum, frame) -> None:
        if hit.is_set():
            raise KeyboardInterrupt
        hit.set()
        print(f"\nCtrl-C: {what} (Ctrl-C again to stop at once)", file=sys.stderr, flush=True)

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield hit.is_set
    finally:
        signal.signal(signal.SIGINT, previous)
