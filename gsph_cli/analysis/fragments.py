"""Connected fragments and non-affine (clumped) motion of a run's bodies.

Two particles are linked when they are closer than a link distance (in initial spacings of
their body; 1.5 is the lattice's nearest neighbours, a little stretched); a fragment is a
connected set of linked particles. SPH's tensile instability first pulls particles into
strings around voids that stay linked, so the fragment count barely sees it; the
non-affinity D2min does: the lattice of a body that deformed smoothly, however much, keeps
D2min ~ 0, a clumped one does not.

Pairs come from the core's neighbour search (gsph_cli.core.neighbours) with every
particle's reach set to the link distance.
"""

from pathlib import Path

import numpy as np
from numba import njit

from gsph_cli.analysis.run_reader import RunReader
from gsph_cli.core.neighbours import build_neighbour_lists

LINKS = (1.2, 1.5, 2.0)  # link distances, in initial spacings, at which compare.py counts fragments


def close_pairs(x: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i < j) of distinct points closer than r (0 < |x_i - x_j| < r)."""
    start, index = build_neighbour_lists(np.ascontiguousarray(x, dtype=float), np.full(len(x), float(r)), 1.0)
    i = np.repeat(np.arange(len(x)), np.diff(start))
    keep = index > i
    return i[keep], index[keep].astype(np.int64)


@njit(cache=True)
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit(cache=True)
def _union_labels(n, ii, jj):
    """Union-find over the pairs (ii, jj): each point's label is the smallest index of its set."""
    parent = np.arange(n)
    for k in range(ii.shape[0]):
        ri, rj = _find(parent, ii[k]), _find(parent, jj[k])
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    labels = np.empty(n, dtype=np.int64)
    for i in range(n):
        labels[i] = _find(parent, i)
    return labels


def fragments(x: np.ndarray, link: float) -> np.ndarray:
    """Fragment label of each point (the smallest index of its fragment): the connected sets
    of the pairs closer than `link`."""
    i, j = close_pairs(x, link)
    return _union_labels(len(x), i, j)


def fragment_sizes(x: np.ndarray, link: float) -> np.ndarray:
    """Sizes of the fragments, largest first."""
    return np.sort(np.bincount(np.unique(fragments(x, link), return_inverse=True)[1]))[::-1]


def non_affinity(x0: np.ndarray, x1: np.ndarray, spacing: float, link: float = 1.5) -> np.ndarray:
    """Falk & Langer's D2min of each particle, in spacing^2: the mean squared residual of its
    initial neighbours' (closer than link spacings) offsets after the best-fitting local
    deformation gradient F. Zero for any affine motion however large (the flattening of a
    plastically deformed body); tensile-instability clumping and cracks, which move
    neighbours against each other, make it O(displacement^2 / spacing^2)."""
    i, j = close_pairs(x0, link * spacing)
    i, j = np.concatenate([i, j]), np.concatenate([j, i])
    d0, d1 = x0[j] - x0[i], x1[j] - x1[i]
    n, d = x0.shape
    a = np.zeros((n, d, d))
    b = np.zeros((n, d, d))
    np.add.at(a, i, d0[:, :, None] * d0[:, None, :])
    np.add.at(b, i, d1[:, :, None] * d0[:, None, :])
    f = b @ np.linalg.inv(a)
    residual = d1 - np.einsum("kab,kb->ka", f[i], d0)
    return np.bincount(i, np.sum(residual ** 2, axis=1), n) / np.bincount(i, minlength=n) / spacing ** 2


def bodies_at_end(folder: Path):
    """(deck, time, [(name, spacing, x0, x1)] per body) of a run folder: each body's initial
    and last positions, matched by particle id."""
    run = RunReader(folder)
    first, last = run.first(), run.last()
    deck = last["deck"]
    d = deck["case"]["dimension"]
    order = np.argsort(last["fields"]["particle_id"])
    out = []
    for b, spec in enumerate(deck["bodies"]):
        mine = first["fields"]["body_id"] == b
        k = order[np.searchsorted(last["fields"]["particle_id"], first["fields"]["particle_id"][mine], sorter=order)]
        out.append((spec["name"], spec["spacing"], first["positions"][mine, :d], last["positions"][k, :d]))
    return deck, last["time"], out


def impact_observables(folder: Path) -> dict:
    """Per body of an impact run: the fragments (and the largest) at each of LINKS, and the
    non-affinity D2min (median; share of particles above 0.5 spacing^2), which sees tensile
    clumping. Formatted for compare.py's table."""
    row = {}
    for name, spacing, x0, x1 in bodies_at_end(folder)[2]:
        sizes = [fragment_sizes(x1, link * spacing) for link in LINKS]
        row[f"{name} fragments (largest) at {'/'.join(map(str, LINKS))}"] = " / ".join(
            f"{len(z)} ({z[0]})" for z in sizes) + f" of {len(x1)}"
        d2 = non_affinity(x0, x1, spacing)
        row[f"{name} D2min median, >0.5"] = f"{np.median(d2):.3f}, {np.mean(d2 > 0.5):.0%}"
    return row
