"""The time-step limit from the rates, beside the CFL limit of integrate.cfl_time_step.

The CFL condition bounds how far a signal travels in a step, not how much a step
changes a particle. At the first steps of a strong contact the accelerations are
huge while the sound speeds are still those of the cold side, and a CFL step can
overshoot into negative internal energy. Two standard bounds close that gap:
dt <= f sqrt(h / |a|) (the particle moves at most ~f^2 h / 2 from the force alone)
and dt <= f rho / |drho/dt| (the density changes by at most the fraction f).
"""

import math

from numba import njit, prange

from gsph_cli.core.integrate import cfl_limit


@njit(cache=True, inline="always")
def rate_limit(i, h, v_new, v_old, dt_last, rho, drho_dt, factor):
    """factor * min(sqrt(h / |a|), rho / |drho/dt|) for one particle, with the acceleration
    of the last step a = (v^{n+1} - v^n) / dt (both stages together); inf if both vanish."""
    a2 = 0.0
    for k in range(v_new.shape[1]):
        a = (v_new[i, k] - v_old[i, k]) / dt_last
        a2 += a * a
    limit = math.inf
    if a2 > 0.0:
        limit = factor * math.sqrt(h[i] / math.sqrt(a2))
    if drho_dt[i] != 0.0:
        limit = min(limit, factor * rho[i] / abs(drho_dt[i]))
    return limit


@njit(cache=True, parallel=True)
def rate_time_step(n, h, v_new, v_old, dt_last, rho, drho_dt, factor):
    """min over particles of rate_limit."""
    dt = math.inf
    for i in prange(n):
        dt = min(dt, rate_limit(i, h, v_new, v_old, dt_last, rho, drho_dt, factor))
    return dt


@njit(cache=True, parallel=True)
def particle_time_steps(n, h, c, v, rho, mat, shear_modulus, cfl, v_old, dt_last, drho_dt, factor, out):
    """out[i]: the step particle i alone allows, its CFL limit and (factor > 0 and a last
    step dt_last > 0) its rate limit; the minimum over i is the run's step. For the
    diagnosis of a collapsed step: which particles hold it down."""
    for i in prange(n):
        out[i] = cfl_limit(i, h, c, v, rho, mat, shear_modulus, cfl)
        if factor > 0.0 and dt_last > 0.0:
            out[i] = min(out[i], rate_limit(i, h, v, v_old, dt_last, rho, drho_dt, factor))
