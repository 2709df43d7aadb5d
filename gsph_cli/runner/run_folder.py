"""A run's output folder: the lock that keeps a second run out of it, and the manifest
that marks it as a run and lists every file the run wrote.

The manifest (``gsph_run.txt``) is append-only: a file's name is added (and flushed to
disk) before the file first appears under it, so even a killed run never leaves a file
the manifest does not name. ``--overwrite`` deletes exactly the files it names; a folder
without a manifest is not a run and is never written into unless it is empty.
"""

import fcntl
import os
import re
import uuid
from pathlib import Path

from gsph_cli.output import OutputError
from gsph_cli.output.atomic import remove_stale_temps, write_text_atomic
from gsph_cli.output.errors import describe
from gsph_cli.run_files import MANIFEST, PVD, RUN_FILES_RE, SWEEP_LOG, SWEEP_RESULT, XDMF

# The sweep's own files beside a point's run (its log and result): not the run's, not foreign.
SWEEP_FILES = (SWEEP_LOG, SWEEP_RESULT)
_HEADER = "# gsph run {run_id}: the files this run wrote, one a line (gsph run --overwrite deletes exactly these)\n"
_HEADER_RE = re.compile(r"# gsph run ([0-9a-f]{32})\b")
# The names a run writes under, whose temporaries (.NAME.<pid>.tmp) a new holder of the lock removes.
_OWNED_RE = RUN_FILES_RE
_TEMP_RE = re.compile(r"\.(.+)\.\d+\.tmp")


class FolderError(Exception):
    """The output folder cannot take this run (exit code 2)."""


def new_run_id() -> str:
    return uuid.uuid4().hex


def _safe_name(name: str) -> bool:
    return bool(name) and "/" not in name and "\0" not in name and name not in (".", "..", MANIFEST)


