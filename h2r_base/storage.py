"""Where things live (``$H2R_HOME``), atomic writes (temp file + rename) and content hashes."""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from h2r_base.errors import H2RError

_UMASK = os.umask(0)
os.umask(_UMASK)


def h2r_home() -> Path:
    """``$H2R_HOME``, default ``~/.cache/h2r``: holds ``demos/``, ``features/`` and ``weights/``."""
    return Path(os.environ.get("H2R_HOME") or Path.home() / ".cache" / "h2r")


def check_folder(path: Path, what: str) -> None:
    """Raise :class:`ConfigError` unless ``path`` is a folder this process can write, or one it can make
    (its nearest existing ancestor is a writable folder). Checked before any work starts, so a run
    does not fail after training on a results folder that names a file."""
    from h2r_base.errors import ConfigError

    probe = Path(path).absolute()
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    if not probe.is_dir():
        raise ConfigError(f"{what} {path} cannot be a folder: {probe} is a file")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ConfigError(f"{what} {path} is not writable here ({probe} is read-only); name another folder")


@contextmanager
def file_lock(path: Path, waiting: str) -> Iterator[None]:
    """Hold an exclusive lock on ``path`` (made if needed) for the ``with`` block.

    Two runs on one ``$H2R_HOME`` take it per demo entry and per cell, so the second waits for the
    first (one line, ``waiting``, says so) and then reuses its work instead of doing it twice. The
    operating system drops the lock when its holder dies, whatever the signal: no stale locks.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            print(f"[h2r-eval] waiting: {waiting} ({path})", file=sys.stderr, flush=True)
            fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def atomic_write(path: Path, write) -> None:
    """Call ``write(file)`` on a temp file beside ``path``, then rename it over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as err:
        _raise_if_full(err, path)
        raise
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600 files; give them the permissions open() would
        os.replace(tmp, path)
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(err, OSError):
            _raise_if_full(err, path)
        raise


class DiskFullError(H2RError):
    """No space left while writing a file (the file it would have replaced is untouched)."""


def _raise_if_full(err: OSError, path: Path) -> None:
    if err.errno in (errno.ENOSPC, errno.EDQUOT):
        free = shutil.disk_usage(path.parent).free if path.parent.exists() else 0
        raise DiskFullError(f"no space left writing {path} ({free / 2**20:.1f} MiB free); nothing was replaced: "
                            "free space, or point $H2R_HOME / --results at another disk") from None


def atomic_write_json(path: Path, obj: Any) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    atomic_write(Path(path), lambda f: f.write((json.dumps(obj, indent=1, sort_keys=False) + "\n").encode()))


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    atomic_write(Path(path), lambda f: f.write(text.encode()))


def atomic_save_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez_compressed`` (lossless) to ``path`` atomically."""
    atomic_write(Path(path), lambda f: np.savez_compressed(f, **arrays))  # type: ignore[arg-type]  # numpy stub


def atomic_save_npy(path: Path, array: np.ndarray) -> None:
    """``np.save`` to ``path`` atomically."""
    atomic_write(Path(path), lambda f: np.save(f, array, allow_pickle=False))


def file_sha256(path: Path) -> str:
    """sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def config_hash(obj: Any, length: int = 16) -> str:
    """A short stable hash of a JSON-able object."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:length]
