"""Isotropic elasticity, no yield: the stress is never returned."""

from numba import njit

from gsph_cli.deck.spec import Section, Value, greater
from gsph_cli.materials.kinds import StrengthKind

CODE = 1

SHEAR_MODULUS = Value("float", "Shear modulus G.", unit="Pa", check=greater(0.0))

KIND = StrengthKind(
    name="elastic",
    code=CODE,
    section=Section("Isotropic elasticity, no yield.", {"shear_modulus": SHEAR_MODULUS}),
    row=(),
)


@njit(cache=True)
def return_map(par, shear_modulus, tau, eps_p, w_p, rho, dt):
    """Elastic: tau untouched, (d_eps_p, w) = (0, 0)."""
    return 0.0, 0.0
