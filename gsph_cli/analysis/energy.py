"""The energy budget of a state: where the initial energy went, summed as the scheme sums it.

The scheme conserves kinetic + internal energy to round-off, so every joule the run heats
is in the internal energy. The budget splits the change of internal energy into
- plastic work: the elastic energy the radial returns removed (Particles.w_p);
- elastic shear energy: the stored deviatoric energy tau : tau / (4 G rho) per unit mass;
- the rest: everything else the internal energy gained, the heat of the scheme's numerical
  dissipation (the Riemann solver's, artificial viscosity's), with the volumetric elastic
  energy of compression (small once a body is at rest and unloaded).
"""

import numpy as np

from gsph_cli.core.state import Particles

PARTS = ("kinetic_energy", "internal_energy", "plastic_work", "elastic_shear_energy")


def energy_parts(p: Particles, shear_modulus: np.ndarray) -> tuple[float, float, float, float]:
    """(kinetic, internal, plastic work, elastic shear energy) of the state [J]. Plain sums, not
    np.dot: a BLAS call may start threads (gsph_cli/__init__.py)."""
    kinetic = 0.5 * float(np.sum(p.m * np.einsum("ij,ij->i", p.v, p.v)))
    internal = float(np.sum(p.m * p.e))
    plastic = float(np.sum(p.m * p.w_p))
    g = shear_modulus[p.mat]
    solid = g > 0.0
    tt = np.einsum("ijk,ijk->i", p.tau[solid], p.tau[solid])
    shear = float(np.sum(p.m[solid] * tt / (4.0 * g[solid] * p.rho[solid])))
    return kinetic, internal, plastic, shear


def numerical_dissipation(internal: float, plastic: float, shear: float, start: tuple) -> float:
    """The rest of the internal energy's change since `start` = (internal, plastic, shear)."""
    return (internal - plastic - shear) - (start[0] - start[1] - start[2])


def budget(parts: tuple, start_parts: tuple) -> dict:
    """The budget of a state against the first one: each part in J and as a fraction of the
    initial total energy."""
    kinetic, internal, plastic, shear = parts
    rest = numerical_dissipation(internal, plastic, shear, start_parts[1:])
    total0 = start_parts[0] + start_parts[1]
    out = {"initial_total": total0, "kinetic": kinetic, "internal": internal, "plastic_work": plastic,
           "elastic_shear_energy": shear, "numerical_dissipation": rest}
    out["fractions"] = {k: (v / total0 if total0 else 0.0) for k, v in out.items() if k != "initial_total"}
    return out
