"""The shear test's viscosity measures recover a known nu from an exact Rayleigh layer, and
measure GSPH's numerical viscosity at first and second order on a small strip."""

import math

import numpy as np
import pytest

from gsph_cli.analysis.run_reader import RunReader
from gsph_cli.analysis.shear_layer import (centre_line_displacement, displacement_thickness, fit_viscosity,
                                           nu_from_thickness, rayleigh_displacement, shear_viscosity)
from gsph_cli.case import build_case
from gsph_cli.deck import resolve
from gsph_cli.deck.validate import parse_toml
from gsph_cli.runner.simulation import Simulation

U, T, DY = 254.0, 100e-6, 0.1e-3  # the shear deck's jump, end time and spacing
Y = np.arange(-5e-3 + DY / 2, 5e-3, DY)  # its centre-line particles


def test_profile_is_the_time_integral_of_the_erf_velocity():
    y = np.array([-1e-3, -0.2e-3, 0.3e-3, 2e-3])
    s = np.linspace(0.0, T, 200001)[1:]
    u = 0.5 * U * (1 + np.vectorize(math.erf)(y[:, None] / (2 * np.sqrt(0.02 * s))))
    x = np.sum(0.5 * (u[:, 1:] + u[:, :-1]), axis=1) * (s[1] - s[0]) + 0.5 * U * (y > 0) * s[0]
    assert rayleigh_displacement(y, U, T, 0.02) == pytest.approx(x, rel=1e-4)


