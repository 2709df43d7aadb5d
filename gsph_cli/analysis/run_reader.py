"""Reading a run's output folder: its snapshots (with the resolved deck each carries), its
summary and its step history. The one reader of the layout of gsph_cli.run_files, for
the post-processing commands, the sweeps, the tools and the tests; the writer side (the
lock and the manifest) is gsph_cli.runner.run_folder.
"""

import json
import tomllib
from pathlib import Path

import h5py
import numpy as np

from gsph_cli.output import OutputError, read_snapshot
from gsph_cli.run_files import HISTORY, PVD, SNAPSHOT_GLOB, SUMMARY, XDMF


class RunReadError(Exception):
    """A folder that does not hold the run asked of it: the message names the folder or file."""


class RunReader:
    """A run's output folder, read on demand."""

    def __init__(self, folder: Path):
        self.path = Path(folder)

    def snapshot_paths(self) -> list[Path]:
        """The HDF5 snapshots, in the order they were written."""
        return sorted(self.path.glob(SNAPSHOT_GLOB))

    def _paths(self) -> list[Path]:
        """As snapshot_paths; RunReadError when the folder or its snapshots are missing."""
        if not self.path.is_dir():
            raise RunReadError(f"{self.path} is not a folder (give a run's output folder, e.g. out/sod)")
        paths = self.snapshot_paths()
        if not paths:
            raise RunReadError(f"{self.path} holds no HDF5 snapshots ({SNAPSHOT_GLOB}; output.formats must "
                               f"include \"hdf5\")")
        return paths

    def snapshot_times(self) -> list[tuple[float, Path]]:
        """(time, path) of every HDF5 snapshot, in time order; only the time is read."""
        found = []
        for path in self._paths():
            try:
                with h5py.File(path, "r") as f:
                    found.append((float(f.attrs["time"]), path))
            except (OSError, KeyError) as exc:
                raise RunReadError(f"cannot read {path}: {exc}") from None
        return sorted(found)

    @staticmethod
    def read(path: Path) -> dict:
        """One snapshot read whole (gsph_cli.output.read_snapshot), with its resolved deck
        parsed ("deck") and its path ("path")."""
        try:
            snap = read_snapshot(path)
        except OutputError as exc:
            raise RunReadError(str(exc)) from None
        snap["deck"] = tomllib.loads(snap["attrs"]["deck"])
        snap["path"] = Path(path)
        return snap

    def first(self) -> dict:
        return self.read(self._paths()[0])

    def last(self) -> dict:
        return self.read(self._paths()[-1])

    def snapshots(self):
        """Every snapshot, read whole, in the order written."""
        return (self.read(path) for path in self._paths())

    def nearest(self, time: float | None) -> dict:
        """The snapshot nearest to `time` (the last one when None), read whole."""
        found = self.snapshot_times()
        path = found[-1][1] if time is None else min(found, key=lambda tp: abs(tp[0] - time))[1]
        return self.read(path)

    def summary(self) -> dict | None:
        """summary.json, or None when the run wrote none (or it cannot be parsed)."""
        try:
            return json.loads((self.path / SUMMARY).read_text())
        except (OSError, ValueError):
            return None

    def history(self) -> np.ndarray | None:
        """history.csv as a structured array (one row per step, columns by name), or None."""
        path = self.path / HISTORY
        return np.genfromtxt(path, delimiter=",", names=True) if path.exists() else None

    def series_index(self) -> str | None:
        """The name of the series' index file ParaView opens: series.xdmf, else series.pvd."""
        return next((name for name in (XDMF, PVD) if (self.path / name).exists()), None)

    def has_run(self) -> bool:
        """A summary and at least one snapshot: a run to read."""
        return (self.path / SUMMARY).exists() and bool(self.snapshot_paths())
