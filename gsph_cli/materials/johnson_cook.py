"""Johnson-Cook strength (Johnson & Cook 1983), with a return map exact for its hardening.

    Y = (A + B eps_p^n) (1 + C ln eps_dot*) (1 - T*^m),
    eps_dot* = max(eps_dot_p / eps_dot0, 1)   (ln eps_dot* floored at 0),
    T* = (T - T_room) / (T_melt - T_room) clamped to [0, 1],
    T = T_room + chi w_p / c_p.

Temperature: from the plastic work per unit mass w_p the particles already carry (the
integral of Y d eps_p / rho), with the Taylor-Quinney factor chi (the share of plastic work
that turns into heat, ~0.9). Not from the internal energy e: in a solid e also holds the
reversible compression energy of the EOS (the Mie-Grueneisen reference curve's share, and
the shock's), which is not heat; and it needs no new evolved field. The temperature is that
of w_p at the start of the increment (the increment's own heating enters the next one).

Rate: eps_dot_p is the plastic strain rate of the increment, d_eps_p / dt, solved for in the
return map, not the total equivalent strain rate: the yield surface then depends on the
flow it produces (the consistent viscoplastic form), an elastic step sees no rate term, and
the elastic part of the strain rate (large at the first shock, while the material has not
yet yielded) does not raise Y.

Return map: with the trial stress of equivalent value s_tr = sqrt(3/2 tau:tau) > Y(0), the
increment x = d_eps_p solves the scalar equation (radial return, tau scaled along itself)

    f(x) = s_tr - 3 G x - Y(eps_p + x, x / dt) = 0,

f strictly decreasing (Y rises with x), f(0) > 0 and f(x_0) <= 0 at x_0 = (s_tr - Y(0))/(3G):
a Newton iteration from x_0, kept inside the bracket by bisection, converges to the root to
round-off (for linear hardening, n = 1 and C = 0, it is the closed-form radial return after
one step). tau is then scaled by Y(eps_p + x, x/dt)/s_tr, and the plastic work per unit mass
of the increment is the exact integral of Y d eps_p / rho over it (the rate and thermal
factors are constant over the increment):

    w = (1 + C ln eps_dot*) (1 - T*^m) (A x + B ((eps_p + x)^(n+1) - eps_p^(n+1)) / (n + 1)) / rho.

At T* = 1 (melt) Y = 0: the deviator is zeroed.
"""

import math

from numba import njit

from gsph_cli.deck.spec import Section, Value, at_least, greater
from gsph_cli.materials.elastic import SHEAR_MODULUS
from gsph_cli.materials.kinds import StrengthKind
from gsph_cli.physics.strength import double_dot

CODE = 3


def _rules(spec: dict) -> list[tuple[str, str]]:
    if not spec["melt_temperature"] > spec["room_temperature"]:
        return [("melt_temperature", f"must exceed room_temperature = {spec['room_temperature']!r}, "
                                     f"got {spec['melt_temperature']!r}")]
    return []


KIND = StrengthKind(
    name="johnson_cook",
    code=CODE,
    section=Section(
        "Johnson-Cook: Y = (A + B eps_p^n)(1 + C ln max(eps_dot_p/eps_dot0, 1))(1 - T*^m), T from the plastic "
        "work (T = room_temperature + taylor_quinney w_p / specific_heat); a Newton return exact for this "
        "hardening (materials/johnson_cook.py).",
        {
            "shear_modulus": SHEAR_MODULUS,
            "A": Value("float", "Yield stress at zero plastic strain, reference rate and room temperature.",
                       unit="Pa", check=greater(0.0)),
            "B": Value("float", "Strain-hardening coefficient.", unit="Pa", check=at_least(0.0)),
            "n": Value("float", "Strain-hardening exponent.", check=greater(0.0)),
            "C": Value("float", "Strain-rate coefficient (of ln eps_dot*, floored at 0).", default=0.0,
                       check=at_least(0.0)),
            "m": Value("float", "Thermal-softening exponent.", default=1.0, check=greater(0.0)),
            "melt_temperature": Value("float", "Melting temperature T_melt (T* = 1: no strength).", unit="K",
                                      check=greater(0.0)),
            "room_temperature": Value("float", "Initial (room) temperature T_room (T* = 0).", unit="K",
                                      default=293.0, check=greater(0.0)),
            "specific_heat": Value("float", "Specific heat c_p that turns plastic work into temperature.",
                                   unit="J/(kg K)", check=greater(0.0)),
            "reference_strain_rate": Value("float", "Reference plastic strain rate eps_dot0.", unit="1/s",
                                           default=1.0, check=greater(0.0)),
            "taylor_quinney": Value("float", "Taylor-Quinney factor chi: the share of the plastic work that "
                                    "heats (0 = isothermal).", default=0.9, check=at_least(0.0)),
        },
    ),
    row=("A", "B", "n", "C", "m", "melt_temperature", "room_temperature", "specific_heat",
         "reference_strain_rate", "taylor_quinney"),
    rules=_rules,
)

