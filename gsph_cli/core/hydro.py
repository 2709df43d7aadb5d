"""The GSPH hydrodynamic stage: SPH gradients (eq 21) and the Godunov rates (eq 20).

Every loop runs per particle over its full neighbour list, in parallel, and reads the pair
geometry the neighbour search stored for each entry (dW/dr, n_ij, and r_ij where the
reconstructions read it). A pair's Riemann problem is solved by each end from its own side
(order 1) or once, by its lower index, and read by both (solved_once); either way the two ends
use mirror-image solutions, bit for bit, so the pair forces are exactly antisymmetric and
momentum is conserved to round-off.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from gsph_cli.core.neighbours import GEO_DWDR, GEO_N
from gsph_cli.core.state import BLOCK
from gsph_cli.physics.reconstruction import (half_step_density, half_step_pressure, hancock_left_state,
                                             hancock_right_state, muscl_left_state, muscl_right_state,
                                             van_leer_slope)
from gsph_cli.physics.eos import eos_is_gas, eos_shock_parameters
from gsph_cli.physics.axisymmetric import (acoustic_mean_pressure, hoop_density_rate, hoop_pressure_acceleration,
                                            hoop_strain_rate, pair_dissipation_radius, pair_radius)
from gsph_cli.physics.gradient_correction import moment_inverse
from gsph_cli.physics.riemann import exact_ideal_gas
from gsph_cli.physics.two_shock import two_shock, two_shock_row

RIEMANN_EXACT = 0
RIEMANN_TWO_SHOCK = 1
RIEMANN_CODES = {"exact": RIEMANN_EXACT, "two_shock": RIEMANN_TWO_SHOCK}


class Gradients(NamedTuple):
    """Per-particle SPH gradients of rho, P (rows, d) and v (rows, d, d), eq (21)."""

    rho: np.ndarray
    p: np.ndarray
    v: np.ndarray


class HalfStep(NamedTuple):
    """rho, P and v of each particle predicted to t + dt/2 ("hancock")."""

    rho: np.ndarray
    p: np.ndarray
    v: np.ndarray


@njit(cache=True, inline="always")
def velocity_gradient_terms(l, dv0, dv1, dv2, g0, g1, g2, d):
    """One entry's share of eq (21) for v: l[3a + b] += dv_a g_b, g = V_j grad_i W_ij, over
    the run's d dimensions; l a 9-tuple of scalars, which stays in registers in a loop."""
    l00, l01, l02, l10, l11, l12, l20, l21, l22 = l
    l00 += dv0 * g0
    if d > 1:
        l01 += dv0 * g1
        l10 += dv1 * g0
        l11 += dv1 * g1
    if d > 2:
        l02 += dv0 * g2
        l12 += dv1 * g2
        l20 += dv2 * g0
        l21 += dv2 * g1
        l22 += dv2 * g2
    return l00, l01, l02, l10, l11, l12, l20, l21, l22


@njit(cache=True, inline="always")
def store_velocity_gradient(l, L):
    """The 9-tuple of velocity_gradient_terms into the 3x3 L."""
    L[0, 0], L[0, 1], L[0, 2], L[1, 0], L[1, 1], L[1, 2], L[2, 0], L[2, 1], L[2, 2] = l


@njit(cache=True, inline="always")
def velocity_gradient(i, v, vol, first, count, nbr, geo, L):
    """L[a, b] = sum_j V_j (v_j - v_i)_a (grad_i W_ij)_b, eq (21) for v; 3x3, zero outside the
    run's dimensions. The one velocity gradient of every scheme and stage (the GSPH slopes, the
    stress rate, AVSPH; the deviatoric corrector sums the same terms beside its work)."""
    d = v.shape[1]
    l = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for k in range(first[i], first[i] + count[i]):
        j = nbr[k]
        w = vol[j] * geo[k, GEO_DWDR]
        g0 = geo[k, GEO_N] * w
        g1 = geo[k, GEO_N + 1] * w if d > 1 else 0.0
        g2 = geo[k, GEO_N + 2] * w if d > 2 else 0.0
        dv1 = v[j, 1] - v[i, 1] if d > 1 else 0.0
        dv2 = v[j, 2] - v[i, 2] if d > 2 else 0.0
        l = velocity_gradient_terms(l, v[j, 0] - v[i, 0], dv1, dv2, g0, g1, g2, d)
    store_velocity_gradient(l, L)


