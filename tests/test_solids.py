"""Solids: elastic wave speed, the Hugoniot of a plate impact, and the split step's
conservation and yield in a free collision of two elastic-plastic bodies."""

import numpy as np
import pytest

from gsph_cli.case import build_case
from gsph_cli.deck import resolve
from gsph_cli.deck.validate import parse_toml
from gsph_cli.physics.kernels import KERNEL_CODES, kernel_dwdr
from gsph_cli.physics.strength import von_mises_stress
from gsph_cli.runner.simulation import Simulation, Totals

RHO0, C0, S, GAMMA0, G = 7850.0, 3630.0, 1.8, 1.81, 80e9  # iron (docs/REFERENCE.md)


def plates_1d(up, t_end, strength="", kernel="gaussian", order=1, dx=1e-4, kind="gsph"):
    """Two 10 mm iron plates meeting at x = 0 at +-up."""
    return resolve(parse_toml(f"""
[case]
name = "plates"
dimension = 1
t_end = {t_end}
[scheme]
kind = "{kind}"
reconstruction = {order}
kernel = "{kernel}"
[materials.iron]
density = {RHO0}
eos = {{ kind = "mie_gruneisen", c0 = {C0}, s = {S}, gamma0 = {GAMMA0} }}
{strength}
[[bodies]]
material = "iron"
shape = {{ kind = "box", min = [-0.01], max = [0.0] }}
spacing = {dx}
velocity = [{up}]
[[bodies]]
material = "iron"
shape = {{ kind = "box", min = [0.0], max = [0.01] }}
spacing = {dx}
velocity = [{-up}]
"""))


def run(deck):
    sim = Simulation(build_case(deck), None)
    start = Totals.of(sim.particles)
    result = sim.run()
    return sim.particles, result, start


def front_position(deck, up):
    """Where the right-going wave has brought the right plate's velocity halfway to rest."""
    p, _, _ = run(deck)
    order = np.argsort(p.x[:, 0])
    x, u = p.x[order, 0], p.v[order, 0]
    k = np.where((x > 0) & (u > -0.5 * up))[0].max()
    return x[k] + (x[k + 1] - x[k]) * (u[k] + 0.5 * up) / (u[k] - u[k + 1])


def wave_speed(up, strength="", kernel="gaussian", kind="gsph"):
    """Front speed in the material from two times (the start-up offset cancels)."""
    t1, t2 = 0.4e-6, 1.2e-6
    x1 = front_position(plates_1d(up, t1, strength, kernel, kind=kind), up)
    x2 = front_position(plates_1d(up, t2, strength, kernel, kind=kind), up)
    return (x2 - x1) / (t2 - t1) + up  # the plate moves at -up


def lattice_gradient_factor(kernel, factor=1.2):
    """sum_j dx (x_i - x_j) dW/dx on a 1D lattice: 1 for an exact gradient. SPH's discrete
    sound speed is c times this factor (M4 at h = 1.2 dx overshoots by 2.2%)."""
    code, h = KERNEL_CODES[kernel], factor
    return sum(2.0 * k * -kernel_dwdr(code, float(k), h, 1) for k in range(1, 5))


ELASTIC = f'strength = {{ kind = "elastic", shear_modulus = {G} }}'


@pytest.mark.parametrize("kind, rel", [("gsph", 2e-3), ("avsph", 5e-3)])
def test_elastic_wave_speed(kind, rel):
    """Uniaxial strain: c_L = sqrt((K + 4G/3)/rho0), K = rho0 c0^2. Missing the factor 2 of the
    corrected eq (33) would give sqrt((K + 2G/3)/rho0), 14% slower; a stress force of the wrong
    sign in either scheme, a wave of the bulk speed or none. (AVSPH's viscosity smears the
    front a little more: measured 0.9992 of the prediction.)"""
    c_l = np.sqrt((RHO0 * C0**2 + 4.0 / 3.0 * G) / RHO0)
    assert wave_speed(1.0, ELASTIC, kind=kind) == pytest.approx(c_l * lattice_gradient_factor("gaussian"), rel=rel)


