"""The Numba core: results independent of the thread count, neighbour lists against brute
force, cell-order reordering, and buffers kept from step to step."""

import numba
import numpy as np
import pytest

from gsph_cli.case import build_case
from gsph_cli.core.neighbours import (GEO_DWDR, GEO_N, NeighbourSearch, build_neighbour_lists, cell_keys,
                                      slot_size)
from gsph_cli.core.gsph import GodunovStepper
from gsph_cli.core.hydro import entry_of
from gsph_cli.deck import load_deck
from gsph_cli.physics.kernels import M4, kernel_dwdr
from tests.conftest import DECKS

FIELDS = ("x", "v", "rho", "e", "h", "p", "c", "tau", "eps_p", "pid")


def stepped(deck: str, overrides: list[str], steps: int):
    case = build_case(load_deck(DECKS / deck, overrides))
    p = case.initial_particles()
    stepper = GodunovStepper(p, case.materials, case.scheme, case.boundaries())
    stepper.refresh_eos()
    for _ in range(steps):
        stepper.step(stepper.stable_dt())
    return p, stepper


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two threads")
@pytest.mark.parametrize("deck, overrides", [
    ("taylor_bar_gsph.toml", ["bodies.*.spacing=0.5e-3"]),  # order 1, wall, strength
    ("taylor_bar_gsph_order2.toml", ["bodies.*.spacing=0.5e-3"]),  # order 2
    ("taylor_bar_gsph_mixed.toml", ["bodies.*.spacing=0.5e-3"]),  # deviatoric kernel switch
])
def test_bitwise_equal_on_one_and_two_threads(deck, overrides):
    """Every loop gathers per particle in a fixed order and writes only its own particle, so
    the thread count cannot change a single bit."""
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one, _ = stepped(deck, overrides, 15)
        numba.set_num_threads(2)
        two, _ = stepped(deck, overrides, 15)
    finally:
        numba.set_num_threads(before)
    for name in FIELDS:
        assert np.array_equal(getattr(one, name), getattr(two, name)), name


def brute_force(x, h, kappa):
    d = x[:, None, :] - x[None, :, :]
    r = np.sqrt(np.sum(d * d, axis=2))
    reach = kappa * 0.5 * (h[:, None] + h[None, :])
    return (r < reach) & (r > 0.0), r


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_neighbour_lists_are_the_brute_force_pairs(dim):
    """Random points and smoothing lengths (so lists differ in length and many overflow their
    slot): the same pairs as an all-pairs search, each with its dW/dr, r and n."""
    rng = np.random.default_rng(dim)
    n = 400
    x = rng.random((n, dim)) * np.array([1.0, 0.5, 0.3][:dim])
    h = 0.02 + 0.06 * rng.random(n)
    search = NeighbourSearch(dim, 2.0, M4)
    near, r = brute_force(x, h, 2.0)
    for build in range(3):  # the first build sizes the slots, later ones reuse them
        x_step = x + 1e-3 * build
        first, count, nbr, geo = search.build(x_step, h, n)
        for i in range(n):
            ks = range(first[i], first[i] + count[i])
            js = nbr[first[i]:first[i] + count[i]]
            assert sorted(js) == list(np.flatnonzero(near[i])), i
            for k, j in zip(ks, js):
                assert geo[k, GEO_N + dim] == pytest.approx(r[i, j], rel=1e-12)
                assert geo[k, GEO_DWDR] == pytest.approx(kernel_dwdr(M4, r[i, j], 0.5 * (h[i] + h[j]), dim),
                                                         rel=1e-10)
                np.testing.assert_allclose(geo[k, GEO_N:GEO_N + dim], (x[i] - x[j]) / r[i, j], rtol=1e-10,
                                           atol=1e-14)
    start, index = build_neighbour_lists(x, h, 2.0)
    assert start[-1] == near.sum() and len(index) == near.sum()


@pytest.mark.parametrize("dim", [2, 3])
def test_a_pair_across_a_cell_corner_is_found(dim):
    """The search skips a stencil cell whose box lies beyond i's largest reach, kappa (h_i + max
    h) / 2. A pair just inside its reach across a cell corner (i near the corner with the smaller
    h, j with the largest) is still listed at both ends; a reach of kappa h_i alone would skip
    j's cell (its corner is 0.05 sqrt(d) > 2 h_i away)."""
    kappa, h_small, h_big = 2.0, 0.03125, 0.0625  # cells of kappa h_big = 0.125: faces exact
    corner = 0.375
    reach = kappa * 0.5 * (h_small + h_big)
    inside = 0.05
    beyond = reach * (1.0 - 1e-9) / np.sqrt(dim) - inside
    x = np.array([[0.0] * dim, [corner - inside] * dim, [corner + beyond] * dim])
    h = np.array([h_big, h_small, h_big])
    first, count, nbr, _ = NeighbourSearch(dim, kappa, M4).build(x, h, 3)
    assert list(nbr[first[1]:first[1] + count[1]]) == [2]
    assert list(nbr[first[2]:first[2] + count[2]]) == [1]


