"""Tests of the exact ideal-gas Riemann solver and the exact-solution sampler.

References: Toro, "Riemann Solvers and Numerical Methods for Fluid Dynamics",
3rd ed., ch. 4, tests 1-5 of Table 4.1 with the star states of Table 4.3
(gamma = 1.4).  Everything else is checked against independent relations
(a pure-Python bisection root of the pressure function, Rankine-Hugoniot
jump conditions, isentropic/Riemann-invariant relations, exact conservation
integrals), with tolerances at the 1e-12 level, so a wrong formula fails.
"""

import math

import numpy as np
import pytest

from gsph_cli.analysis.exact_riemann import sample_riemann, star_state, wave_positions
from gsph_cli.materials.ideal_gas import ideal_gas_sound_speed
from gsph_cli.physics.riemann import (
    MAX_NEWTON_ITER,
    PRESSURE_RTOL,
    exact_ideal_gas,
    exact_ideal_gas_diag,
)

EPS = np.finfo(float).eps
G = 1.4

# ---------------------------------------------------------------------------
# independent reference implementation (pure Python)
# ---------------------------------------------------------------------------


def ref_f(p, rho, pk, g):
    """Pressure function f_K (Toro eq. 4.6/4.7), written independently."""
    if p > pk:
        big_a = 2.0 / ((g + 1.0) * rho)
        big_b = (g - 1.0) / (g + 1.0) * pk
        return (p - pk) * math.sqrt(big_a) / math.sqrt(p + big_b)
    c = math.sqrt(g * pk / rho)
    return 2.0 * c / (g - 1.0) * math.expm1((g - 1.0) / (2.0 * g) * math.log(p / pk))


def ref_df(p, rho, pk, g):
    if p > pk:
        big_a = 2.0 / ((g + 1.0) * rho)
        big_b = (g - 1.0) / (g + 1.0) * pk
        return math.sqrt(big_a / (p + big_b)) * (1.0 - (p - pk) / (2.0 * (p + big_b)))
    c = math.sqrt(g * pk / rho)
    return (p / pk) ** (-(g + 1.0) / (2.0 * g)) / (rho * c)


