"""One GSPH time step, stage by stage (the base, core.stepper, does the rest).

Operator-split (section 6): the hydrodynamic stage always runs (gradients and slopes at
order 2 or with "hancock", the pair Riemann problems, the rates of eq 20, the update of eq
28); the deviatoric stage only when some material has strength (section 6.2), with the
predicted positions of eq (29) only when the deviatoric kernel differs from the
hydrodynamic one; then the positions, h and the EOS (eqs 35, 36).
"""

import time

import numpy as np

from gsph_cli.core.density import summation_density, summed_materials, volume_smoothing_length
from gsph_cli.core.deviatoric import (StressWork, deviator_divergence, deviatoric_acceleration,
                                      half_step_stress, hoop_accelerations, r_weighted, return_predictor,
                                      stress_predictor, work_and_stress_corrector)
from gsph_cli.core.hydro import (RIEMANN_EXACT, Gradients, HalfStep, correct_gradients, exact_pair_stars,
                                 godunov_rates, godunov_rates_from_stars, half_step_states, solved_once,
                                 sph_gradients, two_shock_pair_stars)
from gsph_cli.core.integrate import end_of_step_update, hydrodynamic_update, predicted_positions
from gsph_cli.core.neighbours import Pairs, pair_geometry
from gsph_cli.core.state import State
from gsph_cli.core.stepper import Stepper

_GRADIENT_KINDS = ("vector", "vector", "gradient")  # ghost rows of grad rho, grad P, grad v
_HALF_KINDS = ("scalar", "scalar", "vector")  # of the half-step rho, P, v


