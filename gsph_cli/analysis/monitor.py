"""Probes and observables over time: the deck's [[probes]] and [observables], sampled every
few steps into observables.csv beside history.csv, so that a quantity's history needs no
pass over the snapshots.

A probe is a fixed point; its value is the Shepard average of the particles whose M4
support (radius 2h) covers it, weighted by volume m/rho, empty when none does (the material
has left the point). Observables are per body, except wall_force, the walls' total force
on the particles: the change of total momentum between two rows over their time apart.
"""

from pathlib import Path

import numpy as np

from gsph_cli.analysis.observables import face_extent

PROBE_FIELDS = ("pressure", "density", "internal_energy", "sound_speed", "plastic_strain", "velocity")
OBSERVABLE_NAMES = ("bar_length", "face_width", "face_radius", "max_pressure", "min_pressure", "kinetic_energy",
                    "wall_force")
_AXES = "xyz"
# Particle attribute of each probe field (plastic_strain is zero in a fluid).
_ATTRIBUTE = {"pressure": "p", "density": "rho", "internal_energy": "e", "sound_speed": "c",
              "plastic_strain": "eps_p", "velocity": "v"}


def _m4_shape(q: np.ndarray) -> np.ndarray:
    """The M4 cubic spline without its normalisation (the Shepard average divides it out)."""
    return np.where(q < 1.0, 1.0 - 1.5 * q**2 + 0.75 * q**3, 0.25 * np.clip(2.0 - q, 0.0, None) ** 3)


def probe_weights(p, point: np.ndarray, rz: bool = False) -> tuple[np.ndarray, np.ndarray] | None:
    """(indices, weights summing to 1) of the particles covering `point`, or None. In rz the
    masses are per radian, so a particle's area in the meridian plane is m / (rho r)."""
    q = np.sqrt(np.sum((p.x - point) ** 2, axis=1)) / p.h
    near = np.flatnonzero(q < 2.0)
    if near.size == 0:
        return None
    volume = p.m[near] / p.rho[near] / (np.abs(p.x[near, 0]) if rz else 1.0)
    w = _m4_shape(q[near]) / p.h[near] ** p.dimension * volume
    total = w.sum()
    return (near, w / total) if total > 0 else None


class Monitor:
    """Records the rows of observables.csv."""

    def __init__(self, deck: dict, body_names: tuple[str, ...], rows=None):
        self.dim = deck["case"]["dimension"]
        self.rz = deck["case"].get("geometry") == "rz"
        self.probes = [(pr["name"], np.array(pr["point"], float), pr["fields"]) for pr in deck["probes"]]
        self.names = deck["observables"]["names"]
        self.every = deck["observables"]["every_steps"]
        self.bodies = body_names
        self.spacing = [b["spacing"] for b in deck["bodies"]]
        self.rows: list[list] = list(rows or [])
        self._last = None  # (time, total momentum) of the last row, for wall_force

    @staticmethod
    def wanted(deck: dict) -> bool:
        return bool(deck["probes"] or deck["observables"]["names"])

    def columns(self) -> list[str]:
        cols = ["time", "step"]
        for name, _, fields in self.probes:
            for f in fields:
                cols += [f"{name}.velocity_{_AXES[k]}" for k in range(self.dim)] if f == "velocity" else \
                    [f"{name}.{f}"]
        for obs in self.names:
            cols += [f"wall_force_{_AXES[k]}" for k in range(self.dim)] if obs == "wall_force" else \
                [f"{obs}.{body}" for body in self.bodies]
        return cols

    def record(self, t: float, step: int, p, final: bool = False) -> None:
        if self.rows and self.rows[-1][1] == step or not (final or step % self.every == 0 or not self.rows):
            return
        row = [t, step]
        for _, point, fields in self.probes:
            found = probe_weights(p, point, self.rz)
            for f in fields:
                data = getattr(p, _ATTRIBUTE[f])
                width = self.dim if f == "velocity" else 1
                if found is None:
                    row += [float("nan")] * width
                else:
                    value = np.tensordot(found[1], data[found[0]], axes=1)
                    row += list(np.atleast_1d(value).astype(float))
        momentum = np.sum(p.m[:, None] * p.v, axis=0)
        for obs in self.names:
            row += self._wall_force(t, momentum) if obs == "wall_force" else \
                [self._body_value(obs, p, b) for b in range(len(self.bodies))]
        self._last = (t, momentum)
        self.rows.append(row)

    def _wall_force(self, t: float, momentum: np.ndarray) -> list[float]:
        if self._last is None or t <= self._last[0]:
            return [float("nan")] * self.dim
        return list((momentum - self._last[1]) / (t - self._last[0]))

    def _body_value(self, obs: str, p, b: int) -> float:
        mine = p.body == b
        x, dx = p.x[mine], self.spacing[b]
        if obs == "bar_length":
            return float(np.ptp(x[:, self.dim - 1]) + dx)
        if obs in ("face_width", "face_radius"):
            width = face_extent(x, self.dim, dx, self.rz)
            return width if obs == "face_width" else 0.5 * width
        if obs == "kinetic_energy":
            return 0.5 * float(np.sum(p.m[mine] * np.sum(p.v[mine] ** 2, axis=1)))
        pressure = p.p[mine]
        return float(pressure.max() if obs == "max_pressure" else pressure.min())

    def csv(self) -> str:
        lines = [",".join(self.columns())]
        lines += [",".join(str(v) if isinstance(v, int) else ("" if v != v else f"{v:.10g}") for v in row)
                  for row in self.rows]
        return "\n".join(lines) + "\n"

    @staticmethod
    def read_rows(path: Path, up_to_step: int) -> list[list]:
        """The rows of an earlier run's observables.csv up to a step (for a restart)."""
        rows = []
        try:
            text = path.read_text(encoding="utf-8", errors="replace")
        except FileNotFoundError:  # none yet: the rows start at the restart
            return rows
        except OSError as exc:
            from gsph_cli.output import OutputError
            from gsph_cli.output.errors import describe

            raise OutputError(f"cannot read {path}: {describe(exc)}", path) from exc
        for line in text.splitlines()[1:]:
            values = line.split(",")
            try:
                row = [float(values[0]), int(values[1])] + [float(v) if v else float("nan") for v in values[2:]]
            except (ValueError, IndexError):  # a line that is not a row: left out
                continue
            if row[1] <= up_to_step:
                rows.append(row)
        return rows
