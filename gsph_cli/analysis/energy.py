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

from gsph_cli.core.state import Particles


def energy_parts(p: Particles, shear_modulus: np.ndarray) -> tuple[float, float, float, float, float]:
    """(kinetic, internal, plastic work, elastic shear energy, deviatoric work) of the state [J].
    Plain sums, not np.dot: a BLAS call may start threads (gsph_cli/__init__.py); the method
    a.sum(), the same reduction as np.sum(a) without its Python wrapper (the run loop records
    these every step)."""
    kinetic = 0.5 * float((p.m * np.einsum("ij,ij->i", p.v, p.v)).sum())
    internal = float((p.m * p.e).sum())
    plastic = float((p.m * p.w_p).sum())
    shear = 0.0  # the sum of nothing (no material has strength: not even the gather of g)
    g = shear_modulus[p.mat] if (shear_modulus > 0.0).any() else None
    if g is not None and (solid := g > 0.0).any():
        # all solid: the arrays themselves, the same numbers in the same order as masked copies
        tau, m, g, rho = (p.tau, p.m, g, p.rho) if solid.all() else (p.tau[solid], p.m[solid], g[solid],
                                                                       p.rho[solid])
        shear = float((m * np.einsum("ijk,ijk->i", tau, tau) / (4.0 * g * rho)).sum())
    return kinetic, internal, plastic, shear, float((p.m * p.w_dev).sum())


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
