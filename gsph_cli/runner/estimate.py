"""How long a run will take (gsph check): its steps and wall time, estimated from a trial of
its first steps through the run loop itself (Simulation: the guard's scan, the rollback copy,
the history row and the rate bound of every step, and the snapshots, written to a scratch
folder in the deck's formats), on the thread count the run will use, and from a preview: the
whole run at PREVIEW_COARSENING times every body's spacing.

The trial is TRIAL_STEPS steps, or, when they take less than TRIAL_SECONDS, as many as
take about that long (at most the whole run). It gives the cost of a step and the dt the
trial ends with (its last steps' median; the opening transient of an impact or a shock sets
it; the first dt alone can be several times too long). Stepping: the mean wall time of a
trial step, the first left out (it sizes the neighbour lists), times the steps; the compile
(or the load of the compiled code) before the first step is a start-up cost, left out as
gsph check warms the cache for the run. Output: the time of one snapshot (the trial's last;
the first also pays for its imports, counted once) times the snapshots the deck's cadence
asks for.

Steps: the trial's, plus those of the time left. The dt of a run can change long after any
trial: in the copper Taylor bar in (r, z) it halves over 40 us, not from the sound speed (the
copper compresses by 1-2%) but from h, which follows the meridian-plane density m / (r rho):
the impact face spreads, its rings move out from the axis (4.7 times the radius at 0.4 mm)
and h falls as (r / r0)^(-1/2). That is the flow's kinematics, which a coarser lattice
follows too, while dt at a given state scales with the spacing. So the time left takes the
preview's steps after the trial's end time, scaled by the preview's dt there over the trial's
(about the coarsening). The preview costs about coarsening^-(d + 1) of the run: at least
PREVIEW_COARSENING times coarser, more when it would take longer than PREVIEW_SECONDS. A
preview that cannot be built (a spacing that no longer fits the deck) or does not reach t_end
(a lattice too coarse to stay stable) is left out, and the time left is taken at the trial's
last dt (Estimate.no_preview says why).
"""

import copy
import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

TRIAL_STEPS = 20
# A trial shorter than this is taken again this long: a run on a loaded machine loses time
# slices to other processes every few milliseconds, which 20 short steps may never see.
TRIAL_SECONDS = 0.5
# The preview's spacing over the deck's, at least: a lattice this much coarser follows the
# same flow at PREVIEW_COARSENING^-(d + 1) of the cost (d the dimension).
PREVIEW_COARSENING = 2.0
# The longest preview wanted: a run whose preview would take longer is previewed coarser.
PREVIEW_SECONDS = 10.0
# The preview's dt at the trial's end: the median of this many of its steps from there.
PREVIEW_DT_STEPS = 5


@dataclass
class Estimate:
    steps: float
    stepping_seconds: float  # the run's wall_seconds["stepping"]
    output_seconds: float  # its wall_seconds["output"]
    snapshots: int
    setup_seconds: float  # building the particles and the stepper
    trial_steps: float  # the steps at the trial's last dt alone
    whole_run: bool  # the trial was the whole run: no preview
    preview_coarsening: float  # the preview's spacing over the deck's
    no_preview: str  # why the preview was left out; "" if it counted the steps

    @property
    def seconds(self) -> float:
        """The run's wall time once compiled: setup, stepping and output."""
        return self.setup_seconds + self.stepping_seconds + self.output_seconds


class _StepClock:
    """A progress display that only notes when each step of the loop ended, and the output
    time so far (Simulation's wall["output"]), so that a step's own time is known."""

    def __init__(self):
        self.marks: list[tuple[float, float]] = []
        self.sim = None

    def begin_compile(self):
        pass

    def end_compile(self, seconds):
        pass

    def start(self, sim):
        self.sim = sim
        self.marks.append((time.perf_counter(), sim.wall["output"]))

    def update(self, sim):
        self.marks.append((time.perf_counter(), sim.wall["output"]))

    def stop(self):
        pass

    def step_seconds(self) -> np.ndarray:
        """The wall time of each step, less any snapshot written in it."""
        t, out = np.array(self.marks).T
        return np.diff(t) - np.diff(out)


