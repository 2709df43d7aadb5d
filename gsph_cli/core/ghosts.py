"""Boundaries as ghost particles: periodic images and rigid frictionless walls.

Ghosts are appended after the real particles in layers: first one layer per periodic axis
(images shifted by the period of particles within reach of either end), then one layer per
wall, in the deck's order. A wall ghost has the same scalars, its normal velocity reversed,
tangential velocity kept, and its stress deviator reflected (R tau R, R = I - 2 n n); a
periodic image is a plain copy, shifted. "Within reach" means closer than kappa * max h, the
largest pair support; with a Verlet skin, kappa (1 + skin) max h. The layers are laid out
with the pair lists: every step, or with a skin whenever the lists are made, and in between
only the ghosts' state is refreshed from their sources (core.stepper).

The sources of wall w's layer are the real particles, the periodic images, and
the ghosts of earlier wall layers whose wall is perpendicular to w. Where two or
three perpendicular walls meet, this mirrors the mirrors: the corner (and
triple-corner) images a body needs there, so that perpendicular walls act as
symmetry planes and a half or quarter model sees the rest of the full one.

The stage loops only update the real rows; `refresh` rewrites the ghost rows
from their sources after each update, layer by layer (a layer's sources may be
ghosts of an earlier layer, refreshed first). None of this exists when the deck
declares no boundary.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from gsph_cli.core.state import Particles

# -- jitted pieces --------------------------------------------------------------


@njit(cache=True, inline="always")
def _wall_distance(x, i, wall_point, wall_normal, w):
    """Signed distance of particle i from wall w, positive on the bodies' side."""
    dist = 0.0
    for a in range(x.shape[1]):
        dist += (x[i, a] - wall_point[w, a]) * wall_normal[w, a]
    return dist


@njit(cache=True)
def find_wall_sources(x, n_plain, m, ghost_wall, mirrors, w, walls, reach, src, wall):
    """(source, wall) of every ghost of wall w: rows 0..m-1 on the inner side of w, within
    `reach` of it. Rows 0..n_plain-1 (real particles, periodic images) always qualify; a row
    n_plain + g is a ghost of wall ghost_wall[g], and qualifies only if mirrors[ghost_wall[g]]
    (that wall is perpendicular to w). walls: (points, normals). Written while they fit in src
    and wall; returns how many there are."""
    wall_point, wall_normal = walls
    k = 0
    for i in range(m):
        if i >= n_plain and not mirrors[ghost_wall[i - n_plain]]:
            continue
        if 0.0 <= _wall_distance(x, i, wall_point, wall_normal, w) < reach:
            if k < src.shape[0]:
                src[k] = i
                wall[k] = w
            k += 1
    return k


@njit(cache=True)
def find_periodic_sources(x, n, axis, lo, hi, reach, src, shift):
    """(source, shift) of every periodic image along `axis`: rows within `reach` of one end
    are copied past the other end; written while they fit. Returns how many there are."""
    period = hi - lo
    k = 0
    for i in range(n):
        if x[i, axis] - lo < reach:
            if k < src.shape[0]:
                src[k] = i
                shift[k] = period
            k += 1
        if hi - x[i, axis] < reach:
            if k < src.shape[0]:
                src[k] = i
                shift[k] = -period
            k += 1
    return k


# The refreshes touch only the ghost rows, a thin layer: serial, not worth a parallel region.
@njit(cache=True)
def mirror_positions(x, base, src, wall, wall_point, wall_normal):
    """x_g = x_s - 2 ((x_s - p) . n) n."""
    d = x.shape[1]
    for g in range(src.shape[0]):
        s, w = src[g], wall[g]
        dist = _wall_distance(x, s, wall_point, wall_normal, w)
        for a in range(d):
            x[base + g, a] = x[s, a] - 2.0 * dist * wall_normal[w, a]


@njit(cache=True)
def mirror_vectors(v, base, src, wall, wall_normal):
    """v_g = v_s - 2 (v_s . n) n: normal component reversed, tangential kept; a plain copy
    where wall[g] < 0 (a periodic image)."""
    d = v.shape[1]
    for g in range(src.shape[0]):
        s, w = src[g], wall[g]
        if w < 0:
            for a in range(d):
                v[base + g, a] = v[s, a]
            continue
        vn = 0.0
        for a in range(d):
            vn += v[s, a] * wall_normal[w, a]
        for a in range(d):
            v[base + g, a] = v[s, a] - 2.0 * vn * wall_normal[w, a]