def test_slots_hold_all_but_one_percent_of_the_lists():
    """The slot size is the length all but 1% of the lists fit, with 3% room, plus one: a skewed
    distribution (a 3D body's thin surface layer) does not make the interior's lists overflow."""
    count = np.array([40] * 30 + [60] * 69 + [66])
    assert slot_size(100, count, 0.01, 1.03) == 63  # ceil(1.03 * 60) + 1; one list (66) overflows
    assert slot_size(100, count, 0.0, 1.0) == 67  # none may overflow: the longest, plus one
    assert slot_size(0, count, 0.01, 1.03) == 1


def _other_ends(first, count, nbr, n):
    """For every entry k of the real lists (i lists j), the entry of i in j's list (-1: none,
    or j is a ghost, which has no list)."""
    where = {}
    for i in range(n):
        for k in range(first[i], first[i] + count[i]):
            where[(i, int(nbr[k]))] = k
    ends = np.full(nbr.shape[0], -1)
    for (i, j), k in where.items():
        ends[k] = where.get((j, i), -1)
    return ends


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_every_entry_has_its_mirror(dim):
    """The lists are symmetric: j lists i whenever i lists j, with the same r and dW/dr and the
    opposite n, bit for bit (each end of a pair computes its share of the pair's force)."""
    rng = np.random.default_rng(7)
    n = 300
    x = rng.random((n, dim)) * np.array([1.0, 0.5, 0.3][:dim])
    h = 0.02 + 0.06 * rng.random(n)
    search = NeighbourSearch(dim, 2.0, M4)
    for build in range(2):  # slots sized exactly, then lists that overflow
        first, count, nbr, geo = search.build(x + 1e-3 * build, h, n)
        ends = _other_ends(first, count, nbr, n)
        for i in range(n):
            for k in range(first[i], first[i] + count[i]):
                km = ends[k]
                assert km >= 0 and nbr[km] == i
                assert geo[km, GEO_N + dim] == geo[k, GEO_N + dim] and geo[km, GEO_DWDR] == geo[k, GEO_DWDR]
                assert np.array_equal(geo[km, GEO_N:GEO_N + dim], -geo[k, GEO_N:GEO_N + dim])


@pytest.mark.parametrize("deck, overrides", [
    ("taylor_bar_gsph.toml", ["bodies.*.spacing=0.5e-3"]),  # two-shock, order 1
    ("taylor_bar_gsph_order2.toml", ["bodies.*.spacing=0.5e-3"]),  # MUSCL states
    ("taylor_bar_copper_rz.toml", ["bodies.*.spacing=0.8e-3"]),  # rz, Hancock, the mean pressure
    ("sod.toml", ["bodies.*.spacing=0.02", "scheme.reconstruction=2"]),  # the exact solver
])
def test_each_end_solves_the_mirror_image(deck, overrides):
    """Each entry solves its pair's Riemann problem from its own side (order 1, two-shock) or
    the lower index solves it for both (the reconstructions, the exact solver: *_pair_stars and
    its lookup of the other end); either way the two ends' solutions must be mirror images bit
    for bit (the same P* and, in rz, mean pressure, the opposite u*), or the pair forces are
    not antisymmetric and momentum is not conserved."""
    case = build_case(load_deck(DECKS / deck, overrides))
    p = case.initial_particles()
    stepper = GodunovStepper(p, case.materials, case.scheme, case.boundaries())
    stepper.record_stars = True
    stepper.refresh_eos()
    for _ in range(8):  # waves running, so that the states differ from pair to pair
        stepper.step(stepper.stable_dt())
    pairs = stepper.lists.last
    ends = _other_ends(pairs.first, pairs.count, pairs.nbr, p.n)
    k = np.flatnonzero(ends >= 0)
    km = ends[k]
    star = stepper.star
    assert np.ptp(star[k, 0]) > 0.0 and np.ptp(star[k, 1]) > 0.0  # not a trivial state
    assert np.array_equal(star[km, 0], star[k, 0])
    assert np.array_equal(star[km, 1], -star[k, 1])
    assert np.array_equal(star[km, 2:], star[k, 2:])  # the mean pressure, in rz
    assert star.shape[1] == (3 if case.scheme.axisymmetric else 2)


