"""Rigid walls (mirrored ghosts): rest stays rest, and a flow stopped by a wall reaches the
exact reflected-shock state; perpendicular walls are symmetry planes with corner images, so a
half or quarter model follows the full one."""

import numpy as np
import pytest

from gsph_cli.analysis.exact_riemann import star_state
from gsph_cli.case import build_case
from gsph_cli.core.ghosts import Boundaries
from gsph_cli.deck import load_deck, resolve
from gsph_cli.deck.validate import parse_toml
from gsph_cli.runner.simulation import Simulation, Totals
from tests.conftest import DECKS


def gas_on_wall(u, t_end, order=2, dim=1):
    lo, hi = ([0.0] + [0.0] * (dim - 1)), ([1.0] + [0.4] * (dim - 1))
    return resolve(parse_toml(f"""
[case]
name = "wall"
dimension = {dim}
t_end = {t_end}
[scheme]
reconstruction = {order}
[materials.gas]
eos = {{ kind = "ideal_gas", gamma = 1.4 }}
[[bodies]]
material = "gas"
shape = {{ kind = "box", min = {lo}, max = {hi} }}
spacing = {0.005 if dim == 1 else 0.02}
density = 1.0
pressure = 1.0
velocity = {[u] + [0.0] * (dim - 1)}
[[walls]]
point = {[0.0] * dim}
normal = {[1.0] + [0.0] * (dim - 1)}
"""))


def run(deck):
    sim = Simulation(build_case(deck), None)
    start = Totals.of(sim.particles)
    result = sim.run()
    return sim.particles, result, start


def test_gas_at_rest_on_a_wall_stays_at_rest():
    p, result, _ = run(gas_on_wall(0.0, 0.05))
    near = p.x[:, 0] < 0.2  # the free end at x = 1 is far away
    assert np.max(np.abs(p.v[near, 0])) < 1e-12
    # The summed density (core.density) counts the wall's images: uniform up to the wall, at
    # the cut Gaussian's lattice sum, 1 + 9e-6.
    np.testing.assert_allclose(p.rho[near], p.rho[near][0], rtol=1e-12)
    assert abs(p.rho[near][0] - 1.0) < 1e-5
    assert "ghosts" in result.stages


def symmetric_collision(order):
    """The wall's mirror problem without a wall: the gas and its mirror image colliding."""
    return resolve(parse_toml(f"""
[case]
name = "collision"
dimension = 1
t_end = 0.15
[scheme]
reconstruction = {order}
[materials.gas]
eos = {{ kind = "ideal_gas", gamma = 1.4 }}
[[bodies]]
material = "gas"
shape = {{ kind = "box", min = [-1.0], max = [0.0] }}
spacing = 0.005
density = 1.0
pressure = 1.0
velocity = [1.0]
[[bodies]]
material = "gas"
shape = {{ kind = "box", min = [0.0], max = [1.0] }}
spacing = 0.005
density = 1.0
pressure = 1.0
velocity = [-1.0]
"""))