@njit(cache=True)
def mirror_tensors(t, base, src, wall, wall_normal):
    """t_g = R t_s R with R = I - 2 n n (for a gradient: R grad_s R); wall_normal has as many
    components as the tensor has rows (padded with zeros for a 3x3 deviator in 1D/2D); a
    plain copy where wall[g] < 0 (a periodic image)."""
    d = t.shape[1]
    for g in range(src.shape[0]):
        s, w = src[g], wall[g]
        if w < 0:
            for a in range(d):
                for b in range(d):
                    t[base + g, a, b] = t[s, a, b]
            continue
        for a in range(d):
            for b in range(d):
                acc = 0.0
                for p in range(d):
                    rap = (1.0 if a == p else 0.0) - 2.0 * wall_normal[w, a] * wall_normal[w, p]
                    for q in range(d):
                        rqb = (1.0 if q == b else 0.0) - 2.0 * wall_normal[w, q] * wall_normal[w, b]
                        acc += rap * t[s, p, q] * rqb
                t[base + g, a, b] = acc


@njit(cache=True)
def shift_positions(x, base, src, axis, shift):
    for g in range(src.shape[0]):
        for a in range(x.shape[1]):
            x[base + g, a] = x[src[g], a]
        x[base + g, axis] += shift[g]


@njit(cache=True)
def copy_rows(f, base, src):
    for g in range(src.shape[0]):
        f[base + g] = f[src[g]]


@njit(cache=True, parallel=True)
def reflect_crossings(x, v, n, wall_point, wall_normal):
    """A particle that ended a step behind a wall is put back by specular reflection: its
    position mirrored into the body, its outward normal velocity reversed (no energy change).
    Without this, a particle past its own ghost would be pushed further out."""
    d = x.shape[1]
    for i in prange(n):
        for w in range(wall_point.shape[0]):
            dist = _wall_distance(x, i, wall_point, wall_normal, w)
            vn = 0.0
            for a in range(d):
                vn += v[i, a] * wall_normal[w, a]
            if dist < 0.0:
                for a in range(d):
                    x[i, a] -= 2.0 * dist * wall_normal[w, a]
                    if vn < 0.0:
                        v[i, a] -= 2.0 * vn * wall_normal[w, a]


@njit(cache=True, parallel=True)
def wrap_periodic(x, n, axis, lo, hi):
    """Bring particles that left [lo, hi) back by one period."""
    period = hi - lo
    for i in prange(n):
        if x[i, axis] < lo:
            x[i, axis] += period
        elif x[i, axis] >= hi:
            x[i, axis] -= period


# -- orchestration ----------------------------------------------------------------


@dataclass(frozen=True)
class Periodic:
    axis: int
    lo: float
    hi: float


@dataclass
class _Layer:
    base: int  # index of the layer's first ghost in the extended arrays
    src: np.ndarray  # source row of each ghost
    wall: np.ndarray | None = None  # mirror layers: the wall of each ghost
    periodic: Periodic | None = None  # image layers: the axis ...
    shift: np.ndarray | None = None  # ... and the shift of each ghost


PERPENDICULAR = 1e-6  # |n_w . n_v| below this: walls w and v are perpendicular


def _room(a: np.ndarray, k: int) -> np.ndarray:
    return a if a.shape[0] >= k else np.empty(int(1.25 * k) + 16, dtype=a.dtype)


