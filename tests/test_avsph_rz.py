"""AVSPH in axisymmetric (r, z) geometry (core.avsph, physics.axisymmetric): exact flows that
need the hoop terms, conservation of z-momentum and energy, the elastic-plastic deviator
under a uniform radial strain rate, and the copper Taylor bar."""

import math

import numpy as np
import pytest

from gsph_cli.case import build_case
from gsph_cli.deck import load_deck
from gsph_cli.physics.strength import von_mises_stress
from gsph_cli.runner.simulation import Simulation, Totals
from tests.conftest import DECKS
from tests.test_axisymmetric import COLLISION, DUST, _case

AVSPH = ["scheme.kind=avsph"]


def _homologous(tmp_path, rate, overrides):
    """Pressureless dust with v_r = rate r after 100 steps of 1e-7 s: (particles, exact rho)."""
    case = _case(tmp_path, DUST, AVSPH + overrides)
    p = case.initial_particles()
    p.v[:, 0] = rate * p.x[:, 0]
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    for _ in range(100):
        stepper.step(1e-7)
    return p, 1000.0 / (1.0 + rate * 1e-5) ** 2


@pytest.mark.parametrize("rate, overrides", [(1e4, []), (-1e4, ["scheme.av_beta=0"])])
def test_homologous_expansion_and_compression(tmp_path, rate, overrides):
    """v_r = a r: each particle keeps its velocity and rho = rho0 / (1 + a t)^2, half of the
    change from the hoop term -rho v_r / r (without it the error would be 0.5 of the change).
    Measured: 0.70% (expanding) and 0.23% (compressing) of the change inside, to the lattice's
    gradient factor (M4, h = 1.2 dx: 0.991 in 2D), on the axis too. The compression runs with
    beta = 0 (alpha's term is c ~ 1e-3 m/s): a uniform compression makes Monaghan's Pi
    uniform and non-zero, and its r-weighted pair force, which has no hoop counterpart (Pi is a
    pair quantity), pushes along r (measured with beta = 1: 2.7% of the change in rho, 9.2% in
    v_r; any symmetric pair weight that is r at r_i = r_j leaves Pi rho / (2 r) of it, O(h) as
    Pi is), the known inconsistency of a pair viscosity in rz."""
    p, exact = _homologous(tmp_path, rate, overrides)
    change = abs(exact / 1000.0 - 1.0)
    inner = p.x[:, 0] < 0.8
    assert np.abs(p.rho[inner] / exact - 1.0).max() < 0.012 * change
    axis = p.x[:, 0] < 0.05
    assert np.abs(p.rho[axis] / exact - 1.0).max() < 0.012 * change
    v_exact = rate * p.x[inner, 0] / (1.0 + rate * 1e-5)
    assert np.abs(p.v[inner, 0] / v_exact - 1.0).max() < 1e-6


def _collision(tmp_path, on_axis=False):
    """test_axisymmetric's two elastic-plastic iron bodies hitting along z, with AVSPH: two rings
    (r >= 3 mm, far from the axis), or on the axis a cylinder and a ball: (case, particles,
    stepper)."""
    text = COLLISION
    values = ("0.0", "2e-3", "0.0", "1.5e-3") if on_axis else ("3e-3", "5e-3", "4e-3", "0.9e-3")
    for key, value in zip(("R0", "R1", "RC", "RS"), values):
        text = text.replace(key, value)
    case = _case(tmp_path, text, AVSPH)
    p = case.initial_particles()
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    return case, p, stepper


def test_rates_conserve_z_momentum_and_energy_to_round_off(tmp_path):
    """Semi-discretely, off the axis: sum m a_z = 0 and sum m (v . a + de/dt) = 0 (the pair work
    is the force's, the hoop work the hoop force's), with pressure, deviator and viscosity all
    active (a state taken mid-impact, with a random velocity and deviator added). A wrong r-weight in the energy,
    or the hoop work left out, breaks the balance by order one."""
    case, p, stepper = _collision(tmp_path)
    for _ in range(60):
        stepper.step(2e-8)
    rng = np.random.default_rng(1)
    p.v[:] += rng.normal(scale=10.0, size=p.v.shape)
    tau = rng.normal(scale=1e8, size=(p.n, 3, 3))
    tau = 0.5 * (tau + tau.transpose(0, 2, 1))
    tau -= np.eye(3) * np.trace(tau, axis1=1, axis2=2)[:, None, None] / 3.0
    p.tau[:] = tau
    st = stepper.state()
    rows, pairs, _ = stepper._neighbours(0.0)
    stepper._rates(st, pairs, rows)
    r = stepper.rates
    power = p.m * (np.sum(p.v * r.acc, axis=1) + r.de_dt)
    scale = np.sum(np.abs(p.m * r.de_dt))
    assert np.sum(p.m * np.abs(r.acc[:, 0] * p.x[:, 0])) > 0.0 and scale > 0.0
    assert abs(np.sum(power)) < 1e-12 * scale
    assert abs(np.sum(p.m * r.acc[:, 1])) < 1e-12 * np.sum(np.abs(p.m * r.acc[:, 1]))


