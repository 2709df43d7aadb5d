"""The time loop: stepping, snapshot cadence, the instability guard, interruption and
restart, conservation bookkeeping, timing.

Orchestration only; the physics is in gsph_cli.core and gsph_cli.physics.
"""

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gsph_cli import __version__, source_id
from gsph_cli.analysis.energy import budget, energy_parts, numerical_dissipation
from gsph_cli.analysis.monitor import Monitor
from gsph_cli.case import Case
from gsph_cli.core.fields import FIELDS, evolved
from gsph_cli.core.guard import CHECK_NAMES, OK, TIME_STEP, offending_particles
from gsph_cli.core.state import Particles, copy_flat
from gsph_cli.core.stepper import REORDER_EVERY, Stepper
from gsph_cli.core.timestep import NO_BOUND, PROBE, Vote, smallest
from gsph_cli.deck import resolved_deck_text
from gsph_cli.output import Field, OutputError, SnapshotSeries
from gsph_cli.output.atomic import remove_quietly, temp_path, write_text_atomic
from gsph_cli.output.errors import describe
from gsph_cli.output.hdf5 import write_hdf5
from gsph_cli.run_files import DECK, FAILED_STATE, HISTORY, OBSERVABLES_CSV
from gsph_cli.runner.signals import EXIT_SIGNAL, Interrupted, SignalGuard

# A step that would leave less than this fraction of dt before an output time or
# t_end is stretched to land on it; one that would leave less than a whole dt is
# shortened to half the remainder, so no sliver steps are taken.
_LANDING_SLACK = 1e-6
# An output time within this fraction of t_end is t_end: k * every rounds to just
# below t_end (20 * 2e-6 = 3.9999999999999996e-05), which would give two final frames.
_END_TOLERANCE = 1e-9

EXIT_UNSTABLE = 3
EXIT_OUTPUT = 4
# The index files (series.xdmf, series.pvd) are rewritten at most this often, and at the
# end: rewriting them at every snapshot made output.every_steps = 1 quadratic in time.
INDEX_SECONDS = 2.0

_DIAGNOSED = 10  # offending particles listed in a diagnosis
_PROBE_HALVINGS = 30
_RETRIES = 10  # halvings of a rejected step before the run is declared unstable


@dataclass
class Totals:
    mass: float
    momentum: np.ndarray
    energy: float
    momentum_scale: float  # sum m (|v| + c): what momentum errors are measured against

    @staticmethod
    def of(p: Particles) -> "Totals":
        speed = np.sqrt(np.sum(p.v * p.v, axis=1))
        return Totals(float(np.sum(p.m)), np.sum(p.m[:, None] * p.v, axis=0),
                      float(np.sum(p.m * (p.e + 0.5 * speed**2))), float(np.sum(p.m * (speed + p.c))))

    def to_json(self) -> str:
        return json.dumps({"mass": self.mass, "momentum": self.momentum.tolist(), "energy": self.energy,
                           "momentum_scale": self.momentum_scale})

    @staticmethod
    def from_json(text: str) -> "Totals":
        d = json.loads(text)
        return Totals(d["mass"], np.array(d["momentum"]), d["energy"], d["momentum_scale"])


@dataclass
class RunResult:
    status: str  # "completed", "unstable", "interrupted" or "output failed"
    exit_code: int
    steps: int
    time: float
    particles: int
    wall: dict  # seconds: setup, jit_compile, stepping, output, total
    stages: dict  # seconds per stage of the step
    conservation: dict
    files: list = field(default_factory=list)
    diagnosis: dict | None = None
    energy_budget: dict = field(default_factory=dict)
    steps_taken: int = 0  # steps of this invocation (a restart starts from a later step)
    rejected_steps: int = 0  # steps that spoiled the state and were retried at half the size
    output_error: str | None = None  # why output failed (status "output failed")

    @property
    def particle_steps_per_second(self) -> float:
        return self.particles * self.steps_taken / self.wall["stepping"] if self.wall["stepping"] > 0 else 0.0


