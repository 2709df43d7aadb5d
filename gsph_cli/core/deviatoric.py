"""The deviatoric stage: stress from the strain rate, its forces and work (eqs 29-35).

Runs only when some material has strength; particles without strength keep a zero
deviator. Density is held at the hydrodynamic value rho~ (the stage is at constant
volume). Both the force and the work use the same pairs, kernel gradients and
volumes, so the stage conserves momentum and, with the time-centred velocity in
the work term, total energy to round-off.

Four gathers, each fused with the per-particle update that follows it, in three walks
of the lists: stress predictor; force and velocity update; work and energy update with
the stress corrector (both read only velocities final after the force, so one walk
gathers both). The pair
geometry (dW/dr and n_ij, columns GEO_DWDR and GEO_N + a; the stage never reads r_ij) comes
from the neighbour search, or from the predicted positions of eq (29) when the deviatoric
kernel differs.
"""

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from gsph_cli.core.hydro import store_velocity_gradient, velocity_gradient, velocity_gradient_terms
from gsph_cli.core.neighbours import GEO_DWDR, GEO_N
from gsph_cli.core.state import BLOCK
from gsph_cli.physics.axisymmetric import hoop_strain_rate, hoop_stress_acceleration, radius_of
from gsph_cli.physics.plasticity import plastic_return
from gsph_cli.physics.strength import deviatoric_stress_rate, stress_update


class StressWork(NamedTuple):
    """The work arrays of the stage (rows with ghosts): the predicted stress tau~, the stress and
    density of the force and work sums (rz: r tau~ and rho r, r_weighted; planar: tau~ and rho
    themselves), the hoop acceleration (rz; zeros otherwise), the velocity of the work term and
    the time-centred velocity of the stress corrector."""

    tau_new: np.ndarray
    tau_w: np.ndarray
    rho_w: np.ndarray
    hoop: np.ndarray
    v_half: np.ndarray
    v_tc: np.ndarray


@njit(cache=True, parallel=True)
def volumes(rows, m, rho, vol):
    """V_j = m_j / rho_j, once per row (ghosts included) instead of once per pair."""
    for j in prange(rows):
        vol[j] = m[j] / rho[j]


@njit(cache=True, parallel=True)
def areas(rows, m, rho, x, h, radius, vol):
    """rz: radius_j = |r_j| floored (physics.axisymmetric) and the planar area A_j = m_j / (rho_j
    radius_j), the V_j of the (r, z) sums, once per row (ghosts included)."""
    for j in prange(rows):
        radius[j] = radius_of(x[j, 0], h[j])
        vol[j] = m[j] / (rho[j] * radius[j])


@njit(cache=True, parallel=True)
def r_weighted(rows, x, rho, radius, tau, tau_w, rho_w):
    """rz: tau_w = r tau (signed r: a ghost across the axis carries -r) and rho_w = rho radius,
    the stress and the density of the r-weighted planar force and work sums."""
    for j in prange(rows):
        rho_w[j] = rho[j] * radius[j]
        for a in range(3):
            for b in range(3):
                tau_w[j, a, b] = x[j, 0] * tau[j, a, b]


@njit(cache=True, parallel=True)
def hoop_accelerations(n, tau, rho, radius, out):
    """rz: -tau_tt / (rho r), the hoop term of the deviatoric force along r."""
    for i in prange(n):
        out[i] = hoop_stress_acceleration(tau[i, 2, 2], rho[i], radius[i])


