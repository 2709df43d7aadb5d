"""Second-order (MUSCL) Riemann states along the pair axis, eqs (22)-(26).

Along n_ij (pointing from j to i) particle i holds the right state and j the left
state. With the pair difference dQ1 = (Q_i - Q_j) / r_ij and the projected SPH
gradient dQ2 = grad(Q_i) . n_ij, the limited slope is van Leer's harmonic mean, and
the state is extrapolated from the particle to the time-centred interface:
Q_R = Q_i - slope_i (r_ij - c_i dt) / 2, Q_L = Q_j + slope_j (r_ij - c_j dt) / 2
(the printed factor "[1 - c dt]" read as (1 - c dt / r_ij), clamped at 0).
"""

from numba import njit


@njit(cache=True, inline="always")
def van_leer_slope(dq1, dq2):
    """Van Leer's limited harmonic mean of two slopes, eq (26)."""
    prod = dq1 * dq2
    if prod > 0.0:
        return 2.0 * prod / (dq1 + dq2)
    return 0.0


@njit(cache=True, inline="always")
def muscl_right_state(q_i, slope_i, r, c_i, dt):
    """Q_R from particle i, eq (22)."""
    return q_i - slope_i * 0.5 * max(r - c_i * dt, 0.0)


@njit(cache=True, inline="always")
def muscl_left_state(q_j, slope_j, r, c_j, dt):
    """Q_L from particle j, eq (22)."""
    return q_j + slope_j * 0.5 * max(r - c_j * dt, 0.0)


# -- time_integration = "hancock": states at the time-centred interface -----------------
#
# The c dt shift of eq (22) leaves the two states of a smooth flow apart by slope * c dt, a jump
# the Riemann solver dissipates at a rate proportional to dt: the paper's update is first order
# in time. Instead each particle's values are first predicted to t + dt/2 from its SPH gradients
# (a MUSCL-Hancock step, in the particle's Lagrangian frame), then extrapolated in space to the
# pair's midpoint: in smooth flow the two states then agree to second order in h and dt.


@njit(cache=True, inline="always")
def half_step_density(rho, div_v, dt):
    """rho(t + dt/2) = rho - (dt/2) rho div v (continuity, Lagrangian)."""
    return rho - 0.5 * dt * rho * div_v


@njit(cache=True, inline="always")
def half_step_pressure(rho, p, c, div_v, dt):
    """P(t + dt/2) = P - (dt/2) rho c^2 div v (isentropic: dP = c^2 drho)."""
    return p - 0.5 * dt * rho * c * c * div_v


@njit(cache=True, inline="always")
def hancock_right_state(q_half, slope_i, r):
    """Q_R at the pair's midpoint from particle i's half-step value."""
    return q_half - 0.5 * slope_i * r


@njit(cache=True, inline="always")
def hancock_left_state(q_half, slope_j, r):
    """Q_L at the pair's midpoint from particle j's half-step value."""
    return q_half + 0.5 * slope_j * r
