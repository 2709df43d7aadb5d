"""The time-step vote: each limiter returns its bound and the particle that sets it.

The CFL condition (integrate.cfl_time_step) bounds how far a signal travels in a step,
not how much a step changes a particle. At the first steps of a strong contact the
accelerations are huge while the sound speeds are still those of the cold side, and a CFL
step can overshoot into negative internal energy. Two standard bounds close that gap:
dt <= f sqrt(h / |a|) (the particle moves at most ~f^2 h / 2 from the force alone)
and dt <= f rho / |drho/dt| (the density changes by at most the fraction f).
The step is the smallest bound; the vote keeps which limiter and which particle set it,
for the run log and the diagnosis of a collapsed step.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from gsph_cli.core.integrate import cfl_limit, first_minimum, smaller
from gsph_cli.core.state import BLOCK

CFL = 0
ACCELERATION = 1
DENSITY_RATE = 2
PROBE = 3  # the first step's rate bound, from trial steps
LIMITER_NAMES = {CFL: "CFL (signal speed)", ACCELERATION: "acceleration", DENSITY_RATE: "density rate",
                 PROBE: "trial steps"}


class Vote(NamedTuple):
    """A time-step bound and its reason: the limiter (a code above) and the particle's row
    (-1: none, or the probe)."""

    dt: float
    limiter: int
    particle: int

    def describe(self, pid) -> str:
        who = f" at particle {int(pid[self.particle])}" if self.particle >= 0 else ""
        return f"{LIMITER_NAMES[self.limiter]}{who}"


NO_BOUND = Vote(math.inf, CFL, -1)


def smallest(*votes: Vote) -> Vote:
    """The vote with the smallest dt (the first on a tie)."""
    return min(votes, key=lambda vote: vote.dt)


@njit(cache=True, inline="always")
def rate_limits(i, h, v_new, v_old, dt_last, rho, drho_dt, factor):
    """(factor sqrt(h / |a|), factor rho / |drho/dt|) for one particle, with the acceleration
    of the last step a = (v^{n+1} - v^n) / dt (both stages together); inf where one vanishes."""
    a2 = 0.0
    for k in range(v_new.shape[1]):
        a = (v_new[i, k] - v_old[i, k]) / dt_last
        a2 += a * a
    by_acc = by_rho = math.inf
    if a2 > 0.0:
        by_acc = factor * math.sqrt(h[i] / math.sqrt(a2))
    if drho_dt[i] != 0.0:
        by_rho = factor * rho[i] / abs(drho_dt[i])
    return by_acc, by_rho


@njit(cache=True, parallel=True)
def time_step_votes(n, st, mt, cfl, rates, dt_last, factor):
    """The CFL bound and the rate limits in one pass over the particles (one parallel region
    a step, not two): (dt, i) of the CFL step as integrate.cfl_time_step gives it, then (dt,
    limiter, i) of the smallest rate limit, ACCELERATION or DENSITY_RATE; each with the first
    particle that sets it."""
    h = st.h
    c = st.c
    v = st.v
    rho = st.rho
    mat = st.mat
    shear_modulus = mt.shear_modulus
    v_old = rates.v_old
    drho_dt = rates.drho_dt
    blocks = (n + BLOCK - 1) // BLOCK
    best = np.full(3 * blocks, math.inf)
    who = np.full(3 * blocks, -1)
    for blk in prange(blocks):
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            limit = cfl_limit(i, h, c, v, rho, mat, shear_modulus, cfl)
            if smaller(limit, best[3 * blk]):
                best[3 * blk] = limit
                who[3 * blk] = i
            by_acc, by_rho = rate_limits(i, h, v, v_old, dt_last, rho, drho_dt, factor)
            if smaller(by_acc, best[3 * blk + 1]):
                best[3 * blk + 1] = by_acc
                who[3 * blk + 1] = i
            if smaller(by_rho, best[3 * blk + 2]):
                best[3 * blk + 2] = by_rho
                who[3 * blk + 2] = i
    dt_cfl, i_cfl = first_minimum(best[0::3], who[0::3])
    dt_acc, i_acc = first_minimum(best[1::3], who[1::3])
    dt_rho, i_rho = first_minimum(best[2::3], who[2::3])
    if smaller(dt_rho, dt_acc):
        return dt_cfl, i_cfl, dt_rho, DENSITY_RATE, i_rho
    return dt_cfl, i_cfl, dt_acc, ACCELERATION, i_acc


@njit(cache=True, parallel=True)
def particle_time_steps(n, st, mt, cfl, rates, dt_last, factor, out):
    """out[i]: the step particle i alone allows, its CFL limit and (factor > 0 and a last
    step dt_last > 0) its rate limits; the minimum over i is the run's step. For the
    diagnosis of a collapsed step: which particles hold it down."""
    h = st.h
    c = st.c
    v = st.v
    rho = st.rho
    mat = st.mat
    shear_modulus = mt.shear_modulus
    v_old = rates.v_old
    drho_dt = rates.drho_dt
    for i in prange(n):
        out[i] = cfl_limit(i, h, c, v, rho, mat, shear_modulus, cfl)
        if factor > 0.0 and dt_last > 0.0:
            by_acc, by_rho = rate_limits(i, h, v, v_old, dt_last, rho, drho_dt, factor)
            out[i] = min(out[i], by_acc, by_rho)
