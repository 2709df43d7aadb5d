"""The instability guard: checks every particle after every step.

The jitted scan is the fast path (one pass, no allocation) and only answers
which check failed first; the diagnosis of the offending particles is then
gathered with numpy, off the hot path.
"""

import math

import numpy as np
from numba import njit, prange

from gsph_cli.materials import GAS_CODES
from gsph_cli.physics.eos import eos_is_gas

OK = 0
NOT_FINITE = 1
DENSITY = 2
SMOOTHING_LENGTH = 3
INTERNAL_ENERGY = 4
DOMAIN = 5
TIME_STEP = 6

CHECK_NAMES = {
    NOT_FINITE: "a field is NaN or infinite",
    DENSITY: "density is not positive",
    SMOOTHING_LENGTH: "smoothing length is not positive",
    INTERNAL_ENERGY: "internal energy is negative in an ideal gas",
    DOMAIN: "a particle left the domain",
    TIME_STEP: "the time step collapsed",
}


@njit(cache=True, inline="always")
def _finite_rows(a, i):
    for k in range(a.shape[1]):
        if not math.isfinite(a[i, k]):
            return False
    return True


@njit(cache=True, inline="always")
def _check(i, x, v, rho, e, h, p, tau, mat, mat_eos, domain_lo, domain_hi):
    """The first check particle i fails, or OK."""
    if not (_finite_rows(x, i) and _finite_rows(v, i) and math.isfinite(rho[i]) and math.isfinite(e[i])
            and math.isfinite(h[i]) and math.isfinite(p[i])):
        return NOT_FINITE
    for a in range(3):
        for b in range(3):
            if not math.isfinite(tau[i, a, b]):
                return NOT_FINITE
    if rho[i] <= 0.0:
        return DENSITY
    if h[i] <= 0.0:
        return SMOOTHING_LENGTH
    if e[i] < 0.0 and eos_is_gas(mat_eos[mat[i]]):
        return INTERNAL_ENERGY
    for a in range(domain_lo.shape[0]):
        if x[i, a] < domain_lo[a] or x[i, a] > domain_hi[a]:
            return DOMAIN
    return OK


@njit(cache=True, parallel=True)
def scan_particles(n, st, mt, domain_lo, domain_hi):
    """(check, particle) of the first failing particle of the State st in particle order, or
    (OK, -1). domain_lo/hi: the declared domain, or empty arrays when there is none."""
    x = st.x
    v = st.v
    rho = st.rho
    e = st.e
    h = st.h
    p = st.p
    tau = st.tau
    mat = st.mat
    mat_eos = mt.eos
    first = n
    for i in prange(n):
        if _check(i, x, v, rho, e, h, p, tau, mat, mat_eos, domain_lo, domain_hi) != OK:
            first = min(first, i)
    if first == n:
        return OK, -1
    return _check(first, x, v, rho, e, h, p, tau, mat, mat_eos, domain_lo, domain_hi), first


def offending_particles(check: int, p, mat_eos, domain) -> np.ndarray:
    """Indices of every particle that fails `check` (for the diagnosis)."""
    if check == NOT_FINITE:
        bad = ~(np.isfinite(p.x).all(axis=1) & np.isfinite(p.v).all(axis=1) & np.isfinite(p.rho)
                & np.isfinite(p.e) & np.isfinite(p.h) & np.isfinite(p.p)
                & np.isfinite(p.tau.reshape(p.n, 9)).all(axis=1))
    elif check == DENSITY:
        bad = p.rho <= 0.0
    elif check == SMOOTHING_LENGTH:
        bad = p.h <= 0.0
    elif check == INTERNAL_ENERGY:
        bad = (p.e < 0.0) & np.isin(mat_eos[p.mat], GAS_CODES)
    elif check == DOMAIN:
        lo, hi = domain
        bad = ((p.x < lo) | (p.x > hi)).any(axis=1)
    else:
        bad = np.zeros(p.n, dtype=bool)
    return np.flatnonzero(bad)
