"""Tillotson (1962) EOS for hypervelocity impact, in Melosh's (1989) tabulation.

With eta = rho/rho0, mu = eta - 1, z = rho0/rho - 1 and w = 1 + E/(E0 eta^2):

    compressed (rho >= rho0), and cold expanded (rho < rho0, E <= E_iv):
        P_c = (a + b/w) rho E + A mu + B mu^2
    hot expanded (rho < rho0, E >= E_cv):
        P_e = a rho E + (b rho E / w + A mu exp(-beta z)) exp(-alpha z^2)
    between (rho < rho0, E_iv < E < E_cv), the blend linear in E:
        P = ((E - E_iv) P_e + (E_cv - E) P_c) / (E_cv - E_iv).

At rho = rho0 (mu = z = 0) P_e = P_c, and the blend equals P_c at E_iv and P_e at E_cv:
P is continuous everywhere.  Sound speed: the thermodynamic c^2 = dP/drho|_E + (P/rho^2)
dP/dE|_rho with the analytic derivatives of each branch (the blend's dP/dE includes
(P_e - P_c)/(E_cv - E_iv)), floored at SOUND_SPEED2_FLOOR c0^2, c0^2 = A/rho0 (the cold
compressed branch's dP/drho at rho0).  Energy from pressure: P is not linear in E, so e
is found by bisection on a bracket that doubles from E0 (exact to the last bits).

Degenerate states: w is floored at ``W_FLOOR`` = 0.1 (reached only for E < -0.9 E0 eta^2,
a negative energy no physical state has), so no division by zero; a non-positive
density gives the rho -> 0 limit P_c = B - A (cold), P_e = 0.

Two-shock solver: a = c0 = sqrt(A/rho0), A = ``s``, a deck key: the slope of the
Tillotson Hugoniot in the Us-up plane, fitted by tools/tillotson_hugoniot.py (aluminium:
c0 = 5277.5 m/s, s = 1.445 on up <= 3 km/s, within 0.72 % of the Hugoniot there;
its slope at up -> 0 is (2 + 2B/A + a + b)/4 = 1.465).
"""

import math

from numba import njit

from gsph_cli.deck.spec import Section, Value, at_least, greater
from gsph_cli.materials.kinds import EosKind
from gsph_cli.materials.sound import SOUND_SPEED2_FLOOR

CODE = 3

W_FLOOR = 0.1


def _rules(spec: dict) -> list[tuple[str, str]]:
    if not spec["E_cv"] > spec["E_iv"]:
        return [("E_cv", f"must exceed E_iv = {spec['E_iv']!r} (the blend runs from E_iv to E_cv), "
                         f"got {spec['E_cv']!r}")]
    return []


KIND = EosKind(
    name="tillotson",
    code=CODE,
    section=Section(
        "Tillotson (1962) EOS for hypervelocity impact (compressed, expanded and blended hot-expanded "
        "branches; materials/tillotson.py). Aluminium (Melosh 1989): density 2700, A 75.2e9, B 65e9, E0 5e6, "
        "E_iv 3e6, E_cv 13.9e6, a 0.5, b 1.63, alpha 5, beta 5, s 1.445.",
        {
            "A": Value("float", "Bulk modulus A (the mu term).", unit="Pa", check=greater(0.0)),
            "B": Value("float", "Nonlinear compression coefficient B (the mu^2 term).", unit="Pa"),
            "E0": Value("float", "Reference specific energy E0.", unit="J/kg", check=greater(0.0)),
            "E_iv": Value("float", "Specific energy of incipient vaporisation: the expanded state is the "
                          "compressed form up to it.", unit="J/kg", check=greater(0.0)),
            "E_cv": Value("float", "Specific energy of complete vaporisation: the expanded form from it on.",
                          unit="J/kg", check=greater(0.0)),
            "a": Value("float", "Tillotson a.", check=at_least(0.0)),
            "b": Value("float", "Tillotson b.", check=at_least(0.0)),
            "alpha": Value("float", "Tillotson alpha (decay of the expanded thermal term).", check=at_least(0.0)),
            "beta": Value("float", "Tillotson beta (decay of the expanded cold term).", check=at_least(0.0)),
            "s": Value("float", "Hugoniot slope dUs/dup for the two-shock solver (with a = sqrt(A/rho0)); "
                       "tools/tillotson_hugoniot.py fits it to this EOS's Hugoniot.", check=at_least(0.0)),
        },
    ),
    row=("density", "A", "B", "E0", "E_iv", "E_cv", "a", "b", "alpha", "beta", "s"),
    gas=False,
    riemann=("two_shock",),
    rules=_rules,
)


