"""An (r, z) snapshot swept about the axis into 3D particles, for pictures of the whole body.

Each particle becomes a ring of copies at equal angles, about one spacing apart along its
circle (at least 4). Positions (r cos t, r sin t, z); a vector (v_r, v_z) becomes
(v_r cos t, v_r sin t, v_z); a 3x3 tensor in the (r, z, theta) basis is turned to x, y, z;
mass per radian becomes the mass of the copy's sector; other fields are copied.
"""

import numpy as np


def ring_counts(r: np.ndarray, spacing: float) -> np.ndarray:
    """Copies per particle: 2 pi r / spacing, rounded, at least 4."""
    return np.maximum(4, np.rint(2.0 * np.pi * np.abs(r) / spacing)).astype(np.int64)


def revolve(positions: np.ndarray, fields: dict, spacing: float) -> tuple[np.ndarray, dict]:
    """(points (M, 3), fields) of the swept particles; `positions` are (r, z, 0) rows and
    `fields` the snapshot's arrays by name (vectors (N, 3), tensors (N, 3, 3))."""
    r, z = positions[:, 0], positions[:, 1]
    counts = ring_counts(r, spacing)
    src = np.repeat(np.arange(len(r)), counts)
    start = np.cumsum(counts) - counts
    k = np.arange(len(src)) - np.repeat(start, counts)
    theta = 2.0 * np.pi * (k + 0.5) / counts[src]
    c, s = np.cos(theta), np.sin(theta)
    points = np.stack([r[src] * c, r[src] * s, z[src]], axis=1)
    out = {}
    for name, data in fields.items():
        a = data[src]
        if name == "mass":  # per radian -> the copy's sector
            a = a * (2.0 * np.pi / counts[src])
        elif a.ndim == 2 and a.shape[1] == 3:
            a = np.stack([a[:, 0] * c, a[:, 0] * s, a[:, 1]], axis=1)
        elif a.ndim == 3:
            q = np.zeros((len(src), 3, 3))  # columns: e_r, e_z, e_theta in x, y, z
            q[:, 0, 0], q[:, 1, 0] = c, s
            q[:, 2, 1] = 1.0
            q[:, 0, 2], q[:, 1, 2] = -s, c
            a = np.einsum("nij,njk,nlk->nil", q, a, q)
        out[name] = a
    return points, out
