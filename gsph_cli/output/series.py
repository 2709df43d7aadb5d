"""A time series of particle snapshots: HDF5 (+ XDMF index) and/or VTU (+ PVD).

Particles move, so every snapshot carries its own geometry.  Layout of the
output folder::

    snap_00000.h5, snap_00001.h5, ...    one HDF5 file per snapshot
    snap_00000.vtu, snap_00001.vtu, ...  one VTU per snapshot
    series.xdmf                          XDMF temporal collection of the .h5 files
    series.pvd                           ParaView collection of the .vtu files

The number in a file name is the snapshot counter, not the time step.

Crash safety: every file is written under a temporary name in the same folder
and renamed into place; the snapshot files of a call are renamed first and the
index files (series.xdmf, series.pvd) are rewritten afterwards (at most every
``index_seconds``, and at ``flush()``), so at any moment the index files name
only complete files.  A failed ``write`` removes
what it created and raises ``OutputError``; earlier snapshots are untouched.
"""

from __future__ import annotations

import os
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from . import hdf5 as _hdf5
from . import vtk as _vtk
from . import xdmf as _xdmf
from .atomic import (fsync_dir, fsync_path, open_exclusive, remove_quietly,
                     remove_stale_temps, temp_path)
from .errors import OutputError, describe
from .hdf5 import RESERVED_ATTRS, RESERVED_DATASETS, SnapshotInfo, read_snapshot
from gsph_cli.run_files import PVD as PVD_NAME
from gsph_cli.run_files import SERIES_RE as _OWNED_RE
from gsph_cli.run_files import SNAPSHOT_RE as _SNAP_RE
from gsph_cli.run_files import WRITE_TEST, snapshot_stem
from gsph_cli.run_files import XDMF as XDMF_NAME

_now = time.monotonic

__all__ = ["Field", "SnapshotSeries", "read_snapshot", "check_writable", "OutputError",
           "FORMATS"]

FORMATS = ("hdf5", "xdmf", "vtu")
# fsync every file before it is renamed into place (and the folder after the
# renames), so the index files never point at data still in the page cache
# after a power loss.  Not needed against kill -9; costs little (see timings).
DURABLE = True

_ALLOWED_DTYPES = {np.dtype(t) for t in ("float64", "float32", "int64", "int32")}


@dataclass(frozen=True)
class Field:
    """One per-particle quantity of a snapshot.

    ``data``: (N,) scalar, (N, 3) vector or (N, 3, 3) tensor; float64/float32
    or int32/int64.  Vectors (N, d) and tensors (N, d, d) with d < 3 (1D/2D
    runs) are padded with zeros to 3 components, like the positions.
    ``units``: e.g. "kg/m^3"; "1" for dimensionless quantities and ids.
    """

    name: str
    data: np.ndarray
    units: str


def check_writable(out_dir: Path) -> None:
    """Create ``out_dir`` if needed and check a file can be written in it.

    Raises OutputError with a message naming the folder otherwise.
    """
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except FileExistsError as exc:
        raise OutputError(f"output folder {out_dir} exists but is not a folder",
                          out_dir) from exc
    except OSError as exc:
        raise OutputError(f"cannot create output folder {out_dir}: {describe(exc)}",
                          out_dir) from exc
    if not out_dir.is_dir():
        raise OutputError(f"output folder {out_dir} exists but is not a folder", out_dir)
    probe = out_dir / f".{WRITE_TEST}.{os.getpid()}.tmp"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        try:
            os.write(fd, b"gsph")
        finally:
            os.close(fd)
    except OSError as exc:
        remove_quietly(probe)
        raise OutputError(f"output folder {out_dir} is not writable: {describe(exc)}",
                          out_dir) from exc
    try:
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"output folder {out_dir}: cannot delete files in it: "
                          f"{describe(exc)}", out_dir) from exc


def _normalize_formats(formats: Iterable[str]) -> tuple[str, ...]:
    if isinstance(formats, str):
        formats = [formats]
    fmts = []
    for f in formats:
        f = str(f).strip().lower()
        if f not in FORMATS:
            raise ValueError(f"unknown output format {f!r} (choose from {', '.join(FORMATS)})")
        if f not in fmts:
            fmts.append(f)
    if "xdmf" in fmts and "hdf5" not in fmts:
        raise ValueError('output format "xdmf" requires "hdf5" (the XDMF indexes the '
                         "HDF5 snapshots)")
    return tuple(f for f in FORMATS if f in fmts)


