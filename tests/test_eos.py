"""Tests of the equations of state in gsph_cli.physics.eos.

Checked against exact relations, not against the code's own formulas:
the Us = c0 + s up Hugoniot (Mie-Grueneisen closed form), the reference state,
the thermodynamic sound speed as a finite-difference derivative along an
isentrope de = (P/rho^2) drho, and the inverse e(rho, P).
"""

import math

import numpy as np
import pytest

from gsph_cli.materials.mie_gruneisen import MG_CAP_DENOMINATOR
from gsph_cli.physics.eos import (
    EOS_CODES,
    EOS_PARAMETERS,
    IDEAL_GAS,
    MIE_GRUNEISEN,
    N_EOS_PARAMETERS,
    SOUND_SPEED2_FLOOR,
    STIFFENED_GAS,
    eos_energy_from_pressure,
    eos_pressure,
    eos_reference_density,
    eos_shock_parameters,
    eos_sound_speed,
)

# (rho0, c0, s, gamma0): docs/REFERENCE.md (Taylor bar iron; Howell & Ball aluminium)
IRON = (7850.0, 3630.0, 1.8, 1.81)
ALUMINIUM = (2785.0, 5328.0, 1.338, 2.0)


def row(*values):
    par = np.zeros(N_EOS_PARAMETERS)
    par[: len(values)] = values
    return par


def mg(material):
    return row(*material)


def sg(material):
    rho0, c0, s, gamma0 = material
    return row(rho0, c0, gamma0, s)  # stiffened gas: (density, c0, gamma, s)


SOLIDS = [
    pytest.param(MIE_GRUNEISEN, mg(IRON), id="mg-iron"),
    pytest.param(MIE_GRUNEISEN, mg(ALUMINIUM), id="mg-al"),
    pytest.param(STIFFENED_GAS, sg(IRON), id="sg-iron"),
    pytest.param(STIFFENED_GAS, sg(ALUMINIUM), id="sg-al"),
]


def p_of(code, par, rho, e):
    return eos_pressure(code, par, rho, e)


def c_of(code, par, rho, e):
    return eos_sound_speed(code, par, rho, e, eos_pressure(code, par, rho, e))


def isentrope_energy(code, par, rho, e, rho_end, steps=8):
    """Integrate de/drho = P(rho, e)/rho^2 from rho to rho_end (classical RK4)."""
    h = (rho_end - rho) / steps

    def f(r, en):
        return eos_pressure(code, par, r, en) / (r * r)

    for _ in range(steps):
        k1 = f(rho, e)
        k2 = f(rho + 0.5 * h, e + 0.5 * h * k1)
        k3 = f(rho + 0.5 * h, e + 0.5 * h * k2)
        k4 = f(rho + h, e + h * k3)
        e += h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
        rho += h
    return e


def isentropic_c2(code, par, rho, e, rel=1e-5):
    """dP/drho along the isentrope through (rho, e): central difference."""
    dr = rel * rho
    e_p = isentrope_energy(code, par, rho, e, rho + dr)
    e_m = isentrope_energy(code, par, rho, e, rho - dr)
    return (eos_pressure(code, par, rho + dr, e_p) - eos_pressure(code, par, rho - dr, e_m)) / (2.0 * dr)


# ---------------------------------------------------------------------------
# registry
# ---------------------------------------------------------------------------


def test_codes_and_parameter_layout():
    assert EOS_CODES == {"ideal_gas": 0, "mie_gruneisen": 1, "stiffened_gas": 2, "tillotson": 3}
    assert (IDEAL_GAS, MIE_GRUNEISEN, STIFFENED_GAS) == (0, 1, 2)
    assert EOS_PARAMETERS[IDEAL_GAS] == ("gamma",)
    assert EOS_PARAMETERS[MIE_GRUNEISEN] == ("density", "c0", "s", "gamma0")
    assert EOS_PARAMETERS[STIFFENED_GAS] == ("density", "c0", "gamma", "s")
    assert N_EOS_PARAMETERS == 11  # the Tillotson row
    assert all(len(v) <= N_EOS_PARAMETERS for v in EOS_PARAMETERS.values())


def test_unknown_code_is_nan():
    par = row(1.4)
    assert math.isnan(eos_pressure(7, par, 1.0, 1.0))
    assert math.isnan(eos_sound_speed(7, par, 1.0, 1.0, 1.0))
    assert math.isnan(eos_energy_from_pressure(7, par, 1.0, 1.0))
    assert math.isnan(eos_reference_density(7, par))


# ---------------------------------------------------------------------------
# ideal gas (unchanged)
# ---------------------------------------------------------------------------


