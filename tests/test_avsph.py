"""The AVSPH baseline: it converges on Sod, conserves momentum to round-off and energy to
second order in dt, and carries strength like GSPH."""

import numpy as np
import pytest

from gsph_cli.case import build_case
from gsph_cli.deck import load_deck
from gsph_cli.physics.strength import von_mises_stress
from gsph_cli.runner.simulation import Simulation, Totals
from tests.test_solids import colliding_blocks_2d
from tests.test_sod import LEFT, RIGHT, GAMMA, RESOLUTIONS
from gsph_cli.analysis.errors import riemann_l1
from tests.conftest import DECKS


def run_deck(deck):
    sim = Simulation(build_case(deck), None)
    start = Totals.of(sim.particles)
    return sim.particles, sim.run(), start


@pytest.fixture(scope="module")
def sod_avsph():
    out = {}
    for n, dx in RESOLUTIONS.items():
        p, result, start = run_deck(load_deck(DECKS / "sod.toml", ["scheme.kind=avsph", f"bodies.*.spacing={dx}"]))
        out[n] = (riemann_l1(p.x[:, 0], p.rho, p.v[:, 0], p.p, 0.2, LEFT, RIGHT, GAMMA), p, result, start)
    return out


@pytest.mark.parametrize("q", ["rho", "u", "p"])
def test_avsph_converges_on_sod(sod_avsph, q):
    e = [sod_avsph[n][0][q] for n in RESOLUTIONS]
    assert e[0] > 1.4 * e[1] > 1.4**2 * e[2]  # measured rates ~0.7 (L1(rho) 0.0185, 0.0115, 0.0069)


def test_avsph_conserves_momentum_and_energy():
    """With the tube's ends free (no walls) every force is internal."""
    p, result, start = run_deck(load_deck(DECKS / "sod.toml", ["scheme.kind=avsph", "bodies.*.spacing=0.0025",
                                                              "walls=[]"]))
    end = Totals.of(p)
    assert abs(end.momentum[0] - start.momentum[0]) < 1e-13 * start.momentum_scale
    assert result.conservation["energy_relative"] < 1e-4


def test_avsph_energy_error_is_second_order_in_dt():
    drift = []
    for cfl in (0.2, 0.1):
        p, result, start = run_deck(load_deck(DECKS / "sod.toml", ["scheme.kind=avsph", "bodies.*.spacing=0.01",
                                                                  f"scheme.cfl={cfl}", "scheme.rate_limit=0"]))
        drift.append(abs(Totals.of(p).energy - start.energy) / start.energy)
    assert drift[1] < drift[0] / 3.0  # 4x for a second-order integrator


def test_avsph_with_strength():
    """The 2D strength collision: momentum to round-off; total energy to the predictor-
    corrector's O(dt^2) error (1.9e-4 measured; the stress work or the velocity gradient with
    a wrong sign, or the work left out, give 3-60x that); the yield cap holds."""
    deck = colliding_blocks_2d()
    deck["scheme"]["kind"] = "avsph"
    p, result, start = run_deck(deck)
    assert result.status == "completed"
    assert np.max(np.abs(Totals.of(p).momentum - start.momentum)) < 1e-12 * start.momentum_scale
    assert abs(Totals.of(p).energy - start.energy) < 5e-4 * start.energy
    seq = np.array([von_mises_stress(p.tau[i]) for i in range(p.n)])
    assert seq.max() <= 0.6e9 * (1 + 1e-12) and p.eps_p.max() > 1e-3


def test_energy_equation_is_the_first_law_of_the_continuity_at_equal_densities():
    """No viscosity, equal densities, unequal pressures, converging flow: de_i/dt must be
    (P_i / rho_i^2) drho_i/dt particle by particle (the pressure of i, not of j). Where the
    densities differ it is not (see the module docstring)."""
    case = build_case(load_deck(DECKS / "sod.toml", ["scheme.kind=avsph", "scheme.av_alpha=0", "scheme.av_beta=0",
                                                     "bodies.*.spacing=0.01", "bodies.1.density=1.0",
                                                     "bodies.0.velocity=[0.3]", "bodies.1.velocity=[-0.3]",
                                                     "walls=[]"]))
    p = case.initial_particles()
    stepper = case.stepper(p)
    stepper.refresh_eos()
    st = stepper.state()
    stepper._rates(st, stepper.lists.build(st.x[:p.n], st.h[:p.n], p.n), p.n)
    rhs = p.p / p.rho**2 * stepper.rates.drho_dt
    assert np.ptp(p.p) > 0.5 and np.ptp(p.rho) == 0.0
    np.testing.assert_allclose(stepper.rates.de_dt, rhs, atol=1e-12 * np.max(np.abs(rhs)))


def test_viscosity_only_acts_on_approaching_pairs():
    from gsph_cli.core.avsph import monaghan_viscosity

    assert monaghan_viscosity(0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0) == 0.0
    mu = 1.0 * -0.5 / (1.0 + 0.01)
    assert monaghan_viscosity(-0.5, 1.0, 1.0, 2.0, 4.0, 1.0, 2.0) == pytest.approx((-2.0 * mu + 2.0 * mu**2) / 4.0)
