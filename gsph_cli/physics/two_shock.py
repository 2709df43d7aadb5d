"""Dukowicz (1985) non-iterative two-shock Riemann solver, for any EOS.

Each side K (state rho_K, u_K, p_K) is joined to the star state (p*, u*) by a
shock whose speed relative to the fluid is linear in the velocity jump,
Us - u = a_K + A_K |u* - u_K| (a, A from ``eos.eos_shock_parameters``: a = c,
A = (gamma + 1)/2 for a gas; a = c0, A = s for a solid).  With the shock
impedance W_K = rho_K (a_K + A_K |u* - u_K|) the two branches are
(Dukowicz 1985, the impedance form)::

    p* = p_R + W_R (u* - u_R) = p_L - W_L (u* - u_L).

Solution
--------
Write x_L = u_L - u* and x_R = u* - u_R for the compression taken by each side
(> 0 compression, < 0 expansion) and w_K(x) = rho_K (a_K + A_K |x|) x, so that
p* = p_L + w_L(x_L) = p_R + w_R(x_R).  With the mean velocity ubar = (u_L + u_R)/2,
the half approach speed d = (u_L - u_R)/2 and u* = ubar + y, x_L = d - y and
x_R = d + y, and

    G(y) = (p_R + w_R(d + y)) - (p_L + w_L(d - y))

is continuous and non-decreasing, strictly increasing whenever some rho a or
rho A is positive: the root is unique.  G is quadratic on each of the three
intervals cut by the kinks y = -|d| and y = +|d|.  With sigma_K = sign(x_K) on
the interval holding the root (found from the signs of G at the kinks) and
q_K = sigma_K rho_K A_K, z_K = rho_K a_K, G(y) = alpha y^2 + beta y + gamma with

    alpha = q_R - q_L,
    beta  = (z_L + z_R) + 2 d (q_L + q_R),
    gamma = (p_R - p_L) + d (z_R - z_L) + d^2 (q_R - q_L).

The root is the one where G' = 2 alpha y + beta = +sqrt(beta^2 - 4 alpha gamma)
(G increases through it): y = -2 gamma/(beta + sqrt(.)) for beta >= 0 (no
cancellation, and the linear root -gamma/beta when alpha = 0: A = 0, or equal
rho A on both sides in the same-sign case), y = (sqrt(.) - beta)/(2 alpha) for
beta < 0.  The one degenerate
case, beta + sqrt(.) = 0, happens only when every impedance at the root
vanishes (both sides cold and at rest relative to each other, or empty) and
returns y = 0.  p* is the mean of the two branch pressures (equal up to
round-off).

Mirror symmetry
---------------
Swapping the sides and negating the velocities maps d -> d, ubar -> -ubar,
(x_L, x_R) -> (x_R, x_L), alpha -> -alpha, beta -> beta, gamma -> -gamma and the
kink tests onto each other.  Every expression above is a commutative sum or
product of per-side terms or an exact negation of one, so the mirrored problem
yields bitwise the same p* and bitwise -u*.

Tension and expansion
---------------------
Nothing in the closed form needs p > 0: states in tension (p_K < 0, solids) are
solved as they are, and nothing is capped or clipped.  In expansion (x_K < 0)
the branch w_K(x) = rho_K (a_K + A_K |x|) x falls faster than the acoustic one,
so a strongly separating pair yields p* below both p_K and possibly negative.
That is tension for a solid; for a gas it is the two-shock approximation
failing where the exact solver would open a vacuum, and a caller that mixes
gases into this solver should clip p* at 0 itself.  For finite input with
rho, a, A >= 0 the result is always finite.

Scalar float64 in/out, allocation-free and exception-free, for other @njit code.
"""

import math

from numba import njit


@njit(cache=True, error_model="numpy", inline="always")
def _branch_pressure(p, rho, a, big_a, x):
    """p + W x, W = rho (a + A |x|): the shock branch of one side (Dukowicz 1985)."""
    return p + rho * (a + big_a * abs(x)) * x


