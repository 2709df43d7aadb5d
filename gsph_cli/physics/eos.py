"""Equations of state: the dispatch from a material's integer code to its kind's functions.

A material's EOS is an integer code plus a row of float parameters, so the hot loops
dispatch on plain numbers. Each kind is a module of ``gsph_cli.materials`` (its code,
deck keys, row layout, nature and @njit functions); the registry there lists them.
Every function below is one hand-written if/elif over the registered codes
(tests/test_materials.py checks that every registered kind answers in each). For a known
code and finite input with rho > 0 no function returns NaN (the solids also at rho = 0);
an unknown code gives NaN.

Sound speed of the solids: the thermodynamic c^2 = dP/drho|_e + (P/rho^2) dP/de|_rho,
floored at ``SOUND_SPEED2_FLOOR`` c0^2 (materials/sound.py).
"""

import math

from numba import njit

from gsph_cli.materials import EOS_CODES, EOS_KINDS, N_EOS_PARAMETERS  # noqa: F401  (re-exported)
from gsph_cli.materials import ideal_gas, mie_gruneisen, stiffened_gas, tillotson
from gsph_cli.materials.sound import SOUND_SPEED2_FLOOR  # noqa: F401  (re-exported)

IDEAL_GAS = ideal_gas.CODE
MIE_GRUNEISEN = mie_gruneisen.CODE
STIFFENED_GAS = stiffened_gas.CODE
TILLOTSON = tillotson.CODE

#: Order of each kind's parameters in its row of the material table, by code.
EOS_PARAMETERS = {k.code: k.row for k in EOS_KINDS.values()}


@njit(cache=True, error_model="numpy")
def eos_pressure(code, par, rho, e):
    if code == IDEAL_GAS:
        return ideal_gas.pressure(par, rho, e)
    if code == MIE_GRUNEISEN:
        return mie_gruneisen.pressure(par, rho, e)
    if code == STIFFENED_GAS:
        return stiffened_gas.pressure(par, rho, e)
    if code == TILLOTSON:
        return tillotson.pressure(par, rho, e)
    return math.nan


@njit(cache=True, error_model="numpy")
def eos_sound_speed(code, par, rho, e, p):
    """Sound speed at (rho, e); p must be eos_pressure(code, par, rho, e)."""
    if code == IDEAL_GAS:
        return ideal_gas.sound_speed(par, rho, e, p)
    if code == MIE_GRUNEISEN:
        return mie_gruneisen.sound_speed(par, rho, e, p)
    if code == STIFFENED_GAS:
        return stiffened_gas.sound_speed(par, rho, e, p)
    if code == TILLOTSON:
        return tillotson.sound_speed(par, rho, e, p)
    return math.nan


@njit(cache=True, error_model="numpy")
def eos_energy_from_pressure(code, par, rho, p):
    """Specific internal energy e such that P(rho, e) = p (closed form where P is linear in e,
    a root find for Tillotson). A solid without e-dependence returns e = 0."""
    if code == IDEAL_GAS:
        return ideal_gas.energy(par, rho, p)
    if code == MIE_GRUNEISEN:
        return mie_gruneisen.energy(par, rho, p)
    if code == STIFFENED_GAS:
        return stiffened_gas.energy(par, rho, p)
    if code == TILLOTSON:
        return tillotson.energy(par, rho, p)
    return math.nan


@njit(cache=True, error_model="numpy")
def eos_reference_density(code, par):
    """rho0 of a solid; 0 for an ideal gas (no reference state)."""
    if code == IDEAL_GAS:
        return ideal_gas.reference_density(par)
    if code == MIE_GRUNEISEN:
        return mie_gruneisen.reference_density(par)
    if code == STIFFENED_GAS:
        return stiffened_gas.reference_density(par)
    if code == TILLOTSON:
        return tillotson.reference_density(par)
    return math.nan


@njit(cache=True, error_model="numpy", inline="always")
def eos_shock_parameters(code, par, rho, p, c):
    """(a, A) of the linear shock-speed law Us - u = a + A |u* - u| used by the
    two-shock solver (Dukowicz 1985), from the kind's module: a gas takes its local
    sound speed c and the strong-shock slope A = (gamma + 1)/2; a solid its Us-up fit."""
    if code == IDEAL_GAS:
        return ideal_gas.shock_parameters(par, rho, p, c)
    if code == MIE_GRUNEISEN:
        return mie_gruneisen.shock_parameters(par, rho, p, c)
    if code == STIFFENED_GAS:
        return stiffened_gas.shock_parameters(par, rho, p, c)
    if code == TILLOTSON:
        return tillotson.shock_parameters(par, rho, p, c)
    return math.nan, math.nan


@njit(cache=True, error_model="numpy", inline="always")
def eos_is_gas(code):
    """A gas (EosKind.gas): cannot pull, so no tension, e >= 0 and P* floored at 0."""
    if code == IDEAL_GAS:
        return ideal_gas.KIND_GAS
    if code == MIE_GRUNEISEN:
        return mie_gruneisen.KIND_GAS
    if code == STIFFENED_GAS:
        return stiffened_gas.KIND_GAS
    if code == TILLOTSON:
        return tillotson.KIND_GAS
    return False
