"""Neighbour search: a hashed cell list, per-particle neighbour lists and the pair geometry.

Pairs interact when 0 < r_ij < kappa * h_ij with h_ij = (h_i + h_j) / 2, so the cell
size kappa * max(h) bounds every pair's support. Cells are keyed by their integer
coordinates and found through a hash table, so memory stays O(N) however far
debris spreads. Every particle gets its FULL list of neighbours (j != i, in a
fixed order: the 3^d cells around its own, axis 0 fastest, ascending index within
a cell), which lets every physics loop gather per particle in parallel without
write races and with results independent of the thread count.

One set of lists per step serves every loop of the step: a new search's, or with a Verlet
skin (PairLists) the pairs in reach kept from the lists of an earlier, wider search. Each
entry also stores the pair geometry the loops would otherwise recompute in every gather:
dW/dr(r_ij, h_ij), n_ij = (x_i - x_j) / r_ij and, for the schemes that read it, r_ij (rows of
``geo``, columns GEO_DWDR, GEO_N + a and GEO_N + d; lists made without `distances` have no r
column: the GSPH order-1 walks never read it, and a row of 1 + d columns is a quarter less
memory traffic for each of them). Coincident pairs (r_ij = 0) carry no force and are left out.

Storage: the entries of particle i are [first[i], first[i] + count[i]) of ``nbr``
and ``geo``. The lists are symmetric (j lists i whenever i lists j), which the pair
loops rely on: each end of a pair computes its share. Each particle owns a fixed slot
of ``cap`` entries at i * cap (the length all but 1% of the last build's lists fit),
filled in the same pass that counts; the few particles with more neighbours than that get
their lists again, appended after the slots. The fill reads the candidates' positions and
h from a copy in cell order (``xh``), in sequence whatever the order of the particles. The
buffers live in NeighbourSearch and are reused from step to step.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from gsph_cli.physics.kernels import kernel_dwdr

_EMPTY = -1
# The columns of a geo row. Kernels compile them in as constants (a change here recompiles
# every module that imports them: gsph_cli.jit_cache).
GEO_DWDR = 0
GEO_N = 1  # n_ij along axis a: GEO_N + a; r_ij (when stored) at GEO_N + d
NO_GEOMETRY = -1  # the kernel code of a search that lists the pairs without their geometry


@njit(cache=True)
def _bounds(x, h, n):
    """max h and the bounding box (lower corner, upper corner) of the first n rows."""
    d = x.shape[1]
    hmax = h[0]
    lo = x[0].copy()
    hi = x[0].copy()
    for i in range(1, n):
        hmax = max(hmax, h[i])
        for a in range(d):
            lo[a] = min(lo[a], x[i, a])
            hi[a] = max(hi[a], x[i, a])
    return hmax, lo, hi


@njit(cache=True, parallel=True)
def cell_keys(x, h, n, kappa, keys):
    """keys[i] = linear key (axis 0 fastest) of the cell of i, for cells of size kappa * max h,
    coordinates shifted by one so that every probed neighbour cell has coordinates >= 0.
    Returns the cell counts along axes 0 and 1 (1 for an axis the run lacks): key strides; and
    the grid (lower corner, cell size, max h, the largest extent) for the cell-box test."""
    d = x.shape[1]
    hmax, lo, hi = _bounds(x, h, n)
    cell = kappa * hmax
    n0 = int(np.floor((hi[0] - lo[0]) / cell)) + 3
    n1 = int(np.floor((hi[1] - lo[1]) / cell)) + 3 if d > 1 else 1
    for i in prange(n):
        c0 = int(np.floor((x[i, 0] - lo[0]) / cell)) + 1
        c1 = int(np.floor((x[i, 1] - lo[1]) / cell)) + 1 if d > 1 else 0
        c2 = int(np.floor((x[i, 2] - lo[2]) / cell)) + 1 if d > 2 else 0
        keys[i] = (c2 * n1 + c1) * n0 + c0
    return n0, n1, lo, cell, hmax, np.max(hi - lo)


@njit(cache=True, inline="always")
def _hash(key, mask):
    # Multiplicative hashing; the int64 product wraps, the mask keeps it in range.
    return ((key * 6364136223846793005) >> 17) & mask


@njit(cache=True)
def bin_particles(keys, n, table_key, table_cell, cell_of, cell_key, cell_first, order):
    """Counting sort of the particles by cell, stable (ascending index within a cell); cells
    numbered in order of first appearance. Returns the number of cells, or -1 when the hash
    table is more than half full (the caller doubles it and calls again)."""
    size = table_key.shape[0]
    mask = size - 1
    table_key[:] = _EMPTY
    n_cells = 0
    last_key = _EMPTY
    last_cell = -1
    for i in range(n):
        key = keys[i]
        if key != last_key:  # consecutive particles mostly share a cell: skip the probe
            slot = _hash(key, mask)
            while table_key[slot] != _EMPTY and table_key[slot] != key:
                slot = (slot + 1) & mask
            if table_key[slot] == _EMPTY:
                if 2 * (n_cells + 1) > size:
                    return -1
                table_key[slot] = key
                table_cell[slot] = n_cells
                cell_key[n_cells] = key
                cell_first[n_cells] = 0
                n_cells += 1
            last_key = key
            last_cell = table_cell[slot]
        cell_of[i] = last_cell
        cell_first[last_cell] += 1  # a count, for now
    start = 0
    for c in range(n_cells):
        size_c = cell_first[c]
        cell_first[c] = start
        start += size_c
    cell_first[n_cells] = start
    for i in range(n):  # ascending i: stable within a cell
        c = cell_of[i]
        order[cell_first[c]] = i
        cell_first[c] += 1
    for c in range(n_cells - 1, 0, -1):  # the fills moved every start to the next one
        cell_first[c] = cell_first[c - 1]
    cell_first[0] = 0
    return n_cells


@njit(cache=True, inline="always")
def _find_cell(key, table_key, table_cell, mask):
    slot = _hash(key, mask)
    while True:
        k = table_key[slot]
        if k == key:
            return table_cell[slot]
        if k == _EMPTY:
            return -1
        slot = (slot + 1) & mask


@njit(cache=True, parallel=True)
def cell_stencils(n_cells, cell_key, n0, n1, d, table_key, table_cell, stencil):
    """stencil[c, o]: the cell at offset o (axis 0 fastest) around cell c, or -1 if empty. The
    grid's padding keeps every probed cell's coordinates in range, so the neighbour at offset
    (o0, o1, o2) has key + (o2 n1 + o1) n0 + o0: no key is split into coordinates."""
    mask = table_key.shape[0] - 1
    for c in prange(n_cells):
        key = cell_key[c]
        o = 0
        for o2 in range(-1 if d > 2 else 0, 2 if d > 2 else 1):
            for o1 in range(-1 if d > 1 else 0, 2 if d > 1 else 1):
                row = key + (o2 * n1 + o1) * n0
                for o0 in range(-1, 2):
                    stencil[c, o] = _find_cell(row + o0, table_key, table_cell, mask)
                    o += 1


@njit(cache=True, parallel=True)
def sorted_candidates(rows, x, h, order, xh):
    """xh[k] = (x_j, h_j) of j = order[k]: the candidates in cell order, read in sequence by the
    list fill however the particles themselves are ordered."""
    d = x.shape[1]
    for k in prange(rows):
        j = order[k]
        for a in range(d):
            xh[k, a] = x[j, a]
        xh[k, d] = h[j]


@njit(cache=True, inline="always")
def entry_geometry(k, i, j, x, h, kernel, d, geo):
    """Row k of geo for the pair (i, j): dW/dr at the mean smoothing length, n_ij =
    (x_i - x_j) / r and r (if geo has its column); all zero for a coincident pair, which then
    carries nothing."""
    r2 = 0.0
    for a in range(d):
        dx = x[i, a] - x[j, a]
        r2 += dx * dx
    r = math.sqrt(r2)
    if r == 0.0:
        for col in range(geo.shape[1]):
            geo[k, col] = 0.0
        return
    r_inv = 1.0 / r
    geo[k, GEO_DWDR] = kernel_dwdr(kernel, r, 0.5 * (h[i] + h[j]), d)
    if geo.shape[1] > GEO_N + d:
        geo[k, GEO_N + d] = r
    for a in range(d):
        geo[k, GEO_N + a] = (x[i, a] - x[j, a]) * r_inv


@njit(cache=True, inline="always")
def _listed_geometry(e, j, xi0, xi1, xi2, hi, x, h, kernel, d, geo):
    """entry_geometry for a listed pair (r > 0: the list leaves coincident pairs out), from i's
    position and h already in registers: the same arithmetic without the zero branch."""
    dx0 = xi0 - x[j, 0]
    r2 = dx0 * dx0
    dx1 = dx2 = 0.0
    if d > 1:
        dx1 = xi1 - x[j, 1]
        r2 += dx1 * dx1
    if d > 2:
        dx2 = xi2 - x[j, 2]
        r2 += dx2 * dx2
    r = math.sqrt(r2)
    r_inv = 1.0 / r
    geo[e, GEO_DWDR] = kernel_dwdr(kernel, r, 0.5 * (hi + h[j]), d)
    if geo.shape[1] > GEO_N + d:
        geo[e, GEO_N + d] = r
    geo[e, GEO_N] = dx0 * r_inv
    if d > 1:
        geo[e, GEO_N + 1] = dx1 * r_inv
    if d > 2:
        geo[e, GEO_N + 2] = dx2 * r_inv


@njit(cache=True, inline="always")
def _list_geometry(i, x, h, kernel, nbr, geo, start, stop):
    """The geometry of entries start..stop - 1 of i's list. The dimension is made a literal per
    branch: with it and without entry_geometry's zero branch the loop runs in half the time
    (3.5M entries, 77k bar at h = 2 dx: 48 -> 23 ms on one thread)."""
    d = x.shape[1]
    xi0 = x[i, 0]
    xi1 = x[i, 1] if d > 1 else 0.0
    xi2 = x[i, 2] if d > 2 else 0.0
    hi = h[i]
    if d == 2:
        for e in range(start, stop):
            _listed_geometry(e, nbr[e], xi0, xi1, xi2, hi, x, h, kernel, 2, geo)
    elif d == 3:
        for e in range(start, stop):
            _listed_geometry(e, nbr[e], xi0, xi1, xi2, hi, x, h, kernel, 3, geo)
    else:
        for e in range(start, stop):
            _listed_geometry(e, nbr[e], xi0, xi1, xi2, hi, x, h, kernel, 1, geo)


class Cells(NamedTuple):
    """The candidates of a search: each row's cell, each cell's first candidate in sorted
    order, the sorted candidates' rows and (x, h), and each cell's stencil of neighbour cells;
    the grid's lower corner, cell size and max h, and the slack of the cell-box test."""

    cell_of: np.ndarray
    cell_first: np.ndarray
    order: np.ndarray
    xh: np.ndarray
    stencil: np.ndarray
    lower: np.ndarray
    size: float
    h_max: float
    slack: float