def snapshot_fields(p: Particles, strength: bool) -> tuple[np.ndarray, list[Field]]:
    """Positions and the fields a snapshot holds (the field registry, core.fields), vectors
    padded to 3 components for ParaView; the strength fields only when some material has
    strength. Together with the time and step they are everything a restart needs."""
    n, d = p.n, p.dimension
    out = []
    for f in FIELDS:
        if f.snapshot is None or f.name == "x" or (f.strength and not strength):
            continue
        data = getattr(p, f.name)
        if f.shape == "vector":
            data = np.zeros((n, 3))
            data[:, :d] = getattr(p, f.name)
        out.append(Field(f.snapshot, data, f.unit))
    return p.x, out


def next_output_time(t: float, every: float, t_end: float = np.inf) -> float:
    """The first multiple of `every` after t (inf when time cadence is off), or t_end
    when that multiple is t_end up to round-off."""
    if every <= 0:
        return np.inf
    due = (np.floor(t / every * (1.0 + 1e-12)) + 1.0) * every
    return t_end if abs(due - t_end) <= _END_TOLERANCE * t_end else due


def landing_step(t: float, dt: float, target: float) -> float:
    """dt adjusted so the steps meet `target` exactly without a sliver step before it:
    stretched by at most _LANDING_SLACK to land on it, or, when less than two steps
    remain, shortened to half of what remains."""
    remaining = target - t
    if dt * (1.0 + _LANDING_SLACK) >= remaining:
        return remaining
    if dt < remaining < 2.0 * dt:
        return 0.5 * remaining
    return dt


class History:
    """Per-step scalars (energies, pressure extremes), kept in memory and written as
    history.csv beside the snapshots: a time history finer than the snapshot cadence.

    The file is appended to (and flushed to disk) before each snapshot is written, so it
    holds every row up to the last snapshot whenever the run is killed; a restart keeps
    the rows up to its snapshot's step and drops a torn last line."""

    COLUMNS = ("time", "step", "dt", "kinetic_energy", "internal_energy", "total_energy",
               "max_pressure", "min_pressure", "plastic_work", "elastic_shear_energy", "numerical_dissipation",
               "deviatoric_work")

    def __init__(self, shear_modulus: np.ndarray, rows=None):
        self.shear_modulus = shear_modulus
        self.rows: list[tuple] = list(rows or [])
        self.parts = None  # the energy parts of the last row recorded
        self._saved = 0  # rows already in the file

    def record(self, t: float, step: int, dt: float, p: Particles) -> None:
        """One row; the energy budget (analysis.energy) against the first row's."""
        kinetic, internal, plastic, shear, deviatoric = self.parts = energy_parts(p, self.shear_modulus)
        start = (self.rows[0][4], self.rows[0][8], self.rows[0][9]) if self.rows else (internal, plastic, shear)
        self.rows.append((t, step, dt, kinetic, internal, kinetic + internal, float(p.p.max()), float(p.p.min()),
                          plastic, shear, numerical_dissipation(internal, plastic, shear, start), deviatoric))

    def budget(self) -> dict:
        """The energy budget of the last row against the first (summary.json); empty if
        no row was recorded (a restart stopped before its first step)."""
        if self.parts is None:
            return {}
        first = self.rows[0]
        return budget(self.parts, (first[3], first[4], first[8], first[9], first[11]))

    def csv(self) -> str:
        return ",".join(self.COLUMNS) + "\n" + self._lines(self.rows)

    @staticmethod
    def _lines(rows) -> str:
        return "".join(",".join(f"{v:.17g}" if isinstance(v, float) else str(v) for v in row) + "\n" for row in rows)

    def start(self, path: Path) -> None:
        """Write the file afresh: the header and the rows so far."""
        write_text_atomic(path, self.csv())
        self._saved = len(self.rows)

    def append(self, path: Path) -> None:
        """Append the rows not yet in the file, flushed to disk."""
        if self._saved == len(self.rows):
            return
        try:
            fd = os.open(path, os.O_WRONLY | os.O_APPEND | getattr(os, "O_NOFOLLOW", 0))
            with os.fdopen(fd, "a", encoding="utf-8", newline="\n") as fh:
                fh.write(self._lines(self.rows[self._saved:]))
                fh.flush()
                os.fsync(fh.fileno())
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {describe(exc)}", path) from exc
        self._saved = len(self.rows)

    @staticmethod
    def read(path: Path, up_to_step: int, shear_modulus: np.ndarray) -> "History":
        """The rows of an earlier run's history.csv up to a step (for a restart); a last
        line cut short by a kill (no newline), or a line otherwise unreadable, is left out."""
        try:
            text = path.read_text(encoding="utf-8", errors="replace")
        except FileNotFoundError:
            text = ""
        except OSError as exc:
            raise OutputError(f"cannot read {path}: {describe(exc)}", path) from exc
        rows = []
        for line in text.split("\n")[1:-1]:  # the header; the text after the last newline
            try:
                row = tuple(int(v) if k == 1 else float(v) for k, v in enumerate(line.split(",")))
            except ValueError:
                continue
            if len(row) <= len(History.COLUMNS) and row[1] <= up_to_step:  # (an older version's
                rows.append(row + (float("nan"),) * (len(History.COLUMNS) - len(row)))  # lacks the budget)
        return History(shear_modulus, rows)