def test_steps_conserve_z_momentum_to_round_off_and_energy_to_second_order(tmp_path):
    """1.2 us of the off-axis impact (plastic): z-momentum to round-off; total energy to the
    predictor-corrector's O(dt^2), measured 6.3e-5 at dt = 1e-8 (0.68 of the CFL step) and
    1.7e-5 at 5e-9 (3.7x)."""
    drift = []
    for dt, steps in ((1e-8, 120), (5e-9, 240)):
        case, p, stepper = _collision(tmp_path)
        start = Totals.of(p)
        scale = float(np.sum(p.m * np.abs(p.v[:, 1])))
        for _ in range(steps):
            stepper.step(dt)
        end = Totals.of(p)
        assert p.eps_p.max() > 0.0 and np.all(p.w_p >= 0.0)
        assert abs(end.momentum[1] - start.momentum[1]) < 1e-12 * scale
        drift.append(abs(end.energy - start.energy) / start.energy)
    assert drift[0] < 1e-4 and drift[1] < drift[0] / 3.0


def test_on_the_axis_z_momentum_and_energy_leave_the_mirror_residual(tmp_path):
    """The cylinder and ball hitting on the axis: pairs with the axis's ghosts have no real
    partner (the odd r-weight of r sigma), so z-momentum and energy are not conserved to
    round-off; measured 5.7e-4 of the z-momentum and 1.9e-3 of the energy (GSPH: 4.8e-4 to
    7.8e-4 and 1.5e-3 to 1.8e-3), and it does not shrink with dt (5.3e-4, 1.6e-3 at dt / 2).
    Pinned so that it cannot grow unseen."""
    case, p, stepper = _collision(tmp_path, on_axis=True)
    start = Totals.of(p)
    scale = float(np.sum(p.m * np.abs(p.v[:, 1])))
    for _ in range(120):
        stepper.step(1e-8)
    end = Totals.of(p)
    assert p.eps_p.max() > 0.1
    assert abs(end.momentum[1] - start.momentum[1]) < 2e-3 * scale
    assert abs(end.energy - start.energy) < 3e-3 * start.energy


IRON_CYLINDER = """
[case]
name = "rz_radial_strain"
dimension = 2
geometry = "rz"
t_end = 1e-6
[scheme]
kind = "avsph"
kernel = "m4"
[materials.iron]
density = 7850.0
eos = { kind = "mie_gruneisen", c0 = 3630.0, s = 1.8, gamma0 = 1.81 }
strength = { kind = "von_mises", shear_modulus = 80e9, yield_stress = 0.6e9 }
[[bodies]]
material = "iron"
shape = { kind = "box", min = [0.0, 0.0], max = [0.01, 0.002] }
spacing = 0.0005
[[periodic]]
axis = 1
min = 0.0
max = 0.002
"""