@pytest.mark.parametrize("deck, overrides", [
    ("sod.toml", ["bodies.*.spacing=0.02"]),  # gases: the floor of P* at 0
    ("taylor_bar_copper_rz.toml", ["bodies.*.spacing=0.8e-3"]),  # solids in tension; rz: the mean pressure
])
def test_each_entry_solves_its_own_pair(monkeypatch, deck, overrides):
    """godunov_rates solves a list's problems in a batch (gathered left states, two_shock_row,
    the gas floor after): each entry's P* and u* must be _two_shock_star of its own pair's
    states, bit for bit, and in rz its mean pressure acoustic_mean_pressure's. The velocities
    are scrambled first, so that many pairs separate hard enough for P* < 0: gases must floor
    it, solids keep the tension."""
    import gsph_cli.core.gsph as gsph
    from gsph_cli.core.hydro import _two_shock_star
    from gsph_cli.physics.axisymmetric import acoustic_mean_pressure
    from gsph_cli.physics.eos import eos_shock_parameters
    from gsph_cli.physics.two_shock import two_shock

    calls = []
    rates = gsph.godunov_rates
    monkeypatch.setattr(gsph, "godunov_rates", lambda *a: calls.append(a) or rates(*a))
    order1 = ["scheme.riemann=two_shock", "scheme.reconstruction=1", "scheme.time_integration=euler"]
    p, stepper = stepped(deck, overrides + order1, 2)
    n, st, mt, pairs, sc, out, _ = calls[-1]
    c = np.max(st.c[:n])
    st.v[:] = np.random.default_rng(3).normal(0.0, 2.0 * c, st.v.shape)
    star = np.full((pairs.nbr.shape[0], 3 if sc.axisymmetric else 2), np.nan)
    rates(n, st, mt, pairs, sc, out, star)
    tension = floored = 0
    for i in range(n):
        for k in range(pairs.first[i], pairs.first[i] + pairs.count[i]):
            j = pairs.nbr[k]
            nk = pairs.geo[k, GEO_N:GEO_N + st.v.shape[1]]
            ka, kb = st.mat[i], st.mat[j]
            want = _two_shock_star(mt.eos[kb], mt.par[kb], st.rho[j], st.v[j] @ nk, st.p[j], st.c[j],
                                   mt.eos[ka], mt.par[ka], st.rho[i], st.v[i] @ nk, st.p[i], st.c[i])
            assert (star[k, 0], star[k, 1]) == want, (i, j)
            if sc.axisymmetric:
                assert star[k, 2] == acoustic_mean_pressure(st.rho[j], st.c[j], st.p[j], st.rho[i], st.c[i], st.p[i])
            a_l, big_a_l = eos_shock_parameters(mt.eos[kb], mt.par[kb], st.rho[j], st.p[j], st.c[j])
            a_r, big_a_r = eos_shock_parameters(mt.eos[ka], mt.par[ka], st.rho[i], st.p[i], st.c[i])
            raw, _ = two_shock(st.rho[j], st.v[j] @ nk, st.p[j], a_l, big_a_l, st.rho[i], st.v[i] @ nk, st.p[i], a_r,
                               big_a_r)
            tension += raw < 0.0
            floored += raw < 0.0 and want[0] == 0.0
    assert tension > 0
    assert floored == (tension if deck == "sod.toml" else 0)


