"""The time loop: stepping, snapshot cadence, the instability guard, interruption and
restart, conservation bookkeeping, timing.

Orchestration only; the physics is in gsph_cli.core and gsph_cli.physics.
"""

import json
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gsph_cli import __version__
from gsph_cli.analysis.energy import budget, energy_parts, numerical_dissipation
from gsph_cli.analysis.monitor import CSV_NAME as MONITOR_CSV
from gsph_cli.analysis.monitor import Monitor
from gsph_cli.case import Case
from gsph_cli.core.guard import CHECK_NAMES, OK, TIME_STEP, offending_particles, scan_particles
from gsph_cli.core.state import Particles
from gsph_cli.core.stepper import REORDER_EVERY, GodunovStepper
from gsph_cli.core.timestep import particle_time_steps, rate_time_step
from gsph_cli.deck import resolved_deck_text
from gsph_cli.output import Field, SnapshotSeries
from gsph_cli.output.atomic import write_text_atomic
from gsph_cli.output.hdf5 import write_hdf5

# A step that would leave less than this fraction of dt before an output time or
# t_end is stretched to land on it; one that would leave less than a whole dt is
# shortened to half the remainder, so no sliver steps are taken.
_LANDING_SLACK = 1e-6
# An output time within this fraction of t_end is t_end: k * every rounds to just
# below t_end (20 * 2e-6 = 3.9999999999999996e-05), which would give two final frames.
_END_TOLERANCE = 1e-9

EXIT_UNSTABLE = 3
EXIT_SIGNAL = {signal.SIGINT: 130, signal.SIGTERM: 143}

# What a step changes; kept from the step before so an unstable step can be undone.
_EVOLVED = ("x", "v", "rho", "e", "h", "tau", "eps_p", "w_p", "w_dev")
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
    status: str  # "completed", "unstable" or "interrupted"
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

    @property
    def particle_steps_per_second(self) -> float:
        return self.particles * self.steps_taken / self.wall["stepping"] if self.wall["stepping"] > 0 else 0.0


def snapshot_fields(p: Particles, strength: bool) -> tuple[np.ndarray, list[Field]]:
    """Positions and the fields a snapshot holds, padded to 3-vectors for ParaView; the
    stress deviator and plastic strain only when some material has strength. Together
    with the time and step they are everything a restart needs."""
    n, d = p.n, p.dimension
    vel = np.zeros((n, 3))
    vel[:, :d] = p.v
    extra = [Field("stress_deviator", p.tau, "Pa"), Field("plastic_strain", p.eps_p, "1"),
             Field("plastic_work", p.w_p, "J/kg"), Field("deviatoric_work", p.w_dev, "J/kg")] if strength else []
    return p.x, extra + [
        Field("velocity", vel, "m/s"),
        Field("density", p.rho, "kg/m^3"),
        Field("pressure", p.p, "Pa"),
        Field("internal_energy", p.e, "J/kg"),
        Field("sound_speed", p.c, "m/s"),
        Field("smoothing_length", p.h, "m"),
        Field("initial_smoothing_length", p.h0, "m"),
        Field("mass", p.m, "kg"),
        Field("material_id", p.mat, "1"),
        Field("body_id", p.body, "1"),
        Field("particle_id", p.pid, "1"),
    ]