class GodunovStepper(Stepper):
    """Advances Particles in place by one operator-split GSPH step."""

    record_stars = False  # True: every entry's Riemann solution is kept in self.star (diagnostics)

    def _reads_distances(self) -> bool:
        """r_ij: the moments of the gradients (order 2, hancock) and their slopes, and the
        summation density; the order-1 walks read dW/dr and n_ij alone."""
        s = self.scheme
        return s.order == 2 or s.half_step or bool(summed_materials(self.materials.eos, s.density).any())

    def _allocate(self, n: int, d: int) -> None:
        s = self.scheme
        self.kernel_switch = self.strength and s.deviatoric_kernel != s.kernel
        self.summed = summed_materials(self.materials.eos, s.density)  # per material: density (D1)
        self.summation = bool(self.summed.any())
        self.once = bool(solved_once(s))  # each pair solved once, for both ends (*_pair_stars)
        self.star = np.zeros((0, 3 if self.rz else 2))  # P*, u* (rz: P mean) per entry: solved once, or recorded
        if self.rz and self.strength:  # the r-weighted stress and density of the deviatoric sums
            self._work("tau_w", (3, 3))
            self._work("rho_w")
        self.hoop = np.zeros(n if self.strength else 0)
        self.gradients = s.order == 2 or s.half_step
        if self.gradients:
            self._work("grad_rho", (d,))
            self._work("grad_p", (d,))
            self._work("grad_v", (d, d))
        if s.half_step:
            self._work("rho_h")
            self._work("p_h")
            self._work("v_h", (d,))
            self.acc_dev = np.zeros((n, d))
        # hancock: the inverse moments that correct the gradients of the MUSCL slopes.
        self.minv = np.zeros((n, d, d) if s.half_step else (1, d, d))
        if self.strength:
            for name, shape in (("tau_new", (3, 3)), ("v_half", (d,)), ("v_tc", (d,))):
                self._work(name, shape)
            if self.kernel_switch:
                self._work("x_dev", (d,))
                self.geo_dev = np.zeros((0, self.lists.geo.shape[1]))
        self._no_gradients = Gradients(np.zeros((1, d)), np.zeros((1, d)), np.zeros((1, d, d)))  # never read

    def step(self, dt: float) -> None:
        """The stages in order; each reads the State st (the buffers, ghost rows included)."""
        t0 = time.perf_counter()
        rows, pairs, t0 = self._neighbours(t0)  # ghost rows, pair lists
        st = self.state()
        if self.summation:
            self._summation_density(st, pairs)  # eq D1
            t0 = self.times.add("density", t0)
        self._volumes(st, rows)
        grads, half, t0 = self._gradient_stage(st, pairs, dt, rows, t0)  # eq 21; hancock: t + dt/2
        self._hydrodynamic_stage(st, pairs, dt, grads, half)  # Riemann problems, eq 20
        t0 = self.times.add("hydrodynamic", t0)
        hydrodynamic_update(self.p.n, dt, st, self.rates, self.scheme.conservative_energy, self.rz)  # eq 28
        t0 = self.times.add("update", t0)
        if self.strength:  # section 6.2, at rho~
            self._refresh(st.v, "vector")
            self._refresh(st.rho)
            self._deviatoric_stage(st, pairs, dt, rows)
            t0 = self.times.add("deviatoric", t0)
        end_of_step_update(self.p.n, dt, st, self.rates, self.h_max, self.mt)  # eqs 35, 36, the EOS
        if self.summation:
            volume_smoothing_length(self.p.n, st, self.summed, self.scheme.smoothing_factor, self.h_max,
                                    self.rz)  # eq D2
        self._finish(dt, t0)

    # -- stages ---------------------------------------------------------------------

    def _summation_density(self, st: State, pairs: Pairs) -> None:
        """The gases' rho from the kernel sum (core.density, eq D1), then their P and c, and the
        ghost rows of all three."""
        summation_density(self.p.n, st, pairs, self.summed, self.scheme.kernel, self.rz)
        self.refresh_eos()
        for a in (st.rho, st.p, st.c):
            self._refresh(a)

    def _refresh_group(self, group, kinds) -> None:
        for a, kind in zip(group, kinds):
            self._refresh(a, kind)

    def _gradient_stage(self, st: State, pairs: Pairs, dt: float, rows: int, t0: float):
        """Gradients (eq 21) for the slopes, and with "hancock" the half-step states (and the
        half-step stress without the kernel switch): (Gradients, HalfStep, the time). Order 1
        Euler has neither (placeholders, never read)."""
        s, b, n = self.scheme, self._buf, self.p.n
        grads, half = self._no_gradients, HalfStep(st.rho, st.p, st.v)
        if not self.gradients:
            return grads, half, t0
        grads = Gradients(b["grad_rho"], b["grad_p"], b["grad_v"])
        sph_gradients(n, st, pairs, s.half_step, self.minv, grads)
        self._refresh_group(grads, _GRADIENT_KINDS)
        t0 = self.times.add("gradients", t0)
        if not s.half_step:
            return grads, half, t0
        # The predictions use the plain gradients, the operators of the rates themselves (so
        # a linear wave stays neutral); the slopes use the corrected ones (exact for linear
        # fields, so the states of a smooth flow meet without a jump).
        half = HalfStep(b["rho_h"], b["p_h"], b["v_h"])
        if self.strength:
            tau_w, rho_w = self._weighted(st, st.tau, rows)
            deviator_divergence(n, rho_w, st.vol, pairs, tau_w, self.acc_dev)
            if self.rz:
                hoop_accelerations(n, st.tau, st.rho, st.radius, self.hoop)
                self.acc_dev[:, 0] += self.hoop
            if not self.kernel_switch:
                half_step_stress(n, grads.v, st, self.mt, dt, self.rz, b["tau_new"])
        half_step_states(n, dt, st, grads, self.acc_dev, self.rz, half)
        self._refresh_group(half, _HALF_KINDS)
        correct_gradients(n, self.minv, grads)
        self._refresh_group(grads, _GRADIENT_KINDS)
        return grads, half, self.times.add("gradients", t0)

    def _hydrodynamic_stage(self, st: State, pairs: Pairs, dt: float, grads: Gradients, half: HalfStep) -> None:
        """The pairs' Riemann problems and the rates of eq (20): solved by each end in one walk
        (order 1 Euler, two-shock), or (solved_once) solved once per pair first, into star,
        for both ends."""
        s = self.scheme
        entries = pairs.nbr.shape[0]
        if (self.record_stars or self.once) and self.star.shape[0] < entries:
            self.star = np.empty((entries, self.star.shape[1]))
        if not self.once:
            godunov_rates(self.p.n, st, self.mt, pairs, s, self.rates, self.star)
            return
        solve_pairs = exact_pair_stars if s.riemann == RIEMANN_EXACT else two_shock_pair_stars
        solve_pairs(self.p.n, st, self.mt, pairs, s, dt, grads, half, self.star)
        godunov_rates_from_stars(self.p.n, st, pairs, s, self.rates, self.star)

    def _weighted(self, st: State, tau: np.ndarray, rows: int):
        """The stress and density of the deviatoric force and work sums: in rz r tau and rho r
        (physics.axisymmetric), else tau and rho themselves."""
        if not self.rz:
            return tau, st.rho
        b = self._buf
        r_weighted(rows, st.x, st.rho, st.radius, tau, b["tau_w"], b["rho_w"])
        return b["tau_w"], b["rho_w"]

    def _deviatoric_stage(self, st: State, pairs: Pairs, dt: float, rows: int) -> None:
        """Section 6.2: stress predictor, its forces and work, then the final stress. With
        "hancock" the predictor goes half a step (from L^n, or from L(v~) with the kernel switch),
        returned to the yield surface, at the half-step positions; without the switch it was made
        from the gradients in the gradient stage."""
        s, mt, b, n = self.scheme, self.mt, self._buf, self.p.n
        tau_new = b["tau_new"]
        self._volumes(st, rows)  # with rho~: fixed through the stage
        if self.kernel_switch:
            x_dev = b["x_dev"]
            predicted_positions(n, 0.5 * dt if s.half_step else dt, st.x, st.v, x_dev)  # eq (29)
            self._refresh(x_dev, "position")
            if self.geo_dev.shape[0] < pairs.geo.shape[0]:
                self.geo_dev = np.empty_like(pairs.geo)
            pairs = pairs._replace(geo=self.geo_dev)
            pair_geometry(n, x_dev, st.h, s.deviatoric_kernel, pairs)  # eq (30)
            if s.half_step:
                stress_predictor(n, st, pairs, mt, 0.5 * dt, self.rz, tau_new)
                return_predictor(n, st, mt, 0.5 * dt, tau_new)
        if not s.half_step:
            stress_predictor(n, st, pairs, mt, dt, self.rz, tau_new)
        self._refresh(tau_new, "deviator")
        tau_w, rho_w = self._weighted(st, tau_new, rows)
        if self.rz:
            hoop_accelerations(n, tau_new, st.rho, st.radius, self.hoop)
        work = StressWork(tau_new, tau_w, rho_w, self.hoop, b["v_half"], b["v_tc"])
        deviatoric_acceleration(n, st, pairs, work, dt, s.conservative_energy, self.rates.v_old)
        self._refresh(st.v, "vector")
        self._refresh(work.v_half, "vector")
        self._refresh(work.v_tc, "vector")
        work_and_stress_corrector(n, st, pairs, mt, work, dt, tau_new if s.half_step else st.tau, self.rz)