def _check_attrs(attrs: dict) -> dict:
    out = {}
    for key, value in dict(attrs).items():
        if not isinstance(key, str) or not key:
            raise ValueError(f"snapshot attribute names must be non-empty strings, got {key!r}")
        if key in RESERVED_ATTRS:
            raise ValueError(f"snapshot attribute name {key!r} is reserved "
                             f"({', '.join(RESERVED_ATTRS)} are set by the writer)")
        if isinstance(value, (np.integer, np.floating, np.str_)):
            value = value.item()
        if not isinstance(value, (str, int, float)):
            raise TypeError(f"snapshot attribute {key!r} must be str, int or float, "
                            f"got {type(value).__name__}")
        out[key] = value
    return out


def _pad_positions(positions) -> np.ndarray:
    pos = np.asarray(positions)
    if pos.ndim == 1:
        pos = pos[:, None]
    if pos.ndim != 2 or not 1 <= pos.shape[1] <= 3:
        raise ValueError(f"positions must have shape (N, d) with d in 1..3, got {pos.shape}")
    if pos.dtype.kind not in "fiu":
        raise ValueError(f"positions must be numeric, got dtype {pos.dtype}")
    out = np.zeros((pos.shape[0], 3), dtype=np.float64)
    out[:, : pos.shape[1]] = pos
    return out


def _prepare_field(fld, n: int) -> Field:
    name, data, units = fld.name, fld.data, fld.units
    if not isinstance(name, str) or not name or "/" in name or name in (".", ".."):
        raise ValueError(f"invalid field name {name!r} (non-empty, no '/')")
    if name in RESERVED_DATASETS:
        raise ValueError(f"field name {name!r} is reserved ({', '.join(RESERVED_DATASETS)})")
    if not isinstance(units, str):
        raise ValueError(f"field {name!r}: units must be a string, got {units!r}")
    data = np.asarray(data)
    native = data.dtype.newbyteorder("=")
    if native not in _ALLOWED_DTYPES:
        raise ValueError(f"field {name!r}: dtype {data.dtype} not supported "
                         "(float64, float32, int64, int32)")
    data = np.ascontiguousarray(data, dtype=native)
    shape = data.shape
    if not shape or shape[0] != n:
        raise ValueError(f"field {name!r}: shape {shape} does not match {n} particles")
    if data.ndim == 1 or shape[1:] in ((3,), (3, 3)):
        pass
    elif data.ndim == 2 and shape[1] in (1, 2):
        padded = np.zeros((n, 3), dtype=data.dtype)
        padded[:, : shape[1]] = data
        data = padded
    elif data.ndim == 3 and shape[1] == shape[2] and shape[1] in (1, 2):
        padded = np.zeros((n, 3, 3), dtype=data.dtype)
        padded[:, : shape[1], : shape[2]] = data
        data = padded
    else:
        raise ValueError(f"field {name!r}: shape {shape} is not (N,), (N, d) or (N, d, d) "
                         "with d in 1..3")
    return Field(name, data, units)


@dataclass(frozen=True)
class _VtuEntry:
    index: int
    time: float
    path: Path


