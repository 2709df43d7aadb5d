"""The time-step vote: each limiter returns its bound and the particle that sets it.

The CFL condition (integrate.cfl_time_step) bounds how far a signal travels in a step,
not how much a step changes a particle. At the first steps of a strong contact the
accelerations are huge while the sound speeds are still those of the cold side, and a CFL
step can overshoot into negative internal energy. Two standard bounds close that gap:
dt <= f sqrt(h / |a|) (the particle moves at most ~f^2 h / 2 from the force alone)
and dt <= f rho / |drho/dt| (the density changes by at most the fraction f).
In rz the hoop terms carry a length of their own, the radius r: P / (rho r) in the
momentum equation, -rho v_r / r and -P v_r / (rho r) in the density and energy rates, and
the hoop pressure nearly cancels the r-weighted planar force (both over r) for a particle at
rest near the axis. A particle at r << h (the first ring of a flow onto the axis: Noh's
implosion holds it near r = dx / 8, about h / 10) moves through its hoop terms on the time
r / c, which a step set by h does not resolve: its radial oscillation grows from step to step
(the density swinging between 15 and 0.2 at 40 across) until the run stops. The density-rate
bound does not catch it: it sees the hoop rate summed with the planar divergence, which
cancels it in part, and only at the last step's v_r, which vanishes where the oscillation
turns. rz adds dt <= HOOP_CFL r / (c + |v_r|) (r floored as in the hoop terms,
physics.axisymmetric.radius_of): a signal crosses at most the particle's distance to the axis
in a step. With HOOP_CFL = 1 it binds only where r < cfl h (0.3 h at the default cfl), nearer
the axis than a lattice's first column (r = dx / 2, h / 2.4), which keeps its CFL step.
The step is the smallest bound; the vote keeps which limiter and which particle set it,
for the run log and the diagnosis of a collapsed step.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from gsph_cli.core.integrate import cfl_limit, first_minimum, smaller
from gsph_cli.core.state import BLOCK
from gsph_cli.physics.axisymmetric import radius_of

CFL = 0
ACCELERATION = 1
DENSITY_RATE = 2
PROBE = 3  # the first step's rate bound, from trial steps
HOOP = 4  # rz: a signal across the particle's radius
LIMITER_NAMES = {CFL: "CFL (signal speed)", ACCELERATION: "acceleration", DENSITY_RATE: "density rate",
                 PROBE: "trial steps", HOOP: "hoop (signal across the radius)"}
HOOP_CFL = 1.0  # dt <= HOOP_CFL r / (c + |v_r|) in rz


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


@njit(cache=True, inline="always")
def hoop_limit(i, x, v, h, c):
    """rz: HOOP_CFL r / (c + |v_r|) (r floored, radius_of); inf where c + |v_r| = 0."""
    speed = c[i] + abs(v[i, 0])
    if speed == 0.0:
        return math.inf
    return HOOP_CFL * radius_of(x[i, 0], h[i]) / speed


@njit(cache=True, parallel=True)
def time_step_votes(n, st, mt, cfl, rates, dt_last, factor, rz):
    """The CFL bound and the rate limits in one pass over the particles (one parallel region
    a step, not two): (dt, i) of the CFL step as integrate.cfl_time_step gives it, then (dt,
    limiter, i) of the smallest rate limit, ACCELERATION, DENSITY_RATE or (rz) HOOP;
    each with the first particle that sets it."""
    h = st.h
    c = st.c
    v = st.v
    x = st.x
    rho = st.rho
    mat = st.mat
    shear_modulus = mt.shear_modulus
    v_old = rates.v_old
    drho_dt = rates.drho_dt
    blocks = (n + BLOCK - 1) // BLOCK
    best = np.full(4 * blocks, math.inf)
    who = np.full(4 * blocks, -1)
    for blk in prange(blocks):
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            limit = cfl_limit(i, h, c, v, rho, mat, shear_modulus, cfl)
            if smaller(limit, best[4 * blk]):
                best[4 * blk] = limit
                who[4 * blk] = i
            by_acc, by_rho = rate_limits(i, h, v, v_old, dt_last, rho, drho_dt, factor)
            if smaller(by_acc, best[4 * blk + 1]):
                best[4 * blk + 1] = by_acc
                who[4 * blk + 1] = i
            if smaller(by_rho, best[4 * blk + 2]):
                best[4 * blk + 2] = by_rho
                who[4 * blk + 2] = i
            if rz:
                by_hoop = hoop_limit(i, x, v, h, c)
                if smaller(by_hoop, best[4 * blk + 3]):
                    best[4 * blk + 3] = by_hoop
                    who[4 * blk + 3] = i
    dt_cfl, i_cfl = first_minimum(best[0::4], who[0::4])
    dt_acc, i_acc = first_minimum(best[1::4], who[1::4])
    dt_rho, i_rho = first_minimum(best[2::4], who[2::4])
    dt_hoop, i_hoop = first_minimum(best[3::4], who[3::4])
    dt_rate, limiter, i_rate = dt_acc, ACCELERATION, i_acc
    if smaller(dt_rho, dt_acc):
        dt_rate, limiter, i_rate = dt_rho, DENSITY_RATE, i_rho
    if smaller(dt_hoop, dt_rate):
        dt_rate, limiter, i_rate = dt_hoop, HOOP, i_hoop
    return dt_cfl, i_cfl, dt_rate, limiter, i_rate


@njit(cache=True, parallel=True)
def particle_time_steps(n, st, mt, cfl, rates, dt_last, factor, out, rz):
    """out[i]: the step particle i alone allows, its CFL limit and (factor > 0 and a last
    step dt_last > 0) its rate limits, in rz the hoop rate's too; the minimum over i is the
    run's step. For the diagnosis of a collapsed step: which particles hold it down."""
    h = st.h
    c = st.c
    v = st.v
    x = st.x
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
            if rz:
                out[i] = min(out[i], hoop_limit(i, x, v, h, c))
