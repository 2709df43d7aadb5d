"""Configurations side by side (tools/compare.py): one panel each, all of one size on the same
axes and on one colour scale taken from the GSPH panels, so that AVSPH's noise does not wash
out their structure. A panel is (name, positions, particle diameters, values)."""

from pathlib import Path

import numpy as np

from gsph_cli.post.plot import draw_discs


def colour_scale(panels: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]) -> tuple[float, float, str]:
    """(low, high, colour map) from the GSPH panels' values: their 1st to 99th percentiles,
    made symmetric about zero (with a diverging map) when the values take both signs."""
    pooled = np.concatenate([v for name, _, _, v in panels if "gsph" in name] or [v for _, _, _, v in panels])
    lo, hi = np.percentile(pooled, [1, 99])
    if lo < 0 < hi:
        m = max(-lo, hi)
        return -m, m, "RdBu_r"
    return lo, hi, "viridis"


def draw_panels(panels, label: str, png: Path):
    """One panel per configuration, equal in size and aspect, on the same axes and colour scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lo, hi, cmap = colour_scale(panels)
    xy_all = np.concatenate([x[:, :2] for _, x, _, _ in panels]) * 1e3
    pad = max(dx.max() for _, _, dx, _ in panels) * 1e3
    (x0, y0), (x1, y1) = xy_all.min(axis=0) - pad, xy_all.max(axis=0) + pad
    width = 3.2 * (x1 - x0) / (y1 - y0) + 0.3
    fig, axes = plt.subplots(1, len(panels), figsize=(max(2.5, width) * len(panels) + 1.5, 4.2),
                             sharex=True, sharey=True, squeeze=False)
    for ax, (name, x, dx, v) in zip(axes[0], panels):
        discs = draw_discs(ax, x[:, :2] * 1e3, dx * 1e3, v, cmap=cmap)
        discs.set_clim(lo, hi)
        ax.set_title(name, fontsize=9)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [mm]")
    axes[0][0].set_ylabel("y [mm]")
    fig.colorbar(discs, ax=axes[0].tolist(), label=label, shrink=0.85, extend="both")
    fig.suptitle("colour scale: 1st-99th percentile of the GSPH panels; values beyond it are clipped", fontsize=8)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return axes[0]