@pytest.mark.parametrize("order", [1, 2])
def test_wall_is_its_mirror_problem(order):
    """Gas at u = -1 onto a wall at x = 0 must evolve exactly like the free collision of the gas
    with its mirror image (the Riemann problem (rho, +1, p | rho, -1, p)): same pressures and
    velocities on x > 0 to round-off. The state reached is the scheme's reflected shock, which
    near the wall shows the usual start-up dip (wall heating)."""
    wall, _, _ = run(gas_on_wall(-1.0, 0.15, order))
    free, _, _ = run(symmetric_collision(order))
    right = free.x[:, 0] > 0.0
    a, b = np.argsort(wall.x[:, 0]), np.argsort(free.x[right, 0])
    np.testing.assert_allclose(wall.x[a, 0], free.x[right][b, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(wall.p[a], free.p[right][b], rtol=1e-10)
    np.testing.assert_allclose(wall.v[a, 0], free.v[right][b, 0], rtol=0, atol=1e-10)
    p_star = star_state((1.0, 1.0, 1.0), (1.0, -1.0, 1.0), 1.4)[0]
    plateau = (wall.x[:, 0] > 0.05) & (wall.x[:, 0] < 0.12)
    assert wall.p[plateau].mean() == pytest.approx(p_star, rel=0.05 if order == 2 else 0.12)


def test_wall_in_2d_keeps_particles_out_and_conserves_energy():
    """No particle ends a step behind the wall (one that overshoots in the first impact is
    reflected back specularly)."""
    p, _, start = run(gas_on_wall(-1.0, 0.05, 1, dim=2))
    assert p.x[:, 0].min() >= 0.0
    # A frictionless rigid wall does no work: the real particles hold exactly half the energy
    # of the mirror-symmetric system, which the scheme conserves to round-off.
    assert abs(Totals.of(p).energy - start.energy) < 1e-12 * start.energy


def test_plate_onto_rigid_wall_hugoniot():
    """Strengthless iron at 200 m/s onto a rigid wall: P = rho0 (c0 + s v) v = 6.26 GPa."""
    deck = resolve(parse_toml("""
[case]
name = "plate"
dimension = 1
t_end = 1.0e-6
[scheme]
reconstruction = 2
[materials.iron]
density = 7850.0
eos = { kind = "mie_gruneisen", c0 = 3630.0, s = 1.8, gamma0 = 1.81 }
[[bodies]]
material = "iron"
shape = { kind = "box", min = [0.0], max = [0.01] }
spacing = 5e-5
velocity = [-200.0]
[[walls]]
point = [0.0]
normal = [1.0]
"""))
    p, _, _ = run(deck)
    plateau = (p.x[:, 0] > 0.5e-3) & (p.x[:, 0] < 2.5e-3)
    v = 200.0
    assert p.p[plateau].mean() == pytest.approx(7850.0 * (3630.0 + 1.8 * v) * v, rel=0.015)
    assert np.abs(p.v[plateau, 0]).max() < 0.02 * v


# -- perpendicular walls: symmetry planes with corner images ------------------------------


def _walls_toml(walls) -> str:
    return "".join(f"[[walls]]\npoint = {list(map(float, p))}\nnormal = {list(map(float, n))}\n" for p, n in walls)


def _axis(dim, a, sign=1.0):
    e = [0.0] * dim
    e[a] = sign
    return e


@pytest.mark.parametrize("dim", [2, 3])
def test_gas_at_rest_in_a_closed_box_stays_at_rest(dim):
    """A uniform gas at rest filling a box closed by 2 dim walls: every corner (and in 3D every
    triple corner) sees its corner images, so no particle accelerates. With one layer of
    mirrors only, the corner particles felt the missing diagonal images (|v| ~ 0.1 c)."""
    size = 0.3
    walls = [(_axis(dim, a, 0.0), _axis(dim, a)) for a in range(dim)]
    walls += [([size if b == a else 0.0 for b in range(dim)], _axis(dim, a, -1.0)) for a in range(dim)]
    deck = resolve(parse_toml(f"""
[case]
name = "box"
dimension = {dim}
t_end = 0.02
[materials.gas]
eos = {{ kind = "ideal_gas", gamma = 1.4 }}
[[bodies]]
material = "gas"
shape = {{ kind = "box", min = {[0.0] * dim}, max = {[size] * dim} }}
spacing = 0.03
density = 1.0
pressure = 1.0
""" + _walls_toml(walls)))
    p, result, _ = run(deck)
    assert result.steps >= 10
    assert np.abs(p.v).max() < 1e-13
    # Uniform to round-off (the corner images complete every kernel sum of core.density), at
    # the cut Gaussian's lattice sum on the cubic lattice: 1 - 1.2e-4 (2D), 1 - 2.3e-4 (3D).
    np.testing.assert_allclose(p.rho, p.rho[0], rtol=1e-13)
    assert abs(p.rho[0] - 1.0) < 3e-4


def _expected_images(x, walls, reach):
    """Every image of x across a non-empty set of the (mutually perpendicular) walls whose
    planes all lie within reach: what the full mirror-symmetric body puts around the corner."""
    images = []
    for subset in range(1, 2 ** len(walls)):
        chosen = [walls[w] for w in range(len(walls)) if subset >> w & 1]
        keep = np.ones(len(x), dtype=bool)
        y = x.copy()
        for point, normal in chosen:
            dist = (x - point) @ normal
            keep &= (dist >= 0.0) & (dist < reach)
            y = y - 2.0 * ((y - point) @ normal)[:, None] * normal
        images.append(y[keep])
    return np.concatenate(images)


def _lay_out(walls, x, reach, periodic=()):
    points = np.array([p for p, _ in walls], dtype=float)
    normals = np.array([n for _, n in walls], dtype=float)
    b = Boundaries(x.shape[1], (points, normals), periodic)
    store = {"x": np.zeros((len(x), x.shape[1]))}
    store["x"][:] = x

    def reserve(rows):
        if rows > len(store["x"]):
            grown = np.zeros((rows, x.shape[1]))
            grown[:len(store["x"])] = store["x"]
            store["x"] = grown
        return store["x"]

    xs, m = b.lay_out(store["x"], len(x), reach, reserve)
    return b, xs[:m]


def _sorted_rows(a):
    return a[np.lexsort(np.round(a, 12).T[::-1])]


def _rotation(dim, seed):
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(dim, dim)))
    return q


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("rotated", [False, True])
def test_corner_ghosts_are_the_full_mirror_set(dim, rotated):
    """Particles in the corner of 2 and of 3 perpendicular walls (axis-aligned, or turned and
    moved anywhere): the ghosts are exactly the full model's particles around the corner,
    count and positions; and their vectors, velocity gradients and 3 x 3 deviators are the
    reflected ones (S v, S g S, S tau S with S the composed reflection), which checks the
    padded normals of mirror_tensors in 2D."""
    rng = np.random.default_rng(1)
    frame = _rotation(dim, 7) if rotated else np.eye(dim)
    origin = np.array([0.3, -0.2, 0.1][:dim]) if rotated else np.zeros(dim)
    local = rng.uniform(0.0, 1.0, size=(400, dim))
    x = origin + local @ frame.T
    reach = 0.3
    for n_walls in range(2, dim + 1):
        walls = [(origin, frame[:, a]) for a in range(n_walls)]
        b, xs = _lay_out(walls, x, reach)
        expected = _expected_images(x, walls, reach)
        ghosts = xs[len(x):]
        assert len(ghosts) == len(expected) > 0
        np.testing.assert_allclose(_sorted_rows(ghosts), _sorted_rows(expected), atol=1e-12)
        # fields: every ghost is its real particle's image under the composition S of
        # reflections it was made by; follow the source chain back to a real row
        rows = len(xs)
        v = np.zeros((rows, dim))
        v[:len(x)] = rng.normal(size=(len(x), dim))
        grad = np.zeros((rows, dim, dim))
        grad[:len(x)] = rng.normal(size=(len(x), dim, dim))
        tau = np.zeros((rows, 3, 3))
        sym = rng.normal(size=(len(x), 3, 3))
        tau[:len(x)] = sym + sym.transpose(0, 2, 1)
        b.refresh(v, "vector")
        b.refresh(grad, "gradient")
        b.refresh(tau, "deviator")
        source = np.arange(rows)
        reflection = np.tile(np.eye(3), (rows, 1, 1))
        for layer in b.layers:
            normal3 = np.zeros(3)
            normal3[:dim] = walls[layer.wall[0]][1]
            r = np.eye(3) - 2.0 * np.outer(normal3, normal3)
            for g, s in enumerate(layer.src):
                source[layer.base + g] = source[s]
                reflection[layer.base + g] = r @ reflection[s]
        real = source[len(x):]
        s3 = reflection[len(x):]
        s = s3[:, :dim, :dim]
        np.testing.assert_allclose(v[len(x):], np.einsum("gab,gb->ga", s, v[real]), atol=1e-12)
        np.testing.assert_allclose(grad[len(x):], s @ grad[real] @ s.transpose(0, 2, 1), atol=1e-12)
        np.testing.assert_allclose(tau[len(x):], s3 @ tau[real] @ s3.transpose(0, 2, 1), atol=1e-12)


