"""One HDF5 file per snapshot (h5py).

Layout of ``snap_XXXXX.h5``::

    /position       (N, 3) float64      particle positions, padded with zeros
    /connectivity   (N,)   int64        arange(N): the XDMF Polyvertex topology
    /<field>        (N,) | (N, 3) | (N, 3, 3), attribute ``units``
    file attributes: time, step, dt, snapshot (the counter), plus the series attrs

Datasets are created in the order given (the file tracks creation order), so
``read_snapshot`` returns the fields in the order they were written.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from .atomic import open_exclusive
from .errors import OutputError, describe

# File attributes owned by the output layer (the series attrs may not use them).
RESERVED_ATTRS = ("time", "step", "dt", "snapshot")
# Datasets owned by the output layer (fields may not use these names).
RESERVED_DATASETS = ("position", "connectivity")

# Oldest on-disk format that still has creation-order tracking and large
# (> 64 KiB, e.g. a long deck text) attributes; every HDF5 >= 1.8 reads it,
# including the one ParaView bundles.
LIBVER = ("v108", "v108")

# Compression of the datasets (output.hdf5_compression), off by default.  Measured
# here (100k particles, 34 arrays, 30 MB per snapshot, smooth fields plus noisy
# ones): gzip level 1 with shuffle wrote in ~360 ms instead of ~20 ms for files
# only ~24 % smaller.  ParaView's HDF5 has gzip but no lzf filter.
GZIP_LEVEL = 1


@dataclass(frozen=True)
class DatasetInfo:
    """What the XDMF needs to know about one field dataset."""

    name: str
    tail: tuple[int, ...]   # () scalar, (3,) vector, (3, 3) tensor
    kind: str               # "f" float, "i" signed int, "u" unsigned int
    itemsize: int


@dataclass(frozen=True)
class SnapshotInfo:
    """Metadata of one written HDF5 snapshot (enough to rebuild the XDMF)."""

    index: int
    path: Path
    time: float
    n: int
    datasets: tuple[DatasetInfo, ...]


def _dataset_kwargs(arr: np.ndarray, compression: str | None) -> dict:
    if compression is None or arr.size == 0:
        return {}
    level = {"compression_opts": GZIP_LEVEL} if compression == "gzip" else {}
    return {"compression": compression, "shuffle": True, "chunks": True, **level}


def write_hdf5(path: Path, *, index: int, time: float, step: int, dt: float,
               positions: np.ndarray, fields, attrs: dict,
               durable: bool = True, compression: str | None = None) -> tuple[DatasetInfo, ...]:
    """Write one snapshot to ``path`` (the caller's temporary name).

    The HDF5 file is assembled in memory (core driver, no backing store) and
    its image written with plain Python I/O: when HDF5 itself hits ENOSPC
    while writing or closing a file on disk, h5py 3.16 / HDF5 1.14 can
    segfault the whole process (seen here on a full tmpfs).  This way a
    disk error is an ordinary ``OSError`` from ``write``.  It also costs no
    time (building the image of a 30 MB snapshot takes ~25 ms).
    """
    n = positions.shape[0]
    infos = []
    estimate = positions.nbytes + 8 * n + sum(f.data.nbytes for f in fields) \
        + sum(len(str(v)) for v in attrs.values()) + (1 << 20)
    with h5py.File(str(path), "w", driver="core", backing_store=False,
                   block_size=int(estimate), libver=LIBVER, track_order=True) as f:
        f.attrs["time"] = float(time)
        f.attrs["step"] = int(step)
        f.attrs["dt"] = float(dt)
        f.attrs["snapshot"] = int(index)
        for key, value in attrs.items():
            f.attrs[key] = value
        f.create_dataset("position", data=positions, **_dataset_kwargs(positions, compression))
        f["position"].attrs["units"] = "m"
        conn = np.arange(n, dtype=np.int64)
        f.create_dataset("connectivity", data=conn, **_dataset_kwargs(conn, compression))
        for fld in fields:
            ds = f.create_dataset(fld.name, data=fld.data,
                                  **_dataset_kwargs(fld.data, compression))
            ds.attrs["units"] = fld.units
            infos.append(DatasetInfo(fld.name, tuple(fld.data.shape[1:]),
                                     fld.data.dtype.kind, fld.data.dtype.itemsize))
        f.flush()
        image = f.id.get_file_image()
    with open_exclusive(path) as fh:  # never through a planted symlink
        fh.write(image)
        fh.flush()
        if durable:
            os.fsync(fh.fileno())
    return tuple(infos)


def _plain(value):
    """numpy scalar / bytes attribute -> plain Python value."""
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_snapshot(path: Path) -> dict:
    """Read one HDF5 snapshot back.

    Returns ``{"time", "step", "dt", "index", "attrs": {...}, "positions": (N, 3),
    "fields": {name: array}, "units": {name: units}}``; arrays are returned
    exactly as written (same dtype, same bits).
    """
    path = Path(path)
    try:
        with h5py.File(path, "r") as f:
            fattrs = {k: _plain(v) for k, v in f.attrs.items()}
            out = {
                "time": float(fattrs.pop("time")),
                "step": int(fattrs.pop("step")),
                "dt": float(fattrs.pop("dt")),
                "index": int(fattrs.pop("snapshot", -1)),
                "attrs": fattrs,
                "positions": f["position"][...],
                "fields": {},
                "units": {},
            }
            for name, obj in f.items():
                if name in RESERVED_DATASETS or not isinstance(obj, h5py.Dataset):
                    continue
                out["fields"][name] = obj[...]
                out["units"][name] = _plain(obj.attrs.get("units", ""))
    except (OSError, KeyError) as exc:
        raise OutputError(f"cannot read snapshot {path}: {describe(exc)}", path) from exc
    return out


def scan_hdf5(path: Path, index: int) -> SnapshotInfo:
    """Metadata of an existing snapshot (used when appending to a series)."""
    try:
        with h5py.File(path, "r") as f:
            time = float(f.attrs["time"])
            n = int(f["position"].shape[0])
            infos = []
            for name, obj in f.items():
                if name in RESERVED_DATASETS or not isinstance(obj, h5py.Dataset):
                    continue
                infos.append(DatasetInfo(name, tuple(obj.shape[1:]), obj.dtype.kind,
                                         obj.dtype.itemsize))
    except (OSError, KeyError) as exc:
        raise OutputError(f"cannot read existing snapshot {path}: {describe(exc)}",
                          path) from exc
    return SnapshotInfo(index, path, time, n, tuple(infos))
