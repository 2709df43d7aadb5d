"""Total Lagrangian SPH for solids: the per-particle and per-pair mathematics (scheme.kind =
"tlsph"; the loops are in core/tlsph.py).

Every sum runs over the neighbours of the reference state X (the positions at t = 0), with
the reference kernel gradient g_ij = grad_X W(X_i - X_j, h0) and the reference weights w_j:
V0 = m / rho0, in rz the reference area per radian A0 = m / (rho0 R). The kernel never
stretches with the flow, so a pair that parts under tension keeps its force: there is no
tensile instability (Belytschko, Guo, Liu & Xiao 2000; Bonet & Kulasegaram 2000). What a
flow does to the neighbourhood enters through the deformation gradient F = dx/dX.

  B_i = sum_j w_j (X_j - X_i) (x) g_ij,  L_i = B_i^-T              (gradient correction)
  F_i = sum_j w_j (x_j - x_i) (x) L_i g_ij                          (deformation gradient)
  P_i = J_i sigma_i F_i^-T,  sigma = tau - (p + q) I                (first Piola stress)
  m_i dv_i/dt = sum_j w_i w_j (s_i P_i L_i + s_j P_j L_j) g_ij      (momentum)
  m_i de_i/dt = (m_i / rho0_i) P_i : dF_i/dt                        (energy)

with s = 1 (planar) or R (rz). The momentum equation is the derivative of the internal
energy sum_i V0_i e(F_i) with respect to x_i, so the pair forces are antisymmetric and the
energy equation is exactly their work: momentum and energy are conserved to round-off.
In rz the hoop stretch is F_tt = r / R, its rate v_r / R, and the hoop term of the
momentum equation is -w_i P_tt,i along r (the derivative of V0_i P_tt F_tt by r_i).

The fixed neighbourhood has zero-energy modes, which the gradient-corrected F does not see
(a particle displaced against an affine motion of its neighbours changes no F). The
hourglass control of Ganzenmüller (2015) penalises them: each pair compares its separation
with the one its two F predict, and a spring along the pair, stiffened by the p-wave
modulus M = rho c_L^2, pulls it back. Its work goes to heat, pair by pair, so total energy
is kept. Shocks get the bulk viscosity of explicit finite elements (von Neumann & Richtmyer,
with Landshoff's linear term): a pressure q on compression only, so it leaves shear flow and
the plastic flow of a Taylor bar alone.
"""

import math

from numba import njit

from gsph_cli.physics.strength import longitudinal_wave_speed


@njit(cache=True, inline="always")
def det3(a):
    """det of a 3x3 block."""
    return (a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
            - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
            + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]))


@njit(cache=True, inline="always")
def inverse3(a, out):
    """out = a^-1 for a 3x3 block; returns det a (out untouched if det a = 0)."""
    det = det3(a)
    if det == 0.0:
        return det
    r = 1.0 / det
    out[0, 0] = (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]) * r
    out[0, 1] = (a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]) * r
    out[0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) * r
    out[1, 0] = (a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]) * r
    out[1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) * r
    out[1, 2] = (a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]) * r
    out[2, 0] = (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]) * r
    out[2, 1] = (a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]) * r
    out[2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) * r
    return det


@njit(cache=True, inline="always")
def pad_out_of_plane(F, d, hoop):
    """The rows and columns a d-dimensional run does not have: F_aa = 1 for a >= d (plane and
    uniaxial strain), or in rz (hoop > 0) the hoop stretch F_tt = r / R in slot 2."""
    for a in range(d, 3):
        for b in range(3):
            F[a, b] = 0.0
            F[b, a] = 0.0
        F[a, a] = 1.0
    if hoop > 0.0:
        F[2, 2] = hoop


@njit(cache=True, inline="always")
def velocity_gradient_of(F_dot, F_inv, out):
    """l = dF/dt F^-1 (3x3): the spatial velocity gradient."""
    for a in range(3):
        for b in range(3):
            s = 0.0
            for c in range(3):
                s += F_dot[a, c] * F_inv[c, b]
            out[a, b] = s


@njit(cache=True, inline="always")
def first_piola(J, tau, p, F_inv, out):
    """P = J (tau - p I) F^-T (3x3): the first Piola stress of the Cauchy stress tau - p I
    (p includes the bulk viscosity)."""
    for a in range(3):
        for b in range(3):
            s = 0.0
            for c in range(3):
                sig = tau[a, c] - p if a == c else tau[a, c]
                s += sig * F_inv[b, c]
            out[a, b] = J * s


