"""Strength: the dispatch from a material's strength code to its kind's return map.

Each strength kind is a module of ``gsph_cli.materials`` (code, deck keys, row layout,
return map); ``plastic_return`` is one hand-written if/elif over the registered codes
(tests/test_materials.py checks that every registered kind is in it).
"""

import math

from numba import njit

from gsph_cli.materials import elastic, johnson_cook, no_strength, von_mises

NO_STRENGTH = no_strength.CODE
ELASTIC = elastic.CODE
VON_MISES = von_mises.CODE
JOHNSON_COOK = johnson_cook.CODE


@njit(cache=True)
def plastic_return(code, par, shear_modulus, tau, eps_p, w_p, rho, dt):
    """Return the trial deviator ``tau`` (3x3, in place) onto the kind's yield surface at plastic
    strain eps_p and plastic work w_p [J/kg], over an increment of duration dt; returns
    (d_eps_p, w), w the plastic work per unit mass of the increment. Unknown code: tau untouched,
    (NaN, NaN)."""
    if code == VON_MISES:
        return von_mises.return_map(par, shear_modulus, tau, eps_p, w_p, rho, dt)
    if code == JOHNSON_COOK:
        return johnson_cook.return_map(par, shear_modulus, tau, eps_p, w_p, rho, dt)
    if code == ELASTIC:
        return elastic.return_map(par, shear_modulus, tau, eps_p, w_p, rho, dt)
    if code == NO_STRENGTH:
        return no_strength.return_map(par, shear_modulus, tau, eps_p, w_p, rho, dt)
    return math.nan, math.nan