# The cell-box test's slack, in units of the grid's extent plus a cell: above the round-off of a
# particle's offset in its cell and of a candidate's cell (a few ulps of the coordinates), so
# that a skipped cell never holds a particle the exact test would take.
_BOX_SLACK = 1e-12


@njit(cache=True, inline="always")
def _face_gaps(xa, lower, size):
    """Squared distances from coordinate xa to the lower and upper faces of its cell along one
    axis (the cell of cell_keys: the same arithmetic)."""
    u = (xa - lower) / size
    below = (u - np.floor(u)) * size
    above = size - below
    return below * below, above * above


@njit(cache=True, inline="always")
def _list_neighbours(i, x, h, kappa, kernel, cells, nbr, geo, base, limit):
    """Writes up to `limit` neighbours of i (and their geometry, unless kernel is NO_GEOMETRY)
    from entry `base` on; returns how many neighbours i has."""
    d = x.shape[1]
    if d == 2:
        count = _candidates(i, x, h, kappa, cells, nbr, base, limit, 2)
    elif d == 3:
        count = _candidates(i, x, h, kappa, cells, nbr, base, limit, 3)
    else:
        count = _candidates(i, x, h, kappa, cells, nbr, base, limit, 1)
    if kernel != NO_GEOMETRY:
        _list_geometry(i, x, h, kernel, nbr, geo, base, base + min(count, limit))
    return count


