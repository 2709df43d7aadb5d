"""Per-particle strength physics of the deviatoric stage (paper section 6, eqs 27-35); the
return maps of the strength kinds are in gsph_cli/materials (dispatch: physics/plasticity.py).

Conventions:
- the deviatoric stress of a particle is a full symmetric 3x3 block (a view ``tau[i]``
  of an (N, 3, 3) array); 1D is uniaxial strain and 2D is plane strain, so the zz
  (and, in 1D, yy) components are carried and the trace stays zero;
- the velocity gradient is L[a, b] = d v_a / d x_b, a 3x3 array whose rows/columns of
  the dimensions a run does not have are zero;
- strain rate eps_dot = (L + L^T)/2 and spin omega = (L - L^T)/2, so
  omega[a, b] = (d v_a/d x_b - d v_b/d x_a)/2. A body turning anticlockwise about z at
  rate w (v = w e_z x x) has omega[1, 0] = +w, omega[0, 1] = -w, and a material vector
  dx moves by d(dx)/dt = omega . dx;
- with that omega, eq (31) read literally, tau^{ag} omega^{bg} + tau^{gb} omega^{ag}, is
  tau . omega^T + omega . tau = omega . tau - tau . omega: the stress turns WITH the body
  (d/dt (R tau0 R^T) for dR/dt = omega . R), i.e. the Jaumann rate.

Functions act on one particle, write into an output 3x3 passed in (no allocation) or
return scalars, and raise no exceptions (degenerate inputs are guarded, see each).
"""

import math

from numba import njit


@njit(cache=True)
def double_dot(a, b):
    """a : b = sum_ab a[a, b] b[a, b] over the full 3x3 blocks."""
    s = 0.0
    for p in range(3):
        for q in range(3):
            s += a[p, q] * b[p, q]
    return s


@njit(cache=True)
def strain_and_spin_rates(L, eps_dot, omega):
    """eps_dot = (L + L^T)/2, omega = (L - L^T)/2 (see module docstring for the sign)."""
    for a in range(3):
        for b in range(3):
            eps_dot[a, b] = 0.5 * (L[a, b] + L[b, a])
            omega[a, b] = 0.5 * (L[a, b] - L[b, a])


@njit(cache=True)
def jaumann_stress_rate(tau, eps_dot, omega, G, out):
    """Eq (31): tau_dot^ab = 2G (eps^ab - delta^ab eps^gg/3) + tau^ag w^bg + tau^gb w^ag.

    ``out`` must not alias ``tau``, ``eps_dot`` or ``omega``.
    """
    third_tr = (eps_dot[0, 0] + eps_dot[1, 1] + eps_dot[2, 2]) / 3.0
    for a in range(3):
        for b in range(3):
            s = eps_dot[a, b] - third_tr if a == b else eps_dot[a, b]
            s *= 2.0 * G
            for g in range(3):
                s += tau[a, g] * omega[b, g] + tau[g, b] * omega[a, g]
            out[a, b] = s


@njit(cache=True)
def deviatoric_stress_rate(L, tau, G, eps_dot, omega, out):
    """Eq (31) from the velocity gradient L; eps_dot and omega are 3x3 scratch (filled)."""
    strain_and_spin_rates(L, eps_dot, omega)
    jaumann_stress_rate(tau, eps_dot, omega, G, out)


@njit(cache=True)
def stress_update(tau, tau_dot, dt, out):
    """Eq (32): out = tau + dt tau_dot, made exactly symmetric and trace-free.

    ``out`` may be ``tau`` itself (in-place update).
    """
    for a in range(3):
        for b in range(a, 3):
            s = 0.5 * ((tau[a, b] + tau[b, a]) + dt * (tau_dot[a, b] + tau_dot[b, a]))
            out[a, b] = s
            out[b, a] = s
    third_tr = (out[0, 0] + out[1, 1] + out[2, 2]) / 3.0
    for a in range(3):
        out[a, a] -= third_tr


@njit(cache=True)
def j2(tau):
    """Second deviatoric invariant J2 = tau : tau / 2 (full 3x3, tau_zz included)."""
    return 0.5 * double_dot(tau, tau)


@njit(cache=True)
def von_mises_stress(tau):
    """Equivalent stress sigma_eq = sqrt(3/2 tau : tau) = sqrt(3 J2)."""
    return math.sqrt(1.5 * double_dot(tau, tau))


@njit(cache=True)
def cauchy_stress(tau, p, out):
    """Eq (27): sigma^ab = tau^ab - P delta^ab. ``out`` may be ``tau``."""
    for a in range(3):
        for b in range(3):
            out[a, b] = tau[a, b] - p if a == b else tau[a, b]


@njit(cache=True)
def longitudinal_wave_speed(rho, c_bulk, G):
    """c_L = sqrt(c^2 + 4G/(3 rho)) = sqrt((K + 4G/3)/rho), K = rho c^2 (time step).

    Returns c_bulk for rho <= 0 (no division; the caller diagnoses such a state).
    """
    if rho <= 0.0:
        return c_bulk
    return math.sqrt(c_bulk * c_bulk + 4.0 * G / (3.0 * rho))
