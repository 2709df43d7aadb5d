#!/usr/bin/env python3
"""Connected fragments and non-affine (clumped) motion of a run's bodies at its last snapshot.

Two particles are linked when they are closer than LINK times their body's initial
spacing (default 1.5: the lattice's nearest neighbours, a little stretched); a fragment
is a connected set of linked particles. SPH's tensile instability first pulls particles
into strings around voids that stay linked, so the fragment count barely sees it; the
non-affinity D2min does: the lattice of a body that deformed smoothly, however much,
keeps D2min ~ 0, a clumped one does not.

    python tools/fragments.py out/impact_gsph [--link 1.5] [--min-size 1]
"""

import argparse
import tomllib
from pathlib import Path

import numpy as np

from gsph_cli.output import read_snapshot


def close_pairs(x: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i < j) of points closer than r, from a cell grid of size r."""
    n, d = x.shape
    cells = np.floor((x - x.min(axis=0)) / r).astype(np.int64)
    dims = cells.max(axis=0) + 3  # a margin of one cell each side keeps offset keys unique
    key = np.ravel_multi_index((cells + 1).T, dims)
    order = np.argsort(key)
    sorted_key = key[order]
    ii, jj = [], []
    for off in np.array(np.meshgrid(*[[-1, 0, 1]] * d, indexing="ij")).reshape(d, -1).T:
        other = np.ravel_multi_index((cells + 1 + off).T, dims)
        lo, hi = np.searchsorted(sorted_key, other), np.searchsorted(sorted_key, other, side="right")
        counts = hi - lo
        i = np.repeat(np.arange(n), counts)
        j = order[np.repeat(lo - (np.cumsum(counts) - counts), counts) + np.arange(i.size)]  # each i's cell run
        keep = (j > i) & (np.sum((x[i] - x[j]) ** 2, axis=1) < r * r)
        ii.append(i[keep])
        jj.append(j[keep])
    return np.concatenate(ii), np.concatenate(jj)


def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def fragments(x: np.ndarray, link: float) -> np.ndarray:
    """Fragment label of each point: union-find over the pairs closer than `link`."""
    parent = np.arange(len(x))
    for i, j in zip(*close_pairs(x, link)):
        ri, rj = _find(parent, i), _find(parent, j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    return np.array([_find(parent, i) for i in range(len(x))])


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
    """(deck, time, [(name, spacing, x0, x1)] per body): each body's initial and last positions,
    matched by particle id."""
    paths = sorted(Path(folder).glob("snap_*.h5"))
    first, last = read_snapshot(paths[0]), read_snapshot(paths[-1])
    deck = tomllib.loads(last["attrs"]["deck"])
    d = deck["case"]["dimension"]
    order = np.argsort(last["fields"]["particle_id"])
    out = []
    for b, spec in enumerate(deck["bodies"]):
        mine = first["fields"]["body_id"] == b
        k = order[np.searchsorted(last["fields"]["particle_id"], first["fields"]["particle_id"][mine], sorter=order)]
        out.append((spec["name"], spec["spacing"], first["positions"][mine, :d], last["positions"][k, :d]))
    return deck, last["time"], out


def fragment_sizes(x: np.ndarray, link: float) -> np.ndarray:
    """Sizes of the fragments, largest first."""
    return np.sort(np.bincount(np.unique(fragments(x, link), return_inverse=True)[1]))[::-1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--link", type=float, default=1.5, help="link distance in initial spacings")
    ap.add_argument("--min-size", type=int, default=1, help="smallest fragment counted")
    args = ap.parse_args()
    _, t, bodies = bodies_at_end(args.out_dir)
    print(f"{args.out_dir} at t = {t * 1e6:.4g} us (link {args.link} spacings)")
    for name, spacing, x0, x1 in bodies:
        sizes = fragment_sizes(x1, args.link * spacing)
        sizes = sizes[sizes >= args.min_size]
        d2 = non_affinity(x0, x1, spacing)
        print(f"  {name:12s} {len(sizes):5d} fragments; largest {sizes[:3].tolist()} of {len(x1)} particles; "
              f"D2min median {np.median(d2):.3f}, > 0.5 for {np.mean(d2 > 0.5):.0%}; "
              f"extent {np.round(np.ptp(x1, axis=0) * 1e3, 2).tolist()} mm")


if __name__ == "__main__":
    main()