def test_ideal_gas_unchanged():
    par = row(1.4)
    for rho, e in [(1.0, 2.5), (0.125, 2.0), (8.0, 1e-3)]:
        p = eos_pressure(IDEAL_GAS, par, rho, e)
        assert p == (1.4 - 1.0) * rho * e
        assert eos_sound_speed(IDEAL_GAS, par, rho, e, p) == math.sqrt(1.4 * p / rho)
        assert eos_energy_from_pressure(IDEAL_GAS, par, rho, p) == pytest.approx(e, rel=1e-15)
        assert c_of(IDEAL_GAS, par, rho, e) ** 2 == pytest.approx(isentropic_c2(IDEAL_GAS, par, rho, e), rel=1e-7)
    assert eos_sound_speed(IDEAL_GAS, par, 1.0, 0.0, 0.0) == 0.0
    assert eos_reference_density(IDEAL_GAS, par) == 0.0
    a, big_a = eos_shock_parameters(IDEAL_GAS, par, 1.0, 1.0, 1.183)
    assert (a, big_a) == (1.183, 1.2)


# ---------------------------------------------------------------------------
# solids: reference state
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("code, par", SOLIDS)
def test_reference_state(code, par):
    rho0, c0 = par[0], par[1]
    assert eos_pressure(code, par, rho0, 0.0) == 0.0
    assert c_of(code, par, rho0, 0.0) == pytest.approx(c0, rel=1e-15)
    assert eos_reference_density(code, par) == rho0
    assert eos_energy_from_pressure(code, par, rho0, 0.0) == 0.0


def test_shock_parameters_of_solids():
    a, big_a = eos_shock_parameters(MIE_GRUNEISEN, mg(IRON), 8000.0, 1e9, 4000.0)
    assert (a, big_a) == (3630.0, 1.8)
    a, big_a = eos_shock_parameters(STIFFENED_GAS, sg(ALUMINIUM), 3000.0, 1e9, 6000.0)
    assert (a, big_a) == (5328.0, 1.338)


# ---------------------------------------------------------------------------
# Mie-Grueneisen: the Us-up Hugoniot
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("material", [IRON, ALUMINIUM], ids=["iron", "al"])
def test_mie_gruneisen_on_us_up_hugoniot(material):
    """(rho0 Us/(Us - up), up^2/2) is on the Hugoniot: P = rho0 Us up (to round-off).

    The Liu & Liu cubic fails this by 0.3-7 % for up of a few km/s.  Tolerance:
    1e-13 relative, plus the effect of rounding rho itself (|dP/drho| <= Us^2 here)."""
    rho0, c0, s, _ = material
    par = mg(material)
    eps = np.finfo(float).eps
    for up in np.linspace(1.0, 8000.0, 97):
        us = c0 + s * up
        rho = rho0 * us / (us - up)
        e = 0.5 * up * up
        assert 1.0 - s * (1.0 - rho0 / rho) > MG_CAP_DENOMINATOR  # below the cap
        exact = rho0 * us * up
        tol = 1e-13 * exact + 2.0 * eps * rho * us * us
        assert abs(eos_pressure(MIE_GRUNEISEN, par, rho, e) - exact) <= tol


def test_mie_gruneisen_against_closed_form_value():
    """One off-Hugoniot state by hand: P = rho0 c0^2 chi (1 - G chi/2)/(1 - s chi)^2 + G rho0 e."""
    rho0, c0, s, g = IRON
    rho, e = 9000.0, 2.0e5
    chi = 1.0 - rho0 / rho
    expected = rho0 * c0**2 * chi * (1.0 - 0.5 * g * chi) / (1.0 - s * chi) ** 2 + g * rho0 * e
    assert eos_pressure(MIE_GRUNEISEN, mg(IRON), rho, e) == pytest.approx(expected, rel=1e-14)
    # tension: linear reference curve c0^2 (rho - rho0)
    rho = 7000.0
    expected = c0**2 * (rho - rho0) + g * rho0 * e
    assert eos_pressure(MIE_GRUNEISEN, mg(IRON), rho, e) == pytest.approx(expected, rel=1e-14)


def test_mie_gruneisen_beyond_cap_is_finite_increasing_and_c1():
    rho0, c0, s, g = IRON
    par = mg(IRON)
    chi_c = (1.0 - MG_CAP_DENOMINATOR) / s
    rho_c = rho0 / (1.0 - chi_c)
    # C1 at the cap: one-sided slopes agree
    h = 1e-6 * rho_c
    left = (p_of(MIE_GRUNEISEN, par, rho_c, 0.0) - p_of(MIE_GRUNEISEN, par, rho_c - h, 0.0)) / h
    right = (p_of(MIE_GRUNEISEN, par, rho_c + h, 0.0) - p_of(MIE_GRUNEISEN, par, rho_c, 0.0)) / h
    assert right == pytest.approx(left, rel=1e-4)
    rhos = rho0 * np.array([2.0, 2.2, 2.5, 3.0, 10.0, 1e3, 1e6])
    ps = np.array([p_of(MIE_GRUNEISEN, par, r, 1e5) for r in rhos])
    cs = np.array([c_of(MIE_GRUNEISEN, par, r, 1e5) for r in rhos])
    assert np.all(np.isfinite(ps)) and np.all(np.isfinite(cs))
    assert np.all(np.diff(ps) > 0.0)
    assert np.all(cs > 0.0)