@njit(cache=True, inline="always")
def bulk_viscosity(rho, c, length, div_v, q_linear, q_quadratic):
    """q = rho (q_quadratic length^2 div^2 - q_linear c length div) on compression (div v < 0),
    else 0: the shock viscosity of explicit finite elements, length the particle's current
    spacing."""
    if div_v >= 0.0:
        return 0.0
    return rho * length * (q_quadratic * length * div_v * div_v - q_linear * c * div_v)


@njit(cache=True, inline="always")
def p_wave_modulus(rho, c, G):
    """M = rho c_L^2 = K + 4G/3: the stiffness of the hourglass spring."""
    cl = longitudinal_wave_speed(rho, c, G)
    return rho * cl * cl


@njit(cache=True, inline="always")
def hourglass_mismatch(F_i, F_j, X_ij, x_ij, d):
    """delta_ij = ((F_i + F_j) X_ij / 2 - x_ij) . x_ij / |x_ij|: how much closer the pair is
    than the mean of its two F predicts (X_ij = X_j - X_i, x_ij = x_j - x_i), and |x_ij|."""
    r2 = 0.0
    for a in range(d):
        r2 += x_ij[a] * x_ij[a]
    r = math.sqrt(r2)
    if r == 0.0:
        return 0.0, 0.0
    s = 0.0
    for a in range(d):
        pred = 0.0
        for b in range(d):
            pred += 0.5 * (F_i[a, b] + F_j[a, b]) * X_ij[b]
        s += (pred - x_ij[a]) * x_ij[a]
    return s / r, r


@njit(cache=True, inline="always")
def hourglass_magnitude(alpha, w_i, w_j, s_ij, W0, r0, M_ij, delta):
    """|f| of the pair's hourglass force on i, along -x_ij / |x_ij| (Ganzenmüller 2015, with the
    two particles' mismatch averaged): alpha w_i w_j s_ij W0 M delta / r0^2, W0 = W(r0, h0)
    and s_ij the pair's mean s (R in rz)."""
    return alpha * w_i * w_j * s_ij * W0 * M_ij * delta / (r0 * r0)


@njit(cache=True, inline="always")
def smallest_stretch(F, d):
    """The smallest singular value of the d x d block of F, from its Gram matrix F^T F
    (closed form for d <= 2, Cardano's for 3): the stretch of the most compressed direction,
    which sets the particle's current spacing for the time step."""
    c00 = c01 = c02 = c11 = c12 = c22 = 0.0
    for a in range(d):
        c00 += F[a, 0] * F[a, 0]
        if d > 1:
            c01 += F[a, 0] * F[a, 1]
            c11 += F[a, 1] * F[a, 1]
        if d > 2:
            c02 += F[a, 0] * F[a, 2]
            c12 += F[a, 1] * F[a, 2]
            c22 += F[a, 2] * F[a, 2]
    if d == 1:
        return math.sqrt(c00)
    if d == 2:
        mean = 0.5 * (c00 + c11)
        dev = math.sqrt(max(0.25 * (c00 - c11) ** 2 + c01 * c01, 0.0))
        return math.sqrt(max(mean - dev, 0.0))
    # eigenvalues of the symmetric 3x3 Gram matrix (Smith 1961)
    q = (c00 + c11 + c22) / 3.0
    p1 = c01 * c01 + c02 * c02 + c12 * c12
    p2 = (c00 - q) ** 2 + (c11 - q) ** 2 + (c22 - q) ** 2 + 2.0 * p1
    if p2 <= 0.0:
        return math.sqrt(max(q, 0.0))
    pp = math.sqrt(p2 / 6.0)
    b00, b11, b22 = (c00 - q) / pp, (c11 - q) / pp, (c22 - q) / pp
    b01, b02, b12 = c01 / pp, c02 / pp, c12 / pp
    half_det = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02))
    half_det = min(1.0, max(-1.0, half_det))
    phi = math.acos(half_det) / 3.0
    smallest = q + 2.0 * pp * math.cos(phi + 2.0 * math.pi / 3.0)
    return math.sqrt(max(smallest, 0.0))
