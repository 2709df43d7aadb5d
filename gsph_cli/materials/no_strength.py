"""No strength: a fluid, or a solid EOS without a strength table. Zero shear modulus, no
deviatoric stress (the deviatoric stage skips it). Not a deck kind: it is what a material
without ``strength`` gets."""

from numba import njit

from gsph_cli.materials.kinds import StrengthKind

CODE = 0

KIND = StrengthKind(name="none", code=CODE, section=None, row=())


@njit(cache=True)
def return_map(par, shear_modulus, tau, eps_p, w_p, rho, dt):
    """Nothing to return: (0, 0)."""
    return 0.0, 0.0