def test_uniform_radial_strain_rate_elastic_then_on_the_yield_surface(tmp_path):
    """v_r = a r, v_z = 0 in a cylinder periodic in z: strain rates a / (1 + a t) along r and
    theta, 0 along z, so until yield tau = (2G/3) ln(1 + a t) (1, -2, 1) in the arrays' order
    (rr, zz, tt), uniform, and no force; then the von Mises return holds it on Y0, in the same
    direction: (Y0 / 3) (1, -2, 1). The free outer surface's wave (c_L = 5.2 km/s) does not
    reach r < 4 mm before the end. Measured inside before yield: rr -1.8%, zz -0.5%, tt +0.9%
    (the lattice's gradient factor 0.991 on L_rr; GSPH the same), and -2.5% at most on the
    axis ring, whose v_r the mirror slows by 1.6% (0.04 m/s). Without the hoop strain rate
    tau_tt would be -1 times the exact one."""
    case = _case(tmp_path, IRON_CYLINDER)
    p = case.initial_particles()
    a = 1e4
    p.v[:, 0] = a * p.x[:, 0]
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    G, Y0 = 80e9, 0.6e9
    t, dt = 0.0, 5e-9
    direction = np.array([1.0, -2.0, 1.0])
    elastic_checks = 0
    while t < 0.6e-6:
        stepper.step(dt)
        t += dt
        inner = p.x[:, 0] < 4e-3
        diag = np.stack([p.tau[inner, 0, 0], p.tau[inner, 1, 1], p.tau[inner, 2, 2]], axis=1)
        s = 2.0 * G / 3.0 * math.log(1.0 + a * t)
        if 3.0 * s < 0.9 * Y0 and t > 0.1e-6:  # elastic, tau well above round-off
            np.testing.assert_allclose(diag, s * direction[None, :] * np.ones_like(diag), rtol=3e-2)
            elastic_checks += 1
    assert elastic_checks > 20 and 3.0 * s > 1.5 * Y0  # yielded long ago
    seq = np.array([von_mises_stress(p.tau[i]) for i in np.flatnonzero(inner)])
    np.testing.assert_allclose(seq, Y0, rtol=1e-12)
    np.testing.assert_allclose(diag, Y0 / 3.0 * direction[None, :] * np.ones_like(diag), rtol=3e-2)
    assert np.all(p.eps_p[inner] > 0.0)


def test_copper_taylor_bar_runs_and_conserves_energy():
    """The copper bar of decks/taylor_bar_copper_rz.toml with AVSPH (alpha = beta = 1) at 0.8 mm
    (160 particles) for 10 us: it completes, yields, the impact face spreads (measured: 3.68 mm
    from 3.2; GSPH 4.31), and total energy is kept to 4.4e-3 (GSPH 3.2e-3): the error of the
    wall's and the axis's ghosts, which have no real partner, and of the time integration."""
    deck = load_deck(DECKS / "taylor_bar_copper_rz.toml",
                     AVSPH + ["scheme.av_alpha=1", "scheme.av_beta=1", "bodies.*.spacing=0.8e-3", "case.t_end=10e-6"])
    sim = Simulation(build_case(deck), None)
    start = Totals.of(sim.particles)
    result = sim.run()
    p = sim.particles
    assert result.status == "completed" and p.eps_p.max() > 0.1
    face = p.x[:, 1] < 1e-3
    assert p.x[face, 0].max() > 1.1 * 3.2e-3
    assert abs(Totals.of(p).energy - start.energy) < 1e-2 * start.energy


def test_energy_equation_is_the_first_law_of_the_continuity_at_any_density(tmp_path):
    """No viscosity, no strength: the rz pair work is (P_i / rho_i) times the continuity's own
    planar divergence, and the hoop work P v_r / (rho r) that of its hoop term, so de_i/dt =
    (P_i / rho_i^2) drho_i/dt particle by particle, also where the densities differ (the two
    rings with random velocities and densities, +-5%). The planar form does not have this
    (test_avsph)."""
    text = COLLISION.replace('strength = { kind = "von_mises", shear_modulus = 80e9, yield_stress = 0.6e9, '
                             'hardening = 1e9 }', "")
    for key, value in zip(("R0", "R1", "RC", "RS"), ("3e-3", "5e-3", "4e-3", "0.9e-3")):
        text = text.replace(key, value)
    case = _case(tmp_path, text, AVSPH + ["scheme.av_alpha=0", "scheme.av_beta=0"])
    p = case.initial_particles()
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    rng = np.random.default_rng(2)
    p.v[:] += rng.normal(scale=10.0, size=p.v.shape)
    p.rho[:] *= 1.0 + 0.05 * rng.uniform(-1.0, 1.0, p.n)
    stepper.refresh_eos()
    st = stepper.state()
    rows, pairs, _ = stepper._neighbours(0.0)
    stepper._rates(st, pairs, rows)
    rhs = p.p / p.rho**2 * stepper.rates.drho_dt
    assert np.ptp(p.rho) > 0.05 * 7850.0 and np.ptp(p.p) > 1e9 and not stepper.strength
    np.testing.assert_allclose(stepper.rates.de_dt, rhs, atol=1e-12 * np.max(np.abs(rhs)))