class RunFolder:
    def __init__(self, path: Path):
        self.path = Path(path)
        self.run_id: str | None = None
        self._names: set[str] = set()
        self._manifest = None  # the open manifest, appended to
        self._lock_fd: int | None = None

    # -- the lock --------------------------------------------------------------------
    def lock(self) -> None:
        """Create the folder if need be and hold an exclusive lock on it until release()."""
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        except OSError as exc:
            raise FolderError(f"output folder {self.path}: {describe(exc)}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = _lock_holder(fd)
            os.close(fd)
            who = f"process {holder}" if holder else "another process"
            raise FolderError(f"output folder {self.path} is in use by another gsph run ({who}); wait for it to "
                              f"end or choose another folder with --out") from None
        self._lock_fd = fd

    def release(self) -> None:
        if self._manifest is not None:
            self._manifest.close()
            self._manifest = None
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # closing the descriptor drops the lock
            self._lock_fd = None

    # -- what the folder holds ---------------------------------------------------------
    def recorded(self) -> tuple[str | None, list[str]]:
        """The run id and file names of the manifest; (None, []) when there is none."""
        try:
            lines = (self.path / MANIFEST).read_text(encoding="utf-8", errors="replace").splitlines()
        except FileNotFoundError:
            return None, []
        except OSError as exc:
            raise FolderError(f"cannot read {self.path / MANIFEST}: {describe(exc)}") from None
        head = _HEADER_RE.match(lines[0]) if lines else None
        if head is None:
            raise FolderError(f"{self.path / MANIFEST} is not a gsph run manifest; move it away or choose another "
                              f"folder with --out")
        names = list(dict.fromkeys(n for n in lines[1:] if _safe_name(n)))  # a torn last line is dropped
        return head[1], names

    def foreign(self, recorded: list[str]) -> list[str]:
        """Names in the folder that neither this run's manifest nor the sweep accounts for
        (a killed run's temporaries are its own)."""
        known = set(recorded) | {MANIFEST, *SWEEP_FILES}

        def ours(name):
            temp = _TEMP_RE.fullmatch(name)
            return name in known or bool(temp and _OWNED_RE.fullmatch(temp[1]))

        return sorted(n for n in os.listdir(self.path) if not ours(n))

    # -- starting, and recording files ------------------------------------------------
    def start(self, run_id: str, overwrite: bool) -> None:
        """Take the folder for a new run (deleting exactly the old run's files when
        overwrite). FolderError if it holds anything else."""
        old_id, old = self.recorded()
        strangers = self.foreign(old)
        if old_id is None and strangers:
            raise FolderError(f"output folder {self.path} holds files that are not a gsph run (e.g. "
                              f"{strangers[0]}); choose an empty folder or a new one with --out")
        if old_id is not None and not overwrite:
            raise FolderError(f"output folder {self.path} already holds a run ({len(old)} files, e.g. "
                              f"{(old or [MANIFEST])[0]}); pass --overwrite to replace it, --restart to continue "
                              f"it, or choose another folder with --out")
        for name in self._index_first(old):
            self._unlink(name)
        self._unlink(MANIFEST)  # last: until here it names what is left
        self.run_id = run_id
        write_text_atomic(self.path / MANIFEST, _HEADER.format(run_id=run_id))
        self._open()

    def resume(self, run_id: str) -> None:
        """Continue the run run_id here (a restart). FolderError if the folder holds another
        run or files that are not a run; an empty folder starts a manifest."""
        old_id, old = self.recorded()
        if old_id is None:
            self.start(run_id, overwrite=False)
            return
        if old_id != run_id:
            raise FolderError(f"output folder {self.path} holds another run (run id {old_id}), not the one the "
                              f"snapshot belongs to ({run_id}); restart into the snapshot's own folder or an empty "
                              f"one with --out")
        self.run_id, self._names = run_id, set(old)
        self._open()

    def _open(self) -> None:
        """Append to the manifest; first remove the temporaries of killed runs (with the lock
        held, nobody else writes here)."""
        remove_stale_temps(self.path, _OWNED_RE, any_pid=True)
        fd = os.open(self.path / MANIFEST, os.O_WRONLY | os.O_APPEND | getattr(os, "O_NOFOLLOW", 0))
        self._manifest = os.fdopen(fd, "a", encoding="utf-8", newline="\n")

    @property
    def names(self) -> frozenset:
        """The files the manifest names so far."""
        return frozenset(self._names)

    def claim(self, path: Path) -> None:
        """Record a file of the run before it is first written."""
        name = Path(path).name
        if self._manifest is None or name in self._names:
            return
        try:
            self._manifest.write(name + "\n")
            self._manifest.flush()
            os.fsync(self._manifest.fileno())
        except OSError as exc:
            raise OutputError(f"cannot write {self.path / MANIFEST}: {describe(exc)}", self.path / MANIFEST) from exc
        self._names.add(name)

    @staticmethod
    def _index_first(names: list[str]) -> list[str]:
        """The index files before the snapshots, so that they never name a deleted file."""
        return sorted(names, key=lambda n: n not in (XDMF, PVD))

    def _unlink(self, name: str) -> None:
        try:
            os.unlink(self.path / name)  # a symlink is removed itself, never its target
        except FileNotFoundError:
            pass
        except IsADirectoryError:
            raise FolderError(f"output folder {self.path}: {name} is a folder where the run keeps a file") from None
        except OSError as exc:
            raise FolderError(f"cannot remove {self.path / name}: {describe(exc)}") from None


def _lock_holder(fd: int) -> int | None:
    """The pid holding the flock on fd's inode, from /proc/locks (Linux); None elsewhere."""
    st = os.fstat(fd)
    try:
        lines = Path("/proc/locks").read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        fields = line.split()
        if len(fields) >= 6 and fields[1] == "FLOCK" and fields[5].rsplit(":", 1)[-1] == str(st.st_ino):
            return int(fields[4]) if fields[4].isdigit() else None
    return None

