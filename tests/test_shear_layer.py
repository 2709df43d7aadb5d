"""The shear test's viscosity measures recover a known nu from an exact Rayleigh layer."""

import math

import numpy as np
import pytest

from tools.shear_layer import displacement_thickness, fit_viscosity, nu_from_thickness, rayleigh_displacement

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