@njit(cache=True, error_model="numpy")
def _branches(rho, e, rho0, big_a, big_b, e0, a, b, alpha, beta):
    """(P_c, dP_c/drho, dP_c/dE, P_e, dP_e/drho, dP_e/dE) at (rho, E), module docstring."""
    if not rho > 0.0:
        return big_b - big_a, 0.0, 0.0, 0.0, 0.0, 0.0
    eta = rho / rho0
    mu = eta - 1.0
    w = 1.0 + e / (e0 * eta * eta)
    dw_drho = -2.0 * (w - 1.0) / rho
    if w < W_FLOOR:
        w = W_FLOOR
        dw_drho = 0.0
    # compressed form
    thermal = a + b / w
    pc = thermal * rho * e + big_a * mu + big_b * mu * mu
    dpc_drho = thermal * e - b * rho * e * dw_drho / (w * w) + (big_a + 2.0 * big_b * mu) / rho0
    dpc_de = a * rho + b * rho / (w * w)
    # expanded form
    z = rho0 / rho - 1.0
    dz_drho = -rho0 / (rho * rho)
    decay = math.exp(-alpha * z * z)
    cold = math.exp(-beta * z)
    t1 = b * rho * e / w
    t2 = big_a * mu * cold
    dt1 = b * e / w - b * rho * e * dw_drho / (w * w)
    dt2 = big_a * cold * (1.0 / rho0 - beta * mu * dz_drho)
    pe = a * rho * e + (t1 + t2) * decay
    dpe_drho = a * e + (dt1 + dt2) * decay + (t1 + t2) * decay * (-2.0 * alpha * z * dz_drho)
    dpe_de = a * rho + decay * b * rho / (w * w)
    return pc, dpc_drho, dpc_de, pe, dpe_drho, dpe_de


@njit(cache=True, error_model="numpy")
def tillotson_state(rho, e, rho0, big_a, big_b, e0, e_iv, e_cv, a, b, alpha, beta):
    """(P, dP/drho|_E, dP/dE|_rho) on the branch (or blend) that holds (rho, E)."""
    pc, dpc_r, dpc_e, pe, dpe_r, dpe_e = _branches(rho, e, rho0, big_a, big_b, e0, a, b, alpha, beta)
    if rho >= rho0 or e <= e_iv:
        return pc, dpc_r, dpc_e
    if e >= e_cv:
        return pe, dpe_r, dpe_e
    span = e_cv - e_iv
    lam = (e - e_iv) / span
    p = lam * pe + (1.0 - lam) * pc
    return p, lam * dpe_r + (1.0 - lam) * dpc_r, lam * dpe_e + (1.0 - lam) * dpc_e + (pe - pc) / span


@njit(cache=True, error_model="numpy")
def pressure(par, rho, e):
    """Tillotson P(rho, E); par = (rho0, A, B, E0, E_iv, E_cv, a, b, alpha, beta, s)."""
    p, _, _ = tillotson_state(rho, e, par[0], par[1], par[2], par[3], par[4], par[5], par[6], par[7], par[8],
                              par[9])
    return p


@njit(cache=True, error_model="numpy")
def sound_speed(par, rho, e, p):
    """c^2 = dP/drho|_E + (P/rho^2) dP/dE|_rho, floored at SOUND_SPEED2_FLOOR A/rho0."""
    c2_min = SOUND_SPEED2_FLOOR * par[1] / par[0]
    if not rho > 0.0:
        return math.sqrt(c2_min)
    _, dp_drho, dp_de = tillotson_state(rho, e, par[0], par[1], par[2], par[3], par[4], par[5], par[6], par[7],
                                        par[8], par[9])
    c2 = dp_drho + p / (rho * rho) * dp_de
    if not c2 > c2_min:
        c2 = c2_min
    return math.sqrt(c2)


@njit(cache=True, error_model="numpy")
def energy(par, rho, p):
    """E with P(rho, E) = p: bisection on a bracket grown by doubling from E0 (P rises with E
    as E -> +-infinity on every branch); 0 if no bracket is found in 200 doublings."""
    scale = par[3]
    f0 = pressure(par, rho, 0.0) - p
    if f0 == 0.0:
        return 0.0
    lo, hi = 0.0, 0.0
    step = scale
    found = False
    for _ in range(200):
        if f0 < 0.0:
            hi = step
            if pressure(par, rho, hi) - p >= 0.0:
                found = True
                break
            lo = hi
        else:
            lo = -step
            if pressure(par, rho, lo) - p <= 0.0:
                found = True
                break
            hi = lo
        step *= 2.0
    if not found:
        return 0.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if pressure(par, rho, mid) - p < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@njit(cache=True, error_model="numpy")
def reference_density(par):
    return par[0]


@njit(cache=True, error_model="numpy")
def shock_parameters(par, rho, p, c):
    """Two-shock law: a = c0 = sqrt(A/rho0), A = s (module docstring)."""
    return math.sqrt(par[1] / par[0]), par[10]

#: KIND.gas as a constant the jitted dispatch can read
KIND_GAS = KIND.gas
