"""Verlet lists (core.neighbours.PairLists): the lists kept from step to step are the pairs a
new search finds, with the same geometry, and the hold test (lists_hold) lets no pair slip
past the skin: its bounds are exact, not merely safe."""

import copy

import numpy as np
import pytest

from gsph_cli.case import build_case
from gsph_cli.core.neighbours import GEO_DWDR, NeighbourSearch, PairLists, lists_hold
from gsph_cli.deck import load_deck
from gsph_cli.physics.kernels import M4
from tests.conftest import DECKS

KAPPA, SKIN = 2.0, 0.1


def _by_neighbour(pairs, n, x):
    """Each particle's entries as {neighbour position: geometry row}: comparable across
    layouts whose ghost rows differ in number and order."""
    first, count, nbr, geo = pairs
    return [{tuple(x[j]): tuple(geo[k]) for k, j in zip(range(first[i], first[i] + count[i]),
                                                           nbr[first[i]:first[i] + count[i]])} for i in range(n)]


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_kept_lists_are_the_pairs_of_a_new_search(dim):
    """Random points drift (a common motion far larger than the skin, plus their own), and their
    h grows: whenever the lists hold, their pairs and geometry are a new search's, bit for bit;
    the walk crosses the hold test's bound several times, so both branches are taken."""
    rng = np.random.default_rng(10 + dim)
    n = 300
    x = rng.random((n, dim)) * np.array([1.0, 0.6, 0.4][:dim])
    h = 0.03 + 0.04 * rng.random(n)
    lists = PairLists(dim, KAPPA, M4, SKIN)
    fresh = NeighbourSearch(dim, KAPPA, M4)
    kept = 0
    for step in range(40):
        if step:
            x = x + 0.05 + 0.0004 * rng.standard_normal((n, dim))  # a common 0.05; the skins 0.006-0.014
            h = h * (1.0 + 0.002 * rng.random(n))
        if lists.kept(x, h, False):
            pairs = lists.current(x, h, n)
            kept += 1
        else:
            pairs = lists.build(x, h, n)
        assert _by_neighbour(pairs, n, x) == _by_neighbour(fresh.build(x, h, n), n, x), step
        assert lists.pairs == fresh.pairs
    assert kept >= 10 and lists.builds >= 4, (kept, lists.builds)


def test_a_row_may_move_its_share_of_the_skin_and_no_more():
    """Rows 0 and 1 a pair's skin apart (kappa s h = 0.2 beyond reach, 2.2 in all), row 2 far
    away: row 0 may close the whole gap, since the mid-range of the displacements takes half of
    it off each end, and not a hair more; h may grow to (1 + s) h0 when nothing moves."""
    x0 = np.array([[0.0], [2.2], [50.0]])
    h0 = np.ones(3)

    def holds(x, h=h0, bounded=False):
        return lists_hold(x, h, x0, h0, KAPPA, SKIN, 1.0, bounded)

    moved = x0.copy()
    moved[0, 0] = 0.2 * (1 - 1e-6)
    assert holds(moved)
    moved[0, 0] = 0.2 * (1 + 1e-6)
    assert not holds(moved)
    grown = h0.copy()
    grown[1] = 1.1 * (1 - 1e-6)
    assert holds(x0, grown)
    grown[1] = 1.1 * (1 + 1e-6)
    assert not holds(x0, grown)
    # A common drift moves no pair; with boundaries it may bring rows within reach of one.
    assert holds(x0 + 1e3)
    assert not holds(x0 + 1e3, bounded=True)
    assert holds(x0 + 0.2 * (1 - 1e-6), bounded=True)  # kappa ((1 + s) max h0 - max h) = 0.2
    assert not holds(x0 + 0.2 * (1 + 1e-6), bounded=True)
    nan = x0.copy()
    nan[2, 0] = np.nan
    assert not holds(nan)


@pytest.mark.parametrize("deck, overrides, steps", [
    ("taylor_bar_gsph.toml", ["bodies.*.spacing=0.5e-3"], 40),  # a wall
    ("taylor_bar_copper_3d_quarter.toml", ["bodies.*.spacing=0.8e-3"], 20),  # two symmetry planes and a wall
    # The bar flies at 1 km/s at a wall 2.7 mm below its lowest particles, beyond the layout's
    # reach of 2.64 mm: no pair changes, so only the drift towards the wall makes new lists, and
    # without that bound the lowest row would meet its own ghost with none laid out (within
    # 1.2 mm of the wall, after about 25 steps).
    ("taylor_bar_gsph.toml", ["bodies.*.spacing=1e-3", "bodies.0.velocity=[0.0, -1000.0]",
                              "walls.0.point=[0.0, -2.2e-3]"], 30),
])
def test_the_kept_layout_and_lists_are_a_new_layouts(deck, overrides, steps):
    """A stepper keeps its ghost layout with its lists. At every step its pairs, ghosts among them,
    are those of a new layout and search at the same state (a twin stepper without a skin), with
    the same geometry bit for bit."""
    case = build_case(load_deck(DECKS / deck, overrides))
    assert case.scheme.neighbour_skin == 0.1
    p = case.initial_particles()
    stepper = case.stepper(p)
    stepper.refresh_eos()
    for _ in range(steps):
        stepper.step(stepper.stable_dt())
        rows, pairs, _ = stepper._neighbours(0.0)
        twin = type(stepper)(copy.deepcopy(p), case.materials, case.scheme._replace(neighbour_skin=0.0),
                             case.boundaries(), reorder=False)
        twin_rows, twin_pairs, _ = twin._neighbours(0.0)
        assert twin.lists.rows == 0  # a search at every step
        mine = _by_neighbour(pairs, p.n, stepper._buf["x"][:rows])
        assert mine == _by_neighbour(twin_pairs, p.n, twin._buf["x"][:twin_rows])
        assert rows >= twin_rows  # the layout reaches kappa (1 + s) max h
    assert 1 < stepper.lists.builds < steps // 2, stepper.lists.builds
    # the kept lists carry their geometry: dW/dr < 0 within reach, and r only where a loop reads it
    assert np.all(pairs.geo[pairs.first[0]:pairs.first[0] + pairs.count[0], GEO_DWDR] < 0.0)
    assert stepper._reads_distances() == (case.scheme.order == 2 or case.scheme.half_step)
    assert pairs.geo.shape[1] == p.dimension + 1 + stepper._reads_distances()