def particles_from_snapshot(snap: dict, dimension: int) -> Particles:
    """The particle state stored in a snapshot (read_snapshot), for a restart."""
    d = dimension
    # a float32 snapshot (output.precision) restarts in float64, the core's type
    f = {k: v.astype(np.float64) if v.dtype == np.float32 else v for k, v in snap["fields"].items()}
    n = f["density"].shape[0]
    return Particles(
        x=np.ascontiguousarray(snap["positions"][:, :d]), v=np.ascontiguousarray(f["velocity"][:, :d]),
        rho=f["density"].copy(), e=f["internal_energy"].copy(), h=f["smoothing_length"].copy(),
        m=f["mass"].copy(), p=f["pressure"].copy(), c=f["sound_speed"].copy(),
        mat=f["material_id"].astype(np.int32), body=f["body_id"].astype(np.int32),
        pid=f["particle_id"].astype(np.int64), h0=f["initial_smoothing_length"].copy(),
        tau=f["stress_deviator"].copy() if "stress_deviator" in f else np.zeros((n, 3, 3)),
        eps_p=f["plastic_strain"].copy() if "plastic_strain" in f else np.zeros(n),
        w_p=f["plastic_work"].copy() if "plastic_work" in f else np.zeros(n),
        w_dev=f["deviatoric_work"].copy() if "deviatoric_work" in f else np.zeros(n))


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
    history.csv beside the snapshots: a time history finer than the snapshot cadence."""

    COLUMNS = ("time", "step", "dt", "kinetic_energy", "internal_energy", "total_energy",
               "max_pressure", "min_pressure", "plastic_work", "elastic_shear_energy", "numerical_dissipation",
               "deviatoric_work")

    def __init__(self, shear_modulus: np.ndarray, rows=None):
        self.shear_modulus = shear_modulus
        self.rows: list[tuple] = list(rows or [])

    def record(self, t: float, step: int, dt: float, p: Particles) -> None:
        """One row; the energy budget (analysis.energy) against the first row's."""
        kinetic, internal, plastic, shear, deviatoric = self.parts = energy_parts(p, self.shear_modulus)
        start = (self.rows[0][4], self.rows[0][8], self.rows[0][9]) if self.rows else (internal, plastic, shear)
        self.rows.append((t, step, dt, kinetic, internal, kinetic + internal, float(p.p.max()), float(p.p.min()),
                          plastic, shear, numerical_dissipation(internal, plastic, shear, start), deviatoric))

    def budget(self) -> dict:
        """The energy budget of the last row against the first (summary.json)."""
        first = self.rows[0]
        return budget(self.parts, (first[3], first[4], first[8], first[9], first[11]))

    def csv(self) -> str:
        lines = [",".join(self.COLUMNS)]
        lines += [",".join(f"{v:.17g}" if isinstance(v, float) else str(v) for v in row) for row in self.rows]
        return "\n".join(lines) + "\n"

    @staticmethod
    def read(path: Path, up_to_step: int, shear_modulus: np.ndarray) -> "History":
        """The rows of an earlier run's history.csv up to a step (for a restart)."""
        rows = []
        if path.exists():
            for line in path.read_text().splitlines()[1:]:
                values = line.split(",")
                step = int(values[1])
                if step <= up_to_step:  # (a history of an older version lacks the budget: NaN)
                    row = tuple(int(v) if k == 1 else float(v) for k, v in enumerate(values))
                    rows.append(row + (float("nan"),) * (len(History.COLUMNS) - len(row)))
        return History(shear_modulus, rows)


@dataclass(frozen=True)
class Restart:
    """Where a restarted run picks up: the state of one snapshot."""

    particles: Particles
    time: float
    step: int
    initial: Totals

    @staticmethod
    def from_snapshot(snap: dict, dimension: int) -> "Restart":
        attrs = snap["attrs"]
        return Restart(particles_from_snapshot(snap, dimension), float(snap["time"]), int(snap["step"]),
                       Totals.from_json(attrs["initial_totals"]))


