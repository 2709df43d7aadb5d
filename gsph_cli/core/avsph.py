"""The AVSPH baseline: standard SPH with Monaghan's artificial viscosity.

The paper's comparison scheme (section 7): the same continuity density, EOS,
strength model (Jaumann rate, von Mises), boundaries and neighbour search as GSPH,
with the momentum and energy equations of standard SPH,

    dv_i/dt = sum_j m_j (sigma_i / rho_i^2 + sigma_j / rho_j^2 - Pi_ij I) . grad_i W_ij
    de_i/dt = -sum_j m_j v_ij . (sigma_i / rho_i^2 - Pi_ij I / 2) . grad_i W_ij

(sigma = -P I + tau). The energy equation takes the particle's own stress: summed over
a pair it is the momentum equation's work, so momentum and total energy are conserved
semi-discretely. (The form with (sigma_i + sigma_j) / 2 conserves too, but drives a cold
particle next to a hot one to negative energy: its neighbour's pressure works against
it.) It is the first law de = (P / rho^2) drho + tau : de / rho of the continuity
density only where a particle's neighbours have its density: the continuity equation
weighs v_ij by V_j = m_j / rho_j, the energy by m_j / rho_i, so across a density jump
(4:1 measured) de/dt and (P / rho^2) drho/dt differ by up to the size of either, a
spurious heating or cooling at contacts, with total energy still conserved. (The
continuity sum_j m_j v_ij . grad W would pair with it, but the paper's comparison keeps
GSPH's continuity.) Monaghan's viscosity

    Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij  if v_ij . x_ij < 0, else 0,
    mu_ij = h_ij v_ij . x_ij / (r_ij^2 + 0.01 h_ij^2)

(bars: pair means), and the integrator its users use: the predictor-corrector of
Monaghan (1989), second order in time, two evaluations of the rates per step, on
the neighbour lists of the step's start.

Axisymmetric (r, z), case.geometry = "rz" (physics.axisymmetric; the decomposition of
Petschek & Libersky 1993 and Omang, Boerve & Trulsen 2006): masses are per radian,
m = rho r A, the planar sums run over the planar density eta = rho r (Brookshaw's planar-
density SPH), and the cylindrical divergence of the stress is the planar one of r sigma
over rho r, less the hoop stress along r. The symmetric form is the one with the pair's
product eta_i eta_j, m_j (r_i sigma_i + r_j sigma_j) / (eta_i eta_j) = A_j (r_i sigma_i +
r_j sigma_j) / eta_i, so that its planar sum is of r sigma, a field linear and odd across
the axis (the mirror): the form with r sigma / eta^2 per particle sums sigma sign(r) / rho,
which jumps at the axis (measured: tau off by 20% on the first ring under a uniform radial
strain rate). With A_j = m_j / (rho_j r_j) the planar area, sigma_tt = tau_tt - P the hoop
stress and rbar_ij the pair's mean |r|:

    drho_i/dt = rho_i sum_j A_j v_ij . grad_i W_ij - rho_i v_r,i / r_i
    dv_i/dt   = sum_j m_j [(r_i sigma_i + r_j sigma_j) / (eta_i eta_j) - Pi_ij rbar_ij / (r_i r_j) I]
                    . grad_i W_ij - sigma_tt,i / (rho_i r_i) e_r
    de_i/dt   = -sum_j m_j v_ij . [r_i sigma_i / (eta_i eta_j) - Pi_ij rbar_ij / (2 r_i r_j) I] . grad_i W_ij
                + sigma_tt,i v_r,i / (rho_i r_i)

(r signed in r sigma: a ghost across the axis carries -r, as GSPH's r_weighted). The pair
force is antisymmetric and the energy equation is its work, and the hoop work balances the
hoop force's power particle by particle: z-momentum and total energy are conserved semi-
discretely to round-off away from the axis (in a step, energy to the predictor-corrector's
O(dt^2), as in planar runs). Unlike the planar form, the pair work is (sigma_i / rho_i) : L
of the continuity's own sum, so without viscosity de/dt = (P / rho^2) drho/dt + tau : eps_dot
/ rho particle by particle at any density. The viscous pressure rho_i rho_j Pi_ij takes the
positive weight rbar_ij (physics.axisymmetric.pair_dissipation_radius, as GSPH's dissipation),
so a pair with a ghost across the axis heats; such pairs have no real partner, so near the
axis z-momentum and energy are kept only to the mirror's residual. Pi is a pair quantity and
has no hoop counterpart: a uniform compression, where Pi is uniform and non-zero, feels its
r-weighted pair force along r. The Jaumann rate takes L_tt = v_r / r (the hoop strain rate)
and evolves tau_tt; the return is the material's, on the full 3x3 deviator. h follows the
planar density (h eta^(1/d) constant): the hoop compression does not close the meridian-
plane spacing.
"""

