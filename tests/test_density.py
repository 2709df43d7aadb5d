"""The summation density of the gases and the smoothing lengths that follow it (core.density):
eqs (D1) and (D2) against exact lattice sums, at walls and contacts, and the deck rules
(conservation with either density: tests/test_sod.py)."""

import numpy as np
import pytest

from gsph_cli.case import build_case
from gsph_cli.core.density import summation_density
from gsph_cli.core.neighbours import NeighbourSearch
from gsph_cli.core.state import State
from gsph_cli.deck import DeckError, load_deck
from gsph_cli.physics.kernels import GAUSSIAN, M4, support_radius
from gsph_cli.runner.simulation import Simulation
from tests.conftest import DECKS


def _summed(x, h, m, kernel, rows=None):
    """rho of eq (D1) for the first `rows` rows of x (all by default), every row a candidate."""
    rows = x.shape[0] if rows is None else rows
    search = NeighbourSearch(x.shape[1], support_radius(kernel), kernel)
    pairs = search.build(x, h, rows)
    n = x.shape[0]
    rho, z = np.zeros(n), np.zeros(n)
    st = State(x, np.zeros_like(x), rho, z, z, m, h, np.zeros(n, dtype=np.int32), np.zeros((n, 3, 3)), z, z[:1],
               z, z, z, z)
    summation_density(rows, st, pairs, np.array([True]), kernel, False)
    return rho[:rows]


def test_lattice_sum_is_the_density_of_the_lattice():
    """A uniform 1D lattice, Gaussian kernel at h = 1.2 dx: sum_j W(j dx) = 1 / dx to within
    the Poisson-sum error 2 exp(-(pi h / dx)^2) ~ 1e-6 and the kernel's jump at its cut,
    W(3h) dx = exp(-9) / (1.2 sqrt(pi)) ~ 6e-5 (measured 9e-6), so rho = m / dx inside."""
    dx = 0.01
    x = (np.arange(200) * dx)[:, None]
    h = np.full(200, 1.2 * dx)
    m = np.full(200, 0.5 * dx)
    rho = _summed(x, h, m, GAUSSIAN)
    interior = slice(20, 180)
    assert np.allclose(rho[interior], 0.5, rtol=6e-5)
    # The free end misses the half of its kernel beyond it: the lattice sum there is half the
    # full one plus half the self term, rho_end / rho = 1/2 + W(0) dx / 2 = 0.735.
    assert abs(rho[0] / 0.5 - (0.5 + 0.5 / (1.2 * np.sqrt(np.pi)))) < 1e-4


def test_square_lattice_in_2d():
    """M4 on a square lattice, h = 1.2 dx: the sum is m / dx^2 to a fraction of a percent."""
    dx = 0.02
    g = np.arange(30) * dx
    x = np.array([(a, b) for a in g for b in g])
    n = x.shape[0]
    rho = _summed(x, np.full(n, 1.2 * dx), np.full(n, dx * dx), M4)
    inner = np.all((x > 5 * dx) & (x < 24 * dx), axis=1)
    assert np.max(np.abs(rho[inner] - 1.0)) < 5e-3


def test_contact_of_unequal_masses_is_sharp():
    """Sod's set-up: one spacing, masses 8:1 across x = 0. The particle's own mass over its
    volume gives each side its own density up to the contact (a mass-weighted sum
    sum_j m_j W_ij would give the particles next to it about the mean, 0.56)."""
    dx = 0.01
    x = ((np.arange(200) - 99.5) * dx)[:, None]
    m = np.where(x[:, 0] < 0, 1.0, 0.125) * dx
    rho = _summed(x, np.full(200, 1.2 * dx), m, GAUSSIAN)
    expected = np.where(x[:, 0] < 0, 1.0, 0.125)
    inner = np.abs(x[:, 0]) < 0.5
    assert np.allclose(rho[inner], expected[inner], rtol=6e-5)


def test_first_step_keeps_the_initial_state_and_walls_count_their_images():
    """decks/sod.toml at rest on both sides: after one step every particle's summed density is
    the deck's to 1e-5, the particles at the walls included (their mirror images fill the
    kernel), and h = 1.2 (m / rho)^(1/d) is the initial h (eq D2)."""
    deck = load_deck(DECKS / "sod.toml", ["bodies.*.spacing=0.01", "bodies.0.pressure=0.1", "case.t_end=1e-4"])
    sim = Simulation(build_case(deck), None)
    sim.run()
    p = sim.particles
    expected = np.where(p.body == 0, 1.0, 0.125)
    assert np.allclose(p.rho, expected, rtol=1e-5)
    assert np.allclose(p.h, 1.2 * p.m / p.rho, rtol=1e-12)
    assert np.allclose(p.h, p.h0, rtol=1e-5)


