"""Ideal gas: P = (gamma - 1) rho e, c^2 = gamma P / rho."""

import math

from numba import njit

from gsph_cli.deck.spec import Section, Value, greater
from gsph_cli.materials.kinds import EosKind

CODE = 0

KIND = EosKind(
    name="ideal_gas",
    code=CODE,
    section=Section("Ideal gas, P = (gamma - 1) rho e.",
                    {"gamma": Value("float", "Ratio of specific heats.", check=greater(1.0))}),
    row=("gamma",),
    gas=True,
    riemann=("exact", "two_shock"),
)


@njit(cache=True, error_model="numpy")
def ideal_gas_pressure(rho, e, gamma):
    """P = (gamma - 1) rho e."""
    return (gamma - 1.0) * rho * e


@njit(cache=True, error_model="numpy")
def ideal_gas_sound_speed(rho, p, gamma):
    """c = sqrt(gamma P / rho), 0 for a cold or empty state."""
    if rho <= 0.0 or p <= 0.0:
        return 0.0
    return math.sqrt(gamma * p / rho)


# row functions: par = (gamma,)
@njit(cache=True, error_model="numpy")
def pressure(par, rho, e):
    return ideal_gas_pressure(rho, e, par[0])


@njit(cache=True, error_model="numpy")
def sound_speed(par, rho, e, p):
    return ideal_gas_sound_speed(rho, p, par[0])


@njit(cache=True, error_model="numpy")
def energy(par, rho, p):
    """e = P / ((gamma - 1) rho)."""
    return p / ((par[0] - 1.0) * rho)


@njit(cache=True, error_model="numpy")
def reference_density(par):
    """No reference state: 0."""
    return 0.0


@njit(cache=True, error_model="numpy")
def shock_parameters(par, rho, p, c):
    """Two-shock law: a = the local sound speed c, A = (gamma + 1)/2 (the strong-shock slope)."""
    return c, 0.5 * (par[0] + 1.0)

#: KIND.gas as a constant the jitted dispatch can read
KIND_GAS = KIND.gas
