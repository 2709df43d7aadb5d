"""Write-to-temporary-then-rename helpers.

Every output file is first written under a hidden temporary name in its final
folder (``.NAME.<pid>.tmp``), flushed to disk, and only then renamed over
its final name with ``os.replace`` (atomic on POSIX within one file system).
A process killed at any moment therefore leaves either the old file or the
complete new one under the final name, never a partial file.

Temporaries are created with O_CREAT | O_EXCL | O_NOFOLLOW: a file or symlink
planted under a temporary's name is removed (the link itself, never its target)
and the temporary created afresh, so nothing is ever written through a link.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from .errors import OutputError, describe


_TMP_RE = re.compile(r"^\.(?P<final>.+)\.(?P<pid>\d+)\.tmp$")


def temp_path(final: Path) -> Path:
    """The temporary name used while ``final`` is being written."""
    return final.with_name(f".{final.name}.{os.getpid()}.tmp")


def open_exclusive(path: Path, mode: str = "wb"):
    """A new file at ``path`` opened for writing, never through a symlink: whatever
    already has the name (a leftover or a planted link) is unlinked first."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags, 0o644)
    except FileExistsError:
        os.unlink(path)
        fd = os.open(path, flags, 0o644)
    if "b" in mode:
        return os.fdopen(fd, mode)
    return os.fdopen(fd, mode, encoding="utf-8", newline="\n")


def fsync_path(path: Path) -> None:
    """Flush a closed file's data to disk (Linux allows fsync on O_RDONLY)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_dir(folder: Path) -> None:
    """Make renames in ``folder`` durable; silently skipped where unsupported."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def remove_quietly(path: Path) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass
    except OSError:
        pass


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. EPERM: exists, owned by someone else
        return True
    return True


def remove_stale_temps(folder: Path, final_re: re.Pattern[str], any_pid: bool = False) -> list[Path]:
    """Delete temporaries left by killed writers (whose pid is gone; any pid if
    ``any_pid``, for the holder of the folder's lock) for final names matching
    ``final_re``; returns what was removed."""
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in names:
        m = _TMP_RE.match(name)
        if not m or not final_re.fullmatch(m["final"]):
            continue
        if not any_pid and _pid_alive(int(m["pid"])) and int(m["pid"]) != os.getpid():
            continue
        path = folder / name
        remove_quietly(path)
        removed.append(path)
    return removed


def write_text_atomic(final: Path, text: str, durable: bool = True) -> None:
    """Write a small text file (deck, summary) under a temporary name, then rename it.

    Raises OutputError naming the file (disk full, permissions, ...)."""
    final = Path(final)
    tmp = temp_path(final)
    try:
        with open_exclusive(tmp, "w") as fh:
            fh.write(text)
            fh.flush()
            if durable:
                os.fsync(fh.fileno())
        os.replace(tmp, final)
    except BaseException as exc:
        remove_quietly(tmp)
        if isinstance(exc, OSError):
            raise OutputError(f"cannot write {final}: {describe(exc)}", final) from exc
        raise