import time
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from gsph_cli.core.hydro import velocity_gradient
from gsph_cli.core.integrate import update_pressure
from gsph_cli.core.neighbours import GEO_DWDR, GEO_N, pair_geometry
from gsph_cli.core.state import BLOCK
from gsph_cli.core.stepper import Stepper
from gsph_cli.physics.axisymmetric import (hoop_density_rate, hoop_pressure_acceleration, hoop_strain_rate,
                                           hoop_stress_acceleration, pair_dissipation_radius, planar_density,
                                           radius_of)
from gsph_cli.physics.plasticity import plastic_return
from gsph_cli.physics.strength import deviatoric_stress_rate


class Start(NamedTuple):
    """The evolved state at the step's start (real rows): the predictor-corrector's base."""

    x: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    e: np.ndarray
    tau: np.ndarray


@njit(cache=True, inline="always")
def monaghan_viscosity(v_dot_x, r, h_ij, c_ij, rho_ij, alpha, beta):
    """Pi_ij of Monaghan & Gingold: acts only on approaching pairs."""
    if v_dot_x >= 0.0:
        return 0.0
    mu = h_ij * v_dot_x / (r * r + 0.01 * h_ij * h_ij)
    return (-alpha * c_ij * mu + beta * mu * mu) / rho_ij


