"""Summation density for gases, and smoothing lengths that follow the particle's volume.

The paper evolves density with the continuity equation (eq 20), which keeps a solid's free
surface at its density but cannot follow a gas into near-vacuum: a particle that has lost
its neighbours keeps the density it had (Toro's 123 problem, the evacuated core of a point
blast). With scheme.density = "summation" the particles of the gas materials take instead
the density of their own volume, the inverse of the kernel sum over their neighbours

    V_i = 1 / sum_j W(r_ij, h_ij),   rho_i = m_i / V_i                          (D1)

(the sum over j includes i itself, W(0, h_i); h_ij = (h_i + h_j) / 2, the pair smoothing
length of the neighbour lists and of every other pair sum, so the lists hold exactly the
pairs the sum needs). This is the "number density" form of the summation (Saitoh & Makino
2013; Hopkins 2013 for its use with Godunov-type SPH): a particle's density is its own mass
over its own volume, so a contact between gases of different particle mass at one spacing
(Sod's tube, 8:1) is sharp instead of smeared over the kernel, and the wall and periodic
ghosts enter the sum as the images they are. The summed density is taken at the start of
the step, from the step's neighbour lists, and replaces rho (and with it P and c) before
any rate is computed; the continuity rate of eq (20) then only carries rho over the step
for the output and the end-of-step EOS. Masses are fixed, so mass is conserved exactly;
momentum and energy are exchanged pair by pair with the same rho on both sides, so they
stay conserved to round-off whatever rho is.

Smoothing lengths follow the volume where the density is summed:

    h_i = eta (m_i / rho_i)^(1/d)                                                (D2)

with eta = scheme.smoothing_factor (h / dx at the start), set at the end of each step from
the step's final density and capped at scheme.h_max_factor times the initial h; the next
step's neighbour search is made with it, so the lists always cover the support. The cap
bounds the cell size of the search (kappa max h) and so keeps it linear in cost.

In (r, z) (masses per radian, m = rho r A with A the planar area) the sum is the planar one:
the kernel sum over the meridian plane, the axis images included, is the inverse of the
particle's planar area, and the density is its mass over that area and its own radius,

    A_i = 1 / sum_j W(r_ij, h_ij),   rho_i = m_i / (A_i r_i)                   (D1, rz)

with r_i floored near the axis as in every rz denominator (physics.axisymmetric.radius_of).
The mass carries the radius the particle started at, so no smoothed radius divides the
sum: a uniform gas sums to the planar lattice's density on every ring, the first included
(the axis images complete its planar neighbourhood), and a ring that converges on the axis
gains density as 1 / r, as it should. h follows the planar area, h_i = eta A_i^(1/2) (D2,
rz), as eq (36) makes it follow the planar density with the continuity density.

Solids keep the continuity density (their free surfaces, which a kernel sum would see as
half-empty).
"""

import numpy as np
from numba import njit, prange

from gsph_cli.core.neighbours import GEO_N
from gsph_cli.materials import GAS_CODES
from gsph_cli.physics.axisymmetric import radius_of
from gsph_cli.physics.kernels import kernel_w

DENSITY_CONTINUITY = 0
DENSITY_SUMMATION = 1
DENSITY_CODES = {"continuity": DENSITY_CONTINUITY, "summation": DENSITY_SUMMATION}


def summed_materials(eos: np.ndarray, density: int) -> np.ndarray:
    """Per material: True where the density is summed (D1): the gases (the registry's gas EOS
    kinds) under "summation"."""
    return np.isin(np.asarray(eos), GAS_CODES) & (density == DENSITY_SUMMATION)


@njit(cache=True, parallel=True)
def summation_density(n, st, pairs, summed, kernel, rz):
    """rho_i = m_i sum_j W(r_ij, h_ij), self included, eq (D1), for the particles of a summed
    material (rz: over r_i as well, eq D1 rz); the others keep their rho."""
    # Groups unpacked before the parallel loop (core.state: writes through a group are lost).
    m = st.m
    h = st.h
    mat = st.mat
    rho = st.rho
    first = pairs.first
    count = pairs.count
    nbr = pairs.nbr
    geo = pairs.geo
    x = st.x
    d = x.shape[1]
    for i in prange(n):
        if not summed[mat[i]]:
            continue
        s = kernel_w(kernel, 0.0, h[i], d)
        for k in range(first[i], first[i] + count[i]):
            j = nbr[k]
            s += kernel_w(kernel, geo[k, GEO_N + d], 0.5 * (h[i] + h[j]), d)
        rho[i] = m[i] * s / radius_of(x[i, 0], h[i]) if rz else m[i] * s


@njit(cache=True, parallel=True)
def volume_smoothing_length(n, st, summed, eta, h_max, rz):
    """h_i = eta (m_i / rho_i)^(1/d), eq (D2), capped at h_max_i, for the particles of a summed
    material (rz: of the planar area m_i / (rho_i r_i)); the others keep the h of eq (36)."""
    m = st.m
    rho = st.rho
    mat = st.mat
    h = st.h
    x = st.x
    d_inv = 1.0 / x.shape[1]
    for i in prange(n):
        if summed[mat[i]]:
            volume = m[i] / (rho[i] * radius_of(x[i, 0], h[i])) if rz else m[i] / rho[i]
            h[i] = min(eta * volume ** d_inv, h_max[i])