def test_stress_free_surfaces_conserve_momentum_and_carry_no_shear():
    x = rayleigh_displacement(Y, U, T, 0.1, half_width=5e-3)  # layer as thick as the strip
    assert x.mean() == pytest.approx(0.5 * U * T, rel=1e-9)
    assert x[-1] - x[-2] == pytest.approx(x[1] - x[0], rel=1e-6)  # odd about the centre
    assert x[-1] - x[-2] < 0.02 * (x[len(Y) // 2] - x[len(Y) // 2 - 1])  # flat at the surfaces


@pytest.mark.parametrize("nu", [0.003, 0.013, 0.056])
def test_thickness_recovers_nu_of_an_unbounded_layer(nu):
    y = np.arange(-20e-3 + DY / 2, 20e-3, DY)
    delta = displacement_thickness(y, rayleigh_displacement(y, U, T, nu), U, T)
    assert delta == pytest.approx(4 * math.sqrt(nu * T) / (3 * math.sqrt(math.pi)), rel=0.01)
    assert nu_from_thickness(delta, T) == pytest.approx(nu, rel=0.02)


def test_sharp_jump_has_no_thickness():
    assert displacement_thickness(Y, U * T * (Y > 0), U, T) == 0.0


@pytest.mark.parametrize("nu", [0.003, 0.013, 0.056, 0.2])
def test_fit_recovers_nu_through_noise_and_the_surfaces(nu):
    rng = np.random.default_rng(1)
    x = rayleigh_displacement(Y, U, T, nu, half_width=5e-3) + rng.normal(0.0, 20e-6, Y.size)
    fitted, rms = fit_viscosity(Y, x, U, T, half_width=5e-3)
    assert fitted == pytest.approx(nu, rel=0.03)
    assert rms == pytest.approx(20e-6, rel=0.2)


def test_ignoring_the_surfaces_biases_a_thick_layer():
    x = rayleigh_displacement(Y, U, T, 0.2, half_width=5e-3)
    assert fit_viscosity(Y, x, U, T)[0] > 1.1 * 0.2


def shear_strip(kind, order=1):
    """A small shear deck: the section 7.4 strip cut to 3 mm x 4 mm, 10 us."""
    scheme = f'kind = "gsph"\nreconstruction = {order}' if kind == "gsph" else 'kind = "avsph"'
    bodies = "".join(f"""
[[bodies]]
name = "{name}"
material = "iron"
shape = {{ kind = "box", min = [{x0}, {y0}], max = [{x1}, {y1}] }}
spacing = 0.1e-3
velocity = [{u}, 0.0]
carve = {"true" if name.startswith("centre_line") else "false"}
""" for name, x0, x1, y0, y1, u in (("upper", -1.5e-3, 1.5e-3, 0.0, 2e-3, 254.0), ("lower", -1.5e-3, 1.5e-3, -2e-3, 0.0, 0.0),
                                    ("centre_line_upper", 0.0, 0.1e-3, 0.0, 2e-3, 254.0),
                                    ("centre_line_lower", 0.0, 0.1e-3, -2e-3, 0.0, 0.0)))
    return resolve(parse_toml(f"""
[case]
name = "shear_small"
dimension = 2
t_end = 10e-6
[scheme]
{scheme}
kernel = "m4"
[materials.iron]
density = 7850.0
eos = {{ kind = "mie_gruneisen", c0 = 3630.0, s = 1.8, gamma0 = 1.81 }}
{bodies}
[[periodic]]
axis = 0
min = -1.5e-3
max = 1.5e-3
"""))


def centre_line(deck, out_dir=None):
    """(y0, X) of the strip's centre line at the end, from the particles in memory."""
    sim = Simulation(build_case(deck), out_dir)
    p = sim.particles
    line = p.body >= 2
    start = dict(zip(p.pid[line], p.x[line]))
    sim.run()
    line = p.body >= 2
    x0 = np.array([start[i] for i in p.pid[line]])
    period = 3e-3  # 0 <= X <= U t = 2.54 mm < period: the wrapped displacement is unambiguous
    return x0[:, 1], (p.x[line, 0] - x0[:, 0] + 0.1 * period) % period - 0.1 * period


def simulated_viscosity(deck):
    y0, x = centre_line(deck)
    return fit_viscosity(y0, x, U, 10e-6, half_width=2e-3)


def test_the_run_folder_gives_the_centre_line_of_the_particles(tmp_path):
    # Read back from the snapshots (unwrapped by continuity), the centre line and its fit are
    # the ones of the particles in memory; the jump and the half-width come from the deck.
    deck = shear_strip("gsph", 1)
    deck["output"]["formats"] = ["hdf5"]
    y0, x = centre_line(deck, tmp_path)
    t, y0_read, x_read = centre_line_displacement(list(RunReader(tmp_path).snapshots()))
    assert t == pytest.approx(10e-6, rel=1e-12)
    mine, read = np.argsort(y0), np.argsort(y0_read)
    assert np.array_equal(y0[mine], y0_read[read])
    assert x_read[read] == pytest.approx(x[mine], abs=1e-12 * U * t)
    nu, rms = fit_viscosity(y0, x, U, t, half_width=2e-3)
    assert shear_viscosity(tmp_path)["nu fit [m2/s]"] == f"{nu:.4f}"


C0, H = 3630.0, 1.2 * 0.1e-3


def test_second_order_cuts_the_godunov_shear_viscosity_fourfold():
    # Continuum estimates for the M4 kernel with the acoustic Riemann solver: first order
    # nu = (3/16) c <r> = (15/112) c h; second order leaves each pair the jump slope * c dt
    # of its MUSCL states instead of slope * r, about a quarter of that at CFL 0.3.
    nu1, _ = simulated_viscosity(shear_strip("gsph", 1))
    nu2, _ = simulated_viscosity(shear_strip("gsph", 2))
    assert nu1 == pytest.approx(15 / 112 * C0 * H, rel=0.15)
    assert 0.15 < nu2 / nu1 < 0.35


def test_monaghan_viscosity_acts_on_approaching_pairs_only():
    # alpha c h / 8 if it acted on every pair (Monaghan 2005, 2D); on the approaching half of a shear flow, half that.
    nu, _ = simulated_viscosity(shear_strip("avsph"))
    assert nu == pytest.approx(C0 * H / 16, rel=0.2)
