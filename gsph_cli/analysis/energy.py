"""The energy budget of a state: where the initial energy went, summed as the scheme sums it.

The scheme conserves kinetic + internal energy to round-off, so every joule the run turns
into heat is in the internal energy. The budget splits its change two ways:
- by stage: the deviatoric work (what the strength stage put into e, Particles.w_dev) and the
  hydrodynamic heat (the rest of the change: the pressure work, reversible, plus the Riemann
  solver's or the artificial viscosity's dissipation);
- by physics: the plastic work (the integral of Y d eps_p, Particles.w_p), the stored elastic
  shear energy tau : tau / (4 G rho), and the numerical dissipation, everything else: with
  the hydrodynamic heat it holds the residual of the operator split (the deviatoric work is
  taken with the velocities of the deviatoric kick, the stress rate with the time-centred
  ones, so the two differ by a term of order dt times the pressure acceleration's gradient;
  it can be negative) and the volumetric elastic energy (small once a body is at rest).
AVSPH has no separate deviatoric stage: its deviatoric work is not split off (zero).
"""

import numpy as np
from numba import njit, prange

from gsph_cli.core.state import BLOCK, Particles


@njit(cache=True, parallel=True)
def _energy_sums(m, v, e, w_p, tau, rho, w_dev, mat, shear_modulus, out):
    """Per block of BLOCK particles: m v.v / 2, m e, m w_p, m tau:tau / (4 G rho) where G > 0,
    m w_dev, in out[block]. One pass over the state, each field read once; the blocks are
    fixed by n and summed in order by the caller, so the sums do not depend on the threads."""
    n = m.shape[0]
    d = v.shape[1]
    for blk in prange(out.shape[0]):
        kin = 0.0
        internal = 0.0
        plastic = 0.0
        shear = 0.0
        dev = 0.0
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            vv = 0.0
            for a in range(d):
                vv += v[i, a] * v[i, a]
            kin += m[i] * vv
            internal += m[i] * e[i]
            plastic += m[i] * w_p[i]
            dev += m[i] * w_dev[i]
            g = shear_modulus[mat[i]]
            if g > 0.0:
                tt = 0.0
                for a in range(3):
                    for b in range(3):
                        tt += tau[i, a, b] * tau[i, a, b]
                shear += m[i] * tt / (4.0 * g * rho[i])
        out[blk, 0] = 0.5 * kin
        out[blk, 1] = internal
        out[blk, 2] = plastic
        out[blk, 3] = shear
        out[blk, 4] = dev


def energy_parts(p: Particles, shear_modulus: np.ndarray) -> tuple[float, float, float, float, float]:
    """(kinetic, internal, plastic work, elastic shear energy, deviatoric work) of the state [J].
    Jitted, in one pass: the history takes a row every step, and after a step, whose neighbour
    lists have streamed through the caches, NumPy's passes (one per field and product) cost
    2.6 ms of the 77k bar's 61 ms step (tools/profile_run_loop.py)."""
    out = np.zeros(((p.n + BLOCK - 1) // BLOCK, 5))
    _energy_sums(p.m, p.v, p.e, p.w_p, p.tau, p.rho, p.w_dev, p.mat, shear_modulus, out)
    return tuple(float(s) for s in out.sum(axis=0))


def numerical_dissipation(internal: float, plastic: float, shear: float, start: tuple) -> float:
    """The internal energy's change since `start` = (internal, plastic, shear) beyond the plastic
    work and the stored shear energy."""
    return (internal - plastic - shear) - (start[0] - start[1] - start[2])


def budget(parts: tuple, start_parts: tuple) -> dict:
    """The budget of a state against the first one (parts as energy_parts): each part in J
    and as a fraction of the initial total energy."""
    kinetic, internal, plastic, shear, deviatoric = parts
    k0, i0, p0, s0, d0 = start_parts
    total0 = k0 + i0
    out = {"initial_total": total0, "kinetic": kinetic, "internal": internal, "plastic_work": plastic,
           "elastic_shear_energy": shear, "numerical_dissipation": numerical_dissipation(internal, plastic, shear,
                                                                                          (i0, p0, s0)),
           "deviatoric_work": deviatoric - d0, "hydrodynamic_heat": (internal - i0) - (deviatoric - d0)}
    out["fractions"] = {k: (v / total0 if total0 else 0.0) for k, v in out.items() if k != "initial_total"}
    return out