@njit(cache=True, inline="always")
def _in_reach(xi0, xi1, xi2, hi, y, j, hj, kappa, d):
    """Whether row j of positions y (its h hj) is a neighbour of the particle at (xi0, xi1, xi2)
    with h hi: 0 < r_ij < kappa h_ij (r > 0 leaves out i itself and coincident particles). The
    search and the Verlet lists' compaction take the same test, the same arithmetic."""
    dx = xi0 - y[j, 0]
    r2 = dx * dx
    if d > 1:
        dx = xi1 - y[j, 1]
        r2 += dx * dx
    if d > 2:
        dx = xi2 - y[j, 2]
        r2 += dx * dx
    reach = kappa * 0.5 * (hi + hj)
    return (r2 < reach * reach) & (r2 > 0.0)


@njit(cache=True, inline="always")
def _candidates(i, x, h, kappa, cells, nbr, base, limit, d):
    """The candidate tests of _list_neighbours in d dimensions, a literal at each call (the
    search 8% faster in 2D, 3% in 3D, than with d read from the array: 77k bar at h = 2 dx and
    41k copper bar, 1 thread).

    A stencil cell whose box lies farther from x_i than i's largest reach, kappa (h_i + max h) / 2,
    is skipped: it can hold no neighbour, so the lists are those of the full stencil, entry for
    entry. A particle at a random place in its cell reaches a corner cell about half the time (in
    3D pi / 6, in 2D pi / 4), an edge cell's about 4 times in 5 (pi / 4)."""
    cell_of = cells.cell_of
    cell_first = cells.cell_first
    order = cells.order
    xh = cells.xh
    stencil = cells.stencil
    lower = cells.lower
    size = cells.size
    xi0 = x[i, 0]
    xi1 = x[i, 1] if d > 1 else 0.0
    xi2 = x[i, 2] if d > 2 else 0.0
    hi = h[i]
    reach_max = kappa * 0.5 * (hi + cells.h_max) + cells.slack
    r2_max = reach_max * reach_max
    b0, a0 = _face_gaps(xi0, lower[0], size)
    b1, a1 = _face_gaps(xi1, lower[1], size) if d > 1 else (0.0, 0.0)
    b2, a2 = _face_gaps(xi2, lower[2], size) if d > 2 else (0.0, 0.0)
    c = cell_of[i]
    count = 0
    o = 0  # the stencil's offset (o0, o1, o2), axis 0 fastest (cell_stencils)
    for o2 in range(3 if d > 2 else 1):
        q2 = b2 if o2 == 0 else a2 if o2 == 2 else 0.0  # (b, a = 0 along an axis the run lacks)
        for o1 in range(3 if d > 1 else 1):
            q1 = q2 + (b1 if o1 == 0 else a1 if o1 == 2 else 0.0)
            for o0 in range(3):
                q = q1 + (b0 if o0 == 0 else a0 if o0 == 2 else 0.0)
                cn = stencil[c, o]
                o += 1
                if cn < 0 or q > r2_max:
                    continue
                for k in range(cell_first[cn], cell_first[cn + 1]):
                    # Branch-free: about half the candidates are taken, at random; every
                    # candidate is written at the next free entry and only a taken one advances
                    # it.
                    if count < limit:
                        nbr[base + count] = order[k]
                    count += _in_reach(xi0, xi1, xi2, hi, xh, k, xh[k, d], kappa, d)
    return count