# ---------------------------------------------------------------------------
# stiffened gas
# ---------------------------------------------------------------------------


def test_stiffened_gas_against_closed_form_value():
    rho0, c0, s, g = ALUMINIUM
    par = sg(ALUMINIUM)
    for rho, e in [(3200.0, 3.0e5), (2500.0, 1.0e4)]:
        p = eos_pressure(STIFFENED_GAS, par, rho, e)
        assert p == pytest.approx(c0**2 * (rho - rho0) + (g - 1.0) * rho * e, rel=1e-14)
        c = eos_sound_speed(STIFFENED_GAS, par, rho, e, p)
        assert c**2 == pytest.approx(c0**2 + (g - 1.0) * (e + p / rho), rel=1e-14)


def test_stiffened_gas_hugoniot_energy_jump():
    """The stiffened gas's own Hugoniot from (rho0, 0, 0): with e = P (1/rho0 - 1/rho)/2,
    P = c0^2 (rho - rho0)/(1 - (gamma - 1)(rho/rho0 - 1)/2), solved by hand."""
    rho0, c0, s, g = ALUMINIUM
    par = sg(ALUMINIUM)
    for ratio in (1.01, 1.1, 1.3, 1.6):
        rho = ratio * rho0
        p_h = c0**2 * (rho - rho0) / (1.0 - 0.5 * (g - 1.0) * (ratio - 1.0))
        e_h = 0.5 * p_h * (1.0 / rho0 - 1.0 / rho)
        assert eos_pressure(STIFFENED_GAS, par, rho, e_h) == pytest.approx(p_h, rel=1e-13)


# ---------------------------------------------------------------------------
# thermodynamic sound speed = isentropic derivative
# ---------------------------------------------------------------------------

SOUND_STATES = [
    # (rho / rho0, e [J/kg]): compression, strong compression, mild tension
    (1.0 + 1e-3, 0.0), (1.05, 1.0e4), (1.3, 5.0e5), (1.8, 2.0e6), (0.97, 0.0), (0.9, 5.0e4),
]


@pytest.mark.parametrize("code, par", SOLIDS)
@pytest.mark.parametrize("ratio, e", SOUND_STATES)
def test_sound_speed_is_isentropic_derivative(code, par, ratio, e):
    rho = ratio * par[0]
    c2 = c_of(code, par, rho, e) ** 2
    assert c2 > SOUND_SPEED2_FLOOR * par[1] ** 2 * 1.0001  # not the floor
    assert c2 == pytest.approx(isentropic_c2(code, par, rho, e), rel=1e-7)


def test_mie_gruneisen_sound_speed_beyond_cap():
    par = mg(IRON)
    for ratio in (2.5, 4.0):
        rho = ratio * IRON[0]
        c2 = c_of(MIE_GRUNEISEN, par, rho, 1e5) ** 2
        assert c2 == pytest.approx(isentropic_c2(MIE_GRUNEISEN, par, rho, 1e5), rel=1e-7)


# ---------------------------------------------------------------------------
# inverse e(rho, P)
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("code, par", SOLIDS)
def test_energy_from_pressure_inverts_pressure(code, par):
    rng = np.random.default_rng(3)
    rho0, c0 = par[0], par[1]
    a0 = rho0 * c0 * c0
    for _ in range(300):
        rho = rho0 * rng.uniform(0.5, 3.0)
        e = rng.uniform(-1e5, 3e6)
        k = par[3] * rho0 if code == MIE_GRUNEISEN else (par[2] - 1.0) * rho  # dP/de
        p = eos_pressure(code, par, rho, e)
        e_back = eos_energy_from_pressure(code, par, rho, p)
        # round-off of (p - P_ref)/k, scaled by the pressures involved
        assert abs(e_back - e) <= 1e-13 * (abs(p) + a0) / k
        assert abs(eos_pressure(code, par, rho, e_back) - p) <= 1e-13 * (abs(p) + a0)


# ---------------------------------------------------------------------------
# tension and degenerate states: finite, floored
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("code, par", SOLIDS)
def test_tension_states_are_finite(code, par):
    rho0, c0 = par[0], par[1]
    floor = math.sqrt(SOUND_SPEED2_FLOOR) * c0
    for ratio in (0.0, 1e-6, 1e-3, 0.1, 0.3, 0.5, 0.9, 0.999999):
        for e in (-1e6, -1e3, 0.0, 1e3, 1e6):
            rho = ratio * rho0
            p = eos_pressure(code, par, rho, e)
            c = eos_sound_speed(code, par, rho, e, p)
            assert math.isfinite(p)
            assert math.isfinite(c) and c >= floor * (1.0 - 1e-15)
            if rho > 0.0:
                assert math.isfinite(eos_energy_from_pressure(code, par, rho, p))
    # a cold state in deep tension sits exactly on the floor
    p = eos_pressure(code, par, 0.3 * rho0, 0.0)
    assert p < 0.0
    assert eos_sound_speed(code, par, 0.3 * rho0, 0.0, p) == pytest.approx(floor, rel=1e-15)