def test_smoothing_length_follows_the_volume_in_an_expansion():
    """Toro's test 2 (coarse): where the gas has thinned, h has grown with m / rho (eq D2),
    beyond what eq (36)'s cap of 4 would allow, and stays within the 1D cap of 64."""
    deck = load_deck(DECKS / "stability" / "toro2.toml", ["bodies.*.spacing=0.01"])
    assert deck["scheme"]["h_max_factor"] == 64.0
    sim = Simulation(build_case(deck), None)
    assert sim.run().status == "completed"
    p = sim.particles
    assert np.allclose(p.h, np.minimum(1.2 * p.m / p.rho, 64.0 * p.h0), rtol=1e-12)
    assert p.h.max() > 8.0 * p.h0.max()


def test_solids_keep_the_continuity_density():
    """A solid impact is the same run with either density key: solids never sum."""
    runs = []
    for density in ("summation", "continuity"):
        deck = load_deck(DECKS / "stability" / "impact_5kms.toml", ["bodies.*.spacing=1e-4", "case.t_end=2e-7",
                                                                    f"scheme.density={density}"])
        sim = Simulation(build_case(deck), None)
        sim.run()
        runs.append(sim.particles.rho.copy())
    assert np.array_equal(runs[0], runs[1])


def test_defaults_by_method_and_geometry(small_deck):
    assert load_deck(small_deck)["scheme"]["density"] == "summation"
    assert load_deck(small_deck, ["scheme.kind=avsph"])["scheme"]["density"] == "continuity"
    assert load_deck(small_deck, ["scheme.density=continuity"])["scheme"]["h_max_factor"] == 4.0
    noh_rz = DECKS / "stability" / "noh_rz.toml"
    assert load_deck(noh_rz)["scheme"]["density"] == "summation"
    assert load_deck(noh_rz, ["scheme.kind=avsph"])["scheme"]["density"] == "continuity"


@pytest.mark.parametrize("overrides, expected", [
    (["scheme.kind=avsph", "scheme.density=summation"],
     'scheme.density: the summation density is for kind = "gsph" (AVSPH keeps the continuity density), '
     'got "summation"'),
    (["scheme.density=kernel"], "scheme.density"),
])
def test_bad_density_keys(small_deck, overrides, expected):
    with pytest.raises(DeckError) as info:
        load_deck(small_deck, overrides)
    assert expected in str(info.value)


RZ_AT_REST = """
[case]
name = "rz_at_rest"
dimension = 2
geometry = "rz"
t_end = 1e-4

[scheme]
kernel = "m4"

[materials.gas]
eos = { kind = "ideal_gas", gamma = 1.4 }

[[bodies]]
material = "gas"
shape = { kind = "box", min = [0.0, 0.0], max = [0.5, 0.25] }
spacing = 0.025
density = 2.0
pressure = 1.0

[[walls]]
point = [0.5, 0.0]
normal = [-1.0, 0.0]

[[periodic]]
axis = 1
min = 0.0
max = 0.25

[output]
dir = "out"
every = 0
formats = ["hdf5"]
"""


def test_rz_sum_is_the_planar_lattice_sum_on_every_ring(tmp_path):
    """A gas at rest in (r, z), summed (eq D1 rz): the axis images, the wall at r = 0.5 and the
    periodic z complete every particle's planar neighbourhood, so m_i sum_j W_ij / r_i, with the
    per-radian mass m_i = rho r_i dx^2, is rho dx^2 sum_j W_ij of the infinite square lattice on
    every ring, the first (r = dx / 2) included: the planar 2D lattice's interior value, to
    round-off. And h = 1.2 (m / (rho r))^(1/2) (eq D2 rz)."""
    path = tmp_path / "rz.toml"
    path.write_text(RZ_AT_REST)
    sim = Simulation(build_case(load_deck(path)), None)
    assert sim.run().status == "completed"
    p = sim.particles
    dx = 0.025
    g = np.arange(30) * dx
    lattice = np.array([(a, b) for a in g for b in g])
    planar = _summed(lattice, np.full(len(lattice), 1.2 * dx), np.full(len(lattice), 2.0 * dx * dx), M4)
    centre = np.argmin(np.sum((lattice - 14.5 * dx) ** 2, axis=1))
    assert abs(planar[centre] / 2.0 - 1.0) < 5e-3  # the lattice sum's own error
    assert np.allclose(p.rho, planar[centre], rtol=1e-12, atol=0.0)
    assert np.allclose(p.h, 1.2 * np.sqrt(p.m / (p.rho * p.x[:, 0])), rtol=1e-12)