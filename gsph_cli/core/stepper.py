"""The base of every scheme: buffers, ghosts, neighbour search, reorder, stage timers and the
time-step vote. A scheme (gsph.GodunovStepper, avsph.ArtificialViscosityStepper) adds only
its own work arrays and stages.

This is orchestration only: the physics of each stage lives in its jitted function. Nothing
large is allocated per step: the work arrays, the neighbour lists and the ghost rows are kept
from step to step and grow when they must.

Ghosts (walls, periodic images) are rows n.. of the arrays the loops read at a neighbour j;
for the particle state (fields.EXTENDED) those arrays are the stepper's own buffers, and the
Particles fields are views of their first n rows, so stepping needs no copies in or out. A
field replaced from outside (``p.x = ...``) is taken over at the next call. The kernels read
the buffers as one State (state()), the pair lists as one Pairs and the material table as
one Materials.

Particles are put in cell order (``reorder``) when the stepper is made and every
REORDER_EVERY steps after (the runner calls it), so that neighbours stay close in memory
as the flow mixes them; ``pid`` keeps each particle's identity. Measured at the end of
the 2D impact (decks/impact_gsph.toml, 15.9k particles at 8 us): 21.5 ms a step in the
order of the start, 18.6 ms re-sorted; a random order costs 2.2x on the 77k Taylor bar.
A re-sort costs about a step's neighbour search, so every 100 steps it is lost in noise.

The public methods are what a runner needs: step, refresh_eos, vote (the next step's bound
and its reason), stable_dt, limiting_particles, scan, reorder, and the stage times.
"""

import time
from dataclasses import dataclass, field, fields
from operator import attrgetter, is_
from typing import NamedTuple

import numpy as np

from gsph_cli.core.density import DENSITY_CONTINUITY
from gsph_cli.core.deviatoric import areas, volumes
from gsph_cli.core.fields import EXTENDED
from gsph_cli.core.ghosts import Boundaries
from gsph_cli.core.guard import scan_particles
from gsph_cli.core.integrate import Rates, cfl_time_step, update_pressure
from gsph_cli.core.neighbours import PairLists, Pairs, cell_keys
from gsph_cli.core.state import MaterialTable, Particles, State
from gsph_cli.core.timestep import CFL, NO_BOUND, Vote, particle_time_steps, smallest, time_step_votes
from gsph_cli.physics.kernels import support_radius

REORDER_EVERY = 100  # steps between re-sorts into cell order
_OWN = ("e", "eps_p", "w_p", "w_dev")  # the Particles arrays a State holds as they are (no ghost rows)
_HELD = attrgetter(*EXTENDED, *_OWN)  # every Particles array the State holds, in one C call
_NO_DOMAIN = (np.zeros(0), np.zeros(0))


class SchemeConfig(NamedTuple):
    """The numerical scheme, as integer codes and numbers the hot loops take (a kernel that
    needs several of them takes the whole config as one argument)."""

    kernel: int  # hydrodynamic stage
    deviatoric_kernel: int
    order: int  # 1 or 2
    riemann: int
    cfl: float
    conservative_energy: bool
    h_max_factor: float
    half_step: bool = False  # time_integration = "hancock": states and stress predicted to t + dt/2
    axisymmetric: bool = False  # case.geometry = "rz": x = (r, z), masses per radian
    density: int = DENSITY_CONTINUITY  # scheme.density: core.density's codes (summation for the gases)
    smoothing_factor: float = 1.2  # eta of h = eta (m / rho)^(1/d) where the density is summed
    neighbour_skin: float = 0.0  # scheme.neighbour_skin: lists within kappa (1 + skin) h kept (PairLists)


@dataclass
class StageTimes:
    seconds: dict = field(default_factory=dict)

    def add(self, stage: str, t0: float) -> float:
        t1 = time.perf_counter()
        self.seconds[stage] = self.seconds.get(stage, 0.0) + (t1 - t0)
        return t1