def ref_pstar(rl, ul, pl, gl, rr, ur, pr, gr):
    """p* by plain geometric bisection, plus its condition number."""

    def f(p):
        return ref_f(p, rl, pl, gl) + ref_f(p, rr, pr, gr) + (ur - ul)

    lo, hi = 1e-300, max(pl, pr, 1e-300)
    while f(hi) < 0.0:
        hi *= 4.0
    for _ in range(400):
        mid = math.sqrt(lo) * math.sqrt(hi)
        if not lo < mid < hi:
            break
        if f(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    p = 0.5 * (lo + hi)
    scale = abs(ref_f(p, rl, pl, gl)) + abs(ref_f(p, rr, pr, gr)) + abs(ur - ul)
    cond = scale / (p * (ref_df(p, rl, pl, gl) + ref_df(p, rr, pr, gr)))
    return p, cond


def ref_crit(rl, pl, gl, rr, pr, gr):
    """Critical velocity difference of the pressure positivity condition."""
    return (2.0 * math.sqrt(gl * pl / rl) / (gl - 1.0)
            + 2.0 * math.sqrt(gr * pr / rr) / (gr - 1.0))


def random_states(n, seed, same_gamma=False, ratio_decades=8):
    """Random non-vacuum Riemann problems with extreme ratios."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        rl, rr = 10.0 ** rng.uniform(-4, 4, 2)
        pl = 10.0 ** rng.uniform(-4, 4)
        pr = pl * 10.0 ** rng.uniform(-ratio_decades, ratio_decades)
        gl, gr = rng.uniform(1.1, 3.0, 2)
        if same_gamma:
            gr = gl
        crit = ref_crit(rl, pl, gl, rr, pr, gr)
        du = crit * rng.uniform(-5.0, 0.99)
        ul = rng.normal() * crit
        out.append((rl, ul, pl, gl, rr, ul + du, pr, gr))
    return out


# ---------------------------------------------------------------------------
# Toro Table 4.3
# ---------------------------------------------------------------------------

# (left, right, published (p*, u*, rho*L, rho*R) as strings: the number of
# decimals published fixes the tolerance, half a unit of the last digit)
TORO = {
    1: ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), ("0.30313", "0.92745", "0.42632", "0.26557")),
    2: ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), ("0.00189", "0.00000", "0.02185", "0.02185")),
    3: ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), ("460.894", "19.5975", "0.57506", "5.99924")),
    4: ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), ("46.0950", "-6.19633", "5.99242", "0.57511")),
    5: ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950),
        ("1691.64", "8.68975", "14.2823", "31.0426")),
}

# Toro's own program stops at a relative pressure change of 1e-6, and his
# test-5 p* and u* are off by 0.7 and 2.4 units of the last printed digit
# from the converged values (1691.64696, 8.689774); allow 3 units there.
LOOSE_DIGITS = {(5, 0): 3.0, (5, 1): 3.0}


def _last_digit(s):
    """Value of one unit in the last published digit."""
    decimals = len(s.split(".")[1]) if "." in s else 0
    return 10.0 ** (-decimals)


@pytest.mark.parametrize("test", sorted(TORO))
def test_toro_table_4_3(test):
    left, right, published = TORO[test]
    got = star_state(left, right, G)
    for k, (val, pub) in enumerate(zip(got, published)):
        tol = LOOSE_DIGITS.get((test, k), 0.5) * _last_digit(pub)
        assert abs(val - float(pub)) <= tol, (test, k, val, pub)
    p, u = exact_ideal_gas(*left, G, *right, G)
    assert (p, u) == got[:2]


# converged star states (this solver; each cross-checked below against the
# independent bisection and the jump relations)
TORO_CONVERGED = {
    1: (0.30313017805064, 0.92745262004895, 0.42631942817850, 0.26557371170531),
    2: (0.00189387342005, 0.0, 0.02185211820681, 0.02185211820681),
    3: (460.89378749138, 19.597451388723, 0.57506229847656, 5.9992407047962),
    4: (46.095044248868, -6.1963282497870, 5.9924168635152, 0.57511278978241),
    5: (1691.6469553991, 8.6897744116324, 14.282349951978, 31.042601641620),
}


@pytest.mark.parametrize("test", sorted(TORO))
def test_toro_full_precision(test):
    left, right, _ = TORO[test]
    p, u, rl, rr = star_state(left, right, G)
    p_ref, cond = ref_pstar(*left, G, *right, G)
    assert abs(p - p_ref) <= (PRESSURE_RTOL + 32 * EPS * cond) * p_ref
    ref = TORO_CONVERGED[test]
    for val, r in zip((p, u, rl, rr), ref):
        assert abs(val - r) <= 2e-12 * max(abs(r), 1.0), (test, val, r)


def test_toro_iteration_counts_and_symmetric_u():
    for left, right, _ in TORO.values():
        _, _, it = exact_ideal_gas_diag(*left, G, *right, G)
        assert 1 <= it <= 5
    # symmetric 123 problem: u* exactly 0, rho*L == rho*R exactly
    p, u, rl, rr = star_state(*TORO[2][:2], G)
    assert u == 0.0 and rl == rr


# ---------------------------------------------------------------------------
# accuracy against the independent bisection, random and two-gamma states
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("same_gamma", [True, False])
def test_random_states_against_bisection(same_gamma):
    worst = 0.0
    for s in random_states(300, seed=11 + same_gamma, same_gamma=same_gamma):
        p, u, it = exact_ideal_gas_diag(*s)
        p_ref, cond = ref_pstar(*s)
        err = abs(p - p_ref) / p_ref
        assert err <= PRESSURE_RTOL + 32 * EPS * cond, (s, p, p_ref, cond)
        if cond < 10.0:
            worst = max(worst, err)
        assert it <= 20
    assert worst <= PRESSURE_RTOL


def _wave_check(rho_k, u_k, p_k, g, p_star, u_star, side):
    """Check the K-wave relations with independent physics; returns rho*_K.

    side = -1 for the left wave, +1 for the right wave.
    """
    c_k = math.sqrt(g * p_k / rho_k)
    if p_star > p_k:
        # shock: Hugoniot density, then shock speed from mass conservation;
        # momentum and energy conservation across the shock must then hold.
        mu = (g - 1.0) / (g + 1.0)
        rho_s = rho_k * (p_star / p_k + mu) / (mu * p_star / p_k + 1.0)
        speed = (rho_s * u_star - rho_k * u_k) / (rho_s - rho_k)
        m_k = rho_k * (u_k - speed)
        m_s = rho_s * (u_star - speed)
        assert abs(m_k - m_s) <= 1e-10 * abs(m_k)
        mom_k = rho_k * (u_k - speed) ** 2 + p_k
        mom_s = rho_s * (u_star - speed) ** 2 + p_star
        assert abs(mom_k - mom_s) <= 1e-10 * mom_k
        h_k = g / (g - 1.0) * p_k / rho_k + 0.5 * (u_k - speed) ** 2
        h_s = g / (g - 1.0) * p_star / rho_s + 0.5 * (u_star - speed) ** 2
        assert abs(h_k - h_s) <= 1e-10 * h_k
        # entropy condition: the shock is compressive
        assert rho_s > rho_k and side * (speed - u_star) > 0.0
        return rho_s
    # rarefaction: isentropic, Riemann invariant across the fan conserved
    rho_s = rho_k * (p_star / p_k) ** (1.0 / g)
    c_s = math.sqrt(g * p_star / rho_s)
    j_k = u_k - side * 2.0 * c_k / (g - 1.0)
    j_s = u_star - side * 2.0 * c_s / (g - 1.0)
    assert abs(j_k - j_s) <= 1e-10 * (abs(u_k) + c_k)
    return rho_s


def test_two_gamma_jump_conditions_and_residual():
    n_shock = n_rare = 0
    for s in random_states(300, seed=5, ratio_decades=4):
        rl, ul, pl, gl, rr, ur, pr, gr = s
        assert gl != gr
        p, u = exact_ideal_gas(*s)
        scale = math.sqrt(gl * pl / rl) + math.sqrt(gr * pr / rr) + abs(ul) + abs(ur)
        # residual of the pressure equation with the per-side gammas
        res = ref_f(p, rl, pl, gl) + ref_f(p, rr, pr, gr) + (ur - ul)
        assert abs(res) <= 1e-10 * scale
        # velocity continuous across the contact (pressure is by construction)
        u_from_left = ul - ref_f(p, rl, pl, gl)
        u_from_right = ur + ref_f(p, rr, pr, gr)
        assert abs(u_from_left - u) <= 1e-10 * scale
        assert abs(u_from_right - u) <= 1e-10 * scale
        _wave_check(rl, ul, pl, gl, p, u, -1)
        _wave_check(rr, ur, pr, gr, p, u, +1)
        n_shock += (p > pl) + (p > pr)
        n_rare += (p <= pl) + (p <= pr)
    assert n_shock > 100 and n_rare > 100


def test_two_gamma_uses_each_sides_gamma():
    # same data, swapping which side has which gamma must change the answer,
    # and a single-gamma solve must differ from the two-gamma solve
    left, right = (1.0, 0.0, 1.0), (0.125, 0.0, 0.1)
    p12, _ = exact_ideal_gas(*left, 1.2, *right, 5.0 / 3.0)
    p21, _ = exact_ideal_gas(*left, 5.0 / 3.0, *right, 1.2)
    p11, _ = exact_ideal_gas(*left, 1.2, *right, 1.2)
    assert len({p12, p21, p11}) == 3
    for gl, gr, p in ((1.2, 5.0 / 3.0, p12), (5.0 / 3.0, 1.2, p21)):
        p_ref, cond = ref_pstar(*left, gl, *right, gr)
        assert abs(p - p_ref) <= (PRESSURE_RTOL + 32 * EPS * cond) * p_ref


# ---------------------------------------------------------------------------
# mirror symmetry (bitwise)
# ---------------------------------------------------------------------------


def _mirror_states(n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        rl, rr = 10.0 ** rng.uniform(-3, 3, 2)
        pl = 10.0 ** rng.uniform(-4, 4)
        pr = pl * 10.0 ** rng.uniform(-8, 8)          # ratios 1e-8 .. 1e8
        gl = rng.uniform(1.1, 3.0)
        gr = gl if i % 2 else rng.uniform(1.1, 3.0)
        crit = ref_crit(rl, pl, gl, rr, pr, gr)
        kind = i % 10
        if kind < 6:
            du = crit * rng.uniform(-4.0, 0.95)        # generic
        elif kind == 6:
            du = crit * (1.0 - 10.0 ** rng.uniform(-10, -1))   # near vacuum
        elif kind == 7:
            du = crit * rng.uniform(1.0, 2.0)          # vacuum generated
        elif kind == 8:
            du = -crit * 10.0 ** rng.uniform(0, 3)     # strong collision
            pl = 0.0 if rng.random() < 0.5 else pl     # sometimes a cold gas
        else:
            du = crit * rng.uniform(-1.0, 0.5)
            if rng.random() < 0.5:                      # vacuum side
                rr, pr = 0.0, 0.0
        ul = rng.normal() * max(crit, 1.0)
        out.append((rl, ul, pl, gl, rr, ul + du, pr, gr))
    return out


def test_mirror_symmetry_bitwise():
    states = _mirror_states(1000, seed=2024)
    for s in states:
        rl, ul, pl, gl, rr, ur, pr, gr = s
        p, u = exact_ideal_gas(rl, ul, pl, gl, rr, ur, pr, gr)
        pm, um = exact_ideal_gas(rr, -ur, pr, gr, rl, -ul, pl, gl)
        assert math.isfinite(p) and math.isfinite(u), s
        assert p >= 0.0
        assert p == pm and u == -um, (s, p, pm, u, um)


# ---------------------------------------------------------------------------
# vacuum and degenerate states
# ---------------------------------------------------------------------------


def test_vacuum_generation():
    left, right = (1.0, -4.0, 0.4), (1.0, 4.0, 0.4)
    p, u = exact_ideal_gas(*left, G, *right, G)
    assert p == 0.0 and u == 0.0
    # asymmetric: u* = mean of the two vacuum-front velocities
    left, right = (1.0, -4.0, 0.4), (0.5, 5.0, 0.2)
    p, u = exact_ideal_gas(*left, G, *right, 1.6)
    cl, cr = math.sqrt(G * 0.4), math.sqrt(1.6 * 0.2 / 0.5)
    expect = 0.5 * ((-4.0 + 2.0 * cl / (G - 1.0)) + (5.0 - 2.0 * cr / 0.6))
    assert p == 0.0 and abs(u - expect) <= 1e-15 * 5.0
    # star_state of a vacuum-generating problem
    assert star_state((1.0, -4.0, 0.4), (1.0, 4.0, 0.4), G) == (0.0, 0.0, 0.0, 0.0)


def test_vacuum_threshold_continuity():
    rl, pl, rr, pr = 1.0, 0.4, 0.5, 0.3
    crit = ref_crit(rl, pl, G, rr, pr, G)
    ul = -0.3
    p_at, u_at = exact_ideal_gas(rl, ul, pl, G, rr, ul + crit, pr, G)
    assert p_at == 0.0
    p_below, u_below = exact_ideal_gas(rl, ul, pl, G, rr, ul + crit * (1 - 1e-9), pr, G)
    assert 0.0 < p_below < 1e-40
    assert abs(u_below - u_at) <= 1e-8 * crit
    # just below: 123-like problem with tiny but positive, accurate p*
    s = (rl, ul, pl, G, rr, ul + 0.999 * crit, pr, G)
    p, _ = exact_ideal_gas(*s)
    p_ref, cond = ref_pstar(*s)
    assert abs(p - p_ref) <= (PRESSURE_RTOL + 32 * EPS * cond) * p_ref


def test_vacuum_input_states():
    cl = math.sqrt(G * 1.0 / 1.0)
    p, u = exact_ideal_gas(1.0, 0.5, 1.0, G, 0.0, 7.0, 0.0, G)     # right vacuum
    assert p == 0.0 and u == 0.5 + 2.0 * cl / (G - 1.0)
    p, u = exact_ideal_gas(0.0, 3.0, 5.0, G, 1.0, 0.5, 1.0, G)     # left vacuum
    assert p == 0.0 and u == 0.5 - 2.0 * cl / (G - 1.0)
    p, u = exact_ideal_gas(0.0, 1.0, 0.0, G, 0.0, 3.0, 0.0, G)     # both vacuum
    assert p == 0.0 and u == 2.0


def test_cold_gas_collision_strong_shock_limit():
    # p_L = p_R = 0 (c = 0, rho > 0): exact answer sqrt(A_L p) + sqrt(A_R p) = -du
    for rl, rr, ul, ur, gl, gr in ((1.0, 1.0, 1.0, -1.0, G, G),
                                   (2.0, 0.5, 3.0, -1.0, 1.2, 5.0 / 3.0)):
        p, u = exact_ideal_gas(rl, ul, 0.0, gl, rr, ur, 0.0, gr)
        sa = math.sqrt(2.0 / ((gl + 1.0) * rl)) + math.sqrt(2.0 / ((gr + 1.0) * rr))
        p_exact = ((ul - ur) / sa) ** 2
        assert abs(p - p_exact) <= 1e-13 * p_exact
        assert abs((ul - math.sqrt(2.0 / ((gl + 1.0) * rl) * p)) - u) <= 1e-13 * abs(ul)
    # separating cold gases: vacuum, u* = mean velocity
    assert exact_ideal_gas(1.0, -1.0, 0.0, G, 1.0, 2.0, 0.0, G) == (0.0, 0.5)
    # negative pressure is treated as zero
    assert exact_ideal_gas(1.0, 1.0, -3.0, G, 1.0, -1.0, 0.0, G) == \
        exact_ideal_gas(1.0, 1.0, 0.0, G, 1.0, -1.0, 0.0, G)


def test_extreme_inputs_finite():
    cases = [
        (1.0, 0.0, 1e-300, G, 1.0, 0.0, 1e300, G),
        (1e-300, 0.0, 1.0, G, 1e300, 0.0, 1.0, G),
        (1.0, 1e-200, 0.0, G, 1.0, -1e-200, 0.0, G),
        (1.0, 0.0, 1.0, 1.0000001, 1.0, 0.0, 0.1, 1.4),
        (1.0, 0.0, 1.0, 100.0, 1.0, 0.0, 1e-3, 1.0001),
        (1.0, 1e6, 1.0, G, 1.0, -1e6, 1.0, G),
    ]
    for s in cases:
        p, u, it = exact_ideal_gas_diag(*s)
        assert math.isfinite(p) and math.isfinite(u) and p >= 0.0, s
        assert it <= MAX_NEWTON_ITER + 1


def test_ideal_gas_sound_speed():
    assert ideal_gas_sound_speed(1.0, 1.0, G) == math.sqrt(G)
    assert ideal_gas_sound_speed(0.0, 1.0, G) == 0.0
    assert ideal_gas_sound_speed(1.0, 0.0, G) == 0.0


# ---------------------------------------------------------------------------
# sampler
# ---------------------------------------------------------------------------

SOD_L, SOD_R = (1.0, 0.0, 1.0), (0.125, 0.0, 0.1)


def test_sod_wave_positions():
    w = wave_positions(SOD_L, SOD_R, G, 0.2, x0=0.0)
    assert w["left_wave"] == "rarefaction" and w["right_wave"] == "shock"
    for key, pub in (("left_head", -0.23664), ("left_tail", -0.01405),
                     ("contact", 0.18549), ("right_head", 0.35043)):
        assert abs(w[key] - pub) <= 0.5e-5, (key, w[key])
    assert w["right_head"] == w["right_tail"]
    assert w["contact_left"] == w["contact_right"] == w["contact"]
    # exact values (c_L t, (u* - c*_L) t, u* t, S_R t)
    p, u, rl, rr = star_state(SOD_L, SOD_R, G)
    assert abs(w["left_head"] + math.sqrt(G) * 0.2) <= 1e-15
    assert abs(w["left_tail"] - (u - math.sqrt(G * p / rl)) * 0.2) <= 1e-15
    assert abs(w["contact"] - u * 0.2) <= 1e-15
    # shock speed from mass conservation across the shock
    assert abs(w["right_head"] - 0.2 * rr * u / (rr - 0.125)) <= 1e-13
    # shift of the origin
    w2 = wave_positions(SOD_L, SOD_R, G, 0.2, x0=0.5)
    assert abs(w2["contact"] - 0.5 - w["contact"]) <= 1e-15


def test_sod_sampler_states_around_waves():
    t = 0.2
    w = wave_positions(SOD_L, SOD_R, G, t)
    p, u, rl, rr = star_state(SOD_L, SOD_R, G)
    d = 1e-9
    probes = {
        w["left_head"] - d: SOD_L,
        w["left_tail"] + d: (rl, u, p),
        w["contact"] - d: (rl, u, p),
        w["contact"] + d: (rr, u, p),
        w["right_head"] - d: (rr, u, p),
        w["right_head"] + d: SOD_R,
        -0.5: SOD_L,
        0.5: SOD_R,
    }
    x = np.array(list(probes))
    rho_s, u_s, p_s, e_s = sample_riemann(x, t, SOD_L, SOD_R, G)
    for i, (r0, u0, p0) in enumerate(probes.values()):
        assert rho_s[i] == r0 and u_s[i] == u0 and p_s[i] == p0, (x[i], rho_s[i], u_s[i], p_s[i])
    assert np.all(e_s == p_s / ((G - 1.0) * rho_s))
    # the fan joins both sides continuously
    for edge, (r0, u0, p0) in ((w["left_head"] + d, SOD_L), (w["left_tail"] - d, (rl, u, p))):
        r, uu, pp, _ = sample_riemann(np.array([edge]), t, SOD_L, SOD_R, G)
        assert abs(r[0] - r0) < 1e-7 and abs(uu[0] - u0) < 1e-7 and abs(pp[0] - p0) < 1e-7


@pytest.mark.parametrize("test", [1, 2, 3, 4, 5])
def test_sampler_fan_relations(test):
    left, right, _ = TORO[test]
    t = 0.05
    w = wave_positions(left, right, G, t)
    for side, (rk, uk, pk), sign in (("left", left, -1.0), ("right", right, 1.0)):
        if w[side + "_wave"] != "rarefaction":
            continue
        a, b = sorted((w[side + "_head"], w[side + "_tail"]))
        x = np.linspace(a, b, 41)[1:-1]
        rho, u, p, _ = sample_riemann(x, t, left, right, G)
        c = np.sqrt(G * p / rho)
        ck = math.sqrt(G * pk / rk)
        # isentropic
        np.testing.assert_allclose(p / rho ** G, pk / rk ** G, rtol=1e-12)
        # Riemann invariant carried through the fan
        np.testing.assert_allclose(u - sign * 2.0 * c / (G - 1.0),
                                   uk - sign * 2.0 * ck / (G - 1.0),
                                   rtol=0, atol=1e-12 * (abs(uk) + ck))
        # the fan is centred: x/t is the characteristic speed u -+ c
        np.testing.assert_allclose(u + sign * c, x / t, rtol=0,
                                   atol=1e-12 * (abs(uk) + ck))


@pytest.mark.parametrize("test", [1, 3, 4, 5])
def test_sampler_shock_jump_conditions(test):
    left, right, _ = TORO[test]
    t = 0.05
    w = wave_positions(left, right, G, t)
    for side in ("left", "right"):
        if w[side + "_wave"] != "shock":
            continue
        xs = w[side + "_head"]
        speed = xs / t
        d = 1e-9 * max(1.0, abs(xs))
        rho, u, p, e = sample_riemann(np.array([xs - d, xs + d]), t, left, right, G)
        v = u - speed
        m = rho * v
        assert abs(m[0] - m[1]) <= 1e-12 * abs(m[0])
        mom = m * v + p
        assert abs(mom[0] - mom[1]) <= 1e-12 * mom[0]
        h = e + p / rho + 0.5 * v ** 2
        assert abs(h[0] - h[1]) <= 1e-12 * h[0]


def _integrals(x_breaks, t, left, right, gamma, x0):
    """Exact integrals of rho, rho u, E over [x_breaks[0], x_breaks[-1]].

    Piecewise Gauss-Legendre between the wave positions: the solution is
    constant or, in a fan, a polynomial in x of degree <= 7 for gamma = 1.4,
    so 8 nodes integrate each piece exactly.
    """
    nodes, weights = np.polynomial.legendre.leggauss(8)
    total = np.zeros(3)
    for a, b in zip(x_breaks[:-1], x_breaks[1:]):
        if b <= a:
            continue
        x = 0.5 * (a + b) + 0.5 * (b - a) * nodes
        rho, u, p, _ = sample_riemann(x, t, left, right, gamma, x0=x0)
        q = np.array([rho, rho * u, p / (gamma - 1.0) + 0.5 * rho * u * u])
        total += 0.5 * (b - a) * (q @ weights)
    return total


def _flux(w, gamma):
    rho, u, p = w
    en = p / (gamma - 1.0) + 0.5 * rho * u * u
    return np.array([rho * u, rho * u * u + p, u * (en + p)])


def _cons(w, gamma):
    rho, u, p = w
    return np.array([rho, rho * u, p / (gamma - 1.0) + 0.5 * rho * u * u])


CONSERVATION_CASES = [TORO[k][:2] for k in sorted(TORO)] + [
    ((1.0, -4.0, 0.4), (1.0, 4.0, 0.4)),      # vacuum generated
    ((1.0, 0.5, 1.0), (0.0, 0.0, 0.0)),       # expansion into vacuum (right)
    ((0.0, 0.0, 0.0), (0.5, -0.3, 2.0)),      # expansion into vacuum (left)
]


@pytest.mark.parametrize("case", range(len(CONSERVATION_CASES)))
def test_sampler_conservation(case):
    left, right = CONSERVATION_CASES[case]
    t, x0 = 0.03, 0.1
    w = wave_positions(left, right, G, t, x0=x0)
    keys = ("left_head", "left_tail", "contact_left", "contact_right",
            "right_tail", "right_head")
    inner = [w[k] for k in keys]
    half = 2.0 * max(abs(v - x0) for v in inner) + 0.1
    a, b = x0 - half, x0 + half
    breaks = np.array([a] + sorted(inner) + [b])
    got = _integrals(breaks, t, left, right, G, x0)
    # d/dt of the integral over [a, b] is F(left) - F(right)
    expect = ((x0 - a) * _cons(left, G) + (b - x0) * _cons(right, G)
              + t * (_flux(left, G) - _flux(right, G)))
    scale = np.abs(expect) + (b - a) * (np.abs(_cons(left, G)) + np.abs(_cons(right, G)))
    assert np.all(np.abs(got - expect) <= 1e-12 * scale), (got, expect)


def test_sampler_vacuum_structure():
    left, right = (1.0, -4.0, 0.4), (1.0, 4.0, 0.4)
    t = 0.1
    w = wave_positions(left, right, G, t)
    c = math.sqrt(G * 0.4)
    assert abs(w["contact_left"] - (-4.0 + 2.0 * c / (G - 1.0)) * t) <= 1e-15
    assert abs(w["contact_right"] - (4.0 - 2.0 * c / (G - 1.0)) * t) <= 1e-15
    assert w["left_tail"] == w["contact_left"]
    x = np.linspace(w["contact_left"], w["contact_right"], 9)[1:-1]
    rho, u, p, e = sample_riemann(x, t, left, right, G)
    assert np.all(rho == 0.0) and np.all(p == 0.0) and np.all(e == 0.0)
    np.testing.assert_allclose(u, x / t, rtol=1e-15)
    # density goes to zero continuously at the fronts
    r, _, _, _ = sample_riemann(np.array([w["contact_left"] - 1e-6]), t, left, right, G)
    assert 0.0 < r[0] < 1e-20
    # one-sided vacuum: front at u_L + 2 c_L/(gamma - 1), fan all the way
    left, right = (1.0, 0.5, 1.0), (0.0, 0.0, 0.0)
    w = wave_positions(left, right, G, t)
    front = (0.5 + 2.0 * math.sqrt(G) / (G - 1.0)) * t
    assert abs(w["contact"] - front) <= 1e-15 and w["right_wave"] == "none"
    rho, u, p, _ = sample_riemann(np.array([front - 1e-3, front + 1e-3]), t, left, right, G)
    assert rho[0] > 0.0 and rho[1] == 0.0 and p[1] == 0.0


def test_sampler_input_validation_and_shape():
    with pytest.raises(ValueError):
        sample_riemann(np.zeros(3), 0.0, SOD_L, SOD_R, G)
    with pytest.raises(ValueError):
        sample_riemann(np.zeros(3), 0.1, SOD_L, SOD_R, 1.0)
    with pytest.raises(ValueError):
        star_state((1.0, 0.0, -1.0), SOD_R, G)
    x = np.linspace(-0.5, 0.5, 12).reshape(3, 4)
    out = sample_riemann(x, 0.2, SOD_L, SOD_R, G)
    assert all(a.shape == (3, 4) for a in out)
