"""Finding a run's snapshots and fields for the post-processing commands."""

import tomllib
from pathlib import Path

import h5py
import numpy as np

from gsph_cli.output import OutputError, read_snapshot


class PostError(Exception):
    """Bad input to a post-processing command: the message names the option and value."""


def snapshot_times(run: Path) -> list[tuple[float, Path]]:
    """(time, path) of every HDF5 snapshot of a run folder, in time order."""
    if not run.is_dir():
        raise PostError(f"RUN: {run} is not a folder (give a run's output folder, e.g. out/sod)")
    found = []
    for path in sorted(run.glob("snap_*.h5")):
        try:
            with h5py.File(path, "r") as f:
                found.append((float(f.attrs["time"]), path))
        except (OSError, KeyError) as exc:
            raise PostError(f"RUN: cannot read {path}: {exc}") from None
    if not found:
        raise PostError(f"RUN: {run} holds no HDF5 snapshots (snap_*.h5; output.formats must include \"hdf5\")")
    return sorted(found)


def nearest_snapshot(run: Path, time: float | None) -> dict:
    """The snapshot nearest to `time` (the last one when None), read whole."""
    found = snapshot_times(run)
    if time is None:
        path = found[-1][1]
    else:
        path = min(found, key=lambda tp: abs(tp[0] - time))[1]
    try:
        snap = read_snapshot(path)
    except OutputError as exc:
        raise PostError(f"RUN: {exc}") from None
    snap["deck"] = tomllib.loads(snap["attrs"]["deck"])
    snap["path"] = path
    return snap


def field_values(snap: dict, spec: str) -> tuple[np.ndarray, str, str]:
    """(values, label, units) of --field SPEC: a scalar field; a vector's magnitude, or one
    component with NAME:K (K = 0, 1, 2); a tensor's von Mises equivalent, or NAME:IJ."""
    name, _, comp = spec.partition(":")
    fields = snap["fields"]
    if name not in fields:
        raise PostError(f"--field: no field {name!r} in {snap['path'].name}; it has "
                        + ", ".join(sorted(fields)))
    data, units = np.asarray(fields[name], dtype=float), snap["units"].get(name, "")
    try:
        if data.ndim == 1:
            if comp:
                raise ValueError
            return data, name, units
        if data.ndim == 2:
            if comp:
                return data[:, int(comp)], f"{name}[{int(comp)}]", units
            return np.linalg.norm(data, axis=1), f"|{name}|", units
        if comp:
            i, j = int(comp[0]), int(comp[1:])
            return data[:, i, j], f"{name}[{i}{j}]", units
        dev = data - np.einsum("nii->n", data)[:, None, None] * np.eye(3) / 3.0
        return np.sqrt(1.5 * np.einsum("nij,nij->n", dev, dev)), f"{name} (von Mises)", units
    except (ValueError, IndexError):
        raise PostError(f"--field: {spec!r}: no such component of {name} (shape "
                        f"{tuple(data.shape[1:])})") from None


def particle_spacing(snap: dict) -> np.ndarray:
    """Each particle's current spacing, (m / rho)^(1/d); in rz, where masses are per radian,
    (m / (rho r))^(1/2)."""
    case = snap["deck"]["case"]
    f = snap["fields"]
    volume = f["mass"] / f["density"]
    if case.get("geometry") == "rz":
        volume = volume / np.maximum(np.abs(snap["positions"][:, 0]), 1e-300)
    return volume ** (1.0 / case["dimension"])
