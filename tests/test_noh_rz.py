"""Noh's cylindrical implosion in axisymmetric (r, z) geometry (decks/stability/noh_rz.toml)
against its exact solution (Noh 1987), at 80 particles across the radius.

The exact answer, gamma = 5/3, rho0 = 1, inflow speed 1, P0 = 0. Ahead of the shock the cold gas
coasts, v_r = -1, and the continuity equation drho/dt + (1/r) d(r rho v_r)/dr = 0 has the
solution rho = rho0 (1 + t / r): drho/dt = rho0 / r, and (1/r) d(-rho0 (r + t))/dr = -rho0 / r.
Behind a shock moving out at D the gas is at rest. In the shock's frame the gas enters at D + 1
with the pre-shock density rho1 = rho0 (1 + 1 / D) (r = D t) and leaves at D with rho2:
  mass      rho1 (D + 1) = rho2 D
  momentum  P2 = rho1 (D + 1) * 1 = rho2 D
  energy    e2 = 1/2 (the inflow's kinetic energy per unit mass, as e2 = u^2 / 2 for any strong shock)
and a strong shock compresses by rho2 / rho1 = (gamma + 1) / (gamma - 1) = 4, so (D + 1) / D = 4:
D = 1/3 = (gamma - 1) / 2, rho1 = 4 rho0, rho2 = 16 rho0 = rho0 ((gamma + 1) / (gamma - 1))^2,
P2 = 16/3, and (gamma - 1) rho2 e2 = 16/3 agrees. At t = 0.6 the shock is at r = 0.2.

AVSPH (Monaghan's viscosity, which in rz has no hoop counterpart, core.avsph) passes without a hoop
viscosity: the pre-shock flow has v_ij = 0 for every pair, so a pair viscosity leaves it cold as it
is exactly (a hoop term -alpha c h v_r / r + beta h^2 (v_r / r)^2 would heat it, the classic
pre-shock heating of Noh's problem); measured at 40, 53 and 80 across, plateau mean 13.85, 14.40,
15.51 (-13%, -10%, -3%: it converges; the deficit is the axis's wall heating, e = 0.69 at r = 0.03
at 40 across, 0.61 at 80, against 0.5), shock 1.2, 0.9, 0.45 spacings outside D t, pre-shock within
2.0%, 0.4%, 0.001%. Hence the tolerances at 80 across: the plateau's mean within 5%, each particle
within 35% (the measured 32% is the ringing Monaghan's viscosity leaves behind the shock, densities
up to 21 at 0.13-0.17; the planar Noh's AVSPH plateau, 1D, is 5.37 against 4), the shock within 1
spacing, the pre-shock density within 1%.

GSPH passes with the summation density of its gases (the default; core.density, eq D1 rz):
plateau 15.91 / 16.09 at first / second order, the shock 0.0034 / 0.0019 out (0.27 / 0.15
spacings), the pre-shock density within 3.5e-4, each particle within 6% / 13%, at the deck's
cfl 0.3 in 284 / 335 steps.

With the continuity density (xfail) it fails. At the deck's cfl 0.3 it used to stop (t = 0.12
at first order, 0.06 at second; 40 across: 0.23, 0.11): the first ring, held near its exact
r = dx/8 (about h / 10), oscillates radially, and a step set by h does not resolve the hoop
terms' time r / c: at 40 across, second order, the ring's density fell 14.8 -> 4.1 in two steps
(3.1e-3, 2.0e-3; v_r +0.1 -> +0.5, r 0.0007 -> 0.0027, h = 0.021), on to 0.19, then it fell back
onto the axis at v_r = -1.38, h and the step collapsing. The density-rate bound did not catch
it: it sees the hoop rate -rho v_r / r summed with the planar divergence, which cancels it in
part, and v_r vanishes where the oscillation turns. The time step's hoop limiter
(core.timestep: dt <= r / (c + |v_r|), binding only at r < cfl h) fixes that: second order now
finishes at 40, 53 and 80 across (325, 461, 738 steps; AVSPH 237, 482 at 40 and 80) and first
order at 40 (310 steps). First order still stops at 53 and 80 across (t = 0.59, 0.37): a
particle on the axis (r = 1e-5, under the radius floor 0.05 h) with its h collapsed (0.002, from
0.023 and 0.015) empties to a negative density (xfail). And the plateau is 10.7 at first order
(40 across) and 11.6, 11.6, 11.6 at second (40, 53, 80 across), -33% and -27%, not converging,
with the shock 1.2-1.7 spacings out: the continuity density under-compresses a strong shock on
a 2D lattice. Not the rz terms: the planar Noh along z (40 per unit, cfl 0.1, a wall at z = 0)
gives 2.93 / 3.17 against 4 in rz and 2.76 / 3.29 in 2D cartesian with walls and the
continuity density (1D: 3.0 / 3.9; the 2D summation density: 5.17 / 5.21); at half the spacing,
second order, 3.02 with the continuity density (no better), 4.13 with the summation density,
3.96 with AVSPH.
"""

