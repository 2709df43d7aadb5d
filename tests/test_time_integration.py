"""time_integration = "hancock": second order in dt, and a standing elastic wave keeps its energy
(gsph_cli.analysis.standing_wave; tools/standing_wave.py prints the full table)."""

import math

import numpy as np
import pytest

from gsph_cli.analysis.standing_wave import PERIOD, energy_loss_per_period, stepped, wave_case


def _order_in_dt(time_integration):
    """Observed order of the time-integration error at fixed CFL: the velocity at t = T/2 with
    dt about CFL 0.3 against the same run with dt / 8, as dt and h halve together (20, 40
    particles per wavelength). Measured: hancock 1.96 (then 2.24 at 80), euler 0.85 (0.99).
    At fixed h, hancock's error has an O(dt h) part (the MUSCL slopes are those at t, as in a
    finite-volume MUSCL-Hancock scheme): it is second order in (dt, h) jointly."""
    errors = []
    for n in (20, 40):
        case = wave_case(n, time_integration)
        steps = int(round(1.5 * n))
        ref = stepped(case, 8 * steps, 0.5 * PERIOD).v[:, 0]
        errors.append(np.abs(stepped(case, steps, 0.5 * PERIOD).v[:, 0] - ref).max())
    return math.log2(errors[0] / errors[1])


def test_hancock_is_second_order_in_dt():
    assert _order_in_dt("hancock") > 1.8


def test_euler_is_first_order_in_dt():
    """The paper's update, for contrast: the test above can tell the two apart."""
    assert _order_in_dt("euler") < 1.3


def test_standing_wave_keeps_its_energy():
    """At CFL 0.3 and 100 particles per wavelength: the paper's update loses 1.6% a period
    (measured), "hancock" 0.025%."""
    assert abs(energy_loss_per_period(wave_case(100, "hancock"))[0]) < 1e-3
    assert energy_loss_per_period(wave_case(100, "euler"))[0] > 1e-2


def test_standing_wave_loss_converges_fast_in_h():
    """At fixed CFL the loss falls at least as h^2 (measured: h^3)."""
    coarse = energy_loss_per_period(wave_case(50, "hancock"))[0]
    fine = energy_loss_per_period(wave_case(100, "hancock"))[0]
    assert coarse > 0.0 and 0.0 < fine < coarse / 4.0


@pytest.mark.parametrize("time_integration", ["euler", "hancock"])
def test_total_energy_conserved_to_round_off(time_integration):
    case = wave_case(40, time_integration)
    p = case.initial_particles()
    e0 = np.sum(p.m * (p.e + 0.5 * p.v[:, 0] ** 2))
    p = stepped(case, 100, 0.5 * PERIOD)
    e1 = np.sum(p.m * (p.e + 0.5 * p.v[:, 0] ** 2))
    assert abs(e1 - e0) < 1e-12 * e0


@pytest.mark.parametrize("deviatoric_kernel", ["m4", "quadratic"])
def test_hancock_collision_conserves_and_respects_the_yield(deviatoric_kernel):
    """The 2D elastic-plastic collision of test_solids at second order with "hancock", with and
    without the kernel switch (whose predictor is a gather at the half-step positions, returned
    to the yield surface): momentum and energy to round-off, no stress beyond yield."""
    from gsph_cli.case import build_case
    from gsph_cli.physics.strength import von_mises_stress
    from gsph_cli.runner.simulation import Simulation, Totals
    from tests.test_solids import colliding_blocks_2d

    deck = colliding_blocks_2d(deviatoric_kernel=deviatoric_kernel, order=2)
    assert deck["scheme"]["time_integration"] == "hancock"
    sim = Simulation(build_case(deck), None)
    start = Totals.of(sim.particles)
    sim.run()
    p = sim.particles
    end = Totals.of(p)
    assert np.max(np.abs(end.momentum - start.momentum)) < 1e-12 * start.momentum_scale
    assert abs(end.energy - start.energy) < 1e-12 * start.energy
    assert max(von_mises_stress(p.tau[i]) for i in range(p.n)) <= 0.6e9 * (1 + 1e-12)
    assert p.eps_p.max() > 1e-3
