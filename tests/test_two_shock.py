"""Tests of the Dukowicz (1985) two-shock solver, gsph_cli.physics.two_shock.

References: the Hugoniot pressure of a symmetric impact, rho0 (c0 + s up) up
(docs/REFERENCE.md); the two-shock equations p* = p_R + W_R (u* - u_R) =
p_L - W_L (u* - u_L), W_K = rho_K (a_K + A_K |u* - u_K|), solved here
independently by bisection; the exact ideal-gas solver for gases.
"""

import math

import numpy as np
import pytest

from gsph_cli.physics.eos import MIE_GRUNEISEN, N_EOS_PARAMETERS, eos_shock_parameters
from gsph_cli.physics.riemann import exact_ideal_gas
from gsph_cli.physics.two_shock import two_shock

IRON = (7850.0, 3630.0, 1.8)  # rho0, c0, s (docs/REFERENCE.md)
ALUMINIUM = (2785.0, 5328.0, 1.338)
GAMMA = 1.4
A_GAS = 0.5 * (GAMMA + 1.0)


def gas_c(rho, p):
    return math.sqrt(GAMMA * p / rho)


def impedance(rho, a, big_a, du):
    return rho * (a + big_a * abs(du))


def reference_two_shock(rho_l, u_l, p_l, a_l, big_a_l, rho_r, u_r, p_r, a_r, big_a_r):
    """Root of g(u) = [p_R + W_R (u - u_R)] - [p_L - W_L (u - u_L)] by plain bisection."""

    def g(u):
        return (p_r + impedance(rho_r, a_r, big_a_r, u - u_r) * (u - u_r)) - (
            p_l - impedance(rho_l, a_l, big_a_l, u - u_l) * (u - u_l))

    lo, hi = min(u_l, u_r) - 1.0, max(u_l, u_r) + 1.0
    while g(lo) > 0.0:
        lo -= 2.0 * (hi - lo)
    while g(hi) < 0.0:
        hi += 2.0 * (hi - lo)
    for _ in range(400):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if g(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    u = 0.5 * (lo + hi)
    return p_r + impedance(rho_r, a_r, big_a_r, u - u_r) * (u - u_r), u


def branches(rho_l, u_l, p_l, a_l, big_a_l, rho_r, u_r, p_r, a_r, big_a_r, u):
    """(right branch, left branch) pressures at u."""
    return (p_r + impedance(rho_r, a_r, big_a_r, u - u_r) * (u - u_r),
            p_l - impedance(rho_l, a_l, big_a_l, u - u_l) * (u - u_l))


def solid_state(material, u, p=0.0):
    rho0, c0, s = material
    return (rho0, u, p, c0, s)


# ---------------------------------------------------------------------------
# solids
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("material, up", [(IRON, 100.0), (ALUMINIUM, 1550.0), (IRON, 3000.0)])
def test_symmetric_solid_impact_is_the_hugoniot(material, up):
    rho0, c0, s = material
    p_star, u_star = two_shock(*solid_state(material, up), *solid_state(material, -up))
    assert u_star == 0.0
    assert p_star == rho0 * (c0 + s * up) * up


def test_symmetric_aluminium_impact_at_3_1_km_s():
    p_star, _ = two_shock(*solid_state(ALUMINIUM, 1550.0), *solid_state(ALUMINIUM, -1550.0))
    assert p_star == pytest.approx(31.95e9, abs=0.005e9)  # docs/REFERENCE.md


def test_shock_parameters_from_the_eos_row():
    par = np.zeros(N_EOS_PARAMETERS)
    par[:4] = (7850.0, 3630.0, 1.8, 1.81)
    a, big_a = eos_shock_parameters(MIE_GRUNEISEN, par, 7850.0, 0.0, 3630.0)
    p_star, u_star = two_shock(7850.0, 100.0, 0.0, a, big_a, 7850.0, -100.0, 0.0, a, big_a)
    assert (p_star, u_star) == (7850.0 * (3630.0 + 1.8 * 100.0) * 100.0, 0.0)


def test_symmetric_impact_from_a_prestressed_state():
    """Equal initial pressure p0 (also tension) just shifts p*: p* = p0 + rho0 Us up."""
    rho0, c0, s = IRON
    for p0 in (-2.0e9, 1.0e8):
        p_star, u_star = two_shock(*solid_state(IRON, 200.0, p0), *solid_state(IRON, -200.0, p0))
        assert u_star == 0.0
        assert p_star == pytest.approx(p0 + rho0 * (c0 + s * 200.0) * 200.0, rel=1e-15)


@pytest.mark.parametrize("u_l, u_r, p_l, p_r", [
    (500.0, 0.0, 0.0, 0.0),          # iron flyer onto aluminium: both shocked
    (3000.0, -200.0, 1e9, -5e8),     # strong, with tension on one side
    (-300.0, 400.0, 2e9, 1e9),       # separating: both expand
    (10.0, 0.0, 5e9, 0.0),           # left pressure wins: left expands, right shocked
    (0.0, 0.0, 0.0, 8e9),            # at rest, pressure jump only
    (0.0, 0.0, -3e9, -1e9),          # both in tension
])
def test_asymmetric_impact_satisfies_both_branches(u_l, u_r, p_l, p_r):
    left = solid_state(IRON, u_l, p_l)
    right = solid_state(ALUMINIUM, u_r, p_r)
    p_star, u_star = two_shock(*left, *right)
    p_right, p_left = branches(*left, *right, u_star)
    scale = abs(p_l) + abs(p_r) + abs(p_star) + 1e-3 * IRON[0] * IRON[1] ** 2
    assert abs(p_star - p_right) <= 1e-13 * scale
    assert abs(p_star - p_left) <= 1e-13 * scale
    p_ref, u_ref = reference_two_shock(*left, *right)
    assert u_star == pytest.approx(u_ref, rel=1e-12, abs=1e-12 * (abs(u_l) + abs(u_r) + 1.0))
    assert p_star == pytest.approx(p_ref, rel=1e-12, abs=1e-13 * scale)


def test_iron_onto_aluminium_impedance_match():
    """Iron flyer at 500 m/s onto aluminium at rest: the shocked iron moves at u*, aluminium
    is pushed at u*, and iron (higher impedance) keeps more than half its speed."""
    p_star, u_star = two_shock(*solid_state(IRON, 500.0), *solid_state(ALUMINIUM, 0.0))
    rho_fe, c_fe, s_fe = IRON
    rho_al, c_al, s_al = ALUMINIUM
    assert 250.0 < u_star < 500.0
    assert p_star == pytest.approx(rho_al * (c_al + s_al * u_star) * u_star, rel=1e-13)
    up_fe = 500.0 - u_star
    assert p_star == pytest.approx(rho_fe * (c_fe + s_fe * up_fe) * up_fe, rel=1e-13)


# ---------------------------------------------------------------------------
# gases with rho != 1
# ---------------------------------------------------------------------------


def gas_side(rho, u, p):
    return (rho, u, p, gas_c(rho, p), A_GAS)


@pytest.mark.parametrize("u_l, p_l, u_r, p_r", [
    (15.0, 10.0, -15.0, 1.0),
    (3.0, 10.0, -3.0, 1.0),
    (0.5, 1.0, -0.5, 1.0),
    (-1.0, 1.0, 1.0, 1.0),          # both expand
    (0.0, 1.0, 0.0, 0.1),           # Sod-like pressure ratio
])
def test_gas_matches_independent_two_shock_root(u_l, p_l, u_r, p_r):
    """rho_L = 8, rho_R = 2.5: a solver that used rho*c for a would be far off here."""
    left, right = gas_side(8.0, u_l, p_l), gas_side(2.5, u_r, p_r)
    p_star, u_star = two_shock(*left, *right)
    p_ref, u_ref = reference_two_shock(*left, *right)
    assert p_star == pytest.approx(p_ref, rel=1e-12, abs=1e-14)
    assert u_star == pytest.approx(u_ref, rel=1e-12, abs=1e-14)


def test_gas_strong_shock_shock_against_exact_solver():
    """rho_L = 8, p_L = 10 | rho_R = 2.5, p_R = 1, colliding at +-U.  The linear law
    a + A|du| with A = (gamma + 1)/2 is the strong-shock asymptote of the gas Hugoniot, so
    the two-shock p* approaches the exact one as 1/U: measured relative error 2.8 % at
    U = 30, 0.85 % at U = 100, 0.086 % at U = 1000; |u* error|/U 0.74 %, 0.24 %, 0.024 %."""
    errors = []
    for big_u, bound, u_bound in ((30.0, 0.03, 0.008), (100.0, 0.009, 0.0025), (1000.0, 0.0009, 0.00025)):
        left, right = gas_side(8.0, big_u, 10.0), gas_side(2.5, -big_u, 1.0)
        p_star, u_star = two_shock(*left, *right)
        p_ex, u_ex = exact_ideal_gas(8.0, big_u, 10.0, GAMMA, 2.5, -big_u, 1.0, GAMMA)
        err = p_star / p_ex - 1.0
        assert 0.0 < err < bound  # the linear law over-estimates the impedance
        assert abs(u_star - u_ex) < u_bound * big_u
        errors.append(err)
    # convergence like 1/U: err * U stays put
    assert errors[2] * 1000.0 == pytest.approx(errors[1] * 100.0, rel=0.05)


def test_gas_rarefaction_stays_finite():
    """Separating gases: p* below both sides (possibly negative: not clipped), u* between."""
    for big_u in (0.3, 1.0, 10.0, 1e3):
        left, right = gas_side(8.0, -big_u, 1.0), gas_side(2.5, big_u, 1.0)
        p_star, u_star = two_shock(*left, *right)
        assert math.isfinite(p_star) and math.isfinite(u_star)
        assert p_star < 1.0
        assert -big_u < u_star < big_u
        p_ref, u_ref = reference_two_shock(*left, *right)
        assert p_star == pytest.approx(p_ref, rel=1e-12)


# ---------------------------------------------------------------------------
# degenerate cases
# ---------------------------------------------------------------------------


def test_equal_states_are_returned_unchanged():
    for state in [solid_state(IRON, 37.0, 1e9), solid_state(ALUMINIUM, -5.0, -2e8), gas_side(2.5, 1.5, 0.7)]:
        p_star, u_star = two_shock(*state, *state)
        assert (p_star, u_star) == (state[2], state[1])


def test_acoustic_limit_a_zero_slope():
    """A = 0: the linear acoustic solution in closed form."""
    rl, ul, pl, al = 8.0, 1.0, 3.0, 2.0
    rr, ur, pr, ar = 2.5, -0.5, 1.0, 0.7
    zl, zr = rl * al, rr * ar
    u_exact = (zl * ul + zr * ur + pl - pr) / (zl + zr)
    p_exact = (zr * pl + zl * pr + zl * zr * (ul - ur)) / (zl + zr)
    p_star, u_star = two_shock(rl, ul, pl, al, 0.0, rr, ur, pr, ar, 0.0)
    assert u_star == pytest.approx(u_exact, rel=1e-15)
    assert p_star == pytest.approx(p_exact, rel=1e-15)


def test_cold_and_empty_states_are_finite():
    # both cold (a = 0) at rest: nothing happens
    assert two_shock(1.0, 0.0, 0.0, 0.0, 1.2, 1.0, 0.0, 0.0, 0.0, 1.2) == (0.0, 0.0)
    # two cold gases colliding: strong-shock answer p* = rho A U^2 with u* = 0
    p_star, u_star = two_shock(1.0, 2.0, 0.0, 0.0, 1.2, 1.0, -2.0, 0.0, 0.0, 1.2)
    assert (p_star, u_star) == (1.2 * 4.0, 0.0)
    # an empty right side (rho = 0) takes no load: p* = p_R
    p_star, u_star = two_shock(*solid_state(IRON, 100.0, 1e9), 0.0, 0.0, 0.0, 0.0, 0.0)
    assert math.isfinite(u_star)
    assert p_star == pytest.approx(0.0, abs=1e-6)
    # both empty
    p_star, u_star = two_shock(0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0)
    assert math.isfinite(p_star) and math.isfinite(u_star)


# ---------------------------------------------------------------------------
# mirror symmetry, bitwise
# ---------------------------------------------------------------------------


def random_states(n, seed):
    rng = np.random.default_rng(seed)
    rho = 10.0 ** rng.uniform(-3.0, 4.5, (n, 2))
    a = 10.0 ** rng.uniform(-2.0, 4.0, (n, 2))
    big_a = rng.uniform(0.0, 3.0, (n, 2))
    u = rng.normal(0.0, 1.0, (n, 2)) * 10.0 ** rng.uniform(-3.0, 3.5, (n, 1))
    p = rng.normal(0.0, 1.0, (n, 2)) * 10.0 ** rng.uniform(-2.0, 10.0, (n, 1))
    # some exact ties: equal velocities, equal pressures, A = 0
    u[::7, 1] = u[::7, 0]
    p[::5, 1] = p[::5, 0]
    big_a[::11] = 0.0
    return rho, u, p, a, big_a


def test_mirror_symmetry_bitwise():
    rho, u, p, a, big_a = random_states(20000, 11)
    for k in range(rho.shape[0]):
        left = (rho[k, 0], u[k, 0], p[k, 0], a[k, 0], big_a[k, 0])
        right = (rho[k, 1], u[k, 1], p[k, 1], a[k, 1], big_a[k, 1])
        p_star, u_star = two_shock(*left, *right)
        mirror_l = (right[0], -right[1], right[2], right[3], right[4])
        mirror_r = (left[0], -left[1], left[2], left[3], left[4])
        p_m, u_m = two_shock(*mirror_l, *mirror_r)
        assert math.isfinite(p_star) and math.isfinite(u_star)
        assert p_m == p_star, k
        assert u_m == -u_star, k


def test_row_solver_is_the_scalar_solver_bitwise():
    """two_shock_row (one right side against m left states, vectorised) gives bit for bit
    what two_shock gives problem by problem, the ties and A = 0 of random_states included."""
    from gsph_cli.physics.two_shock import two_shock_row

    rho, u, p, a, big_a = random_states(4000, 23)
    m = 37  # not a multiple of the vector width: the loop's remainder is run too
    for first in range(0, rho.shape[0] - m, m):
        rows = slice(first, first + m)
        right = (rho[first, 1], p[first, 1], a[first, 1], big_a[first, 1])
        p_star = np.full(m + 3, np.nan)
        u_star = np.full(m + 3, np.nan)
        two_shock_row(m, rho[rows, 0], u[rows, 0], p[rows, 0], a[rows, 0], big_a[rows, 0],
                      right[0], u[rows, 1], right[1], right[2], right[3], p_star, u_star)
        for t in range(m):
            k = first + t
            want = two_shock(rho[k, 0], u[k, 0], p[k, 0], a[k, 0], big_a[k, 0],
                             right[0], u[k, 1], right[1], right[2], right[3])
            assert (p_star[t], u_star[t]) == want, k
        assert np.isnan(p_star[m:]).all() and np.isnan(u_star[m:]).all()  # nothing past m


def test_random_states_satisfy_both_branches():
    """Every random state (tension included): both branch equations hold at (p*, u*)."""
    rho, u, p, a, big_a = random_states(3000, 5)
    for k in range(rho.shape[0]):
        left = (rho[k, 0], u[k, 0], p[k, 0], a[k, 0], big_a[k, 0])
        right = (rho[k, 1], u[k, 1], p[k, 1], a[k, 1], big_a[k, 1])
        p_star, u_star = two_shock(*left, *right)
        p_right, p_left = branches(*left, *right, u_star)
        # round-off scale of the branch terms
        w_l = impedance(left[0], left[3], left[4], u_star - left[1]) * (abs(u_star) + abs(left[1]))
        w_r = impedance(right[0], right[3], right[4], u_star - right[1]) * (abs(u_star) + abs(right[1]))
        scale = abs(left[2]) + abs(right[2]) + w_l + w_r
        assert abs(p_star - p_right) <= 1e-12 * scale, k
        assert abs(p_star - p_left) <= 1e-12 * scale, k


def test_gas_pairs_never_pull():
    """In the pair dispatch a gas side floors the two-shock P* at 0; two solids keep tension."""
    import numpy as np

    from gsph_cli.core.hydro import _two_shock_star
    from gsph_cli.physics.eos import IDEAL_GAS, MIE_GRUNEISEN

    gas = np.array([1.4, 0, 0, 0, 0, 0, 0, 0], dtype=float)
    iron = np.array([7850.0, 3630.0, 1.8, 1.81, 0, 0, 0, 0])
    c = np.sqrt(1.4)
    p_gas, _ = _two_shock_star(IDEAL_GAS, gas, 1.0, -3.0, 1.0, c, IDEAL_GAS, gas, 1.0, 3.0, 1.0, c)
    assert p_gas == 0.0
    p_iron, _ = _two_shock_star(MIE_GRUNEISEN, iron, 7850.0, -50.0, 0.0, 3630.0,
                                MIE_GRUNEISEN, iron, 7850.0, 50.0, 0.0, 3630.0)
    assert p_iron < -1e8