class Stepper:
    """Advances Particles in place, one step at a time, by a scheme's stages (step(), in the
    subclass). The particles are put in cell order first, unless `reorder` is False (a restart
    keeps its snapshot's order, so that it repeats the uninterrupted run bit for bit)."""

    def __init__(self, particles: Particles, materials: MaterialTable, scheme: SchemeConfig,
                 boundaries: Boundaries | None = None, reorder: bool = True):
        self.p = particles
        self.boundaries = boundaries if boundaries is not None and boundaries.active else None
        self.materials = materials
        self.mt = materials.arrays()
        self.scheme = scheme
        self.kappa = support_radius(scheme.kernel)
        self.strength = materials.any_strength
        self.rz = scheme.axisymmetric
        n, d = particles.n, particles.dimension
        self.lists = PairLists(d, self.kappa, scheme.kernel, scheme.neighbour_skin, self._reads_distances())
        self.h_max = particles.h0 * scheme.h_max_factor
        self.rates = Rates(np.zeros((n, d)), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros((n, d)))
        # Arrays with ghost rows: the extended particle fields, and work arrays read at j.
        self.rows = n if self.boundaries is None else n + n // 8 + 64
        self._buf = {name: self._rows_like(getattr(particles, name), self.rows) for name in EXTENDED}
        self._buf["vol"] = np.zeros(self.rows)
        self._buf["radius"] = np.zeros(self.rows if self.rz else 1)  # rz: each row's floored radius
        self._allocate(n, d)
        self._bind()
        self.times = StageTimes()
        self.pair_count = 0  # neighbour entries of the last step
        self.dt_last = 0.0  # the last step's dt (0: none yet): its rates bound the next
        if reorder:
            self.reorder()

    def _reads_distances(self) -> bool:
        """Whether a loop of the scheme reads r_ij from the lists (their geo's r column)."""
        return True

    def _allocate(self, n: int, d: int) -> None:
        """The scheme's own work arrays (ghost rows: with self._work)."""

    # -- arrays ---------------------------------------------------------------------

    @staticmethod
    def _rows_like(a: np.ndarray, rows: int) -> np.ndarray:
        buf = np.zeros((rows,) + a.shape[1:], dtype=a.dtype)
        buf[:a.shape[0]] = a
        return buf

    def _work(self, name: str, shape: tuple = ()) -> None:
        """A work array with ghost rows (it grows with the particle buffers)."""
        self._buf[name] = np.zeros((self.rows,) + shape)

    def _bind(self) -> None:
        """The Particles fields become views of the first n rows of the buffers; the State of
        the kernels is made here, once for as long as no array is replaced."""
        n, b, p = self.p.n, self._buf, self.p
        for name in EXTENDED:
            setattr(p, name, b[name][:n])
        self._held = _HELD(p)
        self._ghosted = tuple((b[name], kind) for name, kind in EXTENDED.items() if name != "x")  # x: lay_out
        self._state = State(b["x"], b["v"], b["rho"], b["p"], b["c"], b["m"], b["h"], b["mat"], b["tau"], b["vol"],
                            b["radius"], p.e, p.eps_p, p.w_p, p.w_dev)

    def _adopt(self) -> None:
        """Take over a field that was replaced from outside since the last call (one identity
        check of every array the State holds: a call of each public method pays it)."""
        held = _HELD(self.p)
        if all(map(is_, held, self._held)):
            return
        for name, view in zip(EXTENDED, self._held):
            a = getattr(self.p, name)
            if a is not view:
                view[:] = a
        self._bind()

    def _reserve(self, rows: int) -> np.ndarray:
        """Room for `rows` rows (real + ghosts) in every extended array; returns positions."""
        if rows > self.rows:
            self.rows = int(1.25 * rows) + 64
            for name, old in self._buf.items():
                new = np.zeros((self.rows,) + old.shape[1:], dtype=old.dtype)
                new[:old.shape[0]] = old
                self._buf[name] = new
            self._bind()
        return self._buf["x"]

    def state(self) -> State:
        """The particle state as the kernels take it (the buffers, ghost rows included)."""
        self._adopt()
        return self._state

    def reorder(self) -> None:
        """Put the particles in the order of their neighbour-search cells (ascending index within
        a cell): a particle's neighbours are then a few rows away. Permutes every Particles field
        (pid follows) and the per-particle rates."""
        p = self.p
        keys = np.empty(p.n, dtype=np.int64)
        cell_keys(p.x, p.h, p.n, self.lists.search.kappa, keys)  # the cells of the search
        perm = np.argsort(keys, kind="stable")
        if np.array_equal(perm, np.arange(p.n)):
            return
        for f in fields(Particles):
            a = getattr(p, f.name)
            a[:] = a[perm]
        for a in self.rates:
            a[:] = a[perm]
        self.h_max = p.h0 * self.scheme.h_max_factor
        self.lists.renew()

    def renew_lists(self) -> None:
        """The next step makes new pair lists and ghost layout, as a stepper made from this state
        would (the runner calls it at each snapshot, so that a restart from it repeats the run
        bit for bit)."""
        self.lists.renew()

    # -- pieces of a step ------------------------------------------------------------

    def _volumes(self, st: State, rows: int) -> None:
        """V_j of the sums: m / rho, or in rz the planar area m / (rho r) (and the radii)."""
        if self.rz:
            areas(rows, st.m, st.rho, st.x, st.h, st.radius, st.vol)
        else:
            volumes(rows, st.m, st.rho, st.vol)

    def _refresh(self, field: np.ndarray, kind: str = "scalar") -> None:
        """Ghost rows of `field` from their sources after the real rows changed."""
        if self.boundaries is not None:
            self.boundaries.refresh(field, kind)

    def _neighbours(self, t0: float) -> tuple[int, Pairs, float]:
        """The step's ghost rows (every extended field), then the pair lists: those kept from an
        earlier step, with its ghost layout, while they hold (PairLists); else a new layout and
        search. Returns (rows in use, Pairs, the time)."""
        self._adopt()
        n, b, lists, bounded = self.p.n, self._buf, self.lists, self.boundaries is not None
        m = lists.rows
        if m:
            if bounded:  # the kept layout's ghosts, at their sources' new state
                self.boundaries.refresh(b["x"], "position")
                self._refresh_ghosts()
            if lists.kept(b["x"][:m], b["h"][:m], bounded):
                t0 = self.times.add("ghosts", t0)
                pairs = lists.current(b["x"][:m], b["h"][:m], n)
                self.pair_count = lists.pairs
                return m, pairs, self.times.add("neighbours", t0)
        m = n
        if bounded:
            _, m = self.boundaries.lay_out(b["x"], n, lists.reach(float(self.p.h.max())), self._reserve)
            self._refresh_ghosts()
            t0 = self.times.add("ghosts", t0)
        pairs = lists.build(b["x"][:m], b["h"][:m], n)
        self.pair_count = lists.pairs
        return m, pairs, self.times.add("neighbours", t0)

    def _refresh_ghosts(self) -> None:
        """Every extended field's ghost rows but the positions (lay_out writes those)."""
        for a, kind in self._ghosted:
            self.boundaries.refresh(a, kind)

    def _finish(self, dt: float, t0: float) -> None:
        """After the positions moved: back inside the walls and periodic axes."""
        if self.boundaries is not None:
            self.boundaries.keep_inside(self.p)
        self.times.add("update", t0)
        self.dt_last = dt

    # -- the public interface ---------------------------------------------------------

    def step(self, dt: float) -> None:
        raise NotImplementedError

    def refresh_eos(self) -> None:
        """P and c of every particle from its EOS (after the state was set from outside)."""
        update_pressure(self.p.n, self.state(), self.mt)

    def vote(self, rate_limit: float = 0.0) -> Vote:
        """The next step's bound and its reason: the CFL limit, and with rate_limit > 0 the
        rate limits (timestep) of the last step taken, if any."""
        if rate_limit <= 0.0 or self.dt_last <= 0.0:
            dt, i = cfl_time_step(self.p.n, self.state(), self.mt, self.scheme.cfl)
            return Vote(dt, CFL, i)
        dt, i, *rates = time_step_votes(self.p.n, self.state(), self.mt, self.scheme.cfl, self.rates, self.dt_last,
                                        rate_limit, self.rz)
        return smallest(Vote(dt, CFL, i), Vote(*rates))

    def rate_vote(self, rate_limit: float) -> Vote:
        """The rate limits of the last step taken alone (NO_BOUND if none or rate_limit = 0)."""
        if rate_limit <= 0.0 or self.dt_last <= 0.0:
            return NO_BOUND
        return Vote(*time_step_votes(self.p.n, self.state(), self.mt, self.scheme.cfl, self.rates, self.dt_last,
                                     rate_limit, self.rz)[2:])

    def stable_dt(self) -> float:
        """The CFL step."""
        return self.vote().dt

    def limiting_particles(self, rate_limit: float, count: int) -> np.ndarray:
        """The `count` particles that hold the step down, smallest own bound first (CFL and,
        with rate_limit > 0, the last step's rates): the diagnosis of a collapsed step."""
        own = np.empty(self.p.n)
        particle_time_steps(self.p.n, self.state(), self.mt, self.scheme.cfl, self.rates, self.dt_last, rate_limit,
                            own, self.rz)
        return np.argsort(own)[:count]

    def scan(self, domain) -> tuple[int, int]:
        """The instability guard (core.guard): (check, particle) of the first particle that
        fails a check, or (OK, -1). domain: (lower, upper) corners, or None."""
        lo, hi = domain if domain is not None else _NO_DOMAIN
        return scan_particles(self.p.n, self.state(), self.mt, lo, hi)