@njit(cache=True, inline="always")
def scalar_gradient_terms(s, dq, g0, g1, g2, d):
    """One entry's share of eq (21) for a scalar field: s[b] += dQ g_b over the run's d
    dimensions; s a 3-tuple of scalars (kept in registers in a loop, as the 9-tuple of
    velocity_gradient_terms)."""
    s0, s1, s2 = s
    s0 += dq * g0
    if d > 1:
        s1 += dq * g1
    if d > 2:
        s2 += dq * g2
    return s0, s1, s2


@njit(cache=True, parallel=True)
def sph_gradients(n, st, pr, corrected, minv, gr):
    """grad Q_i = sum_j V_j (Q_j - Q_i) grad_i W_ij for Q = rho, P, v, eq (21); V_j = m_j / rho_j
    (vol; in rz the planar area, and these are the (r, z) derivatives).

    With `corrected`, also the inverse moment of the same sum (physics.gradient_correction)
    into minv[i], for correct_gradients; minv is not touched otherwise. One walk over each
    list, the sums in scalars: summed into the arrays entry by entry, and the velocity
    gradient in a second walk, the same sums took 26.3 ms where this takes 14.1 (best of 10,
    77k bar at h = 2 dx, 2 threads; bitwise the same)."""
    v = st.v
    d = v.shape[1]
    rho = st.rho
    p = st.p
    vol = st.vol
    first = pr.first
    count = pr.count
    geo = pr.geo
    nbr = pr.nbr
    grad_rho = gr.rho
    grad_p = gr.p
    grad_v = gr.v
    zero3 = (0.0, 0.0, 0.0)
    zero9 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for blk in prange((n + BLOCK - 1) // BLOCK):
        mom = np.empty((3, 3))
        inv = np.empty((3, 3))
        L = np.empty((3, 3))
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            s_rho, s_p, l, m = zero3, zero3, zero9, zero9
            for k in range(first[i], first[i] + count[i]):
                j = nbr[k]
                w = vol[j] * geo[k, GEO_DWDR]  # V_j dW/dr
                n0 = geo[k, GEO_N]
                n1 = geo[k, GEO_N + 1] if d > 1 else 0.0
                n2 = geo[k, GEO_N + 2] if d > 2 else 0.0
                g0, g1, g2 = n0 * w, n1 * w, n2 * w
                s_rho = scalar_gradient_terms(s_rho, rho[j] - rho[i], g0, g1, g2, d)
                s_p = scalar_gradient_terms(s_p, p[j] - p[i], g0, g1, g2, d)
                dv1 = v[j, 1] - v[i, 1] if d > 1 else 0.0
                dv2 = v[j, 2] - v[i, 2] if d > 2 else 0.0
                l = velocity_gradient_terms(l, v[j, 0] - v[i, 0], dv1, dv2, g0, g1, g2, d)
                if corrected:  # M_ab += (x_j - x_i)_a g_b, x_j - x_i = -r n
                    r = geo[k, GEO_N + d]
                    m = velocity_gradient_terms(m, -(r * n0), -(r * n1), -(r * n2), g0, g1, g2, d)
            for b in range(d):
                grad_rho[i, b] = s_rho[b]
                grad_p[i, b] = s_p[b]
            store_velocity_gradient(l, L)
            for a in range(d):
                for b in range(d):
                    grad_v[i, a, b] = L[a, b]
            if corrected:
                store_velocity_gradient(m, mom)
                moment_inverse(mom, d, inv)
                for a in range(d):
                    for b in range(d):
                        minv[i, a, b] = inv[a, b]


@njit(cache=True, parallel=True)
def correct_gradients(n, minv, gr):
    """grad Q_i <- grad Q_i . M_i^-1 (physics.gradient_correction): exact for linear fields."""
    grad_rho = gr.rho
    grad_p = gr.p
    grad_v = gr.v
    d = grad_rho.shape[1]
    for blk in prange((n + BLOCK - 1) // BLOCK):
        row = np.empty(3)
        for i in range(blk * BLOCK, min(n, (blk + 1) * BLOCK)):
            inv = minv[i]
            _right_multiply(grad_rho, i, inv, d, row)
            _right_multiply(grad_p, i, inv, d, row)
            for a in range(d):
                for b in range(d):
                    row[b] = 0.0
                    for c in range(d):
                        row[b] += grad_v[i, a, c] * inv[c, b]
                for b in range(d):
                    grad_v[i, a, b] = row[b]


@njit(cache=True, inline="always")
def _right_multiply(g, i, inv, d, row):
    """g_i <- g_i . inv for a per-particle gradient vector."""
    for b in range(d):
        row[b] = 0.0
        for c in range(d):
            row[b] += g[i, c] * inv[c, b]
    for b in range(d):
        g[i, b] = row[b]


@njit(cache=True, parallel=True)
def half_step_states(n, dt, st, gr, acc_dev, rz, hs):
    """Each particle's rho, P and v predicted to t + dt/2 from its gradients (Hancock):
    rho_h = rho - (dt/2) rho div v, P_h = P - (dt/2) rho c^2 div v,
    v_h = v + (dt/2) (-grad P / rho + a_dev), a_dev the deviatoric acceleration at t
    (zeros without strength); in rz div v has the hoop term v_r / r."""
    v = st.v
    rho = st.rho
    p = st.p
    c = st.c
    radius = st.radius
    grad_p = gr.p
    grad_v = gr.v
    rho_h = hs.rho
    p_h = hs.p
    v_h = hs.v
    d = v.shape[1]
    for i in prange(n):
        div_v = hoop_strain_rate(v[i, 0], radius[i]) if rz else 0.0
        for a in range(d):
            div_v += grad_v[i, a, a]
        rho_h[i] = half_step_density(rho[i], div_v, dt)
        p_h[i] = half_step_pressure(rho[i], p[i], c[i], div_v, dt)
        for a in range(d):
            v_h[i, a] = v[i, a] + 0.5 * dt * (acc_dev[i, a] - grad_p[i, a] / rho[i])


@njit(cache=True, inline="always")
def _gas_floor(p_star, gas_l, gas_r):
    """The two-shock solver may return P* < 0 for separating states: real tension between
    solids, but a gas cannot pull, so P* is floored at 0 when either side is a gas."""
    return 0.0 if p_star < 0.0 and (gas_l or gas_r) else p_star


@njit(cache=True, inline="always")
def _two_shock_star(eos_l, par_l, rho_l, u_l, p_l, c_l, eos_r, par_r, rho_r, u_r, p_r, c_r):
    """(P*, v*) of the pair's Riemann problem along its axis by the two-shock solver, each side
    with its own EOS, P* floored for a gas (_gas_floor)."""
    a_l, big_a_l = eos_shock_parameters(eos_l, par_l, rho_l, p_l, c_l)
    a_r, big_a_r = eos_shock_parameters(eos_r, par_r, rho_r, p_r, c_r)
    p_star, u_star = two_shock(rho_l, u_l, p_l, a_l, big_a_l, rho_r, u_r, p_r, a_r, big_a_r)
    return _gas_floor(p_star, eos_is_gas(eos_l), eos_is_gas(eos_r)), u_star


@njit(cache=True, inline="always")
def project(g, i, n0, n1, n2, d):
    """g_i . n for a per-particle vector field g of shape (N, d)."""
    s = g[i, 0] * n0
    if d > 1:
        s += g[i, 1] * n1
    if d > 2:
        s += g[i, 2] * n2
    return s


@njit(cache=True, inline="always")
def _projected_velocity_gradient(gv, i, n0, n1, n2, d):
    """n . (grad v_i) . n: the slope of the resolved velocity v . n along n."""
    nn = (n0, n1, n2)
    s = 0.0
    for a in range(d):
        for b in range(d):
            s += nn[a] * gv[i, a, b] * nn[b]
    return s


@njit(cache=True, inline="always")
def _pair_states(i, j, k, v, rho, p, c, mat, mat_eos, geo, order, dt, grad_rho, grad_p, grad_v, half_step, rho_h,
                 p_h, v_h):
    """(rho, u, P) of the right state i and the left state j of pair (i, j) along n_ij, entry k
    of i's list. With half_step, the states start from the values predicted to t + dt/2
    (rho_h, p_h, v_h); a pair whose states are not admissible takes the particle values at t."""
    d = v.shape[1]
    r = geo[k, GEO_N + d]
    n0 = geo[k, GEO_N]
    n1 = geo[k, GEO_N + 1] if d > 1 else 0.0
    n2 = geo[k, GEO_N + 2] if d > 2 else 0.0
    u_r = project(v, i, n0, n1, n2, d)
    u_l = project(v, j, n0, n1, n2, d)
    rho_r, p_r, ur, rho_l, p_l, ul = rho[i], p[i], u_r, rho[j], p[j], u_l
    if half_step:
        rec = _hancock_pair(i, j, r, n0, n1, n2, d, order, rho, p, u_r, u_l, grad_rho, grad_p, grad_v,
                            rho_h, p_h, v_h)
        if _admissible(rec, rho[i], p[i], eos_is_gas(mat_eos[mat[i]]),
                       rho[j], p[j], eos_is_gas(mat_eos[mat[j]])):
            rho_r, p_r, ur, rho_l, p_l, ul = rec
    elif order == 2:
        rec = _muscl_pair(i, j, r, n0, n1, n2, d, dt, rho, p, c, u_r, u_l, grad_rho, grad_p, grad_v)
        if _admissible(rec, rho[i], p[i], eos_is_gas(mat_eos[mat[i]]),
                       rho[j], p[j], eos_is_gas(mat_eos[mat[j]])):
            rho_r, p_r, ur, rho_l, p_l, ul = rec
    return rho_r, ur, p_r, rho_l, ul, p_l


@njit(cache=True, inline="always")
def solved_once(sc):
    """Whether each pair is solved once, at its lower index's entry (exact_pair_stars,
    two_shock_pair_stars), rather than by each end itself (godunov_rates): with the exact
    solver, which iterates, and with the reconstructions, whose six states cost more than the
    solver (77k bar at h = 2 dx, order 2, one thread: 215 ms a step from both ends, 147 once,
    the lookups of the other end aside, 35 ms). The two-shock solver at order 1 Euler is
    cheaper to solve twice than to store and look up."""
    return sc.riemann == RIEMANN_EXACT or sc.order == 2 or sc.half_step


@njit(cache=True, inline="always")
def entry_of(i, j, first, count, nbr):
    """The entry of i in j's list (-1 if it is not there). The scan runs through the whole
    list, without a branch that ends it early: it vectorises, and the lookups of a step take
    35 ms against 68 with the exit (77k bar at h = 2 dx, one thread)."""
    me = np.int32(i)  # the type of nbr: a compare of like with like vectorises
    row = nbr[first[j]:first[j] + count[j]]
    at = -1
    for t in range(row.shape[0]):
        if row[t] == me:
            at = t
    return first[j] + at if at >= 0 else -1


@njit(cache=True, inline="always")
def _exact_star(eos_l, par_l, rho_l, u_l, p_l, c_l, eos_r, par_r, rho_r, u_r, p_r, c_r):
    """(P*, v*) of the pair's Riemann problem by the exact ideal-gas solver (gamma: the first
    parameter of the EOS row), in the two-shock solver's argument order."""
    return exact_ideal_gas(rho_l, u_l, p_l, par_l[0], rho_r, u_r, p_r, par_r[0])


@njit(cache=True, inline="always")
def _stars_once(n, st, mt, pr, sc, dt, gr, hs, star, solve):
    """The loop of exact_pair_stars and two_shock_pair_stars, `solve` their solver: (P*, u*,
    in rz P mean) of each pair, solved once, by its lower index i, into star at i's entry and,
    mirrored (u* negated: the other end's axis is -n_ij), at j's entry of i (entry_of); a
    ghost row j >= n has no list. A pair its other end does not list (the lists of a run gone
    unstable, with h < 0, are not symmetric) gets NaN at i, which the run's guard reports."""
    v = st.v
    rho = st.rho
    p = st.p
    c = st.c
    mat = st.mat
    mat_eos = mt.eos
    mat_par = mt.par
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    grad_rho = gr.rho
    grad_p = gr.p
    grad_v = gr.v
    rho_h = hs.rho
    p_h = hs.p
    v_h = hs.v
    order = sc.order
    half_step = sc.half_step
    rz = sc.axisymmetric
    for i in prange(n):
        for k in range(first[i], first[i] + count[i]):
            j = nbr[k]
            if j < i:
                continue
            rho_r, ur, p_r, rho_l, ul, p_l = _pair_states(i, j, k, v, rho, p, c, mat, mat_eos, geo, order, dt,
                                                          grad_rho, grad_p, grad_v, half_step, rho_h, p_h, v_h)
            ka, kb = mat[i], mat[j]
            p_star, u_star = solve(mat_eos[kb], mat_par[kb], rho_l, ul, p_l, c[j],
                                   mat_eos[ka], mat_par[ka], rho_r, ur, p_r, c[i])
            star[k, 0], star[k, 1] = p_star, u_star
            if rz:
                star[k, 2] = acoustic_mean_pressure(rho_l, c[j], p_l, rho_r, c[i], p_r)
            if j < n:
                km = entry_of(i, j, first, count, nbr)
                if km < 0:
                    for col in range(star.shape[1]):
                        star[k, col] = math.nan
                    continue
                star[km, 0], star[km, 1] = p_star, -u_star
                if rz:
                    star[km, 2] = star[k, 2]


# One kernel per solver, so that a cold start compiles only the deck's (one kernel with both
# took a cold start of the order-2 bar deck from 92 to 143 s).

@njit(cache=True, parallel=True)
def exact_pair_stars(n, st, mt, pr, sc, dt, gr, hs, star):
    """_stars_once with the exact solver (ideal gases only; deck check: the EOS row starts
    with gamma)."""
    _stars_once(n, st, mt, pr, sc, dt, gr, hs, star, _exact_star)


@njit(cache=True, parallel=True)
def two_shock_pair_stars(n, st, mt, pr, sc, dt, gr, hs, star):
    """_stars_once with the two-shock solver."""
    _stars_once(n, st, mt, pr, sc, dt, gr, hs, star, _two_shock_star)


@njit(cache=True, inline="always")
def _row_rates(i, k0, p_stars, u_stars, p_means, base, v, rho, p, x, radius, vol, count, nbr, geo, rz, drho_dt,
               acc, de_dt):
    """Eq (20) for particle i from the solutions of its entries, P*, u* (and in rz the mean
    pressure) of its t-th at base + t of p_stars, u_stars (p_means):

    drho_i/dt = 2 rho_i sum_j V_j (v_i^r - v*_ij) dW/dr
    dv_i/dt   = -(2 / rho_i) sum_j V_j P*_ij grad_i W_ij
    de_i/dt   = (2 / rho_i) sum_j V_j P*_ij (v_i^r - v*_ij) dW/dr
    with V_j = m_j / rho_j (vol), v_i^r = v_i . n_ij and n_ij . grad_i W_ij = dW/dr.

    rz (physics.axisymmetric): V_j is the planar area, P* carries the pair's r-weight and
    rho_i becomes rho_i r_i in the force and work; then the hoop terms -rho v_r / r,
    +P / (rho r) along r and its work -(P / rho) v_r / r."""
    d = v.shape[1]
    sum_rho = 0.0
    sum_e = 0.0
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    for t in range(count[i]):
        k = k0 + t
        j = nbr[k]
        n0 = geo[k, GEO_N]
        n1 = geo[k, GEO_N + 1] if d > 1 else 0.0
        n2 = geo[k, GEO_N + 2] if d > 2 else 0.0
        p_star = p_stars[base + t]
        if rz:  # r-weights: odd for the mean pressure, positive for the dissipation
            p_mean = p_means[base + t]
            p_star = (p_mean * pair_radius(x[i, 0], x[j, 0])
                      + (p_star - p_mean) * pair_dissipation_radius(radius[i], radius[j]))
        v_star = u_stars[base + t]
        v_ir = project(v, i, n0, n1, n2, d)
        dwdr = geo[k, GEO_DWDR]
        vol_j = vol[j]
        sum_rho += vol_j * (v_ir - v_star) * dwdr
        sum_e += vol_j * p_star * (v_ir - v_star) * dwdr
        f = -2.0 / rho[i] * vol_j * p_star * dwdr
        a0 += f * n0
        a1 += f * n1
        a2 += f * n2
    if rz:  # the weighted sums over rho_i r_i, then the hoop terms
        r_i = radius[i]
        a_hoop = hoop_pressure_acceleration(p[i], rho[i], r_i)
        acc[i, 0] = a0 / r_i + a_hoop
        acc[i, 1] = a1 / r_i
        drho_dt[i] = 2.0 * rho[i] * sum_rho + hoop_density_rate(rho[i], v[i, 0], r_i)
        de_dt[i] = 2.0 / rho[i] * sum_e / r_i - a_hoop * v[i, 0]
        return
    acc[i, 0] = a0
    if d > 1:
        acc[i, 1] = a1
    if d > 2:
        acc[i, 2] = a2
    drho_dt[i] = 2.0 * rho[i] * sum_rho
    de_dt[i] = 2.0 / rho[i] * sum_e


@njit(cache=True, parallel=True)
def godunov_rates(n, st, mt, pr, sc, rates, star):
    """The GSPH Euler equations with Riemann fluxes, eq (20) (_row_rates), at order 1 Euler with
    the two-shock solver, one walk over each list: each entry solves its pair's Riemann problem
    itself from the particle values (right state i, left j, along n_ij). The other end solves
    the mirrored problem (sides swapped, n negated), which gives bitwise the same P* and -u*
    (physics.two_shock): the pair forces stay exactly antisymmetric, with no table of
    solutions to share and no search for the other end. Per list: the left states gathered
    into scratch rows, solved by two_shock_row (vectorised), floored for a gas (_gas_floor),
    then summed; the arithmetic of _two_shock_star entry by entry, in 0.68x its time (77k bar
    at h = 2 dx, two threads). star has a row per entry when a tool records the solutions
    (record_stars), else 0 rows. sc: the SchemeConfig."""
    # The groups are unpacked here, one field per statement, and the loop hands plain arrays
    # on (core.state: a group read inside a parallel loop cost the pair loop 2.6x).
    v = st.v
    rho = st.rho
    p = st.p
    c = st.c
    mat = st.mat
    vol = st.vol
    x = st.x
    radius = st.radius
    mat_eos = mt.eos
    mat_par = mt.par
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    rz = sc.axisymmetric
    drho_dt = rates.drho_dt
    acc = rates.acc
    de_dt = rates.de_dt
    record = star.shape[0] > 0
    d = v.shape[1]
    for blk in prange((n + BLOCK - 1) // BLOCK):
        lo, hi = blk * BLOCK, min(n, (blk + 1) * BLOCK)
        longest = 0
        for i in range(lo, hi):
            longest = max(longest, count[i])
        # one list's problems: the left states (j), i's velocity along each axis, the solutions
        rho_l = np.empty(longest)
        u_l = np.empty(longest)
        p_l = np.empty(longest)
        a_l = np.empty(longest)
        big_a_l = np.empty(longest)
        gas_l = np.empty(longest, dtype=np.bool_)
        u_r = np.empty(longest)
        p_star = np.empty(longest)
        u_star = np.empty(longest)
        p_mean = np.zeros(longest if rz else 1)
        for i in range(lo, hi):
            k0 = first[i]
            m = count[i]
            ka = mat[i]
            a_r, big_a_r = eos_shock_parameters(mat_eos[ka], mat_par[ka], rho[i], p[i], c[i])
            gas_r = eos_is_gas(mat_eos[ka])
            for t in range(m):
                k = k0 + t
                j = nbr[k]
                n0 = geo[k, GEO_N]
                n1 = geo[k, GEO_N + 1] if d > 1 else 0.0
                n2 = geo[k, GEO_N + 2] if d > 2 else 0.0
                u_r[t] = project(v, i, n0, n1, n2, d)
                u_l[t] = project(v, j, n0, n1, n2, d)
                kb = mat[j]
                rho_l[t] = rho[j]
                p_l[t] = p[j]
                a_l[t], big_a_l[t] = eos_shock_parameters(mat_eos[kb], mat_par[kb], rho[j], p[j], c[j])
                gas_l[t] = eos_is_gas(mat_eos[kb])
                if rz:
                    p_mean[t] = acoustic_mean_pressure(rho[j], c[j], p[j], rho[i], c[i], p[i])
            two_shock_row(m, rho_l, u_l, p_l, a_l, big_a_l, rho[i], u_r, p[i], a_r, big_a_r, p_star, u_star)
            for t in range(m):
                p_star[t] = _gas_floor(p_star[t], gas_l[t], gas_r)
            if record:
                for t in range(m):
                    star[k0 + t, 0] = p_star[t]
                    star[k0 + t, 1] = u_star[t]
                    if rz:
                        star[k0 + t, 2] = p_mean[t]
            _row_rates(i, k0, p_star, u_star, p_mean, 0, v, rho, p, x, radius, vol, count, nbr, geo, rz, drho_dt,
                       acc, de_dt)


@njit(cache=True, parallel=True)
def godunov_rates_from_stars(n, st, pr, sc, rates, star):
    """Eq (20) (_row_rates) from the solutions exact_pair_stars or two_shock_pair_stars left in
    star for both ends of every pair: with the exact solver, which iterates, and with the
    reconstructions, whose six states cost more than the solver (solved_once)."""
    v = st.v
    rho = st.rho
    p = st.p
    vol = st.vol
    x = st.x
    radius = st.radius
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    rz = sc.axisymmetric
    drho_dt = rates.drho_dt
    acc = rates.acc
    de_dt = rates.de_dt
    p_stars = star[:, 0]
    u_stars = star[:, 1]
    p_means = star[:, star.shape[1] - 1]  # rz: the P mean; never read otherwise
    for i in prange(n):
        _row_rates(i, first[i], p_stars, u_stars, p_means, first[i], v, rho, p, x, radius, vol, count, nbr, geo, rz,
                   drho_dt, acc, de_dt)


# A MUSCL state may differ from its particle's value by at most this factor (density, and
# pressure in a gas). Measured: 8 keeps Sod's errors unchanged; 4 costs Sod a little
# accuracy, 2 a lot (L1(rho) 0.0039 -> 0.0048 at 400 particles). Across a 1e6:1 jump in
# density and pressure (Sod's tube) the states are needed: with positivity as the only
# check the run fails at once (t = 4e-8); with 8 it runs to t = 0.086, when the gas
# expanding into the near-vacuum turns an internal energy negative (the vacuum-front
# weakness of the continuity density, as in the free-ended tube).
_MUSCL_FACTOR = 8.0


@njit(cache=True, inline="always")
def _within_factor(q_rec, q):
    return q <= _MUSCL_FACTOR * q_rec and q_rec <= _MUSCL_FACTOR * q


@njit(cache=True, inline="always")
def _admissible(rec, rho_a, p_a, gas_a, rho_b, p_b, gas_b):
    """Keep a pair's MUSCL states only if each stays within _MUSCL_FACTOR of its particle's
    density (and pressure, in a gas; both then stay positive); else the pair takes first-order
    states. Across a strong contact the two sides' reconstructions meet in the middle, and a
    light particle would be given the Riemann solution of a heavy one: it accelerates as the
    light particle it is while v* moves as the heavy state, and its internal energy goes
    negative within a step whatever the step size."""
    if not (_within_factor(rec[0], rho_a) and _within_factor(rec[3], rho_b)):
        return False
    if gas_a and not _within_factor(rec[1], p_a):
        return False
    if gas_b and not _within_factor(rec[4], p_b):
        return False
    return True


@njit(cache=True, inline="always")
def _muscl_pair(ia, ib, r, n0, n1, n2, d, dt, rho, p, c, u_r, u_l, grad_rho, grad_p, grad_v):
    """Limited second-order right (ia) and left (ib) states of rho, P and v . n, eqs (22)-(26)."""
    dq = (rho[ia] - rho[ib]) / r
    rho_r = muscl_right_state(rho[ia], van_leer_slope(dq, project(grad_rho, ia, n0, n1, n2, d)), r, c[ia], dt)
    rho_l = muscl_left_state(rho[ib], van_leer_slope(dq, project(grad_rho, ib, n0, n1, n2, d)), r, c[ib], dt)
    dq = (p[ia] - p[ib]) / r
    p_r = muscl_right_state(p[ia], van_leer_slope(dq, project(grad_p, ia, n0, n1, n2, d)), r, c[ia], dt)
    p_l = muscl_left_state(p[ib], van_leer_slope(dq, project(grad_p, ib, n0, n1, n2, d)), r, c[ib], dt)
    dq = (u_r - u_l) / r
    ur = muscl_right_state(u_r, van_leer_slope(dq, _projected_velocity_gradient(grad_v, ia, n0, n1, n2, d)), r, c[ia], dt)
    ul = muscl_left_state(u_l, van_leer_slope(dq, _projected_velocity_gradient(grad_v, ib, n0, n1, n2, d)), r, c[ib], dt)
    return rho_r, p_r, ur, rho_l, p_l, ul


@njit(cache=True, inline="always")
def _hancock_pair(ia, ib, r, n0, n1, n2, d, order, rho, p, u_r, u_l, grad_rho, grad_p, grad_v, rho_h, p_h, v_h):
    """Right (ia) and left (ib) states of rho, P and v . n at the pair's midpoint and t + dt/2:
    the half-step values, extrapolated in space by the van Leer slopes of the particle values
    at order 2, taken as they are at order 1."""
    uh_r = project(v_h, ia, n0, n1, n2, d)
    uh_l = project(v_h, ib, n0, n1, n2, d)
    if order == 1:
        return rho_h[ia], p_h[ia], uh_r, rho_h[ib], p_h[ib], uh_l
    dq = (rho[ia] - rho[ib]) / r
    rho_r = hancock_right_state(rho_h[ia], van_leer_slope(dq, project(grad_rho, ia, n0, n1, n2, d)), r)
    rho_l = hancock_left_state(rho_h[ib], van_leer_slope(dq, project(grad_rho, ib, n0, n1, n2, d)), r)
    dq = (p[ia] - p[ib]) / r
    p_r = hancock_right_state(p_h[ia], van_leer_slope(dq, project(grad_p, ia, n0, n1, n2, d)), r)
    p_l = hancock_left_state(p_h[ib], van_leer_slope(dq, project(grad_p, ib, n0, n1, n2, d)), r)
    dq = (u_r - u_l) / r
    ur = hancock_right_state(uh_r, van_leer_slope(dq, _projected_velocity_gradient(grad_v, ia, n0, n1, n2, d)), r)
    ul = hancock_left_state(uh_l, van_leer_slope(dq, _projected_velocity_gradient(grad_v, ib, n0, n1, n2, d)), r)
    return rho_r, p_r, ur, rho_l, p_l, ul
