"""The impact test's observables (gsph_cli.analysis.fragments): the pairs of the core's
neighbour search are the brute-force pairs, fragments split at the right link distance, and
the non-affinity D2min is blind to smooth deformation but sees clumping."""

import numpy as np
import pytest

from gsph_cli.analysis.fragments import bodies_at_end, close_pairs, fragment_sizes, non_affinity


def lattice(nx, ny, spacing=1.0, origin=(0.0, 0.0)):
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    return np.c_[i.ravel(), j.ravel()] * spacing + origin


@pytest.mark.parametrize("d", [1, 2, 3])
def test_close_pairs_are_exactly_the_brute_force_pairs(d):
    x = np.random.default_rng(0).random((800, d)) * 5.0 ** (2 / d)
    i, j = close_pairs(x, 0.3)
    d = np.sqrt(np.sum((x[:, None] - x[None]) ** 2, axis=-1))
    bi, bj = np.nonzero(np.triu(d < 0.3, 1))
    assert sorted(zip(i, j)) == sorted(zip(bi, bj))


@pytest.mark.parametrize("link, sizes", [(0.9, [1] * 50), (1.2, [25, 25]), (1.5, [25, 25]), (2.0, [50])])
def test_two_lattice_blocks_split_only_below_their_gap(link, sizes):
    gap = 1.8  # between the blocks' facing rows; the blocks' own spacing is 1
    x = np.r_[lattice(5, 5), lattice(5, 5, origin=(4.0 + gap, 0.0))]
    assert fragment_sizes(x, link).tolist() == sizes


def test_affine_motion_has_no_non_affinity():
    x0 = lattice(12, 12, spacing=0.1)
    c, s = np.cos(0.7), np.sin(0.7)
    f = np.array([[c, -s], [s, c]]) @ np.array([[1.5, 0.4], [0.0, 0.66]])  # flattened, sheared, turned
    assert np.abs(non_affinity(x0, x0 @ f.T + 3.0, 0.1)).max() < 1e-20


def test_paired_columns_have_the_exact_non_affinity():
    # Columns move alternately by +-delta: an interior particle's 6 neighbours in the next
    # columns are off by 2 delta and no linear map absorbs an even pattern, so D2min = 3 delta^2.
    x0 = lattice(10, 10)
    delta = 0.2
    x1 = x0 + np.c_[delta * (-1.0) ** x0[:, 0], np.zeros(len(x0))]
    interior = (x0.min(axis=1) > 0) & (x0.max(axis=1) < 9)
    assert non_affinity(x0, x1, 1.0)[interior] == pytest.approx(3 * delta ** 2, rel=1e-12)


def test_bodies_at_end_match_the_particles_by_id(small_deck, tmp_path):
    # The snapshots hold the particles in the stepper's order, which it changes: each body's
    # initial and last positions, read back, are those of the same particles in memory
    # (in 1D a particle's start names it).
    from gsph_cli.case import build_case
    from gsph_cli.deck import load_deck
    from gsph_cli.runner.simulation import Simulation

    sim = Simulation(build_case(load_deck(small_deck)), tmp_path)
    p = sim.particles
    start = dict(zip(p.pid, p.x[:, 0].copy()))
    sim.run()
    final = dict(zip(p.pid, p.x[:, 0]))
    deck, t, bodies = bodies_at_end(tmp_path)
    assert t == pytest.approx(deck["case"]["t_end"]) and [b[0] for b in bodies] == ["left", "right"]
    for b, (name, spacing, x0, x1) in enumerate(bodies):
        ids = sorted(p.pid[p.body == b], key=start.get)  # by initial position
        order = np.argsort(x0[:, 0])
        assert spacing == 0.01 and x0[order, 0].tolist() == [start[i] for i in ids]
        assert x1[order, 0].tolist() == [final[i] for i in ids]
