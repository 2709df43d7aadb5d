"""Axisymmetric (r, z) geometry: the terms that cylindrical coordinates add to the planar
SPH sums (case.geometry = "rz").

The run is a 2D run in the meridian plane, x = (r, z). A particle's mass is per radian,
m = rho r dA, so its planar area is A = m / (rho r), and the planar SPH sums over A_j
(volumes() in rz) are the (r, z) derivatives. Cylindrical divergences then need the
hoop terms below (Petschek & Libersky 1993; Omang, Boerve & Trulsen 2006 write the
same decomposition):
  div v         = d v_r/dr + d v_z/dz + v_r / r
  (div sigma)_r = planar divergence of (r sigma) / r  - sigma_tt / r
  (div sigma)_z = planar divergence of (r sigma) / r
with sigma_tt the hoop stress (tau[2, 2] - P; the slot that plane strain uses for zz).
The planar sums take r-weighted stresses (r P*, r tau), whose forces are antisymmetric
pair by pair, so z-momentum and total energy are conserved to round-off; the hoop force
and the hoop work are per particle and balance each other exactly.

The axis is a mirror (a wall at r = 0): its ghosts sit at -r with v_r reversed, and carry
their signed r into the r-weights, which makes r an odd field across the axis as it is.
Radii in denominators are floored at AXIS_FLOOR h, so a particle on the axis stays finite.
"""

from numba import njit

AXIS_FLOOR = 0.05  # smallest radius in a denominator, in smoothing lengths


@njit(cache=True, inline="always")
def radius_of(r, h):
    """|r| floored at AXIS_FLOOR h: the radius of a denominator."""
    a = abs(r)
    floor = AXIS_FLOOR * h
    return a if a > floor else floor


@njit(cache=True, inline="always")
def hoop_strain_rate(v_r, radius):
    """eps_dot_tt = v_r / r."""
    return v_r / radius


@njit(cache=True, inline="always")
def hoop_density_rate(rho, v_r, radius):
    """The -rho v_r / r of drho/dt = -rho div v."""
    return -rho * v_r / radius


@njit(cache=True, inline="always")
def hoop_pressure_acceleration(p, rho, radius):
    """+P / (rho r) along r: with the r-weighted planar pressure force, -(1/rho) dP/dr."""
    return p / (rho * radius)


@njit(cache=True, inline="always")
def hoop_stress_acceleration(tau_tt, rho, radius):
    """-tau_tt / (rho r) along r, the hoop term of (div tau)_r / rho."""
    return -tau_tt / (rho * radius)


@njit(cache=True, inline="always")
def planar_density(rho, radius):
    """eta = rho r, the density of the meridian plane (a particle's mass per radian over its
    planar area)."""
    return rho * radius


@njit(cache=True, inline="always")
def pair_radius(r_i, r_j):
    """The r-weight of a pair's pressure: the mean of the two signed radii (odd across the
    axis, as r P is)."""
    return 0.5 * (r_i + r_j)


@njit(cache=True, inline="always")
def acoustic_mean_pressure(rho_l, c_l, p_l, rho_r, c_r, p_r):
    """(Z_r P_l + Z_l P_r) / (Z_l + Z_r), Z = rho c: the part of a Riemann P* that is not
    dissipation. rz weights it by the signed pair radius, and the rest of P*, the solver's
    dissipation, by the mean of |r| (pair_dissipation_radius): a dissipative flux between a
    particle and a ghost across the axis must heat, never cool."""
    z_l = rho_l * c_l
    z_r = rho_r * c_r
    den = z_l + z_r
    return (z_r * p_l + z_l * p_r) / den if den > 0.0 else 0.5 * (p_l + p_r)


@njit(cache=True, inline="always")
def pair_dissipation_radius(radius_i, radius_j):
    """The r-weight of the dissipative part of a pair's P*: the mean of the two radii (>= 0)."""
    return 0.5 * (radius_i + radius_j)
