"""One GSPH time step, stage by stage, with the time spent in each stage.

This is orchestration only: the physics of each stage lives in its jitted
function. Nothing large is allocated per step: the work arrays, the neighbour
lists and the ghost rows are kept from step to step and grow when they must.

Ghosts (walls, periodic images) are rows n.. of the arrays the loops read at a
neighbour j; for the particle state those arrays are the stepper's own buffers,
and the Particles fields are views of their first n rows, so stepping needs no
copies in or out. A field replaced from outside (``p.x = ...``) is taken over at
the next step.

Particles are put in cell order (``reorder``) when the stepper is made and every
REORDER_EVERY steps after (the runner calls it), so that neighbours stay close in memory
as the flow mixes them; ``pid`` keeps each particle's identity. Measured at the end of
the 2D impact (decks/impact_gsph.toml, 15.9k particles at 8 us): 21.5 ms a step in the
order of the start, 18.6 ms re-sorted; a random order costs 2.2x on the 77k Taylor bar.
A re-sort costs about a step's neighbour search, so every 100 steps it is lost in noise.
"""

import time
from dataclasses import dataclass, field, fields

import numpy as np

from gsph_cli.core.density import DENSITY_CONTINUITY, summation_density, summed_materials, volume_smoothing_length
from gsph_cli.core.ghosts import Boundaries
from gsph_cli.core.hydro import correct_gradients, godunov_rates, half_step_states, pair_riemann, sph_gradients
from gsph_cli.core.deviatoric import (areas, deviator_divergence, deviatoric_acceleration, half_step_stress,
                                      hoop_accelerations, r_weighted, return_predictor, stress_predictor, volumes,
                                      work_and_stress_corrector)
from gsph_cli.core.integrate import (cfl_time_step, end_of_step_update, hydrodynamic_update, predicted_positions,
                                     update_pressure)
from gsph_cli.core.neighbours import NeighbourSearch, cell_keys, pair_geometry
from gsph_cli.core.state import MaterialTable, Particles
from gsph_cli.physics.kernels import support_radius


REORDER_EVERY = 100  # steps between re-sorts into cell order

# Particle fields read at a neighbour j, and so given ghost rows; how a ghost gets them.
_EXTENDED = {"x": "position", "v": "vector", "tau": "deviator", "rho": "scalar", "p": "scalar", "c": "scalar",
             "m": "scalar", "h": "scalar", "mat": "scalar"}


@dataclass(frozen=True)
class SchemeConfig:
    """The numerical scheme, as integer codes and numbers the hot loops take."""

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


@dataclass
class StageTimes:
    seconds: dict = field(default_factory=dict)

    def add(self, stage: str, t0: float) -> float:
        t1 = time.perf_counter()
        self.seconds[stage] = self.seconds.get(stage, 0.0) + (t1 - t0)
        return t1