@dataclass(frozen=True)
class Restart:
    """Where a restarted run picks up: the state of one snapshot."""

    particles: Particles
    time: float
    step: int
    initial: Totals


class Simulation:
    """Runs a Case to t_end, writing snapshots on the way; stops cleanly (last good state
    on disk, a diagnosis) when the state goes bad, and on SIGINT/SIGTERM."""

    def __init__(self, case: Case, out_dir: Path | None, progress=None, restart: Restart | None = None,
                 run_folder=None, signals: SignalGuard | None = None, particles: Particles | None = None):
        """out_dir None: run without writing anything (studies and tests). run_folder (a
        RunFolder, locked and started) records every file written; signals: the caller's
        guard, else run() installs its own; particles: the initial state if already built."""
        self.case = case
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.progress = progress  # a runner.progress.RunProgress, or None
        self.wall = {"setup": 0.0, "jit_compile": 0.0, "stepping": 0.0, "output": 0.0}
        t0 = time.perf_counter()
        self.restart = restart
        self.run_folder = run_folder
        self.signals = signals
        self.output_error: str | None = None
        self.particles = restart.particles if restart else particles if particles is not None \
            else case.initial_particles()
        self.stepper: Stepper = case.stepper(self.particles, reorder=restart is None)
        self.stepper.refresh_eos()
        self.t = restart.time if restart else 0.0
        self.steps = restart.step if restart else 0
        self.first_step = self.steps
        self.dt = 0.0
        self.vote: Vote = NO_BOUND  # the bound of the last step and its reason
        self.initial = restart.initial if restart else Totals.of(self.particles)
        shear = case.materials.shear_modulus
        self.history = History.read(self.out_dir / HISTORY, self.steps, shear) if restart and self.out_dir \
            else History(shear)
        self.monitor = None
        if Monitor.wanted(case.deck):
            rows = Monitor.read_rows(self.out_dir / OBSERVABLES_CSV, self.steps) if restart and self.out_dir else None
            self.monitor = Monitor(case.deck, case.body_names, rows)
        self.series = None
        self._written_step = self.steps if restart else None  # a restart's snapshot is on disk already
        self.rejected_steps = 0
        self._good = {name: getattr(self.particles, name).copy() for name in evolved(case.materials.any_strength)}
        self.wall["setup"] = time.perf_counter() - t0

    # -- pieces ------------------------------------------------------------------
    def _warm_up(self) -> None:
        """Compile (or load from the cache) every jitted stage on a few particles."""
        t0 = time.perf_counter()
        few = _subset(self.particles, min(self.particles.n, 8))
        tiny = self.case.stepper(few)
        tiny.refresh_eos()
        tiny.step(min(tiny.stable_dt(), self.case.t_end) * 1e-3)
        tiny.vote(1.0)
        tiny.limiting_particles(1.0, 1)
        tiny.scan(self.case.domain)
        self.wall["jit_compile"] = time.perf_counter() - t0

    def _claim(self, path: Path) -> None:
        if self.run_folder is not None:
            self.run_folder.claim(path)

    def _open_series(self) -> None:
        if self.out_dir is None:
            return
        # output.dir as this run used it (--out included), so the resolved deck names its folder
        deck_text = resolved_deck_text({**self.case.deck, "output": {**self.case.deck["output"],
                                                                     "dir": str(self.out_dir)}})
        self.out_dir.mkdir(parents=True, exist_ok=True)
        for name in (DECK, HISTORY) + ((OBSERVABLES_CSV,) if self.monitor is not None else ()):
            self._claim(self.out_dir / name)
        write_text_atomic(self.out_dir / DECK, deck_text)
        self.history.start(self.out_dir / HISTORY)
        self.attrs = {"deck": deck_text, "gsph_version": __version__, "gsph_source": source_id(),
                      "dimension": self.case.dimension,
                      "units": "SI (m, kg, s, Pa, J/kg)", "initial_totals": self.initial.to_json()}
        if self.run_folder is not None:
            self.attrs["run_id"] = self.run_folder.run_id
        o = self.case.output
        self.series = SnapshotSeries(self.out_dir, o.formats, attrs=self.attrs,
                                     append=self.restart is not None, claim=self._claim,
                                     index_seconds=INDEX_SECONDS, clear=self.run_folder is None,
                                     owned=self.run_folder.names if self.run_folder is not None else None,
                                     hdf5_compression=o.hdf5_compression, vtu_compression=o.vtu_compression)

    def _write(self, final: bool = False) -> None:
        if self.series is None or self._written_step == self.steps:
            return
        self._written_step = self.steps
        t0 = time.perf_counter()
        o = self.case.output
        positions, fields = snapshot_fields(self.particles, self.case.materials.any_strength)
        if o.precision == "float32":
            fields = [Field(f.name, f.data.astype(np.float32), f.units) if f.data.dtype == np.float64 else f
                      for f in fields]
        self.history.append(self.out_dir / HISTORY)  # first: it must reach every snapshot's step
        if self.monitor is not None:  # likewise (a restart keeps its rows up to the snapshot's step)
            write_text_atomic(self.out_dir / OBSERVABLES_CSV, self.monitor.csv())
        self.series.write(step=self.steps, time=self.t, dt=self.dt, positions=positions, fields=fields,
                          vtu=final or self.series.next_index % o.vtu_every == 0)
        self.stepper.renew_lists()  # as a restart from this snapshot will
        self.wall["output"] += time.perf_counter() - t0

    def _keep_good(self) -> None:
        for name, saved in self._good.items():
            _copy(saved, getattr(self.particles, name))

    def _restore_good(self) -> None:
        for name, saved in self._good.items():
            _copy(getattr(self.particles, name), saved)
        self.stepper.refresh_eos()

    def _diagnose(self, check: int, first: int, dt: float, dt0: float) -> dict:
        p = self.particles
        # A collapsed step: the particles that hold it down, smallest own bound first (CFL and
        # the last step's rates, as in the vote).
        bad = self.stepper.limiting_particles(self.case.rate_limit, _DIAGNOSED) if check == TIME_STEP else \
            offending_particles(check, p, self.case.materials.eos, self.case.domain)
        if first >= 0 and first not in bad:
            bad = np.concatenate([[first], bad])
        listed = []
        for i in bad[:_DIAGNOSED]:
            listed.append({
                "particle_id": int(p.pid[i]), "body": self.case.body_names[p.body[i]],
                "position": p.x[i].tolist(), "velocity": p.v[i].tolist(), "density": float(p.rho[i]),
                "pressure": float(p.p[i]), "internal_energy": float(p.e[i]), "smoothing_length": float(p.h[i]),
            })
        return {"check": CHECK_NAMES[check], "step": self.steps + 1, "time": self.t + (dt if check != TIME_STEP else 0),
                "dt": dt, "initial_dt": dt0, "limited_by": self.vote.describe(p.pid),
                "particles_failing": int(len(bad)), "particles": listed,
                "last_good": {"step": self.steps, "time": self.t}}

    def _write_failed_state(self, diagnosis: dict) -> None:
        """The bad state itself, for inspection, outside the series."""
        if self.out_dir is None:
            return
        positions, fields = snapshot_fields(self.particles, self.case.materials.any_strength)
        pos3 = np.zeros((positions.shape[0], 3))
        pos3[:, :positions.shape[1]] = positions
        final = self.out_dir / FAILED_STATE
        tmp = temp_path(final)
        self._claim(final)
        try:
            write_hdf5(tmp, index=-1, time=diagnosis["time"], step=diagnosis["step"], dt=diagnosis["dt"],
                       positions=pos3, fields=fields, attrs={**self.attrs, "diagnosis": json.dumps(diagnosis)})
            tmp.replace(final)
        except OSError as exc:
            remove_quietly(tmp)
            raise OutputError(f"cannot write {final}: {describe(exc)}", final) from exc

    def _time_step(self, first_bound: Vote) -> Vote:
        """The vote for the next step: the stepper's (CFL, and the rates of its last step), or
        before the first step the CFL bound and the trial steps' rate bound."""
        if self.stepper.dt_last > 0.0:
            return self.stepper.vote(self.case.rate_limit)
        return smallest(self.stepper.vote(), first_bound)

    def _probe_rate_bound(self) -> Vote:
        """Before the first step the rates are unknown: take a trial step on a copy, halving
        it until the trial state is sane (a strong contact can need far less than CFL)."""
        if self.case.rate_limit <= 0.0:
            return NO_BOUND
        dt = min(self.stepper.stable_dt(), self.case.t_end - self.t)
        for _ in range(_PROBE_HALVINGS):
            trial = self.case.stepper(self.particles.copy())
            trial.step(dt)
            bound = trial.rate_vote(self.case.rate_limit)
            if trial.scan(self.case.domain)[0] == OK and bound.dt > 0.0:
                return bound
            dt *= 0.5
        return Vote(dt, PROBE, -1)

    # -- the loop ------------------------------------------------------------------
    def run(self) -> RunResult:
        """To t_end, instability or a signal. A file that cannot be written ends the run
        with status "output failed" (exit code 4; the message in output_error)."""
        guard = self.signals if self.signals is not None else SignalGuard().install()
        guard.hold()  # signals are noted from here on, except in the start-up below
        try:
            return self._run(guard)
        except OutputError as exc:
            self.output_error = str(exc)
            return self._result("output failed", EXIT_OUTPUT, None)
        finally:
            if self.series is not None:
                try:
                    self.series.flush()  # the index names every complete snapshot, however the run ends
                except OutputError:
                    pass
            if self.signals is None:
                guard.restore()

    def _start_up(self, guard: SignalGuard) -> Vote | None:
        """Compile and probe the first step's rates; None if a signal came meanwhile."""
        try:
            with guard.interruptible():  # a cold compile can take a minute: stop at once
                if self.progress:
                    self.progress.begin_compile()
                try:
                    self._warm_up()
                finally:  # (an interrupted compile says nothing more)
                    if self.progress:
                        self.progress.end_compile(self.wall["jit_compile"])
                return self._probe_rate_bound()
        except Interrupted:
            return None

    def _run(self, guard: SignalGuard) -> RunResult:
        case = self.case
        self._open_series()
        first_bound = self._start_up(guard)
        if self.monitor is not None:
            self.monitor.record(self.t, self.steps, self.particles)
        if self.restart is None:
            self.history.record(self.t, self.steps, 0.0, self.particles)
            self._write()
        if first_bound is None:
            return self._result("interrupted", guard.exit_code, None)
        every, every_steps = case.output.every, case.output.every_steps
        next_time = next_output_time(self.t, every, case.t_end)
        dt0 = self._time_step(first_bound).dt
        dt_floor = case.dt_min_fraction * dt0
        if self.progress:
            self.progress.start(self)
        t_run = time.perf_counter()
        output_before = self.wall["output"]
        status, code, diagnosis = "completed", 0, None
        try:
            while self.t < case.t_end:
                if guard.received is not None:
                    status, code = "interrupted", EXIT_SIGNAL[guard.received]
                    break
                target = min(case.t_end, next_time)
                self.vote = self._time_step(first_bound)
                dt = landing_step(self.t, self.vote.dt, target)
                if not (dt > 0.0 and (dt >= dt_floor or target - self.t < dt_floor)):  # also a NaN dt
                    status, code = "unstable", EXIT_UNSTABLE
                    diagnosis = self._diagnose(TIME_STEP, -1, dt, dt0)
                    break
                self._keep_good()
                for attempt in range(_RETRIES + 1):
                    self.stepper.step(dt)
                    check, first = self.stepper.scan(case.domain)
                    if check == OK or attempt == _RETRIES or 0.5 * dt < dt_floor:
                        break
                    # A step that spoils the state is taken again at half the size (a strong
                    # contact's first steps can need far less than the CFL step).
                    self._restore_good()
                    dt *= 0.5
                    self.rejected_steps += 1
                self.dt = dt
                if check != OK:
                    status, code = "unstable", EXIT_UNSTABLE
                    diagnosis = self._diagnose(check, int(first), dt, dt0)
                    self._write_failed_state(diagnosis)
                    self._restore_good()
                    break
                self.t = target if self.t + dt >= target else self.t + dt
                self.steps += 1
                if self.steps % REORDER_EVERY == 0:  # a restart from this step's snapshot resumes in this order
                    self.stepper.reorder()
                self.history.record(self.t, self.steps, dt, self.particles)
                if self.monitor is not None:
                    self.monitor.record(self.t, self.steps, self.particles)
                at_time = self.t >= next_time
                if at_time:
                    next_time = next_output_time(self.t, every, case.t_end)
                if (at_time or (every_steps and self.steps % every_steps == 0)) and self.t < case.t_end:
                    self._write()
                if self.progress:
                    self.progress.update(self)
        finally:
            self.wall["stepping"] = time.perf_counter() - t_run - (self.wall["output"] - output_before)
            if self.progress:
                self.progress.stop()
        if self.monitor is not None:
            self.monitor.record(self.t, self.steps, self.particles, final=True)
        self._write(final=True)  # the final state: t_end, the last good state, or where the signal stopped us
        if self.series is not None:
            self.series.flush()
        return self._result(status, code, diagnosis)

    def _result(self, status: str, code: int, diagnosis: dict | None) -> RunResult:
        end, start = Totals.of(self.particles), self.initial
        scale_p = start.momentum_scale
        conservation = {
            "mass_relative": abs(end.mass - start.mass) / start.mass,
            "momentum_absolute": float(np.linalg.norm(end.momentum - start.momentum)),
            "momentum_relative": float(np.linalg.norm(end.momentum - start.momentum)) / scale_p if scale_p else 0.0,
            "energy_relative": abs(end.energy - start.energy) / abs(start.energy) if start.energy else 0.0,
            # Walls take momentum; everything else conserves it.
            "momentum_conserved": self.case.walls is None,
        }
        wall = dict(self.wall)
        wall["total"] = sum(wall.values())
        return RunResult(status, code, self.steps, self.t, self.particles.n, wall,
                         dict(self.stepper.times.seconds), conservation,
                         self._files_written(), diagnosis,
                         steps_taken=self.steps - self.first_step, rejected_steps=self.rejected_steps,
                         energy_budget=self.history.budget(), output_error=self.output_error)


    def _files_written(self) -> list[str]:
        if self.series is None:
            return []
        extra = (DECK, HISTORY) + ((OBSERVABLES_CSV,) if self.monitor is not None else ())
        return [str(f) for f in self.series.files] + [str(self.out_dir / n) for n in extra]


# Below this many values a parallel copy's start costs more than it saves (Sod, 800 particles:
# the run loop's own cost 88 -> 105 us a step with copy_flat for every field).
_PARALLEL_COPY = 1 << 16


def _copy(dst: np.ndarray, src: np.ndarray) -> None:
    """dst[...] = src, on all threads for a large contiguous pair (copy_flat on their flat
    views; the reshape of any other array would be a copy, and the write lost)."""
    if src.size >= _PARALLEL_COPY and dst.flags.c_contiguous and src.flags.c_contiguous:
        copy_flat(dst.reshape(-1), src.reshape(-1))
    else:
        np.copyto(dst, src)


def _subset(p: Particles, k: int) -> Particles:
    return Particles(**{name: getattr(p, name)[:k].copy() for name in p.__dataclass_fields__})