@njit(cache=True, parallel=True)
def fill_lists(n_rows, rows, x, h, kappa, kernel, cells, cap, first_pass, lists):
    """The neighbour lists, into the Pairs arrays `lists`, in two passes. The first: every
    particle i < n_rows its list in its slot of `cap` entries, and its full count. The second,
    for the overflowing particles rows[:n_rows] only: the whole list at first[i], its exact
    count the limit (no write strays into the next list). One call site of the inlined search
    serves both passes: it compiles in 16 s, two kernels in 23 s. With kernel NO_GEOMETRY only
    the neighbours are listed (the lists of a skin, PairLists)."""
    first = lists.first  # (the groups unpacked before the loop, one field a statement: core.state)
    count = lists.count
    nbr = lists.nbr
    geo = lists.geo
    for t in prange(n_rows):
        i = np.int64(t) if first_pass else rows[t]  # (np.int64: one integer type on both branches)
        base = i * cap if first_pass else first[i]
        limit = cap if first_pass else count[i]
        listed = _list_neighbours(i, x, h, kappa, kernel, cells, nbr, geo, base, limit)
        if first_pass:
            first[i] = base
            count[i] = listed


@njit(cache=True)
def place_overflow(n_query, cap, count, first, overflow):
    """Lists longer than their slot get room after all the slots; returns (entries needed,
    overflowing particles, total neighbour entries)."""
    tail = n_query * cap
    n_over = 0
    total = 0
    for i in range(n_query):
        total += count[i]
        if count[i] > cap:
            first[i] = tail
            tail += count[i]
            if n_over < overflow.shape[0]:
                overflow[n_over] = i
            n_over += 1
    return tail, n_over, total