def test_parallel_walls_do_not_mirror_each_others_ghosts():
    """A channel narrower than the reach: each wall mirrors only the real particles (images of
    images across parallel planes would never end)."""
    x = np.random.default_rng(2).uniform(0.0, 1.0, size=(200, 2))
    walls = [([0.0, 0.0], [1.0, 0.0]), ([1.0, 0.0], [-1.0, 0.0])]
    _, xs = _lay_out(walls, x, 0.6)
    assert len(xs) - len(x) == np.sum(x[:, 0] < 0.6) + np.sum(1.0 - x[:, 0] < 0.6)


def copper_block_on_wall(order, half):
    """A 2D copper block (J2 plasticity) at 300 m/s onto a rigid wall at y = 0; its half x > 0
    with the symmetry wall x = 0 has a corner where the impact starts. (Mirrored across the
    impact wall too, it is the quarter of two blocks colliding.)"""
    clip = "clip = { min = [0.0, 0.0] }" if half else ""
    walls = [([0.0, 0.0], [0.0, 1.0])] + ([([0.0, 0.0], [1.0, 0.0])] if half else [])
    return resolve(parse_toml(f"""
[case]
name = "block"
dimension = 2
t_end = 3e-6
[scheme]
reconstruction = {order}
[materials.copper]
density = 8930.0
eos = {{ kind = "mie_gruneisen", c0 = 3815.0, s = 1.49, gamma0 = 2.0 }}
strength = {{ kind = "von_mises", shear_modulus = 43.33e9, yield_stress = 400e6, hardening = 100e6 }}
[[bodies]]
material = "copper"
shape = {{ kind = "box", min = [-4e-3, 0.0], max = [4e-3, 6e-3] }}
spacing = 0.5e-3
velocity = [0.0, -300.0]
{clip}
""" + _walls_toml(walls)))


