"""Periodic axes: images and wrapping are invisible to a uniform flow and to an advected contact."""

import numpy as np
import pytest

from gsph_cli.case import build_case
from gsph_cli.deck import resolve
from gsph_cli.deck.validate import DeckError, parse_toml
from gsph_cli.runner.simulation import Simulation

PERIODIC_1D = """
[case]
name = "contact"
dimension = 1
t_end = {t_end}
[scheme]
reconstruction = {order}
[materials.gas]
eos = {{ kind = "ideal_gas", gamma = 1.4 }}
[[bodies]]
material = "gas"
shape = {{ kind = "box", min = [0.0], max = [0.5] }}
spacing = 0.01
density = 1.0
pressure = 1.0
velocity = [1.0]
[[bodies]]
material = "gas"
shape = {{ kind = "box", min = [0.5], max = [1.0] }}
spacing = 0.01
density = 0.25
pressure = 1.0
velocity = [1.0]
[[periodic]]
axis = 0
min = 0.0
max = 1.0
"""


def run(text):
    sim = Simulation(build_case(resolve(parse_toml(text))), None)
    sim.run()
    return sim.particles


@pytest.mark.parametrize("order", [1, 2])
def test_contact_goes_round_the_period_unchanged(order):
    """Uniform P and u make P* = P and v* = u for every pair, so a contact advected once round
    a periodic tube comes back unchanged to round-off: every particle where it started."""
    start = build_case(resolve(parse_toml(PERIODIC_1D.format(t_end=1.0, order=order)))).initial_particles()
    p = run(PERIODIC_1D.format(t_end=1.0, order=order))
    back = np.argsort(p.pid)  # the runner re-sorts the particles into cell order on the way
    np.testing.assert_allclose(p.x[back, 0], start.x[:, 0], atol=1e-9)
    # The summed density (core.density) is the deck's times the lattice sum of the cut Gaussian,
    # 1 + 9e-6, on both sides of the contact alike (each particle's own mass over its volume).
    ratio = p.rho[back] / start.rho
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-12)
    assert abs(ratio[0] - 1.0) < 1e-5
    np.testing.assert_allclose(p.p, p.p[0], rtol=1e-12)


def test_uniform_flow_doubly_periodic_2d():
    """Periodic in x and y (corner images from two layers): a uniform oblique flow stays uniform."""
    p = run("""
[case]
name = "box"
dimension = 2
t_end = 0.3
[materials.gas]
eos = { kind = "ideal_gas", gamma = 1.4 }
[[bodies]]
material = "gas"
shape = { kind = "box", min = [0.0, 0.0], max = [0.4, 0.2] }
spacing = 0.02
density = 1.0
pressure = 1.0
velocity = [0.7, -0.4]
[[periodic]]
axis = 0
min = 0.0
max = 0.4
[[periodic]]
axis = 1
min = 0.0
max = 0.2
""")
    np.testing.assert_allclose(p.rho, p.rho[0], rtol=1e-12)  # summed: the lattice sum, 1 - 1.2e-4
    assert abs(p.rho[0] - 1.0) < 2e-4
    np.testing.assert_allclose(p.v, np.tile([0.7, -0.4], (p.n, 1)), atol=1e-12)
    assert p.x[:, 0].min() >= 0.0 and p.x[:, 0].max() < 0.4
    assert p.x[:, 1].min() >= 0.0 and p.x[:, 1].max() < 0.2


def test_period_must_fit_the_lattice():
    with pytest.raises(DeckError) as info:
        resolve(parse_toml(PERIODIC_1D.format(t_end=0.1, order=1).replace("max = 1.0\n", "max = 1.005\n")))
    assert "must divide the period of periodic.0" in str(info.value)