# Slots hold the list length that all but this fraction of the particles need, plus a little
# room for the lists to grow before the next build. Sized by the mean instead (1.1 x mean + 1),
# a 3D bar's interior overflowed: its surface has far fewer neighbours than the mean, so 19% of
# the 17k copper bar's lists were made twice (the overflow pass 18% of the search's time).
_OVERFLOW_FRACTION = 0.01
_SLOT_ROOM = 1.03


@njit(cache=True)
def slot_size(n_query, count, fraction, room):
    """The slot size of the next build: the list length exceeded by at most `fraction` of the
    particles' lists (the smallest such), times `room`, plus one."""
    longest = 0
    for i in range(n_query):
        longest = max(longest, count[i])
    histogram = np.zeros(longest + 2, dtype=np.int64)
    for i in range(n_query):
        histogram[count[i]] += 1
    allowed = int(fraction * n_query)
    length = longest
    above = 0  # lists longer than `length`
    while length > 0 and above + histogram[length] <= allowed:
        above += histogram[length]
        length -= 1
    return int(math.ceil(room * length)) + 1


@njit(cache=True, parallel=True)
def pair_geometry(n, x, h, kernel, pr):
    """The geometry of the same pairs at other positions (the deviatoric stage's predicted
    positions, eq 29, with its own kernel; AVSPH's predicted state) into pr.geo: dW/dr, n and
    (if pr.geo has its column) r; zero for a pair that would coincide."""
    d = x.shape[1]
    first = pr.first
    count = pr.count
    nbr = pr.nbr
    geo = pr.geo
    for i in prange(n):
        for k in range(first[i], first[i] + count[i]):
            entry_geometry(k, i, nbr[k], x, h, kernel, d, geo)


class Pairs(NamedTuple):
    """The neighbour lists of the real particles, the kernels' one argument for them: i's
    entries are first[i] .. first[i] + count[i] - 1 of nbr (the neighbour's row) and geo (the
    pair geometry, GEO_*), in stencil-cell order."""

    first: np.ndarray
    count: np.ndarray
    nbr: np.ndarray
    geo: np.ndarray


def _grown(a: np.ndarray, rows: int) -> np.ndarray:
    """`a` if it has `rows` rows, else a larger uninitialised array (a quarter of headroom)."""
    if a.shape[0] >= rows:
        return a
    return np.empty((int(rows * 1.25) + 16,) + a.shape[1:], dtype=a.dtype)


def geo_columns(dimension: int, distances: bool) -> int:
    """The columns of a geo row: dW/dr, n_ij and, with distances, r_ij."""
    return 1 + dimension + int(distances)


