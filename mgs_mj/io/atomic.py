"""Atomic files and directories: a writer killed at any moment leaves the old content
or the new, never a mix. Temporary siblings are hidden (``.<name>.mgs-tmp.<host>.<pid>.<token>``)
and swept once their process is gone."""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import re
import secrets
import shutil
import socket
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    pass

_TMP_MARK = ".mgs-tmp."


# ----------------------------------------------------------------------------- atomic writing


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9-]", "-", socket.gethostname())[:40] or "host"


def _tmp_name(target: Path) -> Path:
    """A hidden sibling name for temporary content of `target`."""
    return target.with_name(f".{target.name}{_TMP_MARK}{_host()}.{os.getpid()}.{secrets.token_hex(4)}")


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(OSError):
            path.unlink()


def _sweep_stale(target: Path) -> None:
    """Remove temporaries of `target` left by killed processes on this host."""
    prefix = f".{target.name}{_TMP_MARK}"
    host = _host()
    try:
        entries = [e.name for e in os.scandir(target.parent) if e.name.startswith(prefix)]
    except OSError:
        return
    for name in entries:
        parts = name[len(prefix):].split(".")
        if len(parts) == 3 and parts[0] == host and parts[1].isdigit() and not _pid_alive(int(parts[1])):
            _remove(target.parent / name)


def scratch_dir(target: str | os.PathLike[str]) -> Path:
    """A new hidden scratch directory beside ``target`` for data on its way into it (a
    long run's streamed voltage and trace); the scratch and temporaries of ``target``
    that killed processes on this host left behind are swept first."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    _sweep_stale(target)
    path = _tmp_name(target)
    path.mkdir()
    return path


def _fsync_path(path: Path, directory: bool = False) -> None:
    try:
        fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # e.g. directories on some platforms
    finally:
        os.close(fd)


def _fsync_tree(root: Path) -> None:
    for dirpath, _dirs, files in os.walk(root):
        for name in files:
            _fsync_path(Path(dirpath) / name)
        _fsync_path(Path(dirpath), directory=True)


_RENAME_NOREPLACE = 1
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
_renameat2_fn: Any = None


def _renameat2(src: Path, dst: Path, flags: int) -> bool:
    """Linux renameat2(2). True if done; False if unsupported here; OSError on a real failure."""
    global _renameat2_fn
    if not sys.platform.startswith("linux"):
        return False
    if _renameat2_fn is None:
        try:
            _renameat2_fn = ctypes.CDLL(None, use_errno=True).renameat2
            _renameat2_fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                      ctypes.c_uint]
            _renameat2_fn.restype = ctypes.c_int
        except (OSError, AttributeError):
            _renameat2_fn = False
    if _renameat2_fn is False:
        return False
    if _renameat2_fn(_AT_FDCWD, os.fsencode(src), _AT_FDCWD, os.fsencode(dst), flags) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), os.fspath(src), None, os.fspath(dst))


def _commit(tmp: Path, target: Path, overwrite: bool) -> Path | None:
    """Move the finished `tmp` onto `target`; return the path of the old content to delete, if any."""
    if not overwrite:
        if _renameat2(tmp, target, _RENAME_NOREPLACE):
            return None
        if os.path.lexists(target):
            raise FileExistsError(errno.EEXIST, "exists (overwrite=False)", os.fspath(target))
        os.rename(tmp, target)
        return None
    try:
        if _renameat2(tmp, target, _RENAME_EXCHANGE):  # atomic swap: tmp now holds the old content
            return tmp
    except FileNotFoundError:
        pass  # nothing at target yet
    if not os.path.lexists(target):
        os.rename(tmp, target)
        return None
    # No atomic exchange on this platform: two renames; a kill between them leaves no target.
    trash = _tmp_name(target)
    os.rename(target, trash)
    try:
        os.rename(tmp, target)
    except BaseException:
        os.rename(trash, target)
        raise
    return trash


@contextlib.contextmanager
def atomic_dir(path: str | os.PathLike[str], overwrite: bool = True) -> Iterator[Path]:
    """Build a directory atomically.

    Yields a fresh temporary directory beside `path` (hidden name ``.<name>.mgs-tmp.<host>.<pid>.<token>``).
    On a clean exit its files are fsynced and it replaces `path` (an old directory or file there is
    swapped out atomically with Linux renameat2(RENAME_EXCHANGE), then deleted; elsewhere two renames
    are used). On an exception the temporary directory is removed and `path` is untouched. A process
    killed at any moment leaves at `path` the complete old content or the complete new one (or, when
    nothing was there, nothing); its leftover temporary is swept by the next atomic write to `path`.

    Args:
        path: the directory to create or replace; missing parent directories are created.
        overwrite: if False, raise FileExistsError when `path` already exists (checked atomically).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    _sweep_stale(target)
    if not overwrite and os.path.lexists(target):
        raise FileExistsError(errno.EEXIST, "exists (overwrite=False)", os.fspath(target))
    tmp = _tmp_name(target)
    tmp.mkdir()
    try:
        yield tmp
        _fsync_tree(tmp)
        old = _commit(tmp, target, overwrite)
    except BaseException:
        _remove(tmp)
        raise
    _fsync_path(target.parent, directory=True)
    if old is not None:
        _remove(old)


@contextlib.contextmanager
def _atomic_file(path: Path) -> Iterator[tuple[Path, Any]]:
    """Yield (tmp_path, text file) beside `path`; on clean exit fsync and os.replace onto `path`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    _sweep_stale(path)
    tmp = _tmp_name(path)
    try:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            yield tmp, f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_path(path.parent, directory=True)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write `text` (UTF-8, newlines as given) to `path` atomically: temp file in the same
    directory, fsync, os.replace. Readers see the old file or the new one, never a partial one."""
    with _atomic_file(Path(path)) as (_tmp, f):
        f.write(text)
