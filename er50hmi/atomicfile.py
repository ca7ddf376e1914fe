"""Atomic file saves and advisory save locks, for every folder er50hmi writes into.

Owns the two primitives a safe save needs, with the same guarantees as the
programs folder (``er50hmi/program/files.py``, whose private helpers of the
same names these are, so that module can import them from here):

- :func:`atomic_write`: the new bytes go to a temp file in the same folder
  (``.<name>.<8 hex>.tmp``), are flushed and fsynced, replace the target in
  one ``os.replace``, and the folder is fsynced. A crash leaves the old or the
  new file, never a mix. A replaced file keeps its mode; a new one follows the
  umask.
- :func:`file_lock`: an advisory lock on ``.<name>.lock`` beside the file
  (``fcntl.flock``; ``msvcrt.locking`` on Windows), held across a
  read-modify-write so two er50hmi processes cannot interleave their saves.
  The lock file is removed on release (not on Windows).

Failures are ``OSError`` (a held lock past the timeout: :class:`LockTimeout`);
callers word them for the user with the file's name.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import stat
import sys
import time
from collections.abc import Iterator
from pathlib import Path

if sys.platform == "win32":
    import msvcrt
else:
    import fcntl

# How long a save waits for another process's save of the same file.
LOCK_TIMEOUT_S = 10.0
_LOCK_POLL_S = 0.002


class LockTimeout(TimeoutError):
    """Another process holds the save lock of a file for longer than the timeout."""


def fsync_dir(folder: Path) -> None:
    """Make a rename or removal in ``folder`` durable (a no-op where not supported)."""
    flags = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0)
    try:
        fd = os.open(folder, flags)
    except OSError:
        return  # not supported on this platform (Windows): replace is still atomic
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def lock_path(folder: Path, fname: str) -> Path:
    return folder / f".{fname}.lock"


def _try_lock(fd: int) -> bool:
    try:
        if sys.platform == "win32":
            os.lseek(fd, 0, os.SEEK_SET)
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        else:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except (BlockingIOError, PermissionError):
        return False
    except OSError as exc:
        # msvcrt reports a held lock as EDEADLOCK/EACCES.
        if sys.platform == "win32" and exc.errno in (13, 36):
            return False
        raise
    return True


def acquire_lock(folder: Path, fname: str, timeout_s: float) -> int | None:
    """An fd holding the lock of ``fname`` in ``folder``, or None when another holder
    keeps it for ``timeout_s``."""
    path = lock_path(folder, fname)
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    deadline = time.monotonic() + timeout_s
    while True:
        fd = os.open(path, flags, 0o666)
        try:
            if _try_lock(fd):
                if sys.platform == "win32":
                    return fd   # lock files are not removed on Windows (open files cannot be)
                # The holder before us removes the file on release: a lock on a
                # removed file guards nothing, so only the file at the path counts.
                try:
                    same = os.path.samestat(os.fstat(fd), os.stat(path))
                except FileNotFoundError:
                    same = False
                if same:
                    return fd
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)
        if time.monotonic() >= deadline:
            return None
        time.sleep(_LOCK_POLL_S)


def release_lock(folder: Path, fname: str, fd: int) -> None:
    try:
        if sys.platform == "win32":
            os.lseek(fd, 0, os.SEEK_SET)
            msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)
        else:
            # Removed while still held, so whoever waits on this file retries.
            with contextlib.suppress(OSError):
                os.unlink(lock_path(folder, fname))
    finally:
        os.close(fd)


@contextlib.contextmanager
def file_lock(folder: Path, fname: str, timeout_s: float = LOCK_TIMEOUT_S) -> Iterator[None]:
    """Hold the save lock of ``folder/fname``; :class:`LockTimeout` after ``timeout_s``."""
    fd = acquire_lock(folder, fname, timeout_s)
    if fd is None:
        raise LockTimeout(f"{folder / fname} is being saved by another program (its lock "
                          f"{lock_path(folder, fname).name} is held for more than "
                          f"{timeout_s:g} s); try again")
    try:
        yield
    finally:
        release_lock(folder, fname, fd)


def _temp_re(fname: str) -> re.Pattern[str]:
    return re.compile(re.escape(f".{fname}.") + r"[0-9a-f]{8}\.tmp")


def remove_stale_temps(folder: Path, fname: str) -> None:
    """Remove the temp files of killed saves of ``fname``; call with its lock held (a
    save holds the lock for as long as its temp file exists)."""
    pattern = _temp_re(fname)
    try:
        entries = os.listdir(folder)
    except OSError:
        return
    for entry in entries:
        if pattern.fullmatch(entry):
            with contextlib.suppress(OSError):
                os.unlink(folder / entry)


def atomic_write(path: Path, data: bytes) -> None:
    """Replace ``path`` with ``data`` atomically (temp file, fsync, replace, fsync folder).

    The caller holds :func:`file_lock` of the file when other processes may save it.
    """
    folder = path.parent
    try:
        mode: int | None = stat.S_IMODE(path.stat().st_mode)
    except OSError:
        mode = None   # a new file: the umask decides
    flags = (os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
             | getattr(os, "O_BINARY", 0))
    tmp: Path | None = None
    for _ in range(100):
        candidate = folder / f".{path.name}.{secrets.token_hex(4)}.tmp"
        try:
            fd = os.open(candidate, flags, 0o666)
        except FileExistsError:
            continue
        tmp = candidate
        break
    if tmp is None:
        raise FileExistsError(f"no free temporary name for {path}")
    try:
        with open(fd, "wb") as f:
            if mode is not None and hasattr(os, "fchmod"):
                os.fchmod(f.fileno(), mode)
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        if mode is not None and not hasattr(os, "fchmod"):
            os.chmod(tmp, mode)
        os.replace(tmp, path)
        tmp = None
        fsync_dir(folder)
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