class Simulation:
    """Runs a Case to t_end, writing snapshots on the way; stops cleanly (last good state
    on disk, a diagnosis) when the state goes bad, and on SIGINT/SIGTERM."""

    def __init__(self, case: Case, out_dir: Path | None, progress=None, restart: Restart | None = None):
        """out_dir None: run without writing anything (studies and tests)."""
        self.case = case
        self.out_dir = Path(out_dir) if out_dir is not None else None
        self.progress = progress  # a runner.progress.RunProgress, or None
        self.wall = {"setup": 0.0, "jit_compile": 0.0, "stepping": 0.0, "output": 0.0}
        t0 = time.perf_counter()
        self.restart = restart
        self.particles = restart.particles if restart else case.initial_particles()
        self.stepper = case.stepper(self.particles, reorder=restart is None)
        self.stepper.refresh_eos()
        self.t = restart.time if restart else 0.0
        self.steps = restart.step if restart else 0
        self.first_step = self.steps
        self.dt = 0.0
        self.initial = restart.initial if restart else Totals.of(self.particles)
        shear = case.materials.shear_modulus
        self.history = History.read(self.out_dir / "history.csv", self.steps, shear) if restart and self.out_dir \
            else History(shear)
        self.monitor = None
        if Monitor.wanted(case.deck):
            rows = Monitor.read_rows(self.out_dir / MONITOR_CSV, self.steps) if restart and self.out_dir else None
            self.monitor = Monitor(case.deck, case.body_names, rows)
        self.series = None
        self._written_step = self.steps if restart else None  # a restart's snapshot is on disk already
        self.signal_received = None
        self.rejected_steps = 0
        self._good = {name: getattr(self.particles, name).copy() for name in _EVOLVED}
        self.wall["setup"] = time.perf_counter() - t0

    # -- pieces ------------------------------------------------------------------
    def _warm_up(self) -> None:
        """Compile (or load from the cache) every jitted stage on a few particles."""
        t0 = time.perf_counter()
        few = _subset(self.particles, min(self.particles.n, 8))
        tiny = self.case.stepper(few)
        tiny.refresh_eos()
        tiny.step(min(tiny.stable_dt(), self.case.t_end) * 1e-3)
        self._scan()
        self.wall["jit_compile"] = time.perf_counter() - t0

    def _open_series(self) -> None:
        if self.out_dir is None:
            return
        # output.dir as this run used it (--out included), so the resolved deck names its folder
        deck_text = resolved_deck_text({**self.case.deck, "output": {**self.case.deck["output"],
                                                                     "dir": str(self.out_dir)}})
        self.out_dir.mkdir(parents=True, exist_ok=True)
        write_text_atomic(self.out_dir / "deck.toml", deck_text)
        self.attrs = {"deck": deck_text, "gsph_version": __version__, "dimension": self.case.dimension,
                      "units": "SI (m, kg, s, Pa, J/kg)", "initial_totals": self.initial.to_json()}
        o = self.case.output
        self.series = SnapshotSeries(self.out_dir, o.formats, attrs=self.attrs, append=self.restart is not None,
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
        self.series.write(step=self.steps, time=self.t, dt=self.dt, positions=positions, fields=fields,
                          vtu=final or self.series.next_index % o.vtu_every == 0)
        write_text_atomic(self.out_dir / "history.csv", self.history.csv())
        if self.monitor is not None:
            write_text_atomic(self.out_dir / MONITOR_CSV, self.monitor.csv())
        self.wall["output"] += time.perf_counter() - t0

    def _scan(self, p: Particles | None = None) -> tuple[int, int]:
        p, domain = p if p is not None else self.particles, self.case.domain
        lo, hi = domain if domain is not None else (np.zeros(0), np.zeros(0))
        return scan_particles(p.n, p.x, p.v, p.rho, p.e, p.h, p.p, p.tau, p.mat, self.case.materials.eos, lo, hi)

    def _keep_good(self) -> None:
        for name, saved in self._good.items():
            np.copyto(saved, getattr(self.particles, name))

    def _restore_good(self) -> None:
        for name, saved in self._good.items():
            np.copyto(getattr(self.particles, name), saved)
        self.stepper.refresh_eos()

    def _time_step_limiters(self) -> np.ndarray:
        """The particles that hold the time step down, smallest first: each one's own CFL and
        rate bounds (as in the step; the rates are the last step's)."""
        p, st = self.particles, self.stepper
        own = np.empty(p.n)
        particle_time_steps(p.n, p.h, p.c, p.v, p.rho, p.mat, self.case.materials.shear_modulus, self.case.scheme.cfl,
                            st.v_old, self.dt, st.drho_dt, self.case.rate_limit, own)
        return np.argsort(own)[:_DIAGNOSED]

    def _diagnose(self, check: int, first: int, dt: float, dt0: float) -> dict:
        p = self.particles
        bad = self._time_step_limiters() if check == TIME_STEP else \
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
                "dt": dt, "initial_dt": dt0, "particles_failing": int(len(bad)), "particles": listed,
                "last_good": {"step": self.steps, "time": self.t}}

    def _write_failed_state(self, diagnosis: dict) -> None:
        """The bad state itself, for inspection, outside the series."""
        if self.out_dir is None:
            return
        positions, fields = snapshot_fields(self.particles, self.case.materials.any_strength)
        pos3 = np.zeros((positions.shape[0], 3))
        pos3[:, :positions.shape[1]] = positions
        final = self.out_dir / "failed_state.h5"
        tmp = final.with_name(f".{final.name}.tmp")
        write_hdf5(tmp, index=-1, time=diagnosis["time"], step=diagnosis["step"], dt=diagnosis["dt"],
                   positions=pos3, fields=fields, attrs={**self.attrs, "diagnosis": json.dumps(diagnosis)})
        tmp.replace(final)

    def _install_signal_handlers(self):
        if threading.current_thread() is not threading.main_thread():
            return {}

        def note(signum, frame):
            self.signal_received = signum

        return {s: signal.signal(s, note) for s in EXIT_SIGNAL}

    def _time_step(self, rate_bound: float) -> float:
        return min(self.stepper.stable_dt(), rate_bound)

    def _rate_bound(self, stepper: GodunovStepper, dt: float) -> float:
        """The rate limit for the next step from the step just taken by `stepper`."""
        if self.case.rate_limit <= 0.0 or dt <= 0.0:
            return np.inf
        q = stepper.p
        return rate_time_step(q.n, q.h, q.v, stepper.v_old, dt, q.rho, stepper.drho_dt, self.case.rate_limit)

    def _probe_rate_bound(self) -> float:
        """Before the first step the rates are unknown: take a trial step on a copy, halving
        it until the trial state is sane (a strong contact can need far less than CFL)."""
        if self.case.rate_limit <= 0.0:
            return np.inf
        dt = min(self.stepper.stable_dt(), self.case.t_end - self.t)
        for _ in range(_PROBE_HALVINGS):
            trial = self.case.stepper(self.particles.copy())
            trial.step(dt)
            bound = self._rate_bound(trial, dt)
            if self._scan(trial.p)[0] == OK and bound > 0.0:
                return bound
            dt *= 0.5
        return dt

    # -- the loop ------------------------------------------------------------------
    def run(self) -> RunResult:
        case = self.case
        self._open_series()
        if self.progress:
            self.progress.begin_compile()
        self._warm_up()
        if self.progress:
            self.progress.end_compile(self.wall["jit_compile"])
        if self.monitor is not None:
            self.monitor.record(self.t, self.steps, self.particles)
        if self.restart is None:
            self.history.record(self.t, self.steps, 0.0, self.particles)
            self._write()
        every, every_steps = case.output.every, case.output.every_steps
        next_time = next_output_time(self.t, every, case.t_end)
        rate_bound = self._probe_rate_bound()
        dt0 = self._time_step(rate_bound)
        dt_floor = case.dt_min_fraction * dt0
        previous = self._install_signal_handlers()
        if self.progress:
            self.progress.start(self)
        t_run = time.perf_counter()
        output_before = self.wall["output"]
        status, code, diagnosis = "completed", 0, None
        try:
            while self.t < case.t_end:
                if self.signal_received is not None:
                    status, code = "interrupted", EXIT_SIGNAL[self.signal_received]
                    break
                target = min(case.t_end, next_time)
                dt = landing_step(self.t, self._time_step(rate_bound), target)
                if not (dt > 0.0 and (dt >= dt_floor or target - self.t < dt_floor)):  # also a NaN dt
                    status, code = "unstable", EXIT_UNSTABLE
                    diagnosis = self._diagnose(TIME_STEP, -1, dt, dt0)
                    break
                self._keep_good()
                for attempt in range(_RETRIES + 1):
                    self.stepper.step(dt)
                    check, first = self._scan()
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
                rate_bound = self._rate_bound(self.stepper, dt)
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
            for s, handler in previous.items():
                signal.signal(s, handler)
            self.wall["stepping"] = time.perf_counter() - t_run - (self.wall["output"] - output_before)
            if self.progress:
                self.progress.stop()
        if self.monitor is not None:
            self.monitor.record(self.t, self.steps, self.particles, final=True)
        self._write(final=True)  # the final state: t_end, the last good state, or where the signal stopped us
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
                         energy_budget=self.history.budget())


    def _files_written(self) -> list[str]:
        if self.series is None:
            return []
        extra = ("deck.toml", "history.csv") + ((MONITOR_CSV,) if self.monitor is not None else ())
        return [str(f) for f in self.series.files] + [str(self.out_dir / n) for n in extra]


def _subset(p: Particles, k: int) -> Particles:
    return Particles(**{name: getattr(p, name)[:k].copy() for name in p.__dataclass_fields__})