def gas_blob(order, quarter):
    """A dense, hot disc carved out of a gas at rest; its quarter x, y > 0 has the two
    symmetry walls x = 0 and y = 0 meeting under the blob's centre."""
    clip = "clip = { min = [0.0, 0.0] }" if quarter else ""
    walls = [([0.0, 0.0], [1.0, 0.0]), ([0.0, 0.0], [0.0, 1.0])] if quarter else []
    return resolve(parse_toml(f"""
[case]
name = "blob"
dimension = 2
t_end = 0.05
[scheme]
reconstruction = {order}
[materials.gas]
eos = {{ kind = "ideal_gas", gamma = 1.4 }}
[[bodies]]
material = "gas"
shape = {{ kind = "box", min = [-0.4, -0.4], max = [0.4, 0.4] }}
spacing = 0.04
density = 1.0
pressure = 1.0
{clip}
[[bodies]]
material = "gas"
shape = {{ kind = "sphere", centre = [0.0, 0.0], radius = 0.15 }}
spacing = 0.04
density = 2.0
pressure = 10.0
carve = true
{clip}
""" + _walls_toml(walls)))


@pytest.mark.parametrize("make, share", [(copper_block_on_wall, 2), (gas_blob, 4)], ids=["copper_half", "gas_quarter"])
@pytest.mark.parametrize("order", [1, 2])
def test_symmetric_part_reproduces_the_full_model(make, share, order):
    """The part of a mirror-symmetric case cut by symmetry walls (a half of the copper block on a
    wall, a quarter of the gas blob) follows the full model's particles on its side to round-off,
    and holds exactly 1/share of its energy, which is conserved. Without corner images the
    particles near the corner differ by percents (positions by 1% of the body)."""
    def start_and_end(deck):
        sim = Simulation(build_case(deck), None)
        x0 = sim.particles.x[np.argsort(sim.particles.pid)].copy()
        start = Totals.of(sim.particles)
        sim.run()
        return sim.particles, x0, start

    full, x0_full, start_full = start_and_end(make(order, False))
    part, x0_part, start_part = start_and_end(make(order, True))
    inside = np.all(x0_full > 0.0, axis=1) if share == 4 else x0_full[:, 0] > 0.0
    # pair the part's particles with the full model's by initial position
    idx_full = np.argsort(full.pid)[inside]
    x0_in = x0_full[inside]
    idx_part = np.argsort(part.pid)
    a = np.lexsort(np.round(x0_in / 1e-9).T[::-1])
    b = np.lexsort(np.round(x0_part / 1e-9).T[::-1])
    np.testing.assert_array_equal(np.round(x0_in[a] / 1e-9), np.round(x0_part[b] / 1e-9))
    fi, pi = idx_full[a], idx_part[b]
    scale = np.abs(full.x).max()
    np.testing.assert_allclose(part.x[pi], full.x[fi], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(part.v[pi], full.v[fi], rtol=0, atol=1e-12 * np.abs(full.v).max())
    np.testing.assert_allclose(part.p[pi], full.p[fi], rtol=0, atol=1e-12 * np.abs(full.p).max())
    np.testing.assert_allclose(part.tau[pi], full.tau[fi], rtol=0, atol=1e-12 * max(np.abs(full.tau).max(), 1.0))
    end_full, end_part = Totals.of(full), Totals.of(part)
    assert abs(end_part.energy * share - end_full.energy) < 1e-12 * abs(end_full.energy)
    assert abs(end_part.energy - start_part.energy) < 1e-12 * abs(start_part.energy)
    if share == 2:  # copper: the work of plastic flow and the stress were really exercised
        assert np.abs(full.tau).max() > 1e8 and full.eps_p.max() > 0.0


def test_corner_of_two_walls_conserves_energy_and_momentum_along_it():
    """A 3D copper block driven into the corner of the symmetry walls x = 0 and y = 0 while it
    slides along z: the walls do no work (energy to round-off) and push only normal to
    themselves (z momentum to round-off), corner images included."""
    deck = resolve(parse_toml("""
[case]
name = "corner3d"
dimension = 3
t_end = 1e-6
[scheme]
reconstruction = 2
[materials.copper]
density = 8930.0
eos = { kind = "mie_gruneisen", c0 = 3815.0, s = 1.49, gamma0 = 2.0 }
strength = { kind = "von_mises", shear_modulus = 43.33e9, yield_stress = 400e6, hardening = 100e6 }
[[bodies]]
material = "copper"
shape = { kind = "box", min = [0.0, 0.0, 0.0], max = [2e-3, 2e-3, 3e-3] }
spacing = 0.25e-3
velocity = [-150.0, -100.0, 200.0]
""" + _walls_toml([([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), ([0.0, 0.0, 0.0], [0.0, 1.0, 0.0])])))
    p, result, start = run(deck)
    end = Totals.of(p)
    assert result.steps >= 20 and p.eps_p.max() > 0.0  # it did yield
    assert abs(end.energy - start.energy) < 1e-12 * start.energy
    assert abs(end.momentum[2] - start.momentum[2]) < 1e-13 * start.momentum_scale
    assert np.all(end.momentum[:2] > 0.8 * start.momentum[:2])  # the walls pushed back (momenta < 0)


@pytest.mark.parametrize("scheme", [["scheme.reconstruction=1"], ["scheme.reconstruction=2"],
                                    ["scheme.kind=tlsph", "scheme.hourglass=1"]], ids=["order1", "order2", "tlsph"])
def test_quarter_copper_bar_deck_follows_the_full_bar(scheme):
    """decks/taylor_bar_copper_3d_quarter.toml against decks/taylor_bar_copper_3d.toml, coarse
    and through the impact's first two microseconds: three perpendicular walls (the target
    and the two symmetry planes) meet at the impact point, so the triple-corner images are
    exercised with strength; the quarter's particles follow their full-model twins to
    round-off. With TLSPH the images are those of the reference state, moved with their
    sources, and the hourglass springs reach across the planes too."""
    sets = ["bodies.*.spacing=0.8e-3", "case.t_end=2e-6"] + scheme
    runs = []
    for name in ("taylor_bar_copper_3d.toml", "taylor_bar_copper_3d_quarter.toml"):
        sim = Simulation(build_case(load_deck(DECKS / name, sets)), None)
        x0 = sim.particles.x[np.argsort(sim.particles.pid)].copy()
        result = sim.run()
        runs.append((sim.particles, x0, result.steps))
    (full, x0_full, steps_full), (quarter, x0_quarter, steps_quarter) = runs
    assert steps_full == steps_quarter >= 20 and 4 * quarter.n == full.n
    inside = np.all(x0_full[:, :2] > 0.0, axis=1)
    a = np.argsort(full.pid)[inside][np.lexsort(np.round(x0_full[inside] / 1e-9).T[::-1])]
    b = np.argsort(quarter.pid)[np.lexsort(np.round(x0_quarter / 1e-9).T[::-1])]
    np.testing.assert_allclose(quarter.x[b], full.x[a], rtol=0, atol=1e-12 * 32.4e-3)
    np.testing.assert_allclose(quarter.v[b], full.v[a], rtol=0, atol=1e-9 * 227.0)
    np.testing.assert_allclose(quarter.tau[b], full.tau[a], rtol=0, atol=1e-9 * 400e6)
    assert full.eps_p.max() > 0.0
