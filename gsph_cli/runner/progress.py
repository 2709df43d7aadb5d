"""What a run tells: a start-up header, a notice while the core compiles, a live bar on a
terminal (plain timestamped lines in logs), the summary; all of it also in run.log."""

import collections
import datetime
import os
import threading
import time
from pathlib import Path

from rich.console import Console
from rich.table import Column
from rich.table import Table

from gsph_cli import __version__, source_id
from gsph_cli.run_files import LOG

_LINE_INTERVAL = 5.0  # seconds between plain progress lines
_RATE_WINDOW = 10.0  # seconds of recent steps the ETA is estimated from
_COMPILE_NOTICE_AFTER = 1.0  # a warm-up longer than this is compiling, not loading the cache


def _stamp() -> str:
    return datetime.datetime.now().strftime("%H:%M:%S")


def clock(seconds: float) -> str:
    """A duration as m:ss or h:mm:ss ('?' when unknown)."""
    if not seconds == seconds or seconds == float("inf"):
        return "?"
    s = int(round(seconds))
    h, rest = divmod(s, 3600)
    return f"{h}:{rest // 60:02d}:{rest % 60:02d}" if h else f"{rest // 60}:{rest % 60:02d}"


class RunLog:
    """Says things on the terminal (unless quiet) and in run.log, each log line timestamped."""

    def __init__(self, console: Console, err: Console, quiet: bool = False):
        self.console, self.err, self.quiet = console, err, quiet
        self._file = None
        self._log: Console | None = None
        self._lock = threading.Lock()

    def open(self, out_dir: Path, append: bool) -> None:
        """Open run.log (appended to by a restart); never through a symbolic link.
        OutputError if it cannot be opened."""
        from gsph_cli.output import OutputError
        from gsph_cli.output.errors import describe

        path = Path(out_dir) / LOG
        flags = os.O_WRONLY | os.O_CREAT | os.O_APPEND | getattr(os, "O_NOFOLLOW", 0) | (0 if append else os.O_TRUNC)
        try:
            self._file = os.fdopen(os.open(path, flags, 0o644), "a", encoding="utf-8")
        except OSError as exc:
            raise OutputError(f"cannot write {path}: {describe(exc)}", path) from exc
        self._log = Console(file=self._file, width=120, highlight=False, soft_wrap=True, no_color=True, markup=False,
                            color_system=None)

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = self._log = None

    def to_log(self, text: str) -> None:
        with self._lock:
            if self._log is not None:
                self._log.print(f"[{_stamp()}] {text}", markup=False)
                self._file.flush()

    def say(self, text: str) -> None:
        """A plain line: terminal and log."""
        if not self.quiet:
            with self._lock:
                self.console.print(text, markup=False, highlight=False)
        self.to_log(text)

    def error(self, text: str) -> None:
        """An error or warning: stderr (even when quiet) and log."""
        with self._lock:
            self.err.print(text, markup=False, highlight=False)
        self.to_log(text)

    def table(self, table: Table) -> None:
        if not self.quiet:
            self.console.print(table)
        with self._lock:
            if self._log is not None:
                self._log.print(table)
                self._file.flush()


def header_lines(case, deck_path: Path, particles: int, threads: int, out_dir: Path) -> list[str]:
    """What is about to run, in a few lines."""
    s, d = case.deck["scheme"], case.dimension
    geometry = "2D axisymmetric (r, z)" if case.deck["case"].get("geometry") == "rz" else \
        {1: "1D", 2: "2D plane strain", 3: "3D"}[d]
    if s["kind"] == "avsph":
        hydro = f"AVSPH (alpha {s['av_alpha']:g}, beta {s['av_beta']:g}), kernel {s['kernel']}"
    elif s["kind"] == "tlsph":
        hydro = (f"TLSPH (hourglass {s['hourglass']:g}, bulk viscosity {s['q_linear']:g} / {s['q_quadratic']:g}), "
                 f"kernel {s['kernel']}, reference-state neighbours")
    else:
        hydro = f"GSPH order {s['reconstruction']}, {s['riemann']} Riemann solver, kernel {s['kernel']}"
    stages = [hydro]
    if case.materials.any_strength and s["kind"] != "tlsph":
        stages.append(f"deviatoric stage, kernel {s['deviatoric_kernel']}")
    bounds = []
    if case.walls is not None:
        bounds.append(f"{len(case.walls[0])} wall(s)")
    if case.periodic:
        bounds.append("periodic in " + ", ".join("xyz"[p.axis] for p in case.periodic))
    o = case.deck["output"]
    return [
        f"gsph {__version__} (source {source_id()[:12]}): {deck_path}",
        f"  case {case.name!r}, {geometry}, {particles} particles in {len(case.body_names)} bod"
        f"{'y' if len(case.body_names) == 1 else 'ies'}, t_end = {case.t_end:g} s",
        f"  stages: {'; '.join(stages)}" + (f"; {', '.join(bounds)}" if bounds else ""),
        f"  threads: {threads}",
        f"  output: {out_dir}/ ({', '.join(o['formats'])}; {_cadence(o)})",
    ]


def _cadence(o: dict) -> str:
    """When snapshots are written, in words."""
    parts = ([f"every {o['every']:g} s"] if o["every"] else []) + \
        ([f"every {o['every_steps']} steps"] if o["every_steps"] else [])
    return " and ".join(parts + ["at the start and the end"])


