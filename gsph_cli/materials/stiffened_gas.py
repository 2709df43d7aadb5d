"""Stiffened gas, Howell & Ball (2002): P = c0^2 (rho - rho0) + (gamma - 1) rho e.

c^2 = c0^2 + (gamma - 1)(e + P/rho), floored at SOUND_SPEED2_FLOOR c0^2.  Linear in rho
and e, finite for any state.  ``s`` is not used by the EOS: it is the Hugoniot slope
handed to the two-shock solver.  A solid (tension allowed) despite its name.
"""

import math

from numba import njit

from gsph_cli.deck.spec import Section, Value, at_least, greater
from gsph_cli.materials.kinds import EosKind
from gsph_cli.materials.sound import SOUND_SPEED2_FLOOR

CODE = 2

KIND = EosKind(
    name="stiffened_gas",
    code=CODE,
    section=Section(
        "Stiffened gas in Howell & Ball's form, P = c0^2 (rho - rho0) + (gamma - 1) rho e.",
        {
            "c0": Value("float", "Sound speed at rest.", unit="m/s", check=greater(0.0)),
            "gamma": Value("float", "Grueneisen-like coefficient gamma.", check=greater(1.0)),
            "s": Value("float", "Hugoniot slope dUs/dup (used by the two-shock solver).", default=1.0,
                       check=at_least(0.0)),
        },
    ),
    row=("density", "c0", "gamma", "s"),
    gas=False,
    riemann=("two_shock",),
)


@njit(cache=True, error_model="numpy")
def stiffened_gas_pressure(rho, e, rho0, c0, gamma):
    """P = c0^2 (rho - rho0) + (gamma - 1) rho e (Howell & Ball 2002)."""
    return c0 * c0 * (rho - rho0) + (gamma - 1.0) * rho * e


@njit(cache=True, error_model="numpy")
def stiffened_gas_sound_speed(rho, e, p, c0, gamma):
    """c^2 = c0^2 + (gamma - 1)(e + P/rho) (Howell & Ball 2002), floored at
    SOUND_SPEED2_FLOOR c0^2."""
    c2_min = SOUND_SPEED2_FLOOR * c0 * c0
    if not rho > 0.0:
        return math.sqrt(c2_min)
    c2 = c0 * c0 + (gamma - 1.0) * (e + p / rho)
    if not c2 > c2_min:
        c2 = c2_min
    return math.sqrt(c2)


# row functions: par = (rho0, c0, gamma, s)
@njit(cache=True, error_model="numpy")
def pressure(par, rho, e):
    return stiffened_gas_pressure(rho, e, par[0], par[1], par[2])


@njit(cache=True, error_model="numpy")
def sound_speed(par, rho, e, p):
    return stiffened_gas_sound_speed(rho, e, p, par[1], par[2])


@njit(cache=True, error_model="numpy")
def energy(par, rho, p):
    """e = (p - c0^2 (rho - rho0)) / ((gamma - 1) rho); 0 when gamma = 1."""
    k = (par[2] - 1.0) * rho
    if k == 0.0:
        return 0.0
    return (p - par[1] * par[1] * (rho - par[0])) / k


@njit(cache=True, error_model="numpy")
def reference_density(par):
    return par[0]


@njit(cache=True, error_model="numpy")
def shock_parameters(par, rho, p, c):
    """Two-shock law: a = c0, A = s."""
    return par[1], par[3]

#: KIND.gas as a constant the jitted dispatch can read
KIND_GAS = KIND.gas