class Boundaries:
    """The ghost layers of one step, and the moves that keep real particles inside.

    The ghosts live in rows n.. of the caller's extended arrays (see GodunovStepper); the
    index arrays of the layers are kept from step to step."""

    def __init__(self, dimension: int, walls=None, periodic=()):
        """walls: (points, unit normals), (n_walls, d) each, normals into the bodies;
        periodic: Periodic axes."""
        self.walls = walls
        self.periodic = tuple(periodic)
        n_walls = 0 if walls is None else len(walls[1])
        self._normals = walls[1] if walls is not None else np.zeros((0, dimension))
        self.normal3 = np.zeros((n_walls, 3))
        self.normal3[:, :dimension] = self._normals
        if walls is not None:
            # _mirrors[w, v]: wall w's layer mirrors the ghosts of wall v (an earlier wall). Only
            # for perpendicular walls: their reflections commute and square to the identity, so
            # one pass through the walls makes every image of images, each once (two walls: 3
            # images of the corner, three: 7), and they tile space around the corner without
            # overlapping the bodies. Two parallel walls (a channel) generate an endless row of
            # images of images; walls at other angles generate images that either fall on the
            # bodies' side or need more than one pass; such walls mirror only the real rows
            # and periodic images, as a single wall does.
            cosines = np.abs(walls[1] @ walls[1].T)
            self._mirrors = (cosines < PERPENDICULAR) & (np.arange(n_walls)[None, :] < np.arange(n_walls)[:, None])
        self._src_rows, self._wall_rows = np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
        self._ghost_wall = np.empty(0, dtype=np.int64)  # the wall of each wall ghost, in row order
        self.layers: list[_Layer] = []
        n_layers = len(self.periodic) + n_walls
        self._src = [np.empty(0, dtype=np.int64) for _ in range(n_layers)]
        self._tag = [np.empty(0, dtype=np.int64) if k >= len(self.periodic) else np.empty(0)
                     for k in range(n_layers)]

    @property
    def active(self) -> bool:
        return self.walls is not None or bool(self.periodic)

    def lay_out(self, x: np.ndarray, n: int, reach: float, reserve) -> tuple[np.ndarray, int]:
        """This step's layers after the n real rows of x; returns (x, rows in use). reserve(rows)
        must return the position array with room for that many rows (the caller grows its
        arrays there). Ghost positions are written here; other fields with refresh()."""
        self.n_real = n
        self.layers = []
        m = n
        for k, axis in enumerate(self.periodic):
            count = find_periodic_sources(x, m, axis.axis, axis.lo, axis.hi, reach, self._src[k], self._tag[k])
            if count > self._src[k].shape[0]:
                self._src[k], self._tag[k] = _room(self._src[k], count), _room(self._tag[k], count)
                find_periodic_sources(x, m, axis.axis, axis.lo, axis.hi, reach, self._src[k], self._tag[k])
            layer = _Layer(m, self._src[k][:count], periodic=axis, shift=self._tag[k][:count])
            x = reserve(m + count)
            self._positions(layer, x)
            self.layers.append(layer)
            m += count
        if self.walls is not None:
            n_plain = m
            for w in range(len(self.walls[0])):
                k = len(self.periodic) + w
                args = (x, n_plain, m, self._ghost_wall, self._mirrors[w], w, self.walls, reach)
                count = find_wall_sources(*args, self._src[k], self._tag[k])
                if count > self._src[k].shape[0]:
                    self._src[k], self._tag[k] = _room(self._src[k], count), _room(self._tag[k], count)
                    find_wall_sources(*args, self._src[k], self._tag[k])
                layer = _Layer(m, self._src[k][:count], wall=self._tag[k][:count])
                x = reserve(m + count)
                self._positions(layer, x)
                self.layers.append(layer)
                m += count
                done = m - n_plain  # wall ghosts so far
                if done > self._ghost_wall.shape[0]:
                    grown = _room(self._ghost_wall, done)
                    grown[:done - count] = self._ghost_wall[:done - count]
                    self._ghost_wall = grown
                self._ghost_wall[done - count:done] = w
        self._flatten(m)
        return x, m

    def refresh(self, field: np.ndarray, kind: str = "scalar") -> None:
        """Rewrite the ghost rows of `field` from their sources. kind: scalar, vector, position,
        gradient (a d x d velocity gradient) or deviator (3 x 3). One jitted call over every
        layer at once (but positions): in row order, so a layer's sources in earlier layers are
        written first."""
        if kind == "position":
            for layer in self.layers:
                self._positions(layer, field)
            return
        base, src, wall = self.n_real, self._all_src, self._all_wall
        if kind == "scalar":
            copy_rows(field, base, src)
        elif kind == "vector":
            mirror_vectors(field, base, src, wall, self._normals)
        else:
            mirror_tensors(field, base, src, wall, self._normals if kind == "gradient" else self.normal3)

    def _positions(self, layer: _Layer, x: np.ndarray) -> None:
        if layer.periodic is not None:
            shift_positions(x, layer.base, layer.src, layer.periodic.axis, layer.shift)
        else:
            mirror_positions(x, layer.base, layer.src, layer.wall, *self.walls)

    def _flatten(self, m: int) -> None:
        """Every layer's sources in one array of rows n..m-1, with the wall of each ghost (-1: a
        periodic image, a plain copy but for its position)."""
        k = m - self.n_real
        if k > self._src_rows.shape[0]:
            self._src_rows, self._wall_rows = _room(self._src_rows, k), _room(self._wall_rows, k)
        self._all_src, self._all_wall = self._src_rows[:k], self._wall_rows[:k]
        for layer in self.layers:
            rows = slice(layer.base - self.n_real, layer.base - self.n_real + layer.src.shape[0])
            self._all_src[rows] = layer.src
            self._all_wall[rows] = -1 if layer.wall is None else layer.wall

    def keep_inside(self, p: Particles) -> None:
        """After the position update: reflect wall crossings, wrap periodic axes."""
        if self.walls is not None:
            reflect_crossings(p.x, p.v, p.n, *self.walls)
        for axis in self.periodic:
            wrap_periodic(p.x, p.n, axis.axis, axis.lo, axis.hi)