class NeighbourSearch:
    """The neighbour lists and pair geometry of one step; buffers reused across steps."""

    def __init__(self, dimension: int, kappa: float, kernel: int, distances: bool = True):
        """kernel NO_GEOMETRY: the lists alone (their geo a placeholder row, never read);
        distances: geo has the r column."""
        self.d, self.kappa, self.kernel = dimension, float(kappa), kernel
        self.geometry = kernel != NO_GEOMETRY
        self.cap = 0  # slot size; 0 at first, so the first build sizes everything exactly
        self.keys = np.empty(0, dtype=np.int64)
        self.cell_of = np.empty(0, dtype=np.int64)
        self.order = np.empty(0, dtype=np.int64)
        self.xh = np.empty((0, dimension + 1))
        self.cell_key = np.empty(0, dtype=np.int64)
        self.cell_first = np.empty(0, dtype=np.int64)
        self.table_key = np.empty(0, dtype=np.int64)
        self.table_cell = np.empty(0, dtype=np.int64)
        self.stencil = np.empty((0, 3**dimension), dtype=np.int64)
        self.first = np.empty(0, dtype=np.int64)
        self.count = np.empty(0, dtype=np.int64)
        self.overflow = np.empty(0, dtype=np.int64)
        self.nbr = np.empty(0, dtype=np.int32)
        self.geo = np.empty((0, geo_columns(dimension, distances)))
        self.pairs = 0  # neighbour entries of the last build

    def _lists(self) -> Pairs:
        return Pairs(self.first, self.count, self.nbr, self.geo)

    def build(self, x: np.ndarray, h: np.ndarray, n_query: int) -> Pairs:
        """The Pairs of the first n_query rows of x (the real particles); every
        row is a candidate neighbour (ghosts included)."""
        n_all = x.shape[0]
        self.keys = _grown(self.keys, n_all)
        self.cell_of = _grown(self.cell_of, n_all)
        self.order = _grown(self.order, n_all)
        self.xh = _grown(self.xh, n_all)
        self.cell_key = _grown(self.cell_key, n_all)
        self.cell_first = _grown(self.cell_first, n_all + 1)
        n0, n1, lower, cell_size, h_max, extent = cell_keys(x, h, n_all, self.kappa, self.keys)
        if self.table_key.shape[0] < n_all // 2:  # cells hold several particles: load < 1/2
            size = 1 << max(4, int(n_all // 2).bit_length())
            self.table_key = np.empty(size, dtype=np.int64)
            self.table_cell = np.empty(size, dtype=np.int64)
        while True:
            n_cells = bin_particles(self.keys, n_all, self.table_key, self.table_cell, self.cell_of,
                                    self.cell_key, self.cell_first, self.order)
            if n_cells >= 0:
                break
            self.table_key = np.empty(2 * self.table_key.shape[0], dtype=np.int64)
            self.table_cell = np.empty_like(self.table_key)
        sorted_candidates(n_all, x, h, self.order, self.xh)
        self.stencil = _grown(self.stencil, n_cells)
        cell_stencils(n_cells, self.cell_key, n0, n1, self.d, self.table_key, self.table_cell, self.stencil)

        cap = self.cap
        self.first = _grown(self.first, n_query)
        self.count = _grown(self.count, n_query)
        self.nbr = _grown(self.nbr, n_query * cap)
        self.geo = _grown(self.geo, n_query * cap if self.geometry else 1)
        cells = Cells(self.cell_of, self.cell_first, self.order, self.xh, self.stencil, lower, cell_size, h_max,
                      _BOX_SLACK * (extent + cell_size))
        args = (x, h, self.kappa, self.kernel, cells)
        fill_lists(n_query, self.overflow, *args, cap, True, self._lists())
        needed, n_over, total = place_overflow(n_query, cap, self.count, self.first, self.overflow)
        if n_over:
            if n_over > self.overflow.shape[0]:
                self.overflow = _grown(self.overflow, n_over)
                place_overflow(n_query, cap, self.count, self.first, self.overflow)
            if needed > self.nbr.shape[0]:  # keep the slots already filled
                nbr = _grown(self.nbr, needed)
                nbr[:n_query * cap] = self.nbr[:n_query * cap]
                self.nbr = nbr
                if self.geometry:
                    geo = _grown(self.geo, needed)
                    geo[:n_query * cap] = self.geo[:n_query * cap]
                    self.geo = geo
            fill_lists(n_over, self.overflow, *args, cap, False, self._lists())
        self.pairs = int(total)
        self.cap = slot_size(n_query, self.count, _OVERFLOW_FRACTION, _SLOT_ROOM)
        return Pairs(self.first[:n_query], self.count[:n_query], self.nbr, self.geo)


# The lists hold while every row's drift stays this much inside its share of the skin: the
# round-off of the distances the search and the compaction compare (a few ulps) never decides.
_SKIN_SAFETY = 1.0 - 1e-9


@njit(cache=True)
def lists_hold(x, h, x0, h0, kappa, skin, h0_max, bounded):
    """Whether lists made at (x0, h0) of the pairs within kappa (1 + skin) h_ij hold every pair
    within kappa h_ij at (x, h). They do when every row has moved, relative to U (the mid-range
    of all the rows' displacements: a common drift moves no pair), by at most
    kappa ((1 + skin) h0 - h) / 2: a pair's distance then shrank by at most its share of the
    skin. With boundaries (`bounded`) each row has also moved by at most
    kappa ((1 + skin) max h0 - max h) in all, so no row has come within reach of a wall or a
    periodic end (the layout's kappa max h) that was out of the layout's reach, kappa (1 + skin)
    max h0, when it was made. A NaN fails."""
    rows, d = x.shape
    lo0 = lo1 = lo2 = math.inf
    hi0 = hi1 = hi2 = -math.inf
    h_now = 0.0
    for i in range(rows):
        h_now = max(h_now, h[i])
        u = x[i, 0] - x0[i, 0]
        lo0, hi0 = min(lo0, u), max(hi0, u)
        if d > 1:
            u = x[i, 1] - x0[i, 1]
            lo1, hi1 = min(lo1, u), max(hi1, u)
        if d > 2:
            u = x[i, 2] - x0[i, 2]
            lo2, hi2 = min(lo2, u), max(hi2, u)
    u0 = 0.5 * (lo0 + hi0)
    u1 = 0.5 * (lo1 + hi1) if d > 1 else 0.0
    u2 = 0.5 * (lo2 + hi2) if d > 2 else 0.0
    wall = _SKIN_SAFETY * kappa * ((1.0 + skin) * h0_max - h_now)
    if bounded and not wall >= 0.0:
        return False
    for i in range(rows):
        a0 = x[i, 0] - x0[i, 0]
        a1 = x[i, 1] - x0[i, 1] if d > 1 else 0.0
        a2 = x[i, 2] - x0[i, 2] if d > 2 else 0.0
        own = _SKIN_SAFETY * 0.5 * kappa * ((1.0 + skin) * h0[i] - h[i])
        drift2 = (a0 - u0) * (a0 - u0) + (a1 - u1) * (a1 - u1) + (a2 - u2) * (a2 - u2)
        if not (own >= 0.0 and drift2 <= own * own):
            return False
        if bounded and not a0 * a0 + a1 * a1 + a2 * a2 <= wall * wall:
            return False
    return True


@njit(cache=True, inline="always")
def _kept(i, x, h, kappa, skin_nbr, start, stop, nbr, d):
    """The entries start..stop - 1 of i's skin list within kappa h_ij at (x, h), written in
    their order from `start` on (the search's test, the same arithmetic); returns how many."""
    xi0 = x[i, 0]
    xi1 = x[i, 1] if d > 1 else 0.0
    xi2 = x[i, 2] if d > 2 else 0.0
    hi = h[i]
    c = 0
    for k in range(start, stop):
        j = skin_nbr[k]
        nbr[start + c] = j  # branch-free, as in the search
        c += _in_reach(xi0, xi1, xi2, hi, x, j, h[j], kappa, d)
    return c


@njit(cache=True, parallel=True)
def kept_entries(n, x, h, kappa, skin_lists, kept, count):
    """The first pass of a compaction: i's pairs within kappa h_ij at (x, h), in its skin
    list's order, into `kept` at the skin list's first[i]; their number into count[i]."""
    first = skin_lists.first
    skin_count = skin_lists.count
    skin_nbr = skin_lists.nbr
    d = x.shape[1]
    for i in prange(n):
        start = first[i]
        stop = start + skin_count[i]
        if d == 2:
            count[i] = _kept(i, x, h, kappa, skin_nbr, start, stop, kept, 2)
        elif d == 3:
            count[i] = _kept(i, x, h, kappa, skin_nbr, start, stop, kept, 3)
        else:
            count[i] = _kept(i, x, h, kappa, skin_nbr, start, stop, kept, 1)


@njit(cache=True, parallel=True)
def dense_lists(n, x, h, kernel, skin_first, kept, lists):
    """The second pass: the kept entries packed list after list (lists.first from the counts),
    with their geometry. Packed, the lists span what a search's would; left in the skin's slots
    they spanned 1.9 times as many entries (the 89k copper bar) and the deviatoric stage's walks
    took 5% longer."""
    first = lists.first
    count = lists.count
    nbr = lists.nbr
    geo = lists.geo
    total = 0
    for i in range(n):
        first[i] = total
        total += count[i]
    for i in prange(n):
        src = skin_first[i]
        dst = first[i]
        for e in range(count[i]):
            nbr[dst + e] = kept[src + e]
        _list_geometry(i, x, h, kernel, nbr, geo, dst, dst + count[i])


class PairLists:
    """The pair lists of every step (Verlet lists when the skin is positive).

    skin = 0: a new search every step; its lists and geometry are the step's. skin > 0: the
    search lists the pairs within kappa (1 + skin) h_ij (no geometry), and each step keeps of
    them those within kappa h_ij at its positions, packed, with their geometry (kept_entries,
    dense_lists): the pairs a new search would find, in the order of the last one (the sums
    differ from a new search's by round-off only). The lists are made again when a row has
    moved too far for the skin to hold them (lists_hold), and after `renew` (a re-sort, a
    snapshot)."""

    def __init__(self, dimension: int, kappa: float, kernel: int, skin: float = 0.0, distances: bool = True):
        self.kappa, self.kernel, self.skin = float(kappa), kernel, float(skin)
        search_kernel = kernel if skin == 0.0 else NO_GEOMETRY  # with a skin: its pairs, their geometry later
        self.search = NeighbourSearch(dimension, self.kappa * (1.0 + self.skin), search_kernel, distances)
        self.rows = 0  # rows (real and ghost) of the lists kept; 0: none
        self.x0 = np.empty((0, dimension))
        self.h0 = np.empty(0)
        self.h0_max = 0.0
        self.kept_nbr = np.empty(0, dtype=np.int32)  # the pairs in reach, at their skin slots
        self.first = np.empty(0, dtype=np.int64)  # and packed: the step's lists
        self.count = np.empty(0, dtype=np.int64)
        self.nbr = np.empty(0, dtype=np.int32)
        self.geo = np.empty((0, geo_columns(dimension, distances)))
        self.pairs = 0  # neighbour entries of the step
        self.builds = 0  # searches made
        self.last: Pairs | None = None  # the step's Pairs

    def reach(self, h_max: float) -> float:
        """How close to a boundary a row must be to have a ghost: kappa (1 + skin) max h."""
        return self.search.kappa * h_max

    def renew(self) -> None:
        """The next step searches anew (the rows were re-sorted, or a restart must find the
        lists this step's search makes)."""
        self.rows = 0

    def kept(self, x: np.ndarray, h: np.ndarray, bounded: bool) -> bool:
        """Whether the lists kept hold at (x, h), the same rows (ghost rows at their sources'
        new positions); bounded: the rows have ghosts (walls or periodic axes)."""
        m = x.shape[0]
        return 0 < m == self.rows and lists_hold(x, h, self.x0[:m], self.h0[:m], self.kappa, self.skin,
                                                 self.h0_max, bounded)

    def build(self, x: np.ndarray, h: np.ndarray, n_query: int) -> Pairs:
        """A new search of the first n_query rows of x among all of them: the step's Pairs."""
        pairs = self.search.build(x, h, n_query)
        self.builds += 1
        if self.skin == 0.0:
            self.pairs, self.last = self.search.pairs, pairs
            return pairs
        m = x.shape[0]
        self.x0, self.h0 = _grown(self.x0, m), _grown(self.h0, m)
        self.x0[:m] = x
        self.h0[:m] = h
        self.h0_max = float(h.max())
        self.rows = m
        return self.current(x, h, n_query)

    def current(self, x: np.ndarray, h: np.ndarray, n_query: int) -> Pairs:
        """The Pairs at (x, h) from the lists kept (kept() must hold)."""
        s = self.search
        skin = Pairs(s.first[:n_query], s.count[:n_query], s.nbr, s.geo)
        self.kept_nbr = _grown(self.kept_nbr, s.nbr.shape[0])
        self.first, self.count = _grown(self.first, n_query), _grown(self.count, n_query)
        kept_entries(n_query, x, h, self.kappa, skin, self.kept_nbr, self.count)
        self.pairs = int(self.count[:n_query].sum())
        self.nbr, self.geo = _grown(self.nbr, self.pairs), _grown(self.geo, self.pairs)
        pairs = Pairs(self.first[:n_query], self.count[:n_query], self.nbr, self.geo)
        dense_lists(n_query, x, h, self.kernel, s.first, self.kept_nbr, pairs)
        self.last = pairs
        return pairs


def build_neighbour_lists(x, h, kappa, n_query=None, kernel=0):
    """CSR neighbour lists (start, index) of the first ``n_query`` rows of x (all rows by
    default): the neighbours of i are index[start[i]:start[i + 1]]. For tests and tools;
    the stepper keeps a NeighbourSearch."""
    n_query = x.shape[0] if n_query is None else n_query
    search = NeighbourSearch(x.shape[1], kappa, kernel)
    first, count, nbr, _ = search.build(np.ascontiguousarray(x), np.ascontiguousarray(h), n_query)
    start = np.zeros(n_query + 1, dtype=np.int64)
    start[1:] = np.cumsum(count)
    index = np.concatenate([nbr[first[i]:first[i] + count[i]] for i in range(n_query)]) if n_query else \
        np.empty(0, dtype=np.int32)
    return start, index.astype(np.int32)