@njit(cache=True, parallel=True)
def stress_predictor(n, st, pr, mt, dt, rz, tau_new):
    """tau~ = tau^n + dt tau_dot(tau^n, L(v~)), eqs (31)-(32); zero without strength. In rz, L
    has the hoop strain rate v_r / r as L_tt."""
    v = st.v
    vol = st.vol
    mat = st.mat
    tau = st.tau
    radius = st.radius
    shear_modulus = mt.shear_modulus
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    for blk in prange((n + BLOCK - 1) // BLOCK):
        L = np.empty((3, 3))
        tau_dot = np.empty((3, 3))
        eps_dot = np.empty((3, 3))
        omega = np.empty((3, 3))
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            G = shear_modulus[mat[i]]
            if G > 0.0:
                velocity_gradient(i, v, vol, first, count, nbr, geo, L)
                if rz:
                    L[2, 2] = hoop_strain_rate(v[i, 0], radius[i])
                deviatoric_stress_rate(L, tau[i], G, eps_dot, omega, tau_dot)
                stress_update(tau[i], tau_dot, dt, tau_new[i])
            else:
                for a in range(3):
                    for b in range(3):
                        tau_new[i, a, b] = 0.0


@njit(cache=True, parallel=True)
def half_step_stress(n, grad_v, st, mt, dt, rz, tau_half):
    """time_integration = "hancock": the stress of the deviatoric force, predicted to t + dt/2,
    tau_h = tau^n + (dt/2) tau_dot(tau^n, L^n) (eqs 31-32 over half a step) and returned to the
    yield surface of eps_p^n (a trial return: eps_p is not changed). L^n is the velocity gradient
    of the hydrodynamic stage's gradients (eq 21 on the same pairs and volumes, uncorrected like
    the corrector's), so no gather."""
    v = st.v
    mat = st.mat
    eps_p = st.eps_p
    tau = st.tau
    radius = st.radius
    shear_modulus = mt.shear_modulus
    w_p = st.w_p
    strength = mt.strength
    strength_par = mt.strength_par
    d = grad_v.shape[1]
    for blk in prange((n + BLOCK - 1) // BLOCK):
        L = np.zeros((3, 3))
        tau_dot = np.empty((3, 3))
        eps_dot = np.empty((3, 3))
        omega = np.empty((3, 3))
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            k = mat[i]
            G = shear_modulus[k]
            if G > 0.0:
                for a in range(d):
                    for b in range(d):
                        L[a, b] = grad_v[i, a, b]
                if rz:
                    L[2, 2] = hoop_strain_rate(v[i, 0], radius[i])
                deviatoric_stress_rate(L, tau[i], G, eps_dot, omega, tau_dot)
                stress_update(tau[i], tau_dot, 0.5 * dt, tau_half[i])
                trial_return(tau_half[i], strength[k], strength_par[k], G, eps_p[i], w_p[i], 0.5 * dt)
            else:
                for a in range(3):
                    for b in range(3):
                        tau_half[i, a, b] = 0.0


@njit(cache=True, inline="always")
def trial_return(tau, strength, strength_par, G, eps_p, w_p, dt):
    """Return of a predicted stress onto the current yield surface (the strength kind's return
    map over the prediction's interval dt), eps_p and w_p unchanged (the work is not booked:
    rho = 1)."""
    plastic_return(strength, strength_par, G, tau, eps_p, w_p, 1.0, dt)


@njit(cache=True, parallel=True)
def return_predictor(n, st, mt, dt, tau_half):
    """trial_return of every particle's stress predicted over dt (the kernel-switch path of
    "hancock")."""
    mat = st.mat
    eps_p = st.eps_p
    w_p = st.w_p
    shear_modulus = mt.shear_modulus
    strength = mt.strength
    strength_par = mt.strength_par
    for i in prange(n):
        k = mat[i]
        if shear_modulus[k] > 0.0:
            trial_return(tau_half[i], strength[k], strength_par[k], shear_modulus[k], eps_p[i], w_p[i], dt)


@njit(cache=True, parallel=True)
def deviator_divergence(n, rho, vol, pr, tau, acc):
    """acc_i = (1/rho_i) sum_j V_j (tau_j - tau_i) . grad_i W_ij: div tau / rho at t (eq 21's
    gradient form), the deviatoric part of the half-step velocity of "hancock"."""
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    d = acc.shape[1]
    for i in prange(n):
        s0 = s1 = s2 = 0.0
        for k in range(first[i], first[i] + count[i]):
            j = nbr[k]
            w = vol[j] * geo[k, GEO_DWDR]
            g0 = geo[k, GEO_N] * w
            s0 += (tau[j, 0, 0] - tau[i, 0, 0]) * g0
            if d > 1:
                g1 = geo[k, GEO_N + 1] * w
                s0 += (tau[j, 0, 1] - tau[i, 0, 1]) * g1
                s1 += (tau[j, 1, 0] - tau[i, 1, 0]) * g0 + (tau[j, 1, 1] - tau[i, 1, 1]) * g1
            if d > 2:
                g2 = geo[k, GEO_N + 2] * w
                s0 += (tau[j, 0, 2] - tau[i, 0, 2]) * g2
                s1 += (tau[j, 1, 2] - tau[i, 1, 2]) * g2
                s2 += ((tau[j, 2, 0] - tau[i, 2, 0]) * g0 + (tau[j, 2, 1] - tau[i, 2, 1]) * g1
                       + (tau[j, 2, 2] - tau[i, 2, 2]) * g2)
        acc[i, 0] = s0 / rho[i]
        if d > 1:
            acc[i, 1] = s1 / rho[i]
        if d > 2:
            acc[i, 2] = s2 / rho[i]


@njit(cache=True, parallel=True)
def deviatoric_acceleration(n, st, pr, sw, dt, conservative_energy, v_old):
    """a'_i = (1/rho_i) sum_j V_j (tau_i + tau_j) . grad_i W_ij, eq (33) with the factor 2
    the printed tau_av form lacks; then v^{n+1} = v~ + dt a' (eq 34), v_half = the velocity
    of the work term: (v~ + v^{n+1}) / 2, or v~ with the literal energy update, and
    v_tc = (v^n + v^{n+1}) / 2 for the stress corrector. In rz, rho and tau are r-weighted
    (r_weighted) and hoop[i] (hoop_accelerations) adds along r; zeros otherwise."""
    v = st.v
    vol = st.vol
    rho = sw.rho_w
    tau = sw.tau_w
    hoop = sw.hoop
    v_half = sw.v_half
    v_tc = sw.v_tc
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    d = v.shape[1]
    for i in prange(n):
        # Written out per dimension, with tau_i in registers (as velocity_gradient).
        ti00, ti01, ti02 = tau[i, 0, 0], tau[i, 0, 1], tau[i, 0, 2]
        ti10, ti11, ti12 = tau[i, 1, 0], tau[i, 1, 1], tau[i, 1, 2]
        ti20, ti21, ti22 = tau[i, 2, 0], tau[i, 2, 1], tau[i, 2, 2]
        s0 = s1 = s2 = 0.0
        for k in range(first[i], first[i] + count[i]):
            j = nbr[k]
            w = vol[j] * geo[k, GEO_DWDR]
            g0 = geo[k, GEO_N] * w
            s0 += (ti00 + tau[j, 0, 0]) * g0
            if d > 1:
                g1 = geo[k, GEO_N + 1] * w
                s0 += (ti01 + tau[j, 0, 1]) * g1
                s1 += (ti10 + tau[j, 1, 0]) * g0
                s1 += (ti11 + tau[j, 1, 1]) * g1
            if d > 2:
                g2 = geo[k, GEO_N + 2] * w
                s0 += (ti02 + tau[j, 0, 2]) * g2
                s1 += (ti12 + tau[j, 1, 2]) * g2
                s2 += (ti20 + tau[j, 2, 0]) * g0
                s2 += (ti21 + tau[j, 2, 1]) * g1
                s2 += (ti22 + tau[j, 2, 2]) * g2
        s = (s0 + hoop[i] * rho[i], s1, s2)
        for a in range(d):
            v_tilde = v[i, a]
            v[i, a] = v_tilde + dt * (s[a] / rho[i])
            v_half[i, a] = 0.5 * (v_tilde + v[i, a]) if conservative_energy else v_tilde
            v_tc[i, a] = 0.5 * (v_old[i, a] + v[i, a])


@njit(cache=True, inline="always")
def work_and_velocity_gradient(i, v_half, v_tc, vol, first, count, nbr, geo, tau, L):
    """Two gathers in one walk of i's list: returns sum_j V_j (v_i - v_j) . tau_av . grad_i W_ij,
    -rho_i de'_i/dt of eq (33) with the work velocity v_half, in the form that balances the force
    pair by pair with the full relative velocity (the printed form projects it on n_ij and loses
    the shear work); and L(v_tc) into L (velocity_gradient, eq 21) for the stress corrector.
    One walk instead of two: the corrector 0.89x (67.3 -> 59.8 ms, old and new alternated, best of
    10, 77k bar at h = 2 dx, one thread on a loaded host)."""
    d = v_half.shape[1]
    # Written out per dimension, terms in the order a, then b, tau_i in registers.
    ti00, ti01, ti02 = tau[i, 0, 0], tau[i, 0, 1], tau[i, 0, 2]
    ti10, ti11, ti12 = tau[i, 1, 0], tau[i, 1, 1], tau[i, 1, 2]
    ti20, ti21, ti22 = tau[i, 2, 0], tau[i, 2, 1], tau[i, 2, 2]
    s = 0.0
    l = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for k in range(first[i], first[i] + count[i]):
        j = nbr[k]
        w = vol[j] * geo[k, GEO_DWDR]
        g0 = geo[k, GEO_N] * w
        g1 = geo[k, GEO_N + 1] * w if d > 1 else 0.0
        g2 = geo[k, GEO_N + 2] * w if d > 2 else 0.0
        dv = v_half[i, 0] - v_half[j, 0]
        s += dv * 0.5 * (ti00 + tau[j, 0, 0]) * g0
        if d > 1:
            s += dv * 0.5 * (ti01 + tau[j, 0, 1]) * g1
        if d > 2:
            s += dv * 0.5 * (ti02 + tau[j, 0, 2]) * g2
        if d > 1:
            dv = v_half[i, 1] - v_half[j, 1]
            s += dv * 0.5 * (ti10 + tau[j, 1, 0]) * g0
            s += dv * 0.5 * (ti11 + tau[j, 1, 1]) * g1
            if d > 2:
                s += dv * 0.5 * (ti12 + tau[j, 1, 2]) * g2
        if d > 2:
            dv = v_half[i, 2] - v_half[j, 2]
            s += dv * 0.5 * (ti20 + tau[j, 2, 0]) * g0
            s += dv * 0.5 * (ti21 + tau[j, 2, 1]) * g1
            s += dv * 0.5 * (ti22 + tau[j, 2, 2]) * g2
        dv1 = v_tc[j, 1] - v_tc[i, 1] if d > 1 else 0.0
        dv2 = v_tc[j, 2] - v_tc[i, 2] if d > 2 else 0.0
        l = velocity_gradient_terms(l, v_tc[j, 0] - v_tc[i, 0], dv1, dv2, g0, g1, g2, d)
    store_velocity_gradient(l, L)
    return s


@njit(cache=True, parallel=True)
def work_and_stress_corrector(n, st, pr, mt, sw, dt, tau_spin, rz):
    """Two gathers in one walk of each list (work_and_velocity_gradient): e^{n+1} = e~ + dt de'/dt with
    the work of tau~ (eqs 33, 34); and tau^{n+1} = tau^n + dt tau_dot(tau_spin, L(v_tc)) with
    the time-centred velocity, then the return onto the yield surface of the material's
    strength kind (section 6.2, after eq 34: von Mises onto Y = Y0 + H eps_p). tau_spin, the
    stress of the Jaumann terms, is tau^n itself (the paper) or the half-step stress
    (time-centred, "hancock"). The work reads tau~ only, so tau is updated in place. w_p
    accumulates the plastic work of the returns (the strength kind's return map), w_dev
    the work put into e here (the energy budget's split by stage). In rz
    the work sums the r-weighted tau_w over rho_w and adds the hoop work -hoop v_r, and L has
    L_tt = v_r / r; planar runs pass tau_w = tau_new, rho_w = rho and zero hoop."""
    v_half = sw.v_half
    v_tc = sw.v_tc
    rho_w = sw.rho_w
    tau_w = sw.tau_w
    hoop = sw.hoop
    rho = st.rho
    vol = st.vol
    e = st.e
    mat = st.mat
    radius = st.radius
    tau = st.tau
    eps_p = st.eps_p
    w_p = st.w_p
    w_dev = st.w_dev
    shear_modulus = mt.shear_modulus
    strength = mt.strength
    strength_par = mt.strength_par
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    for blk in prange((n + BLOCK - 1) // BLOCK):
        L = np.empty((3, 3))
        tau_dot = np.empty((3, 3))
        eps_dot = np.empty((3, 3))
        omega = np.empty((3, 3))
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            work = work_and_velocity_gradient(i, v_half, v_tc, vol, first, count, nbr, geo, tau_w, L)
            de = dt * (-work / rho_w[i] - hoop[i] * v_half[i, 0])
            e[i] += de
            w_dev[i] += de
            k = mat[i]
            G = shear_modulus[k]
            if G > 0.0:
                if rz:
                    L[2, 2] = hoop_strain_rate(v_tc[i, 0], radius[i])
                deviatoric_stress_rate(L, tau_spin[i], G, eps_dot, omega, tau_dot)
                stress_update(tau[i], tau_dot, dt, tau[i])
                d_eps_p, w = plastic_return(strength[k], strength_par[k], G, tau[i], eps_p[i], w_p[i], rho[i], dt)
                eps_p[i] += d_eps_p
                w_p[i] += w
