"""Von Mises plasticity with linear isotropic hardening, Y = Y0 + H eps_p (section 6.2).

The radial return is exact for linear hardening: one closed-form step.
"""

import math

from numba import njit

from gsph_cli.deck.spec import Section, Value, at_least, greater
from gsph_cli.materials.elastic import SHEAR_MODULUS
from gsph_cli.materials.kinds import StrengthKind
from gsph_cli.physics.strength import double_dot

CODE = 2

KIND = StrengthKind(
    name="von_mises",
    code=CODE,
    section=Section(
        "Elastic-perfectly plastic von Mises (radial return), optionally with linear isotropic hardening.",
        {
            "shear_modulus": SHEAR_MODULUS,
            "yield_stress": Value("float", "Initial yield stress Y0.", unit="Pa", check=greater(0.0)),
            "hardening": Value("float", "Linear hardening modulus H: Y = Y0 + H * plastic strain.", unit="Pa",
                               default=0.0, check=at_least(0.0)),
        },
    ),
    row=("yield_stress", "hardening"),
)


@njit(cache=True)
def flow_stress(yield_stress0, hardening, eps_p):
    """Linear isotropic hardening: Y = Y0 + H eps_p."""
    return yield_stress0 + hardening * eps_p


@njit(cache=True)
def radial_return(tau, yield_stress, shear_modulus, hardening):
    """Von Mises return of the trial ``tau`` in place; returns d_eps_p >= 0.

    If sigma_eq = sqrt(3/2 tau:tau) > Y: d_eps_p = (sigma_eq - Y)/(3G + H) and tau is
    scaled by (Y + H d_eps_p)/sigma_eq (for H = 0: by Y/sigma_eq, d_eps_p =
    (sigma_eq - Y)/(3G)); exact for linear hardening. ``yield_stress`` is the current
    Y = Y0 + H eps_p; a negative Y is treated as 0 (no strength left), and a
    non-positive 3G + H gives d_eps_p = 0 with the stress still put on the surface.
    """
    y = yield_stress if yield_stress > 0.0 else 0.0
    s2 = 1.5 * double_dot(tau, tau)
    if not s2 > y * y:  # elastic (or NaN): untouched
        return 0.0
    seq = math.sqrt(s2)
    den = 3.0 * shear_modulus + hardening
    d_eps_p = (seq - y) / den if den > 0.0 else 0.0
    scale = (y + hardening * d_eps_p) / seq
    for a in range(3):
        for b in range(3):
            tau[a, b] *= scale
    return d_eps_p


@njit(cache=True)
def return_with_work(tau, yield_stress, shear_modulus, hardening, rho):
    """radial_return of the trial tau in place; returns (d_eps_p, w), w the plastic work per unit
    mass of the increment, the integral of Y d eps_p over it / rho = (Y + H d_eps_p / 2) d_eps_p /
    rho (exact for linear hardening). This is the heat the scheme's own energy books for the
    flow: its work term takes the stress on the yield surface, not the trial overshoot."""
    d_eps_p = radial_return(tau, yield_stress, shear_modulus, hardening)
    y = yield_stress if yield_stress > 0.0 else 0.0
    return d_eps_p, (y + 0.5 * hardening * d_eps_p) * d_eps_p / rho


@njit(cache=True)
def return_map(par, shear_modulus, tau, eps_p, w_p, rho, dt):
    """par = (Y0, H): return onto Y = Y0 + H eps_p, (d_eps_p, w); an infinite Y is elastic."""
    y = flow_stress(par[0], par[1], eps_p)
    if y < math.inf:
        return return_with_work(tau, y, shear_modulus, par[1], rho)
    return 0.0, 0.0