def test_bulk_wave_speed_without_strength():
    assert wave_speed(1.0) == pytest.approx((C0 + S * 1.0) * lattice_gradient_factor("gaussian"), rel=2e-3)


def test_m4_wave_speed_carries_the_lattice_factor():
    """With M4 at h = 1.2 dx the discrete gradient overshoots by 2.2% and so does the wave."""
    factor = lattice_gradient_factor("m4")
    assert factor == pytest.approx(1.0224, abs=1e-4)
    assert wave_speed(1.0, kernel="m4") == pytest.approx((C0 + S) * factor, rel=2e-3)


@pytest.mark.parametrize("order", [1, 2])
def test_plate_impact_reaches_the_hugoniot(order):
    """Strengthless Mie-Grueneisen iron at +-500 m/s: the shocked plateau sits on the linear
    Us-up Hugoniot, rho = rho0 Us/(Us - up) and P = rho0 Us up (17.78 GPa). The EOS is stiff,
    dP/P ~ 10 drho/rho here, so density is held to 0.25% and pressure to 2.5x that."""
    up = 500.0
    us = C0 + S * up
    p, _, _ = run(plates_1d(up, 1.0e-6, order=order, dx=5e-5))
    plateau = (p.x[:, 0] > 1.5e-3) & (p.x[:, 0] < 3.5e-3)
    assert p.rho[plateau].mean() == pytest.approx(RHO0 * us / (us - up), rel=2.5e-3)
    assert p.p[plateau].mean() == pytest.approx(RHO0 * us * up, rel=1.5e-2)


def colliding_blocks_2d(kernel="m4", deviatoric_kernel="m4", order=1):
    return resolve(parse_toml(f"""
[case]
name = "blocks"
dimension = 2
t_end = 4e-6
[scheme]
reconstruction = {order}
kernel = "{kernel}"
deviatoric_kernel = "{deviatoric_kernel}"
[materials.iron]
density = {RHO0}
eos = {{ kind = "mie_gruneisen", c0 = {C0}, s = {S}, gamma0 = {GAMMA0} }}
strength = {{ kind = "von_mises", shear_modulus = {G}, yield_stress = 0.6e9 }}
[[bodies]]
material = "iron"
shape = {{ kind = "box", min = [-4e-3, -2e-3], max = [0.0, 2e-3] }}
spacing = 2.5e-4
velocity = [200.0, 30.0]
[[bodies]]
material = "iron"
shape = {{ kind = "sphere", centre = [2.1e-3, 0.5e-3], radius = 2e-3 }}
spacing = 2.5e-4
velocity = [-200.0, 0.0]
"""))


@pytest.fixture(scope="module")
def collision():
    return run(colliding_blocks_2d())


def test_free_collision_conserves_momentum_and_energy(collision):
    p, result, start = collision
    end = Totals.of(p)
    assert np.max(np.abs(end.momentum - start.momentum)) < 1e-12 * start.momentum_scale
    assert abs(end.energy - start.energy) < 1e-12 * start.energy
    assert "deviatoric" in result.stages


def test_yield_is_respected_and_plastic_flow_happens(collision):
    p, _, _ = collision
    seq = np.array([von_mises_stress(p.tau[i]) for i in range(p.n)])
    assert seq.max() <= 0.6e9 * (1 + 1e-12)
    assert p.eps_p.max() > 1e-3  # 200 m/s on iron yields
    assert np.all(p.eps_p >= 0.0)


def test_plane_strain_carries_tau_zz(collision):
    p, _, _ = collision
    assert np.max(np.abs(p.tau[:, 2, 2])) > 1e7
    np.testing.assert_allclose(np.trace(p.tau, axis1=1, axis2=2), 0.0, atol=1e-6 * np.abs(p.tau).max())
    assert np.all(p.tau[:, 0, 2] == 0.0) and np.all(p.tau[:, 1, 2] == 0.0)