from functools import lru_cache

import numpy as np
import pytest

from gsph_cli.analysis.stability import (DECKS, NOH_RZ_DENSITY, NOH_RZ_SPEED, noh_rz_plateau, noh_rz_preshock_error,
                                         noh_rz_shock_radius, run, spacing_overrides)
from gsph_cli.deck import load_deck

DECK = DECKS / "noh_rz.toml"
SPACING = load_deck(DECK)["bodies"][0]["spacing"]
CONTINUITY = ("scheme.density=continuity",)
UNDER_COMPRESSES = pytest.mark.xfail(strict=True, reason="GSPH in rz with the continuity density: it under-compresses "
                                                         "the strong shock, plateau 11.6 of 16 (module docstring)")
O1_STOPS = pytest.mark.xfail(strict=True, reason="GSPH o1 in rz with the continuity density at 80 across: a particle "
                                                 "on the axis, its h collapsed, empties at t = 0.37 (module docstring)")


@lru_cache(maxsize=None)
def _run(overrides: tuple):
    """run() of the deck, once per set of overrides (the finishing test and the exact one share it)."""
    return run(DECK, list(overrides))


@pytest.mark.parametrize("overrides", [
    pytest.param(CONTINUITY + ("scheme.reconstruction=2",), id="o2"),
    pytest.param(CONTINUITY + ("scheme.reconstruction=1", *spacing_overrides(DECK, 2.0)), id="o1 40 across"),
    pytest.param(CONTINUITY + ("scheme.reconstruction=1",), id="o1", marks=O1_STOPS),
])
def test_noh_rz_continuity_finishes_at_the_decks_cfl(overrides):
    """GSPH with the continuity density at cfl 0.3 runs to t_end: the hoop limiter (core.timestep)
    resolves the first ring's radial motion at r << h; in a step count of the order of AVSPH's
    (738 at second order against 482 at 80 across, 310-325 against 237 at 40), not a stall."""
    p, result = _run(overrides)
    assert result.status == "completed", result.diagnosis
    assert result.steps < 1000


@pytest.mark.parametrize("overrides", [
    pytest.param(("scheme.kind=avsph",), id="avsph"),
    pytest.param(("scheme.reconstruction=1",), id="gsph o1"),
    pytest.param(("scheme.reconstruction=2",), id="gsph o2"),
    pytest.param(CONTINUITY + ("scheme.reconstruction=2",), id="gsph o2 continuity", marks=UNDER_COMPRESSES),
])
def test_noh_rz_against_exact(overrides):
    """The plateau between 0.3 and 0.8 of D t (away from the axis's wall heating), the shock
    radius (where v_r crosses -1/2) and the pre-shock rho = 1 + t / r at 0.25 < r < 0.35."""
    p, result = _run(overrides)
    assert result.status == "completed", result.diagnosis
    t = result.time
    mean, worst = noh_rz_plateau(p, t)
    assert abs(mean / NOH_RZ_DENSITY - 1.0) < 0.05 and worst < 0.35
    assert abs(noh_rz_shock_radius(p) - NOH_RZ_SPEED * t) < SPACING
    assert noh_rz_preshock_error(p, t) < 0.01


def test_noh_rz_measures_on_the_exact_profile():
    """The measures read the exact solution back: a lattice carrying the exact density and
    velocity at t = 0.6 gives the plateau 16, the shock at D t to a lattice step, no pre-shock
    error."""
    from types import SimpleNamespace
    t = 0.6
    r = np.arange(0.001, 0.4, 0.002)
    shocked = r < NOH_RZ_SPEED * t
    rho = np.where(shocked, NOH_RZ_DENSITY, 1.0 + t / r)
    v = np.stack([np.where(shocked, 0.0, -1.0), np.zeros_like(r)], axis=1)
    p = SimpleNamespace(x=np.stack([r, np.zeros_like(r)], axis=1), v=v, rho=rho)
    assert noh_rz_plateau(p, t) == (NOH_RZ_DENSITY, 0.0)
    assert abs(noh_rz_shock_radius(p) - NOH_RZ_SPEED * t) < 0.002
    assert noh_rz_preshock_error(p, t) < 1e-12