class GodunovStepper:
    """Advances Particles in place by one operator-split GSPH step.

    The hydrodynamic stage always runs; the deviatoric stage only when some
    material has strength, and the predicted positions of eq (29) only when the
    deviatoric kernel differs from the hydrodynamic one. The particles are put in cell
    order first, unless `reorder` is False (a restart keeps its snapshot's order, so that
    it repeats the uninterrupted run bit for bit)."""

    def __init__(self, particles: Particles, materials: MaterialTable, scheme: SchemeConfig,
                 boundaries: Boundaries | None = None, reorder: bool = True):
        self.p = particles
        self.boundaries = boundaries if boundaries is not None and boundaries.active else None
        self.materials = materials
        self.scheme = scheme
        self.kappa = support_radius(scheme.kernel)
        self.strength = materials.any_strength
        self.kernel_switch = self.strength and scheme.deviatoric_kernel != scheme.kernel
        n, d = particles.n, particles.dimension
        self.search = NeighbourSearch(d, self.kappa, scheme.kernel)
        self.h_max = particles.h0 * scheme.h_max_factor
        self.summed = summed_materials(materials.eos, scheme.density)  # per material: density (D1)
        self.summation = bool(self.summed.any())
        self.acc = np.zeros((n, d))
        self.drho_dt = np.zeros(n)
        self.de_dt = np.zeros(n)
        self.dh_dt = np.zeros(n)
        self.v_old = np.zeros((n, d))
        self.star = np.zeros((0, 3 if scheme.axisymmetric else 2))  # P*, u* (rz: and P mean) per entry
        # Arrays with ghost rows: the extended particle fields, and work arrays read at j.
        self.rows = n if self.boundaries is None else n + n // 8 + 64
        self._buf = {name: self._rows_like(getattr(particles, name), self.rows) for name in _EXTENDED}
        self._views: dict = {}
        self._buf["vol"] = np.zeros(self.rows)
        self.rz = scheme.axisymmetric
        # rz: each row's floored radius; with strength the r-weighted stress and density of the
        # force and work sums and the hoop acceleration (planar runs: tau itself, rho, zeros).
        self._buf["radius"] = np.zeros(self.rows if self.rz else 1)
        if self.rz and self.strength:
            self._buf["tau_w"] = np.zeros((self.rows, 3, 3))
            self._buf["rho_w"] = np.zeros(self.rows)
        self.hoop = np.zeros(n if self.strength else 0)
        self.gradients = scheme.order == 2 or scheme.half_step
        if self.gradients:
            self._buf["grad_rho"] = np.zeros((self.rows, d))
            self._buf["grad_p"] = np.zeros((self.rows, d))
            self._buf["grad_v"] = np.zeros((self.rows, d, d))
        if scheme.half_step:
            self._buf["rho_h"] = np.zeros(self.rows)
            self._buf["p_h"] = np.zeros(self.rows)
            self._buf["v_h"] = np.zeros((self.rows, d))
            self.acc_dev = np.zeros((n, d))
        # hancock: the inverse moments that correct the gradients of the MUSCL slopes.
        self.minv = np.zeros((n, d, d) if scheme.half_step else (1, d, d))
        if self.strength:
            for name, shape in (("tau_new", (3, 3)), ("v_half", (d,)), ("v_tc", (d,))):
                self._buf[name] = np.zeros((self.rows,) + shape)
            if self.kernel_switch:
                self._buf["x_dev"] = np.zeros((self.rows, d))
                self.geo_dev = np.zeros((0, 2 + d))
        self._no_gradients = (np.zeros((1, d)), np.zeros((1, d)), np.zeros((1, d, d)))  # order 1: never read
        self._bind()
        self.times = StageTimes()
        self.pair_count = 0  # neighbour entries of the last step
        if reorder:
            self.reorder()

    # -- arrays ---------------------------------------------------------------------

    @staticmethod
    def _rows_like(a: np.ndarray, rows: int) -> np.ndarray:
        buf = np.zeros((rows,) + a.shape[1:], dtype=a.dtype)
        buf[:a.shape[0]] = a
        return buf

    def _bind(self) -> None:
        """The Particles fields become views of the first n rows of the buffers."""
        n = self.p.n
        for name in _EXTENDED:
            view = self._buf[name][:n]
            setattr(self.p, name, view)
            self._views[name] = view

    def _adopt(self) -> None:
        """Take over a field that was replaced from outside since the last step."""
        for name in _EXTENDED:
            a = getattr(self.p, name)
            if a is not self._views[name]:
                self._views[name][:] = a
                setattr(self.p, name, self._views[name])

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

    def reorder(self) -> None:
        """Put the particles in the order of their neighbour-search cells (ascending index within
        a cell): a particle's neighbours are then a few rows away. Permutes every Particles field
        (pid follows) and the per-particle arrays of the stepper."""
        p = self.p
        keys = np.empty(p.n, dtype=np.int64)
        cell_keys(p.x, p.h, p.n, self.kappa, keys)
        perm = np.argsort(keys, kind="stable")
        if np.array_equal(perm, np.arange(p.n)):
            return
        for f in fields(Particles):
            a = getattr(p, f.name)
            a[:] = a[perm]
        for a in (self.v_old, self.drho_dt, self.de_dt, self.dh_dt, self.acc):
            a[:] = a[perm]
        self.h_max = p.h0 * self.scheme.h_max_factor

    # -- the step ---------------------------------------------------------------------

    def refresh_eos(self) -> None:
        p, mt = self.p, self.materials
        update_pressure(p.n, p.mat, mt.eos, mt.par, p.rho, p.e, p.p, p.c)

    def stable_dt(self) -> float:
        p = self.p
        return cfl_time_step(p.n, p.h, p.c, p.v, p.rho, p.mat, self.materials.shear_modulus, self.scheme.cfl)

    def _refresh(self, field: np.ndarray, kind: str = "scalar") -> None:
        """Ghost rows of `field` from their sources after the real rows changed."""
        if self.boundaries is not None:
            self.boundaries.refresh(field, kind)

    def step(self, dt: float) -> None:
        s, mt, p = self.scheme, self.materials, self.p
        t0 = time.perf_counter()
        self._adopt()
        n = m = p.n
        d = p.dimension
        if self.boundaries is not None:
            _, m = self.boundaries.lay_out(self._buf["x"], n, self.kappa * float(p.h.max()), self._reserve)
            for name, kind in _EXTENDED.items():
                if name != "x":
                    self._refresh(self._buf[name], kind)
            t0 = self.times.add("ghosts", t0)
        b = self._buf
        x, v, rho, pres, c, h, mat = b["x"], b["v"], b["rho"], b["p"], b["c"], b["h"], b["mat"]
        first, count, nbr, geo = self.search.build(x[:m], h[:m], n)
        self.pair_count = self.search.pairs
        t0 = self.times.add("neighbours", t0)
        if self.summation:
            self._summation_density(first, count, nbr, geo)
            t0 = self.times.add("density", t0)
        self._volumes(m)
        if self.gradients:
            grads = b["grad_rho"], b["grad_p"], b["grad_v"]
            if self.minv.shape[0] < n:
                self.minv = np.zeros((n, d, d))
            sph_gradients(n, v, rho, pres, b["vol"], first, count, nbr, geo, s.half_step, self.minv, *grads)
            for g, kind in zip(grads, ("vector", "vector", "gradient")):
                self._refresh(g, kind)
            t0 = self.times.add("gradients", t0)
        else:
            grads = self._no_gradients
        half = (rho, pres, v)  # euler: never read
        if s.half_step:
            # The predictions use the plain gradients, the operators of the rates themselves (so
            # a linear wave stays neutral); the slopes use the corrected ones (exact for linear
            # fields, so the states of a smooth flow meet without a jump).
            half = b["rho_h"], b["p_h"], b["v_h"]
            if self.strength:
                tau_w, rho_w = self._weighted(m, b["tau"], rho)
                deviator_divergence(n, rho_w, b["vol"], first, count, nbr, geo, tau_w, self.acc_dev)
                if self.rz:
                    hoop_accelerations(n, b["tau"], rho, b["radius"], self.hoop)
                    self.acc_dev[:, 0] += self.hoop
                if not self.kernel_switch:
                    half_step_stress(n, grads[2], v, mat, mt.shear_modulus, mt.strength, mt.strength_par, p.eps_p,
                                     p.w_p, b["tau"], dt, self.rz, b["radius"], b["tau_new"])
            half_step_states(n, dt, v, rho, pres, c, grads[1], grads[2], self.acc_dev, self.rz, b["radius"], *half)
            for f, kind in zip(half, ("scalar", "scalar", "vector")):
                self._refresh(f, kind)
            correct_gradients(n, self.minv, *grads)
            for g, kind in zip(grads, ("vector", "vector", "gradient")):
                self._refresh(g, kind)
            t0 = self.times.add("gradients", t0)
        if self.star.shape[0] < nbr.shape[0]:
            self.star = np.empty((nbr.shape[0], 3 if self.rz else 2))
        pair_riemann(n, v, rho, pres, c, mat, mt.eos, mt.par, first, self.search.block, nbr, geo, s.order,
                     s.riemann, dt, *grads, s.half_step, *half, self.rz, self.star)
        godunov_rates(n, v, rho, pres, b["vol"], first, count, nbr, geo, self.star, self.rz, x, b["radius"],
                      self.drho_dt, self.acc, self.de_dt)
        t0 = self.times.add("hydrodynamic", t0)
        hydrodynamic_update(n, dt, v, p.e, rho, h, self.acc, self.de_dt, self.drho_dt, self.dh_dt,
                            s.conservative_energy, self.v_old, self.rz, b["radius"])
        t0 = self.times.add("update", t0)
        if self.strength:
            self._refresh(v, "vector")
            self._refresh(rho)
            self._deviatoric_stage(dt, m, first, count, nbr, geo)
            t0 = self.times.add("deviatoric", t0)
        end_of_step_update(n, dt, x, self.v_old, v, h, self.dh_dt, self.h_max, mat, mt.eos, mt.par, rho, p.e, pres, c)
        if self.summation:
            volume_smoothing_length(n, d, p.m, rho, mat, self.summed, s.smoothing_factor, self.h_max, h)  # eq (D2)
        if self.boundaries is not None:
            self.boundaries.keep_inside(p)
        self.times.add("update", t0)

    def _summation_density(self, first, count, nbr, geo) -> None:
        """The gases' rho from the kernel sum (core.density, eq D1), then their P and c, and the
        ghost rows of all three."""
        p, b = self.p, self._buf
        summation_density(p.n, b["m"], b["h"], b["mat"], self.summed, self.scheme.kernel, first, count, nbr, geo,
                          b["rho"])
        self.refresh_eos()
        for name in ("rho", "p", "c"):
            self._refresh(b[name])

    def _volumes(self, rows: int) -> None:
        """V_j of the sums: m / rho, or in rz the planar area m / (rho r) (and the radii)."""
        b = self._buf
        if self.rz:
            areas(rows, b["m"], b["rho"], b["x"], b["h"], b["radius"], b["vol"])
        else:
            volumes(rows, b["m"], b["rho"], b["vol"])

    def _weighted(self, rows: int, tau: np.ndarray, rho: np.ndarray):
        """The stress and density of the deviatoric force and work sums: in rz r tau and rho r
        (physics.axisymmetric), else tau and rho themselves."""
        if not self.rz:
            return tau, rho
        b = self._buf
        r_weighted(rows, b["x"], rho, b["radius"], tau, b["tau_w"], b["rho_w"])
        return b["tau_w"], b["rho_w"]

    def _deviatoric_stage(self, dt, rows, first, count, nbr, geo) -> None:
        """Section 6.2: stress predictor, its forces and work, then the final stress. With
        "hancock" the predictor goes half a step (from L^n, or from L(v~) with the kernel switch),
        returned to the yield surface, at the half-step positions; without the switch it was made
        from the gradients in step()."""
        s, mt, p, b = self.scheme, self.materials, self.p, self._buf
        n = p.n
        v, rho, mat, tau, vol = b["v"], b["rho"], b["mat"], b["tau"], b["vol"]
        tau_new, v_half, v_tc = b["tau_new"], b["v_half"], b["v_tc"]
        self._volumes(rows)  # with rho~: fixed through the stage
        if self.kernel_switch:
            x_dev = b["x_dev"]
            predicted_positions(n, 0.5 * dt if s.half_step else dt, b["x"], v, x_dev)  # eq (29)
            self._refresh(x_dev, "position")
            if self.geo_dev.shape[0] < geo.shape[0]:
                self.geo_dev = np.empty_like(geo)
            geo = self.geo_dev
            pair_geometry(n, x_dev, b["h"], s.deviatoric_kernel, first, count, nbr, geo)  # eq (30)
            if s.half_step:
                stress_predictor(n, v, vol, first, count, nbr, geo, mat, mt.shear_modulus, tau, 0.5 * dt, self.rz,
                                 b["radius"], tau_new)
                return_predictor(n, mat, mt.shear_modulus, mt.strength, mt.strength_par, p.eps_p, p.w_p, 0.5 * dt,
                                 tau_new)
        if not s.half_step:
            stress_predictor(n, v, vol, first, count, nbr, geo, mat, mt.shear_modulus, tau, dt, self.rz, b["radius"],
                             tau_new)
        self._refresh(tau_new, "deviator")
        tau_w, rho_w = self._weighted(rows, tau_new, rho)
        if self.rz:
            hoop_accelerations(n, tau_new, rho, b["radius"], self.hoop)
        deviatoric_acceleration(n, rho_w, vol, first, count, nbr, geo, tau_w, self.hoop, dt, s.conservative_energy,
                                self.v_old, v, v_half, v_tc)
        self._refresh(v, "vector")
        self._refresh(v_half, "vector")
        self._refresh(v_tc, "vector")
        work_and_stress_corrector(n, v_half, v_tc, rho, rho_w, vol, first, count, nbr, geo, tau_new, tau_w, self.hoop,
                                  dt, p.e, mat, mt.shear_modulus, mt.strength, mt.strength_par,
                                  tau_new if s.half_step else tau, self.rz, b["radius"], tau, p.eps_p, p.w_p, p.w_dev)