class SnapshotSeries:
    """Writes numbered snapshots into ``out_dir`` and keeps the index files current."""

    def __init__(self, out_dir: Path, formats: Iterable[str],
                 attrs: dict[str, str | int | float], append: bool = False,
                 claim=None, index_seconds: float = 0.0, clear: bool = True, owned=None,
                 hdf5_compression: str | None = None, vtu_compression: bool = False):
        """formats: any of "hdf5", "xdmf", "vtu" ("xdmf" requires "hdf5").

        attrs are stored on every HDF5 snapshot.  append=False starts a new
        series: snapshot and index files of an earlier series in out_dir
        (snap_NNNNN.h5/.vtu, series.xdmf, series.pvd) are deleted.
        append=True continues the series found in out_dir (restart): new
        snapshots are numbered after every existing one and the XDMF/PVD keep
        the earlier entries -- except, at the first write, entries whose time
        is >= the new snapshot's time (written by the interrupted run after
        the checkpoint it restarts from); those are dropped from the index
        files and deleted, so the series stays monotonic in time (also from an
        index file of a format this series does not write).

        clear=False leaves an earlier series alone (a run's folder, whose own
        manifest has already removed its files: what is left is the user's);
        owned (a set of file names, the manifest's) limits the series that
        append=True continues to those files.
        claim(path) is called before a file first appears under path (the run's
        manifest). index_seconds > 0 rewrites the index files at most that
        often (plus at flush()), so that many snapshots cost linear time.
        """
        self.out_dir = Path(out_dir)
        self.formats = _normalize_formats(formats)
        self.attrs = _check_attrs(attrs)
        self.append = bool(append)
        self.hdf5_compression, self.vtu_compression = hdf5_compression, vtu_compression
        check_writable(self.out_dir)
        remove_stale_temps(self.out_dir, _OWNED_RE)
        self._h5: list[SnapshotInfo] = []
        self._grids: dict[int, str] = {}     # index -> cached XDMF grid fragment
        self._vtu: list[_VtuEntry] = []
        self._written: dict[Path, None] = {}  # ordered set
        self._to_delete: list[Path] = []
        self._claim = claim or (lambda path: None)
        self._owned = owned
        self.index_seconds = float(index_seconds)
        self._index_time = -np.inf  # when the index files were last written
        self._dirty = False  # snapshots not yet in the index files
        self._stale: set[str] = set()  # index files of other formats that name dropped entries
        self._next = 0
        self._restart_pending = self.append
        if self.append:
            self._load_existing()
        elif clear:
            self._clear_existing()

    # ------------------------------------------------------------------ state
    @property
    def files(self) -> list[Path]:
        """Every file written by this series object so far (snapshots, then
        the index files once each), in the order first written."""
        return list(self._written)

    @property
    def next_index(self) -> int:
        """Number the next snapshot will get."""
        return self._next

    @property
    def times(self) -> list[float]:
        """Times of the snapshots currently in the series (HDF5 if written, else VTU)."""
        src = self._h5 if self._h5 or not self._vtu else self._vtu
        return [s.time for s in src]

    def _existing_snapshot_files(self) -> dict[int, dict[str, Path]]:
        found: dict[int, dict[str, Path]] = {}
        try:
            names = os.listdir(self.out_dir)
        except OSError as exc:
            raise OutputError(f"cannot list output folder {self.out_dir}: {describe(exc)}",
                              self.out_dir) from exc
        for name in names:
            m = _SNAP_RE.fullmatch(name)
            if m and (self._owned is None or name in self._owned):
                found.setdefault(int(m[1]), {})[m[2]] = self.out_dir / name
        return found

    def _clear_existing(self) -> None:
        # index files first, so they never name a file already deleted
        for path in [self.out_dir / XDMF_NAME, self.out_dir / PVD_NAME] + [
                p for _, kinds in sorted(self._existing_snapshot_files().items())
                for p in kinds.values()]:
            try:
                os.unlink(path)
            except FileNotFoundError:
                pass
            except OSError as exc:
                raise OutputError(f"cannot remove old output file {path}: {describe(exc)}",
                                  path) from exc

    def _read_pvd(self) -> dict[int, float]:
        path = self.out_dir / PVD_NAME
        if not path.exists():
            return {}
        try:
            root = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as exc:
            raise OutputError(f"cannot read existing {path}: {describe(exc)}", path) from exc
        times = {}
        for ds in root.iter("DataSet"):
            m = _SNAP_RE.fullmatch(os.path.basename(ds.get("file", "")))
            if m and m[2] == "vtu":
                times[int(m[1])] = float(ds.get("timestep", "0"))
        return times

    def _load_existing(self) -> None:
        found = self._existing_snapshot_files()
        pvd_times = self._read_pvd()
        for index in sorted(found):
            kinds = found[index]
            info = None
            if "h5" in kinds:
                info = _hdf5.scan_hdf5(kinds["h5"], index)
                self._h5.append(info)
                self._grids[index] = _xdmf.grid_xml(info)
            if "vtu" in kinds:
                if index in pvd_times:
                    self._vtu.append(_VtuEntry(index, pvd_times[index], kinds["vtu"]))
                elif info is not None:  # renamed in, killed before the PVD update
                    self._vtu.append(_VtuEntry(index, info.time, kinds["vtu"]))
                else:  # its time is unknown: the snapshot that was in flight
                    remove_quietly(kinds["vtu"])
                    continue
            self._next = index + 1

    # ------------------------------------------------------------------ write
    def write(self, *, step: int, time: float, dt: float, positions: np.ndarray,
              fields: list[Field], vtu: bool = True) -> list[Path]:
        """Write one snapshot in every format (the VTU only if ``vtu``), then the
        index files (at most every ``index_seconds``; flush() writes them whatever
        the time).  The PVD names only VTUs that exist, the XDMF only complete
        HDF5 files.

        positions (N, d) with d in 1..3 (padded to 3 components with zeros).
        Returns the snapshot files written.
        Raises OutputError (disk full, permissions, ...) leaving the series as
        it was, or ValueError for malformed input (before touching the disk).
        """
        time, dt, step = float(time), float(dt), int(step)
        pos = _pad_positions(positions)
        n = pos.shape[0]
        flds = [_prepare_field(f, n) for f in fields]
        names = [f.name for f in flds]
        if len(set(names)) != len(names):
            dup = sorted({x for x in names if names.count(x) > 1})
            raise ValueError(f"duplicate field names: {', '.join(dup)}")

        index = self._next
        stem = snapshot_stem(index)
        drop = set()
        if self._restart_pending:
            drop = {s.index for s in self._h5 if s.time >= time} | {v.index for v in self._vtu if v.time >= time}
        data_temps: list[tuple[Path, Path]] = []
        h5_new = vtu_new = None
        current = self.out_dir
        try:
            if "hdf5" in self.formats:
                current = self.out_dir / f"{stem}.h5"
                self._claim(current)
                tmp = temp_path(current)
                data_temps.append((tmp, current))
                infos = _hdf5.write_hdf5(tmp, index=index, time=time, step=step, dt=dt,
                                         positions=pos, fields=flds, attrs=self.attrs,
                                         durable=DURABLE, compression=self.hdf5_compression)
                h5_new = SnapshotInfo(index, current, time, n, infos)
            vtu = vtu and "vtu" in self.formats
            if vtu:
                current = self.out_dir / f"{stem}.vtu"
                self._claim(current)
                tmp = temp_path(current)
                data_temps.append((tmp, current))
                open_exclusive(tmp).close()  # meshio then writes into our own file, not a link
                _vtk.write_vtu(tmp, pos, flds, self.vtu_compression)
                if DURABLE:
                    fsync_path(tmp)
                vtu_new = _VtuEntry(index, time, current)
            renamed = self._commit(data_temps)
        except BaseException as exc:
            for tmp, _ in data_temps:
                remove_quietly(tmp)
            if isinstance(exc, Exception):
                raise OutputError(f"cannot write {current}: {describe(exc)}", current) from exc
            raise

        # The snapshot is on disk: the index files may now name it.
        self._to_delete.extend([s.path for s in self._h5 if s.index in drop]
                               + [v.path for v in self._vtu if v.index in drop])
        hit = {XDMF_NAME: any(s.index in drop for s in self._h5), PVD_NAME: any(v.index in drop for v in self._vtu)}
        self._stale |= {name for name, dropped in hit.items() if dropped and (self.out_dir / name).exists()}
        self._h5 = [s for s in self._h5 if s.index not in drop] + ([h5_new] if h5_new else [])
        self._vtu = [v for v in self._vtu if v.index not in drop] + ([vtu_new] if vtu_new else [])
        for i in drop:
            self._grids.pop(i, None)
        if h5_new is not None:
            self._grids[index] = _xdmf.grid_xml(h5_new)
        self._next = index + 1
        self._restart_pending = False
        for final in renamed:
            self._written[final] = None
        self._dirty = True
        if drop or _now() - self._index_time >= self.index_seconds:
            self.flush()  # dropped files are deleted only once no index names them
        return renamed

    def flush(self) -> None:
        """Rewrite the index files if they lag behind the snapshots; then delete the
        files of dropped entries, which no index names any more."""
        if not self._dirty:
            return
        texts = {}
        if "xdmf" in self.formats or XDMF_NAME in self._stale:
            texts[XDMF_NAME] = _xdmf.collection_xml([self._grids[s.index] for s in self._h5])
        if "vtu" in self.formats or PVD_NAME in self._stale:
            texts[PVD_NAME] = _vtk.pvd_xml([(v.time, v.path.name) for v in self._vtu])
        staged: list[tuple[Path, Path]] = []
        current = self.out_dir
        try:
            for name, text in texts.items():
                current = self.out_dir / name
                self._claim(current)
                staged.append((temp_path(current), current))
                self._stage_text(current, text)
            if DURABLE and staged:
                fsync_dir(self.out_dir)  # the snapshots' renames reach the disk before the index's
            for tmp, final in staged:
                current = final
                os.replace(tmp, final)
                self._written[final] = None
        except BaseException as exc:
            for tmp, _ in staged:
                remove_quietly(tmp)
            if isinstance(exc, Exception):
                raise OutputError(f"snapshots written, but cannot update {current}: {describe(exc)} "
                                  "(retried at the next write)", current) from exc
            raise
        self._dirty, self._stale, self._index_time = False, set(), _now()
        for path in self._to_delete:
            remove_quietly(path)
            self._written.pop(path, None)
        self._to_delete = []

    def _commit(self, data_temps: list[tuple[Path, Path]]) -> list[Path]:
        """Rename the snapshot's files into place: all of them, or (on failure) none."""
        renamed: list[Path] = []
        try:
            for tmp, final in data_temps:
                os.replace(tmp, final)
                renamed.append(final)
        except BaseException:
            for final in renamed:
                remove_quietly(final)
            raise
        return renamed

    def _stage_text(self, final: Path, text: str) -> None:
        """Write an index file's new text under its temporary name."""
        tmp = temp_path(final)
        try:
            with open_exclusive(tmp, "w") as fh:
                fh.write(text)
                fh.flush()
                if DURABLE:
                    os.fsync(fh.fileno())
        except BaseException:
            remove_quietly(tmp)
            raise