def snapshot_count(t_end: float, every: float, every_steps: int, steps: float) -> int:
    """The snapshots a run writes: the initial state, one at each multiple of `every` before
    t_end, one every `every_steps` steps, and the final state."""
    by_time = max(math.ceil(t_end / every * (1.0 - 1e-9)) - 1, 0) if every > 0 else 0
    by_steps = int(steps // every_steps) if every_steps > 0 else 0
    return 2 + by_time + by_steps


def _trial(deck: dict, t_end: float):
    """The deck run to t_end through Simulation, writing into a scratch folder: (simulation,
    step clock)."""
    from gsph_cli.case import build_case
    from gsph_cli.runner.simulation import Simulation

    trial = copy.deepcopy(deck)
    trial["case"]["t_end"] = t_end
    clock = _StepClock()
    with tempfile.TemporaryDirectory(prefix="gsph-check-") as scratch:
        trial["output"]["dir"] = scratch
        sim = Simulation(build_case(trial), Path(scratch), progress=clock)
        sim.run()
    return sim, clock


def steps_after(t: np.ndarray, dt: np.ndarray, t0: float, dt0: float) -> float:
    """The steps from t0 to the end of a run whose dt at t0 is dt0 and whose dt follows the
    preview's (steps ending at the times t, of lengths dt; t0 before the last) in proportion:
    the preview's steps after t0 times its dt at t0 (the median of its next PREVIEW_DT_STEPS;
    single steps land on output times) over dt0."""
    later = t > t0
    return int(later.sum()) * float(np.median(dt[later][:PREVIEW_DT_STEPS])) / dt0


def preview_coarsening(stepping_seconds: float, dimension: int) -> float:
    """The preview's spacing over the deck's for a run of about stepping_seconds: at least
    PREVIEW_COARSENING, more if the preview would take longer than PREVIEW_SECONDS (its cost
    goes as the particles, spacing^-d, times the steps, spacing^-1)."""
    return max(PREVIEW_COARSENING, (stepping_seconds / PREVIEW_SECONDS) ** (1.0 / (dimension + 1)))


class NoPreview(Exception):
    """Why a run has no preview (the time left is then taken at the trial's last dt)."""


def _preview(deck: dict, coarsening: float):
    """(step end times, step lengths) of the whole run at `coarsening` times every body's
    spacing, snapshots only at its start and end; NoPreview if that deck is refused or the
    run stops before t_end."""
    from gsph_cli.deck import DeckError, resolve

    coarse = copy.deepcopy(deck)
    for body in coarse["bodies"]:
        body["spacing"] *= coarsening
    coarse["output"].update(every=0.0, every_steps=0, formats=["hdf5"])
    try:
        sim, _ = _trial(resolve(coarse), deck["case"]["t_end"])
    except DeckError as exc:  # e.g. a spacing that no longer divides a period
        raise NoPreview(f"the deck refuses that spacing ({exc.issues[0]})") from None
    if sim.t < deck["case"]["t_end"]:  # unstable: too few particles across a body
        raise NoPreview(f"it stopped at t = {sim.t:.3g} s")
    t, dt = np.array([(row[0], row[2]) for row in sim.history.rows if row[2] > 0.0]).T
    return t, dt


def estimate_run(deck: dict, dt: float) -> Estimate:
    """The estimate for a resolved deck whose first time step is dt (see the module's text)."""
    t_end = deck["case"]["t_end"]
    trial_end = min(t_end, TRIAL_STEPS * dt)
    while True:
        sim, clock = _trial(deck, trial_end)
        dts = [row[2] for row in sim.history.rows if row[2] > 0.0]
        step_seconds = clock.step_seconds()[1:]  # the first sizes the neighbour lists
        per_step = float(np.mean(step_seconds)) if len(step_seconds) else 0.0
        # The dt the trial ends with: the median of its last steps but the very last (which
        # lands on the trial's end, as others land on output times).
        last_dt = float(np.median(dts[-6:-1])) if len(dts) >= 2 else dt
        if trial_end >= t_end or per_step * len(dts) >= TRIAL_SECONDS or per_step <= 0.0:
            break
        # Too short to see the machine's load (others' time slices): again, about TRIAL_SECONDS long.
        trial_end = min(t_end, sim.t + (TRIAL_SECONDS / per_step - len(dts)) * last_dt)
    trial_steps = len(dts) + (t_end - sim.t) / last_dt
    coarsening = preview_coarsening(per_step * trial_steps, deck["case"]["dimension"])
    steps, no_preview = trial_steps, ""
    if sim.t < t_end:
        try:
            steps = len(dts) + steps_after(*_preview(deck, coarsening), sim.t, last_dt)
        except NoPreview as exc:
            no_preview = str(exc)
    marks = clock.marks or [(0.0, 0.0)]
    first_write = marks[0][1]  # the initial snapshot, written before the first step (imports included)
    last_write = sim.wall["output"] - marks[-1][1]  # the final one, after the last step
    o = sim.case.output
    snapshots = snapshot_count(t_end, o.every, o.every_steps, steps)
    output = max(first_write - last_write, 0.0) + (snapshots - 1) * last_write
    return Estimate(steps, per_step * steps, output, snapshots, sim.wall["setup"], trial_steps,
                    sim.t >= t_end, coarsening, no_preview)