@njit(cache=True, parallel=True)
def avsph_rates(n, st, pr, mt, alpha, beta, strength, rates, dtau_dt, rz):
    """Continuity (eq 10), the SPH momentum and energy equations with Monaghan's viscosity,
    and the Jaumann stress rate (eq 31) from the SPH velocity gradient (eq 21); in rz with the
    r-weights and hoop terms of the module docstring (vol: the planar areas)."""
    x = st.x
    v = st.v
    rho = st.rho
    p = st.p
    c = st.c
    m = st.m
    h = st.h
    tau = st.tau
    vol = st.vol
    radius = st.radius
    mat = st.mat
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    drho_dt = rates.drho_dt
    acc = rates.acc
    de_dt = rates.de_dt
    shear_modulus = mt.shear_modulus
    d = v.shape[1]
    for blk in prange((n + BLOCK - 1) // BLOCK):
        L = np.zeros((3, 3))
        eps = np.zeros((3, 3))
        omega = np.zeros((3, 3))
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            si = 1.0 / (rho[i] * rho[i])  # the weight of sigma_i in the pair force; rz: per pair
            eta_i = planar_density(rho[i], radius[i]) if rz else rho[i]
            div = 0.0
            work = 0.0
            a0 = a1 = a2 = 0.0
            for k in range(first[i], first[i] + count[i]):
                j = nbr[k]
                dwdr = geo[k, GEO_DWDR]
                r = geo[k, GEO_N + d]
                n0 = geo[k, GEO_N]
                w0 = v[i, 0] - v[j, 0]  # v_ij
                n1 = n2 = w1 = w2 = 0.0
                if d > 1:
                    n1 = geo[k, GEO_N + 1]
                    w1 = v[i, 1] - v[j, 1]
                if d > 2:
                    n2 = geo[k, GEO_N + 2]
                    w2 = v[i, 2] - v[j, 2]
                g0, g1, g2 = n0 * dwdr, n1 * dwdr, n2 * dwdr  # grad_i W_ij
                vn = w0 * n0 + w1 * n1 + w2 * n2
                vg = vn * dwdr  # v_ij . grad_i W_ij
                vx = vn * r  # v_ij . x_ij
                sj = 1.0 / (rho[j] * rho[j])
                pi = monaghan_viscosity(vx, r, 0.5 * (h[i] + h[j]), 0.5 * (c[i] + c[j]), 0.5 * (rho[i] + rho[j]),
                                        alpha, beta)
                if rz:  # r_i / (eta_i eta_j), r_j / (eta_i eta_j), and Pi rbar_ij / (r_i r_j)
                    f = 1.0 / (eta_i * planar_density(rho[j], radius[j]))
                    si = x[i, 0] * f
                    sj = x[j, 0] * f
                    pi *= pair_dissipation_radius(radius[i], radius[j]) / (radius[i] * radius[j])
                iso = p[i] * si + p[j] * sj + pi
                f0, f1, f2 = -iso * g0, -iso * g1, -iso * g2  # S_ij . grad_i W_ij, S = sigma/rho^2 - Pi I
                own = -(p[i] * si + 0.5 * pi) * vg  # v_ij . (sigma_i/rho_i^2 - Pi/2 I) . grad_i W_ij
                if strength:
                    g = (g0, g1, g2)
                    w = (w0, w1, w2)
                    for q in range(d):
                        t = 0.0  # ((tau_i si + tau_j sj) . grad_i W)_q
                        for s in range(d):
                            t += (tau[i, q, s] * si + tau[j, q, s] * sj) * g[s]
                            own += w[q] * tau[i, q, s] * si * g[s]
                        if q == 0:
                            f0 += t
                        elif q == 1:
                            f1 += t
                        else:
                            f2 += t
                div += vol[j] * vg
                a0 += m[j] * f0
                a1 += m[j] * f1
                a2 += m[j] * f2
                work += m[j] * own
            drho_dt[i] = rho[i] * div
            de_dt[i] = -work
            if rz:  # the hoop terms: -rho v_r / r, -sigma_tt / (rho r) along r and its work
                a_hoop = hoop_pressure_acceleration(p[i], rho[i], radius[i])
                if strength:
                    a_hoop += hoop_stress_acceleration(tau[i, 2, 2], rho[i], radius[i])
                a0 += a_hoop
                drho_dt[i] += hoop_density_rate(rho[i], v[i, 0], radius[i])
                de_dt[i] -= a_hoop * v[i, 0]
            acc[i, 0] = a0
            if d > 1:
                acc[i, 1] = a1
            if d > 2:
                acc[i, 2] = a2
            G = shear_modulus[mat[i]]
            if strength and G > 0.0:
                velocity_gradient(i, v, vol, first, count, nbr, geo, L)
                if rz:
                    L[2, 2] = hoop_strain_rate(v[i, 0], radius[i])
                deviatoric_stress_rate(L, tau[i], G, eps, omega, dtau_dt[i])
            else:
                for q in range(3):
                    for s in range(3):
                        dtau_dt[i, q, s] = 0.0


@njit(cache=True, parallel=True)
def advance(n, dt, s0, dx, rates, dtau, st):
    """state = state0 + dt * rate, for every evolved field (the predictor and corrector
    half steps; dx is the velocity that moves the positions)."""
    x = st.x
    v = st.v
    rho = st.rho
    e = st.e
    tau = st.tau
    dv = rates.acc
    drho = rates.drho_dt
    de = rates.de_dt
    x0 = s0.x
    v0 = s0.v
    rho0 = s0.rho
    e0 = s0.e
    tau0 = s0.tau
    d = x.shape[1]
    for i in prange(n):
        for q in range(d):
            x[i, q] = x0[i, q] + dt * dx[i, q]
            v[i, q] = v0[i, q] + dt * dv[i, q]
        rho[i] = rho0[i] + dt * drho[i]
        e[i] = e0[i] + dt * de[i]
        for q in range(3):
            for s in range(3):
                tau[i, q, s] = tau0[i, q, s] + dt * dtau[i, q, s]


@njit(cache=True, inline="always")
def smoothing_density(rho, x, h, rz):
    """The density h follows (h rho^(1/d) constant, the integral of eq 36): rho, or in rz the
    planar density rho r (the meridian-plane spacing)."""
    return planar_density(rho, radius_of(x[0], h)) if rz else rho


@njit(cache=True, parallel=True)
def extrapolate_and_yield(n, s0, st, h_max, mt, dt, rz):
    """End of the predictor-corrector step: state^{n+1} = 2 state^{n+1/2} - state^n; h follows
    the density (smoothing_density), capped; the return of the material's strength kind over
    the step dt."""
    x = st.x
    v = st.v
    rho = st.rho
    e = st.e
    tau = st.tau
    h = st.h
    mat = st.mat
    eps_p = st.eps_p
    w_p = st.w_p
    shear_modulus = mt.shear_modulus
    strength = mt.strength
    strength_par = mt.strength_par
    x0 = s0.x
    v0 = s0.v
    rho0 = s0.rho
    e0 = s0.e
    tau0 = s0.tau
    d = x.shape[1]
    for i in prange(n):
        for q in range(d):
            x[i, q] = 2.0 * x[i, q] - x0[i, q]
            v[i, q] = 2.0 * v[i, q] - v0[i, q]
        rho_new = 2.0 * rho[i] - rho0[i]
        eta0 = smoothing_density(rho0[i], x0[i], h[i], rz)
        h[i] = min(h[i] * (eta0 / smoothing_density(rho_new, x[i], h[i], rz)) ** (1.0 / d), h_max[i])
        rho[i] = rho_new
        e[i] = 2.0 * e[i] - e0[i]
        for q in range(3):
            for s in range(3):
                tau[i, q, s] = 2.0 * tau[i, q, s] - tau0[i, q, s]
        k = mat[i]
        if shear_modulus[k] > 0.0:
            d_eps_p, w = plastic_return(strength[k], strength_par[k], shear_modulus[k], tau[i], eps_p[i], w_p[i],
                                        rho[i], dt)
            eps_p[i] += d_eps_p
            w_p[i] += w


_STATE_KINDS = (("v", "vector"), ("rho", "scalar"), ("p", "scalar"), ("c", "scalar"), ("tau", "deviator"))


class ArtificialViscosityStepper(Stepper):
    """Advances Particles by one predictor-corrector step of AVSPH (see the module docstring).

    A sibling of the GSPH stepper on the same base (buffers, ghosts, neighbour search, dt
    vote); its rates keep the meaning the time-step vote reads (v^n, and the last density
    rate)."""

    def __init__(self, particles, materials, scheme, boundaries=None, alpha=1.0, beta=1.0, reorder=True):
        self.alpha, self.beta = float(alpha), float(beta)
        super().__init__(particles, materials, scheme, boundaries, reorder)

    def _allocate(self, n: int, d: int) -> None:
        self.start = Start(np.zeros((n, d)), np.zeros((n, d)), np.zeros(n), np.zeros(n), np.zeros((n, 3, 3)))
        self.dtau_dt = np.zeros((n, 3, 3))

    def _rates(self, st, pairs, rows) -> None:
        self._volumes(st, rows)
        avsph_rates(self.p.n, st, pairs, self.mt, self.alpha, self.beta, self.strength, self.rates, self.dtau_dt,
                    self.rz)

    def _refresh_state(self) -> None:
        for name, kind in _STATE_KINDS:
            self._refresh(self._buf[name], kind)

    def step(self, dt: float) -> None:
        t0 = time.perf_counter()
        rows, pairs, t0 = self._neighbours(t0)
        st, s0, n = self.state(), self.start, self.p.n
        for a, field in zip(s0, (st.x, st.v, st.rho, st.e, st.tau)):
            a[:] = field[:n]
        self.rates.v_old[:] = s0.v
        # Predictor: half a step with the rates at n.
        self._rates(st, pairs, rows)
        advance(n, 0.5 * dt, s0, s0.v, self.rates, self.dtau_dt, st)
        update_pressure(n, st, self.mt)
        self._refresh(st.x, "position")
        self._refresh_state()
        pair_geometry(n, st.x, st.h, self.scheme.kernel, pairs)  # the same pairs, moved
        # Corrector: the rates at the predicted state take the half step again from n ...
        self._rates(st, pairs, rows)
        advance(n, 0.5 * dt, s0, st.v, self.rates, self.dtau_dt, st)
        # ... and the step ends at twice the half step.
        extrapolate_and_yield(n, s0, st, self.h_max, self.mt, dt, self.rz)
        update_pressure(n, st, self.mt)
        t0 = self.times.add("avsph", t0)
        self._finish(dt, t0)
