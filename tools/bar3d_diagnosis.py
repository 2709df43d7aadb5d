#!/usr/bin/env python3
"""Why the 3D copper Taylor bar's face differs from the (r, z) one: the face over time, the
face layer's radii, the rim's neighbours and its azimuthal spacing, from finished run folders.

    python tools/bar3d_diagnosis.py RUN [RUN ...]

For each run folder (3D full or quarter, or rz) and each snapshot: the face radius as
gsph_cli.analysis.observables measures it (largest centre radius within two spacings of the
lowest particle, plus half a spacing), the same from the 95th and 50th percentile of that
layer's radii (one ejected particle moves the first only), the face layer's count, and in 3D
the mean hoop stress -P + tau_tt of the face layer's outer three spacings, the rim's neighbour count (particles within the support 2h, self excluded, ghosts not counted:
across a symmetry plane the count is the quarter's own) and its azimuthal gap (the largest
angle between consecutive rim particles times their radius, over the spacing). Then, at the
last snapshot, the radius profile r_max(z) near the wall and a histogram of the face layer's
radii.
"""

import argparse
from pathlib import Path

import numpy as np
from gsph_cli.analysis.run_reader import RunReader


def radii(snap: dict) -> tuple[np.ndarray, np.ndarray]:
    """(r, z) of every particle: distance from the bar axis and height."""
    x = snap["positions"]
    dim = snap["deck"]["case"]["dimension"]
    if dim == 3:
        return np.hypot(x[:, 0], x[:, 1]), x[:, 2]
    return np.abs(x[:, 0]), x[:, 1]


def face_layer(r: np.ndarray, z: np.ndarray, dx: float) -> np.ndarray:
    """The face layer of gsph_cli.analysis.observables.face_extent: within two spacings of the
    lowest particle."""
    return z < z.min() + 2.0 * dx


def rim_neighbours(x: np.ndarray, h: np.ndarray, rim: np.ndarray) -> np.ndarray:
    """Neighbours within 2 h_i of each rim particle (self excluded, real particles only)."""
    idx = np.flatnonzero(rim)
    return np.array([int((np.sum((x - x[i]) ** 2, axis=1) < (2.0 * h[i]) ** 2).sum()) - 1 for i in idx])


def azimuthal_gap(x: np.ndarray, rim: np.ndarray, dx: float, quarter: bool) -> float:
    """The largest gap between azimuthally consecutive rim particles, as arc length at their
    radius over the spacing (the quarter's two ends are the symmetry planes: the gap to a
    plane counts double, its mirror image being the neighbour there)."""
    phi = np.sort(np.arctan2(x[rim, 1], x[rim, 0]))
    r = np.hypot(x[rim, 0], x[rim, 1]).mean()
    if quarter:
        gaps = np.concatenate([[2.0 * phi[0]], np.diff(phi), [2.0 * (0.5 * np.pi - phi[-1])]])
    else:
        gaps = np.diff(np.concatenate([phi, [phi[0] + 2.0 * np.pi]]))
    return float(gaps.max() * r / dx)


def hoop_stress(snap: dict) -> np.ndarray:
    """sigma_tt = -P + tau_tt of every particle: in rz the tau[2, 2] slot, in 3D e_t . tau . e_t
    with e_t = (-sin phi, cos phi, 0)."""
    tau, p = snap["fields"]["stress_deviator"], snap["fields"]["pressure"]
    if snap["deck"]["case"]["dimension"] != 3:
        return -p + tau[:, 2, 2]
    x = snap["positions"]
    phi = np.arctan2(x[:, 1], x[:, 0])
    e_t = np.stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)], axis=1)
    return -p + np.einsum("ia,iab,ib->i", e_t, tau, e_t)


