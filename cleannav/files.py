"""Atomic file writes: a temp file in the same folder, then a rename, so nothing is left half-written.

Images are RGB everywhere in CleanNav; `save_png` and `read_png` are where they meet OpenCV's BGR.

Temp files are named `.<name>.<random>.tmp` (a writer that needs an extension may append one); a
kill leaves one behind, and the next write of the same file removes it. Files get the usual mode
(0666 less the umask), not `mkstemp`'s 0600. A full disk raises `DiskFullError` naming the file.
"""

from __future__ import annotations

import errno
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable

import cv2
import numpy as np


class DiskFullError(OSError):
    """No room left on the device for a file; the message names the file and the free space."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_FILE_MODE = 0o666 & ~_umask()


def free_bytes(folder: str | Path) -> int:
    """Free bytes on the file system holding `folder` (or its nearest existing parent)."""
    folder = Path(folder).absolute()
    while not folder.exists():
        folder = folder.parent
    return shutil.disk_usage(folder).free


def disk_full(path: str | Path, needed: int | None = None) -> DiskFullError:
    """The error for a file that does not fit: names it, the free space and, if known, what it needs."""
    free = free_bytes(Path(path).parent)
    need = f"; it needs {needed / 2**20:,.1f} MiB" if needed is not None else ""
    error = DiskFullError(
        f"{path}: the disk is full ({free / 2**20:,.1f} MiB free{need}); free some space and run again"
    )
    error.errno = errno.ENOSPC
    return error


def remove_stale_temps(path: str | Path) -> None:
    """Delete temp files of `path` left by a writer that was killed."""
    path = Path(path)
    for stale in path.parent.glob(f".{path.name}.*.tmp*"):
        if stale.is_dir():
            shutil.rmtree(stale, ignore_errors=True)
        else:
            stale.unlink(missing_ok=True)


class WriteError(OSError):
    """A file that cannot be written where it was asked for; the message names the file and its folder."""


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call `write(tmp)` on a temp path next to `path`, then rename it over `path`. A folder that takes no files
    (read-only, not a folder, a system folder) or a `path` that is a folder raises `WriteError` naming `path`."""
    path = Path(path)
    if path.is_dir():
        raise WriteError(f"{path}: is a folder, not a file to write")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temps(path)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as err:
        if _is_disk_full(err):
            raise disk_full(path) from err
        raise WriteError(f"{path}: cannot write into {path.parent} ({err.strerror or err})") from err
    os.close(fd)
    try:
        os.chmod(tmp, _FILE_MODE)
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        if _is_disk_full(err):
            raise disk_full(path) from err
        if isinstance(err, OSError) and not isinstance(err, WriteError):
            raise WriteError(f"{path}: cannot write it ({err.strerror or err})") from err
        raise
    return path


def atomic_write_dir(path: str | Path, write: Callable[[Path], None], needed: int | None = None) -> Path:
    """Call `write(tmp)` on a temp folder `.<name>.tmp` beside `path`, then rename it to `path`, which must
    not exist yet; a failure removes the temp folder, and a full disk raises `DiskFullError` (with the
    bytes `needed`, when known)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        write(tmp)
    except BaseException as err:
        shutil.rmtree(tmp, ignore_errors=True)
        if _is_disk_full(err):
            raise disk_full(path, needed) from err
        raise
    tmp.rename(path)
    return path


def _is_disk_full(err: BaseException | None) -> bool:
    """ENOSPC anywhere in the chain (torch.save re-raises it as a RuntimeError when its zip writer closes)."""
    while err is not None:
        if isinstance(err, OSError) and err.errno == errno.ENOSPC:
            return True
        err = err.__cause__ or err.__context__
    return False


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write `data` to `path` atomically."""
    return atomic_write(path, lambda tmp: tmp.write_bytes(data))


def save_png(path: str | Path, image: np.ndarray) -> Path:
    """Write an RGB uint8 image as a PNG, atomically."""
    ok, png = cv2.imencode(".png", np.ascontiguousarray(image[..., ::-1]))
    if not ok:
        raise RuntimeError(f"{path}: PNG encoding failed")
    return atomic_write_bytes(path, png.tobytes())


def read_png(path: str | Path) -> np.ndarray:
    """An image file as RGB uint8."""
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise FileNotFoundError(f"{path}: not a readable image")
    return np.ascontiguousarray(image[..., ::-1])