class RecentRate:
    """Wall seconds per step over the last _RATE_WINDOW seconds; the ETA is the steps left at
    the current dt times that, so it follows a run whose dt or cost per step changes."""

    def __init__(self):
        self._marks = collections.deque()

    def add(self, now: float, steps: int) -> None:
        if self._marks and now - self._marks[-1][0] < 0.05:  # a mark per 50 ms is plenty
            return
        self._marks.append((now, steps))
        while len(self._marks) > 2 and now - self._marks[1][0] > _RATE_WINDOW:
            self._marks.popleft()

    def eta(self, sim) -> float:
        if len(self._marks) < 2 or sim.dt <= 0:
            return float("nan")
        (w0, s0), (w1, s1) = self._marks[0], self._marks[-1]
        if s1 <= s0:
            return float("nan")
        return (sim.case.t_end - sim.t) / sim.dt * (w1 - w0) / (s1 - s0)


def _throughput(sim, t_start) -> float:
    elapsed = time.perf_counter() - t_start
    return sim.particles.n * (sim.steps - sim.first_step) / elapsed if elapsed > 0 else 0.0


class RunProgress:
    """The progress of the time loop: a rich bar on a terminal, else a plain line every few
    seconds; run.log gets the plain lines in either case."""

    def __init__(self, log: RunLog, live: bool):
        self.log, self.live = log, live and not log.quiet
        self.rate = RecentRate()
        self._timer = None

    # -- the JIT warm-up -----------------------------------------------------------------
    def begin_compile(self) -> None:
        self._timer = threading.Timer(_COMPILE_NOTICE_AFTER, self.log.say,
                                      ["compiling the core (first run only, about 30 s) ..."])
        self._timer.daemon = True
        self._timer.start()

    def end_compile(self, seconds: float) -> None:
        self._timer.cancel()
        if seconds > _COMPILE_NOTICE_AFTER:
            self.log.say(f"core compiled in {seconds:.1f} s (cached for later runs)")

    # -- the time loop -------------------------------------------------------------------
    def start(self, sim) -> None:
        self.t_start = self._last_line = self._last_bar = time.perf_counter()
        self.rate.add(self.t_start, sim.steps)
        if self.live or self.log.quiet:
            self.log.to_log(f"stepping from t = {sim.t:.6g} s")
        else:
            self.log.say(f"stepping from t = {sim.t:.6g} s; a line every {_LINE_INTERVAL:g} s")
        if self.live:
            from rich.progress import BarColumn, Progress, TextColumn  # a terminal only (its import: ~10 ms)

            # one text column, the least needed last: a narrow terminal cuts the end off
            self.bar = Progress(
                BarColumn(bar_width=16, table_column=Column(min_width=16, no_wrap=True)),
                TextColumn("{task.percentage:3.0f}%  t {task.completed:.4g}/{task.total:.4g} s  "
                           "elapsed {task.fields[elapsed]}  "
                           "ETA {task.fields[eta]}  step {task.fields[step]}  dt {task.fields[dt]:.3g} s  "
                           "{task.fields[rate]:.3g} particle-steps/s",
                           table_column=Column(no_wrap=True, overflow="ellipsis")),
                console=self.log.console, transient=False)
            self.task = self.bar.add_task(sim.case.name, total=sim.case.t_end, completed=sim.t, step=sim.steps,
                                          dt=0.0, rate=0.0, elapsed="0:00", eta="?")
            self.bar.start()

    def line(self, sim, now: float) -> str:
        frac = sim.t / sim.case.t_end
        return (f"t = {sim.t:.4g} / {sim.case.t_end:.4g} s ({100 * frac:.0f}%)  step {sim.steps}  "
                f"dt {sim.dt:.3g} s ({sim.vote.describe(sim.particles.pid)})  "
                f"{_throughput(sim, self.t_start):.3g} particle-steps/s  "
                f"elapsed {clock(now - self.t_start)}  ETA {clock(self.rate.eta(sim))}")

    def update(self, sim) -> None:
        now = time.perf_counter()
        self.rate.add(now, sim.steps)
        if self.live and (now - self._last_bar >= 0.1 or sim.t >= sim.case.t_end):
            self._last_bar = now
            self.bar.update(self.task, completed=sim.t, step=sim.steps, dt=sim.dt,
                            rate=_throughput(sim, self.t_start), elapsed=clock(now - self.t_start),
                            eta=clock(self.rate.eta(sim)))
        if now - self._last_line >= _LINE_INTERVAL:
            self._last_line = now
            text = self.line(sim, now)
            if self.live or self.log.quiet:
                self.log.to_log(text)
            else:
                self.log.say(text)

    def stop(self) -> None:
        if self.live:
            self.bar.stop()


def summary_table(result, out_dir, files: int) -> Table:
    table = Table(title="gsph run summary", show_header=False, title_justify="left")
    table.add_column("what", style="bold")
    table.add_column("value")
    w = result.wall
    rows = [
        ("status", f"{result.status} (exit {result.exit_code})"),
        ("simulated time", f"{result.time:.6g} s in {result.steps} steps"),
        ("particles", str(result.particles)),
        ("wall time", f"{w['total']:.2f} s"),
        ("  JIT compile", f"{w['jit_compile']:.2f} s"),
        ("  stepping", f"{w['stepping']:.2f} s"),
        ("  setup + output", f"{w['setup']:.2f} + {w['output']:.2f} s"),
        ("throughput", f"{result.particle_steps_per_second:.3g} particle-steps/s"),
        ("mass error", f"{result.conservation['mass_relative']:.2e} (relative)"),
        ("momentum error", f"{result.conservation['momentum_relative']:.2e} (of sum m(|v| + c))"
                           if result.conservation["momentum_conserved"] else "not conserved (walls take momentum)"),
        ("energy error", f"{result.conservation['energy_relative']:.2e} (relative)"),
        ("output", f"{out_dir}  ({files} files)"),
    ]
    for k, v in rows:
        table.add_row(k, v)
    return table
