"""Per-particle updates of one time step: eqs (28), (29), (34), (35), (36) and the CFL step."""

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from gsph_cli.core.state import BLOCK
from gsph_cli.physics.axisymmetric import hoop_density_rate
from gsph_cli.physics.eos import eos_pressure, eos_sound_speed
from gsph_cli.physics.strength import longitudinal_wave_speed


class Rates(NamedTuple):
    """The rates of a step and v^n, per real particle; the rate limit of the next step's dt
    (timestep.time_step_votes) reads the last step's."""

    acc: np.ndarray  # (n, d)
    drho_dt: np.ndarray
    de_dt: np.ndarray
    dh_dt: np.ndarray
    v_old: np.ndarray  # (n, d): v^n


@njit(cache=True, inline="always")
def cfl_limit(i, h, c, v, rho, mat, shear_modulus, cfl):
    """CFL * h_i / (c_i + |v_i|) for one particle, with c the longitudinal wave speed
    sqrt(c^2 + 4G / (3 rho)) for a material with strength; inf without a signal speed."""
    speed2 = 0.0
    for a in range(v.shape[1]):
        speed2 += v[i, a] * v[i, a]
    signal = longitudinal_wave_speed(rho[i], c[i], shear_modulus[mat[i]]) + math.sqrt(speed2)
    return cfl * h[i] / signal if signal > 0.0 else math.inf


@njit(cache=True, parallel=True)
def cfl_time_step(n, st, mt, cfl):
    """(dt, i): dt = min_i cfl_limit(i), the CFL step, and the first particle that sets it
    (-1 if none has a signal speed)."""
    h = st.h
    c = st.c
    v = st.v
    rho = st.rho
    mat = st.mat
    shear_modulus = mt.shear_modulus
    blocks = (n + BLOCK - 1) // BLOCK
    best = np.full(blocks, math.inf)
    who = np.full(blocks, -1)
    for blk in prange(blocks):
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            limit = cfl_limit(i, h, c, v, rho, mat, shear_modulus, cfl)
            if smaller(limit, best[blk]):
                best[blk] = limit
                who[blk] = i
    return first_minimum(best, who)


@njit(cache=True, inline="always")
def smaller(a, b):
    """a replaces the running minimum b: a < b, or a is NaN (a NaN bound wins, so that a
    spoiled state shows as a NaN step) unless b is NaN already."""
    return (a < b or a != a) and b == b


@njit(cache=True)
def first_minimum(best, who):
    """(value, index) of the smallest of the per-block minima, the first block on a tie."""
    dt, i = math.inf, -1
    for b in range(best.shape[0]):
        if smaller(best[b], dt):
            dt, i = best[b], who[b]
    return dt, i


@njit(cache=True, inline="always")
def smoothing_length_rate(h, rho, drho_dt, d):
    """dh/dt = -h drho/dt / (rho d), eq (36)."""
    return -h * drho_dt / (rho * d)


@njit(cache=True, parallel=True)
def hydrodynamic_update(n, dt, st, rates, conservative_energy, rz):
    """v~ = v + dt a, e~ = e + dt de/dt, rho~ = rho + dt drho/dt, eq (28); dh/dt from eq (36)
    at the state n (h itself moves with the positions at the end of the step); v_old keeps
    v^n for the time-centred velocities.

    With conservative_energy the energy rate is taken with the time-centred
    velocity (v^n + v~)/2 instead of v^n. For eq (20) that changes de/dt by exactly
    -(dt/2)|a|^2, which makes the step conserve total energy to round-off.

    In rz, h follows the planar (meridian-plane) compression: the hoop part of drho/dt is
    taken out (the in-plane spacing does not feel it)."""
    v = st.v
    e = st.e
    rho = st.rho
    h = st.h
    radius = st.radius
    acc = rates.acc
    de_dt = rates.de_dt
    drho_dt = rates.drho_dt
    dh_dt = rates.dh_dt
    v_old = rates.v_old
    d = v.shape[1]
    for i in prange(n):
        a2 = 0.0
        for a in range(d):
            v_old[i, a] = v[i, a]
            v[i, a] += dt * acc[i, a]
            a2 += acc[i, a] * acc[i, a]
        de = de_dt[i]
        if conservative_energy:
            de -= 0.5 * dt * a2
        e[i] += dt * de
        if rz:
            dh_dt[i] = smoothing_length_rate(h[i], rho[i], drho_dt[i] - hoop_density_rate(rho[i], v_old[i, 0],
                                                                                          radius[i]), d)
        else:
            dh_dt[i] = smoothing_length_rate(h[i], rho[i], drho_dt[i], d)
        rho[i] += dt * drho_dt[i]


@njit(cache=True, inline="always")
def position_update(i, dt, x, v_old, v, h, dh_dt, h_max):
    """x^{n+1} = x^n + dt (v^n + v^{n+1}) / 2, eq (35); h^{n+1} = h^n + dt dh/dt (eq 36),
    capped at h_max (expanding debris would otherwise grow h without bound)."""
    for a in range(x.shape[1]):
        x[i, a] += 0.5 * dt * (v_old[i, a] + v[i, a])
    h[i] = min(h[i] + dt * dh_dt[i], h_max[i])


@njit(cache=True, inline="always")
def eos_update(i, mat, mat_eos, mat_par, rho, e, p, c):
    """P and c from the particle's EOS."""
    k = mat[i]
    p[i] = eos_pressure(mat_eos[k], mat_par[k], rho[i], e[i])
    c[i] = eos_sound_speed(mat_eos[k], mat_par[k], rho[i], e[i], p[i])


@njit(cache=True, parallel=True)
def end_of_step_update(n, dt, st, rates, h_max, mt):
    """Positions and h (eqs 35, 36), then P and c of the new state."""
    x = st.x
    v = st.v
    h = st.h
    p = st.p
    c = st.c
    mat = st.mat
    rho = st.rho
    e = st.e
    v_old = rates.v_old
    dh_dt = rates.dh_dt
    mat_eos = mt.eos
    mat_par = mt.par
    for i in prange(n):
        position_update(i, dt, x, v_old, v, h, dh_dt, h_max)
        eos_update(i, mat, mat_eos, mat_par, rho, e, p, c)


@njit(cache=True, parallel=True)
def predicted_positions(n, dt, x, v, out):
    """x~ = x^n + dt v~, eq (29), for the deviatoric kernel's gradients (eq 30)."""
    d = x.shape[1]
    for i in prange(n):
        for k in range(d):
            out[i, k] = x[i, k] + dt * v[i, k]


@njit(cache=True, parallel=True)
def update_pressure(n, st, mt):
    """P and c from each particle's EOS."""
    mat = st.mat
    rho = st.rho
    e = st.e
    p = st.p
    c = st.c
    mat_eos = mt.eos
    mat_par = mt.par
    for i in prange(n):
        eos_update(i, mat, mat_eos, mat_par, rho, e, p, c)