@njit(cache=True, error_model="numpy", inline="always")
def two_shock(rho_l, u_l, p_l, a_l, big_a_l, rho_r, u_r, p_r, a_r, big_a_r):
    """Star state ``(p_star, u_star)`` of Dukowicz's two-shock approximation.

    Left state (rho_l, u_l, p_l) with shock law a_l + big_a_l |du|, right likewise
    (see the module docstring for the equations, the root choice, mirror
    symmetry and tension).
    """
    z_l = rho_l * a_l
    z_r = rho_r * a_r
    m_l = rho_l * big_a_l
    m_r = rho_r * big_a_r
    ubar = 0.5 * (u_l + u_r)
    d = 0.5 * (u_l - u_r)
    jump = u_l - u_r
    dp = p_r - p_l

    # G at the kinks y = -|d| and y = +|d|: one side takes the whole jump there. Every
    # choice below is a select, no branch: the signs are random from pair to pair, and the
    # branches cost the solve 11% (77k Taylor bar, h = 2 dx).
    wl = rho_l * (a_l + big_a_l * abs(jump)) * jump
    wr = rho_r * (a_r + big_a_r * abs(jump)) * jump
    closing = jump >= 0.0
    g_left = dp - wl
    g_right = dp + wr
    g_lo = g_left if closing else g_right
    g_hi = g_right if closing else g_left

    # signs of x_L, x_R on the interval holding the root: (+, -) if G > 0 at the lower kink,
    # else (-, +) if G < 0 at the upper one, else both the sign of the jump
    sig_jump = 1.0 if closing else -1.0
    sig_l = 1.0 if g_lo > 0.0 else (-1.0 if g_hi < 0.0 else sig_jump)
    sig_r = -1.0 if g_lo > 0.0 else (1.0 if g_hi < 0.0 else sig_jump)
    q_l = sig_l * m_l
    q_r = sig_r * m_r

    # G(y) = alpha y^2 + beta y + gamma on that interval (module docstring)
    alpha = q_r - q_l
    beta = (z_l + z_r) + 2.0 * d * (q_l + q_r)
    gamma = (dp + d * (z_r - z_l)) + (d * d) * alpha
    disc = beta * beta - 4.0 * (alpha * gamma)
    sq = math.sqrt(disc if disc > 0.0 else 0.0)
    # y = -2 gamma / (beta + sq) for beta >= 0, (sq - beta) / (2 alpha) otherwise; 0 where
    # that denominator vanishes (one division, its denominator made safe there)
    upper = beta >= 0.0
    num = -2.0 * gamma if upper else sq - beta
    den = beta + sq if upper else 2.0 * alpha
    solvable = den > 0.0 if upper else alpha != 0.0
    y = num / (den if solvable else 1.0)
    if not solvable:
        y = 0.0

    x_l = d - y
    x_r = d + y
    p_star = 0.5 * (_branch_pressure(p_l, rho_l, a_l, big_a_l, x_l)
                    + _branch_pressure(p_r, rho_r, a_r, big_a_r, x_r))
    return p_star, ubar + y


@njit(cache=True, error_model="numpy")
def two_shock_row(m, rho_l, u_l, p_l, a_l, big_a_l, rho_r, u_r, p_r, a_r, big_a_r, p_star, u_star):
    """two_shock for m problems that share the right side's rho_r, p_r, a_r, big_a_r (one
    particle against its neighbours), their other inputs the first m entries of arrays, into
    p_star[:m] and u_star[:m]; the same arithmetic, so bitwise the same results.

    A function of its own and not inlined into the caller's parallel loop: called, its loop
    is vectorised (four solves to an AVX2 instruction: the select-only solve has no branch
    to stop it); inlined there, it stays scalar (77k bar at h = 2 dx, order 1: the rates
    kernel 47 -> 32 ms, two threads)."""
    for t in range(m):
        p_star[t], u_star[t] = two_shock(rho_l[t], u_l[t], p_l[t], a_l[t], big_a_l[t],
                                         rho_r, u_r[t], p_r, a_r, big_a_r)