def test_mixed_kernels_run_and_differ(collision):
    p_same, _, _ = collision
    p_mixed, result, start = run(colliding_blocks_2d(deviatoric_kernel="quadratic"))
    assert np.all(np.isfinite(p_mixed.p))
    assert np.max(np.abs(p_mixed.x - p_same.x)) > 1e-7
    assert abs(Totals.of(p_mixed).energy - start.energy) < 1e-12 * start.energy


def test_fluids_skip_the_deviatoric_stage():
    _, result, _ = run(plates_1d(10.0, 1e-7))
    assert "deviatoric" not in result.stages


def test_3d_strength_collision_conserves_momentum_and_energy():
    """The written-out 3D branches of the deviatoric force and work: a 3D oblique collision with
    von Mises strength conserves momentum and total energy to round-off (a term dropped from
    either branch breaks the pairwise balance), and it shears (tau_xz grows)."""
    p, result, start = run(resolve(parse_toml(f"""
[case]
name = "blocks_3d"
dimension = 3
t_end = 1e-6
[scheme]
kernel = "m4"
[materials.iron]
density = {RHO0}
eos = {{ kind = "mie_gruneisen", c0 = {C0}, s = {S}, gamma0 = {GAMMA0} }}
strength = {{ kind = "von_mises", shear_modulus = {G}, yield_stress = 0.6e9 }}
[[bodies]]
material = "iron"
shape = {{ kind = "box", min = [-2e-3, -1e-3, -1e-3], max = [0.0, 1e-3, 1e-3] }}
spacing = 2.5e-4
velocity = [200.0, 30.0, -20.0]
[[bodies]]
material = "iron"
shape = {{ kind = "sphere", centre = [1.05e-3, 0.3e-3, 0.2e-3], radius = 1e-3 }}
spacing = 2.5e-4
velocity = [-200.0, 0.0, 10.0]
""")))
    end = Totals.of(p)
    assert result.status == "completed"
    assert np.max(np.abs(end.momentum - start.momentum)) < 1e-12 * start.momentum_scale
    assert abs(end.energy - start.energy) < 1e-12 * start.energy
    assert np.abs(p.tau[:, 0, 2]).max() > 1e6


@pytest.mark.parametrize("kind", ["gsph", "avsph"])
def test_prestress_turns_with_a_rigid_rotation(kind):
    """Objectivity in the stepper: a pre-stressed elastic disc in rigid rotation (no strain
    rate) keeps its stress, turned with it: tau = R tau0 R^T. A velocity gradient transposed
    (the spin reversed) turns it the other way, by 0.6 rad at this angle."""
    deck = resolve(parse_toml(f"""
[case]
name = "rotation"
dimension = 2
t_end = 1.0
[scheme]
kind = "{kind}"
kernel = "m4"
[materials.iron]
density = {RHO0}
eos = {{ kind = "mie_gruneisen", c0 = {C0}, s = {S}, gamma0 = {GAMMA0} }}
strength = {{ kind = "elastic", shear_modulus = 10.0 }}
[[bodies]]
material = "iron"
shape = {{ kind = "sphere", centre = [0.0, 0.0], radius = 2e-3 }}
spacing = 1e-4
"""))
    case = build_case(deck)
    p = case.initial_particles()
    omega = 5e4
    p.v[:, 0] = -omega * p.x[:, 1]
    p.v[:, 1] = omega * p.x[:, 0]
    tau0 = np.array([[1e3, 0.0, 0.0], [0.0, -1e3, 0.0], [0.0, 0.0, 0.0]])
    p.tau[:] = tau0
    stepper = case.stepper(p)
    stepper.refresh_eos()
    t, t_end = 0.0, 0.3 / omega
    while t < t_end:
        dt = min(stepper.stable_dt(), t_end - t)
        stepper.step(dt)
        t += dt
    c, s = np.cos(omega * t_end), np.sin(omega * t_end)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    inner = np.hypot(p.x[:, 0], p.x[:, 1]) < 1e-3
    np.testing.assert_allclose(p.tau[inner].mean(axis=0), rotation @ tau0 @ rotation.T, atol=0.05e3)
