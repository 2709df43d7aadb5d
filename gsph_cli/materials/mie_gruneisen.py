"""Mie-Grueneisen solid, closed form on the linear Us = c0 + s up Hugoniot.

With Gamma rho = Gamma0 rho0 (constant) and chi = 1 - rho0/rho:

    P = P_ref(rho) + Gamma0 rho0 e,
    P_ref = rho0 c0^2 chi (1 - Gamma0 chi / 2) / (1 - s chi)^2.

Why this form and not the Liu & Liu cubic in mu: it puts the states (rho0 Us/(Us - up),
e = up^2/2) of the Us-up Hugoniot at P = rho0 Us up exactly, i.e. the very Hugoniot that
the two-shock solver (a = c0, A = s) assumes, so the solver and the EOS agree at the
shock.  The cubic P_H(mu) is only the third-order Taylor expansion of this Hugoniot in
mu: it falls short by 2.3 % (iron, s = 1.8) at mu = 0.2 and 6.8 % at mu = 0.3
(aluminium, s = 1.338: 0.3 % and 1.0 %), so the solver and the EOS would disagree at
strong shocks.  (Both forms are thermodynamically consistent: Liu & Liu's assumes
Gamma = Gamma0, this one Gamma rho = Gamma0 rho0.)

Extreme compression: P_ref is singular at 1 - s chi = 0 (Us -> infinity).  Beyond
chi_cap, where 1 - s chi_cap = ``MG_CAP_DENOMINATOR`` = 0.05 (Us = 20 c0, far outside
any measured linear Us-up fit), P_ref is continued along its tangent in chi (C1, still
increasing): pressure and sound speed stay finite for any density.

Tension (rho < rho0): no Hugoniot exists in expansion; the reference curve is the
linear P_ref = rho0 c0^2 mu = c0^2 (rho - rho0), mu = rho/rho0 - 1, as in the Liu & Liu
and LS-DYNA forms.  It joins the compressive branch with the same value (0) and slope
(c0^2) at rho0.

Sound speed: the thermodynamic c^2 = dP/drho|_e + (P/rho^2) dP/de|_rho, floored at
``SOUND_SPEED2_FLOOR`` c0^2 (physics/eos.py).
"""

import math

from numba import njit

from gsph_cli.deck.spec import Section, Value, at_least, greater
from gsph_cli.materials.kinds import EosKind
from gsph_cli.materials.sound import SOUND_SPEED2_FLOOR

CODE = 1

KIND = EosKind(
    name="mie_gruneisen",
    code=CODE,
    section=Section(
        "Mie-Grueneisen solid on the linear Us = c0 + s up Hugoniot (closed form; see "
        "materials/mie_gruneisen.py).",
        {
            "c0": Value("float", "Bulk sound speed at rest (Hugoniot intercept).", unit="m/s", check=greater(0.0)),
            "s": Value("float", "Hugoniot slope dUs/dup.", check=at_least(0.0)),
            "gamma0": Value("float", "Grueneisen coefficient.", check=at_least(0.0)),
        },
    ),
    row=("density", "c0", "s", "gamma0"),
    gas=False,
    riemann=("two_shock",),
)

#: 1 - s chi at which the closed-form Hugoniot reference is replaced by its tangent
#: (there Us = c0 / 0.05 = 20 c0).
MG_CAP_DENOMINATOR = 0.05


@njit(cache=True, error_model="numpy")
def _mg_reference(rho, rho0, c0, s, gamma0):
    """Cold/Hugoniot reference P_ref(rho) and dP_ref/dchi (see module docstring)."""
    a0 = rho0 * c0 * c0
    if rho < rho0:
        # tension: P_ref = rho0 c0^2 mu = c0^2 (rho - rho0) (Liu & Liu / LS-DYNA);
        # dP_ref/dchi = (rho^2/rho0) dP_ref/drho = a0 (rho/rho0)^2
        r = rho / rho0
        return c0 * c0 * (rho - rho0), a0 * r * r
    chi = (rho - rho0) / rho
    den = 1.0 - s * chi
    if den >= MG_CAP_DENOMINATOR:
        # closed-form Us = c0 + s up Hugoniot reference, Gamma rho = Gamma0 rho0:
        # P_ref = a0 chi (1 - G0 chi/2)/(1 - s chi)^2, P_ref' = a0 (1 + (s - G0) chi)/(1 - s chi)^3
        pr = a0 * chi * (1.0 - 0.5 * gamma0 * chi) / (den * den)
        dpr = a0 * (1.0 + (s - gamma0) * chi) / (den * den * den)
        return pr, dpr
    # beyond the cap: tangent continuation from chi_cap, 1 - s chi_cap = MG_CAP_DENOMINATOR
    dc = MG_CAP_DENOMINATOR
    chi_c = (1.0 - dc) / s
    pr_c = a0 * chi_c * (1.0 - 0.5 * gamma0 * chi_c) / (dc * dc)
    dpr_c = a0 * (1.0 + (s - gamma0) * chi_c) / (dc * dc * dc)
    return pr_c + dpr_c * (chi - chi_c), dpr_c


@njit(cache=True, error_model="numpy")
def mie_gruneisen_pressure(rho, e, rho0, c0, s, gamma0):
    """P = P_ref(rho) + Gamma0 rho0 e (closed Us-up form, module docstring)."""
    pr, _ = _mg_reference(rho, rho0, c0, s, gamma0)
    return pr + gamma0 * rho0 * e


@njit(cache=True, error_model="numpy")
def mie_gruneisen_sound_speed(rho, p, rho0, c0, s, gamma0):
    """c^2 = dP/drho|_e + (P/rho^2) dP/de|_rho = (rho0/rho^2)(P_ref'(chi) + Gamma0 P),
    floored at SOUND_SPEED2_FLOOR c0^2."""
    c2_min = SOUND_SPEED2_FLOOR * c0 * c0
    if not rho > 0.0:
        return math.sqrt(c2_min)
    _, dpr = _mg_reference(rho, rho0, c0, s, gamma0)
    c2 = rho0 * (dpr + gamma0 * p) / (rho * rho)
    if not c2 > c2_min:
        c2 = c2_min
    return math.sqrt(c2)


# row functions: par = (rho0, c0, s, gamma0)
@njit(cache=True, error_model="numpy")
def pressure(par, rho, e):
    return mie_gruneisen_pressure(rho, e, par[0], par[1], par[2], par[3])


@njit(cache=True, error_model="numpy")
def sound_speed(par, rho, e, p):
    return mie_gruneisen_sound_speed(rho, p, par[0], par[1], par[2], par[3])


@njit(cache=True, error_model="numpy")
def energy(par, rho, p):
    """e = (p - P_ref(rho)) / (Gamma0 rho0); 0 when Gamma0 = 0 (no e-dependence)."""
    pr, _ = _mg_reference(rho, par[0], par[1], par[2], par[3])
    k = par[3] * par[0]
    if k == 0.0:
        return 0.0
    return (p - pr) / k


@njit(cache=True, error_model="numpy")
def reference_density(par):
    return par[0]


@njit(cache=True, error_model="numpy")
def shock_parameters(par, rho, p, c):
    """Two-shock law: the Us-up fit itself, a = c0, A = s."""
    return par[1], par[2]

#: KIND.gas as a constant the jitted dispatch can read
KIND_GAS = KIND.gas
