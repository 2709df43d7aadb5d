"""Sod's shock tube (paper section 7.1) against the exact solution, and conservation.

L1 errors are the integral norm over -0.4 < x < 0.4 at t = 0.2 (analysis.errors: each
particle's error weighted by its volume m / rho). The gas takes the summation density
(core.density), the default; the paper's continuity density is checked where it differs."""

import numpy as np
import pytest

from gsph_cli.analysis.errors import riemann_l1
from gsph_cli.case import build_case
from gsph_cli.deck import load_deck
from gsph_cli.runner.simulation import Simulation, Totals
from tests.conftest import DECKS

LEFT, RIGHT, GAMMA = (1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4
RESOLUTIONS = {100: 0.01, 200: 0.005, 400: 0.0025}


def run_sod(n, order, *extra):
    deck = load_deck(DECKS / "sod.toml", [f"bodies.*.spacing={RESOLUTIONS[n]}",
                                          f"scheme.reconstruction={order}", *extra])
    sim = Simulation(build_case(deck), None)
    start = Totals.of(sim.particles)
    result = sim.run()
    return sim.particles, result, start


@pytest.fixture(scope="module")
def sod_runs():
    runs = {}
    for n in RESOLUTIONS:
        for order in (1, 2):
            p, result, start = run_sod(n, order)
            runs[n, order] = (riemann_l1(p.x[:, 0], p.rho, p.v[:, 0], p.p, 0.2, LEFT, RIGHT, GAMMA, m=p.m), result, p,
                              start)
    return runs


def test_second_order_beats_first_order_godunov(sod_runs):
    """400 particles per unit, second order: L1(rho) below a finite-volume first-order Godunov
    code's 0.0069 at 400 cells (a MUSCL code gets 0.0023). Measured 0.0056 (the continuity
    density 0.0053; the summation's error sits at the contact, the continuity's in an offset
    behind it that does not shrink: tools/stability_suite.py --study sod)."""
    assert sod_runs[400, 2][0]["rho"] <= 0.0069


@pytest.mark.parametrize("n", list(RESOLUTIONS))
@pytest.mark.parametrize("q", ["rho", "u", "p"])
def test_second_order_beats_first_order(sod_runs, n, q):
    assert sod_runs[n, 2][0][q] < 0.75 * sod_runs[n, 1][0][q]


@pytest.mark.parametrize("q", ["rho", "u", "p"])
def test_second_order_converges(sod_runs, q):
    e = [sod_runs[n, 2][0][q] for n in RESOLUTIONS]
    assert e[0] > e[1] > e[2]
    # Shocks and contacts cap the rate near 1 for any scheme; demand clearly better than 0.5.
    assert np.log2(e[0] / e[2]) / 2 > 0.5


@pytest.mark.parametrize("q", ["rho", "p"])
def test_first_order_decreases_with_resolution(sod_runs, q):
    e = [sod_runs[n, 1][0][q] for n in RESOLUTIONS]
    assert e[0] > e[1] > e[2]


def test_first_order_density_offset_is_the_continuity_density(sod_runs):
    """First order's continuity density with v* drifts from the particles' own volume density
    m / dx behind the shock (docs/METHOD.md: an offset, not a bug), and its pressure then runs
    the shock ahead. Pin the diagnosis: with the paper's continuity density the lattice density
    m/dx is right to 1% while rho is several % low; the summation density (the default) is the
    volume density, right to 1% too."""
    for density, low in (("continuity", True), ("summation", False)):
        p = sod_runs[400, 1][2] if density == "summation" else run_sod(400, 1, "scheme.density=continuity")[0]
        order = np.argsort(p.x[:, 0])
        x, m, rho = p.x[order, 0], p.m[order], p.rho[order]
        spacing_density = m[1:-1] / (0.5 * (x[2:] - x[:-2]))
        behind_shock = (x[1:-1] > 0.22) & (x[1:-1] < 0.32)
        exact = 0.26557
        assert abs(spacing_density[behind_shock].mean() / exact - 1) < 0.01
        offset = rho[1:-1][behind_shock].mean() / exact - 1
        assert (offset < -0.04) if low else (abs(offset) < 0.01)


def test_shock_and_contact_positions(sod_runs):
    """Second order, 400 particles: the shock (density midway between 0.26557 and 0.125) and the
    contact (midway between 0.42632 and 0.26557) sit within two spacings of Toro's positions
    0.35043 and 0.18549 at t = 0.2."""
    p = sod_runs[400, 2][2]
    order = np.argsort(p.x[:, 0])
    x, rho = p.x[order, 0], p.rho[order]

    def crossing(level, lo, hi):
        k = np.where((x > lo) & (x < hi) & (rho > level))[0].max()
        return x[k] + (x[k + 1] - x[k]) * (rho[k] - level) / (rho[k] - rho[k + 1])

    dx = 0.0025
    assert abs(crossing(0.5 * (0.26557 + 0.125), 0.25, 0.45) - 0.35043) < 2 * dx
    assert abs(crossing(0.5 * (0.42632 + 0.26557), 0.1, 0.25) - 0.18549) < 2 * dx


@pytest.mark.parametrize("density", ["summation", "continuity"])
@pytest.mark.parametrize("order", [1, 2])
def test_conservation(order, density):
    """Mass exactly; momentum to round-off (pair forces are antisymmetric bit for bit); total
    energy to round-off with the conservative (time-centred) energy update, with either
    density (eq (20) exchanges momentum and energy pair by pair with one rho per particle,
    whatever its origin). The tube's ends are left free (no walls), so that every force is
    internal."""
    p, result, start = run_sod(100, order, "walls=[]", f"scheme.density={density}")
    end = Totals.of(p)
    assert end.mass == start.mass
    assert abs(end.momentum[0] - start.momentum[0]) < 1e-13 * start.momentum_scale
    assert abs(end.energy - start.energy) < 1e-13 * start.energy
    assert result.conservation["energy_relative"] < 1e-13


def test_literal_energy_update_does_not_conserve_energy():
    """Eq (28) as printed takes de/dt with v^n: total energy drifts by O(dt) (selectable, not default)."""
    p, result, start = run_sod(100, 2, "scheme.energy=literal")
    drift = abs(Totals.of(p).energy - start.energy) / start.energy
    assert drift > 1e-6


def test_ends_do_not_disturb_the_window(sod_runs):
    """The walls at |x| = 1 close the tube; by t = 0.2 nothing from them has reached
    -0.4 < x < 0.4: moving the gas and its walls out to |x| = 1.5 changes nothing there
    (checked at the coarsest resolution, where the kernel reaches farthest)."""
    near = sod_runs[100, 2][2]
    far, _, _ = run_sod(100, 2, "bodies.0.shape.min=[-1.5]", "bodies.1.shape.max=[1.5]",
                        "walls.0.point=[-1.5]", "walls.1.point=[1.5]")
    window = (near.x[:, 0] > -0.4) & (near.x[:, 0] < 0.4)
    order = np.argsort(far.x[:, 0])
    rho_far = np.interp(near.x[window, 0], far.x[order, 0], far.rho[order])
    assert np.max(np.abs(near.rho[window] - rho_far)) < 1e-8



def test_second_order_survives_a_million_to_one_contact():
    """Sod's tube with the right state at 1e-6 density and pressure, second order: the MUSCL
    states are kept within a factor of their particle's (hydro._MUSCL_FACTOR), else a light
    particle takes the heavy side's Riemann solution and its energy goes negative at once
    (measured with positivity as the only check: unstable at t = 4e-8)."""
    deck = load_deck(DECKS / "sod.toml", ["scheme.reconstruction=2", "bodies.1.density=1e-6",
                                          "bodies.1.pressure=1e-6", "case.t_end=0.05"])
    sim = Simulation(build_case(deck), None)
    result = sim.run()
    assert result.status == "completed" and sim.particles.e.min() > 0.0