def test_entry_of_finds_the_other_end_and_a_missing_one_gives_nan(monkeypatch):
    """entry_of scans j's list for i: the entry where it is (first, middle, last), -1 where it
    is not. A pair its other end does not list (the lists of a run gone unstable, h < 0, are
    not symmetric) gets NaN at its lower index, so that the guard reports that particle
    instead of the rates reading a stale solution."""
    first = np.array([0, 3, 5], dtype=np.int64)
    count = np.array([3, 2, 4], dtype=np.int64)
    nbr = np.array([1, 2, 7, 0, 2, 4, 0, 1, 9], dtype=np.int32)
    assert entry_of(1, 0, first, count, nbr) == 0
    assert entry_of(0, 1, first, count, nbr) == 3
    assert entry_of(2, 1, first, count, nbr) == 4
    assert entry_of(0, 2, first, count, nbr) == 6
    assert entry_of(1, 2, first, count, nbr) == 7
    assert entry_of(3, 2, first, count, nbr) == -1

    import gsph_cli.core.gsph as gsph
    calls = []
    solve, sums = gsph.exact_pair_stars, gsph.godunov_rates_from_stars
    monkeypatch.setattr(gsph, "exact_pair_stars", lambda *a: calls.append(a) or solve(*a))
    monkeypatch.setattr(gsph, "godunov_rates_from_stars", lambda *a: calls.append(a) or sums(*a))
    p, stepper = stepped("sod.toml", ["bodies.*.spacing=0.02"], 1)  # the exact solver: solved once
    args, rate_args = list(calls[-2]), calls[-1]
    pairs, star, rates = args[3], args[8], rate_args[4]
    assert stepper.once
    i = p.n // 2  # take i out of the list of a real neighbour j > i: the pair has lost its other end
    ks = range(pairs.first[i], pairs.first[i] + pairs.count[i])
    j = max(int(pairs.nbr[k]) for k in ks if pairs.nbr[k] < p.n)
    k = next(k for k in ks if pairs.nbr[k] == j)
    assert i < j
    solve(*args)
    assert np.isfinite(star[k]).all()
    nbr, count = pairs.nbr.copy(), pairs.count.copy()
    row = [int(pairs.nbr[e]) for e in range(pairs.first[j], pairs.first[j] + pairs.count[j]) if pairs.nbr[e] != i]
    nbr[pairs.first[j]:pairs.first[j] + len(row)] = row
    count[j] -= 1
    broken = pairs._replace(count=count, nbr=nbr)
    args[3] = broken
    solve(*args)
    assert np.isnan(star[k]).all()
    sums(rate_args[0], rate_args[1], broken, rate_args[3], rates, star)
    assert np.isnan(rates.acc[i]).all() and np.isnan(rates.de_dt[i])
    assert np.isfinite(np.delete(rates.de_dt[:p.n], i)).all()


def test_reorder_keeps_every_particle_whole():
    """The stepper puts the particles in cell order; sorted back by pid they are the initial
    particles, field by field."""
    case = build_case(load_deck(DECKS / "taylor_bar_gsph.toml", ["bodies.*.spacing=0.5e-3"]))
    start = case.initial_particles()
    p = case.initial_particles()
    stepper = GodunovStepper(p, case.materials, case.scheme, case.boundaries())
    assert not np.array_equal(p.pid, start.pid)  # the lattice is not in cell order
    back = np.argsort(p.pid)
    for name in start.__dataclass_fields__:
        assert np.array_equal(getattr(p, name)[back], getattr(start, name)), name
    np.testing.assert_array_equal(stepper.h_max[back], start.h0 * case.scheme.h_max_factor)


def test_reorder_restores_cell_order_of_a_scrambled_state():
    """After the flow has mixed the particles (here: a random permutation of every field),
    reorder puts each cell's particles together again, every particle whole."""
    p, stepper = stepped("taylor_bar_gsph.toml", ["bodies.*.spacing=0.5e-3"], 2)
    by_pid = np.argsort(p.pid)
    state = {name: getattr(p, name)[by_pid].copy() for name in p.__dataclass_fields__}
    perm = np.random.default_rng(3).permutation(p.n)
    for name in p.__dataclass_fields__:
        getattr(p, name)[:] = getattr(p, name)[perm]
    for a in stepper.rates:
        a[:] = a[perm]
    keys = np.empty(p.n, dtype=np.int64)
    cell_keys(p.x, p.h, p.n, stepper.lists.search.kappa, keys)
    assert not np.all(np.diff(keys) >= 0)
    stepper.reorder()
    cell_keys(p.x, p.h, p.n, stepper.lists.search.kappa, keys)
    assert np.all(np.diff(keys) >= 0)
    by_pid = np.argsort(p.pid)
    for name, value in state.items():
        np.testing.assert_array_equal(getattr(p, name)[by_pid], value, err_msg=name)
    np.testing.assert_array_equal(stepper.h_max, p.h0 * stepper.scheme.h_max_factor)


def test_buffers_are_kept_and_outside_replacements_taken_over():
    p, stepper = stepped("taylor_bar_gsph.toml", ["bodies.*.spacing=0.5e-3"], 2)
    nbr, x_buf = stepper.lists.last.nbr, stepper._buf["x"]
    stepper.step(stepper.stable_dt())
    assert stepper.lists.last.nbr is nbr and stepper._buf["x"] is x_buf
    # A field replaced from outside (a restore, say) is copied in at the next step.
    twin, twin_stepper = stepped("taylor_bar_gsph.toml", ["bodies.*.spacing=0.5e-3"], 3)
    p.v = p.v.copy()
    dt = stepper.stable_dt()
    stepper.step(dt)
    twin_stepper.step(dt)
    assert np.array_equal(p.x, twin.x) and np.array_equal(p.v, twin.v)
    assert p.x.base is stepper._buf["x"]