def sector_radii(x: np.ndarray, quarter: bool, sectors: int = 9) -> tuple[float, float]:
    """(smallest, median) over azimuthal sectors (10 degrees each) of the largest radius in the
    sector: a face wide all round has both near its largest radius, a few ejected particles
    leave them below it."""
    phi = np.arctan2(x[:, 1], x[:, 0]) % (2.0 * np.pi)
    r = np.hypot(x[:, 0], x[:, 1])
    span = 0.5 * np.pi if quarter else 2.0 * np.pi
    count = sectors if quarter else 4 * sectors
    k = np.minimum((phi / span * count).astype(int), count - 1)
    best = np.array([r[k == s].max() if (k == s).any() else 0.0 for s in range(count)])
    return float(best.min()), float(np.median(best))


def snapshot_row(snap: dict) -> dict:
    deck = snap["deck"]
    dx = deck["bodies"][0]["spacing"]
    dim = deck["case"]["dimension"]
    r, z = radii(snap)
    face = face_layer(r, z, dx)
    rf = r[face]
    row = {"t_us": snap["time"] * 1e6, "length_mm": (z.max() - z.min() + dx) * 1e3,
           "face_mm": (rf.max() + 0.5 * dx) * 1e3, "p95_mm": (np.percentile(rf, 95) + 0.5 * dx) * 1e3,
           "p50_mm": (np.percentile(rf, 50) + 0.5 * dx) * 1e3, "layer": int(face.sum())}
    row["rim_hoop_MPa"] = float(np.mean(hoop_stress(snap)[face & (r > rf.max() - 3.0 * dx)])) / 1e6
    if dim == 3:
        x, h = snap["positions"], snap["fields"]["smoothing_length"]
        rim = face & (r > rf.max() - dx)  # the outermost spacing of the face layer
        nb = rim_neighbours(x, h, rim)
        inner = face & (r < 0.5 * rf.max())
        row["rim_n"] = f"{nb.min()}-{nb.max()} (mean {nb.mean():.0f}, {rim.sum()} particles)"
        row["inner_n"] = float(np.mean(rim_neighbours(x, h, inner))) if inner.any() else float("nan")
        quarter = len(deck.get("walls", [])) == 3
        row["rim_gap_dx"] = azimuthal_gap(x, rim, dx, quarter)
        lo, med = sector_radii(x[face], quarter)
        row["sector_min_mm"], row["sector_med_mm"] = (lo + 0.5 * dx) * 1e3, (med + 0.5 * dx) * 1e3
    return row


def profile(snap: dict, bins: int = 8) -> list[tuple[float, float]]:
    """(z, largest radius) in bins of half a spacing above the lowest particle."""
    dx = snap["deck"]["bodies"][0]["spacing"]
    r, z = radii(snap)
    out = []
    for k in range(bins):
        sel = (z >= z.min() + 0.5 * k * dx) & (z < z.min() + 0.5 * (k + 1) * dx)
        if sel.any():
            out.append(((z.min() + 0.5 * (k + 0.5) * dx) * 1e3, r[sel].max() * 1e3))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--every", type=int, default=1, help="every k-th snapshot")
    args = ap.parse_args()
    for folder in args.runs:
        reader = RunReader(folder)
        print(f"== {folder}")
        last = None
        for k, snap in enumerate(reader.snapshots()):
            last = snap
            if k % args.every:
                continue
            row = snapshot_row(snap)
            print("  " + "  ".join(f"{key} {val:.3f}" if isinstance(val, float) else f"{key} {val}"
                                   for key, val in row.items()))
        print("  profile at the end (z mm, r_max mm): "
              + ", ".join(f"({z:.2f}, {r:.2f})" for z, r in profile(last)))
        dx = last["deck"]["bodies"][0]["spacing"]
        r, z = radii(last)
        rf = r[face_layer(r, z, dx)] * 1e3
        counts, edges = np.histogram(rf, bins=np.arange(0.0, rf.max() + 0.5, 0.5))
        print("  face-layer radii (mm, bins of 0.5): "
              + ", ".join(f"{edges[i]:.1f}:{c}" for i, c in enumerate(counts) if c))


if __name__ == "__main__":
    main()