#: Newton iterations at most (bisection-safeguarded; the tests converge in <= 8).
MAX_ITERATIONS = 60


@njit(cache=True)
def thermal_factor(par, w_p):
    """1 - T*^m with T = T_room + chi w_p / c_p, T* clamped to [0, 1]."""
    t_star = par[9] * w_p / (par[7] * (par[5] - par[6]))
    if not t_star > 0.0:
        return 1.0
    if t_star >= 1.0:
        return 0.0
    return 1.0 - t_star ** par[4]


@njit(cache=True)
def rate_factor(par, d_eps_p, dt):
    """1 + C ln max(d_eps_p / (dt eps_dot0), 1) and its derivative in d_eps_p."""
    if not (dt > 0.0 and d_eps_p > par[8] * dt):
        return 1.0, 0.0
    return 1.0 + par[3] * math.log(d_eps_p / (par[8] * dt)), par[3] / d_eps_p


@njit(cache=True)
def flow_stress(par, eps_p, d_eps_p, dt, w_p):
    """Y(eps_p + d_eps_p, d_eps_p / dt, T(w_p)) of the module docstring."""
    r, _ = rate_factor(par, d_eps_p, dt)
    return (par[0] + par[1] * (eps_p + d_eps_p) ** par[2]) * r * thermal_factor(par, w_p)


@njit(cache=True)
def _residual(par, s_trial, g3, eps_p, x, dt, theta):
    """f(x) = s_tr - 3G x - Y and df/dx (module docstring)."""
    r, dr = rate_factor(par, x, dt)
    eps = eps_p + x
    hard = par[0] + par[1] * eps ** par[2]
    dhard = par[1] * par[2] * eps ** (par[2] - 1.0) if eps > 0.0 else math.inf
    if par[1] == 0.0:
        dhard = 0.0
    return s_trial - g3 * x - hard * r * theta, -g3 - (dhard * r + hard * dr) * theta


@njit(cache=True)
def return_map(par, shear_modulus, tau, eps_p, w_p, rho, dt):
    """Johnson-Cook return of the trial tau in place over an increment of duration dt; returns
    (d_eps_p, w). par = (A, B, n, C, m, T_melt, T_room, c_p, eps_dot0, chi)."""
    s2 = 1.5 * double_dot(tau, tau)
    theta = thermal_factor(par, w_p)
    y0 = flow_stress(par, eps_p, 0.0, dt, w_p)
    if not s2 > y0 * y0:  # elastic (or NaN): untouched
        return 0.0, 0.0
    s_trial = math.sqrt(s2)
    g3 = 3.0 * shear_modulus
    lo = 0.0
    hi = (s_trial - y0) / g3  # f(hi) = Y(0) - Y(hi) <= 0
    x = hi
    for _ in range(MAX_ITERATIONS):
        f, fp = _residual(par, s_trial, g3, eps_p, x, dt, theta)
        if f == 0.0:
            break
        if f > 0.0:
            lo = x
        else:
            hi = x
        x_new = x - f / fp
        if not (lo < x_new < hi):  # outside the bracket, or stuck (an infinite slope at eps = 0)
            x_new = 0.5 * (lo + hi)
        if abs(x_new - x) <= 4.0e-16 * x_new:
            x = x_new
            break
        x = x_new
    y = flow_stress(par, eps_p, x, dt, w_p)
    scale = y / s_trial
    for a in range(3):
        for b in range(3):
            tau[a, b] *= scale
    r, _ = rate_factor(par, x, dt)
    n1 = par[2] + 1.0
    work = par[0] * x + par[1] * ((eps_p + x) ** n1 - eps_p ** n1) / n1
    return x, r * theta * work / rho
