"""The fields of a snapshot as the post-processing commands show them, and their errors."""

import numpy as np

from gsph_cli.analysis.run_reader import RunReader, RunReadError


class PostError(Exception):
    """Bad input to a post-processing command: the message names the option and value."""


def nearest_snapshot(run, time: float | None) -> dict:
    """The snapshot of run folder RUN nearest to `time` (the last one when None); PostError
    naming RUN when it holds none."""
    try:
        return RunReader(run).nearest(time)
    except RunReadError as exc:
        raise PostError(f"RUN: {exc}") from None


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
