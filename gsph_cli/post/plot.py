"""gsph plot: a PNG of one snapshot of a run, drawn with matplotlib.

2D: every particle a disc as wide as its spacing (m/rho)^(1/2), coloured by the field.
3D: the same for the particles within half a spacing of the mid-plane y = const, in x-z.
1D: the field against x. The colour bar carries the field's units, the title the time.
"""

import io
from pathlib import Path

import numpy as np

from gsph_cli.post.fields import PostError, field_values, nearest_snapshot, particle_spacing

# Units that take an SI prefix on the axes and the colour bar (kg/m^3 and ids do not).
_PREFIXED = ("Pa", "m", "s")
_PREFIXES = ((1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"))


def si_scale(magnitude: float, units: str) -> tuple[float, str]:
    """(factor, label) so that magnitude * factor reads between 1 and 1000 in label units."""
    if units == "m/s" and magnitude >= 1e3:
        return 1e-3, "km/s"
    if units not in _PREFIXED or not magnitude > 0:
        return 1.0, units
    size, prefix = next(((v, p) for v, p in _PREFIXES if magnitude >= v), _PREFIXES[-1])
    if units == "m" and prefix in ("k", "M", "G"):  # lengths stay in m above a metre
        size, prefix = 1.0, ""
    return 1.0 / size, prefix + units


def _section(snap: dict) -> tuple[np.ndarray, np.ndarray, tuple[str, str]]:
    """The particles drawn (a mask) and their 2D coordinates, with the axis names."""
    d = snap["deck"]["case"]["dimension"]
    x = snap["positions"]
    if d == 2:
        return np.ones(len(x), bool), x[:, :2], ("x", "y")
    dx = particle_spacing(snap)
    mid = 0.5 * (x[:, 1].min() + x[:, 1].max())
    near = np.abs(x[:, 1] - mid) <= 0.5 * np.median(dx) + 1e-12
    return near, x[:, [0, 2]], ("x", "z")


def draw_discs(ax, xy: np.ndarray, diameter: np.ndarray, values: np.ndarray, **style):
    """Particles as discs of the given diameters (data units) coloured by values; returns the
    collection, for a colour bar."""
    from matplotlib.collections import EllipseCollection

    discs = EllipseCollection(diameter, diameter, np.zeros_like(diameter), units="xy", offsets=xy,
                              offset_transform=ax.transData, linewidths=0, **{"cmap": "viridis", **style})
    discs.set_array(values)
    ax.add_collection(discs)
    return discs


def plot_snapshot(run: Path, field: str = "pressure", time: float | None = None,
                  out: Path | None = None, dpi: int = 110) -> Path:
    """Draw the snapshot of `run` nearest to `time` (the last when None); return the PNG path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    snap = nearest_snapshot(run, time)
    values, label, units = field_values(snap, field)
    d = snap["deck"]["case"]["dimension"]
    vscale, vunits = si_scale(float(np.max(np.abs(values))), units)
    tscale, tunits = si_scale(max(snap["time"], 1e-300), "s")
    title = f"{snap['deck']['case']['name']}: {label} at t = {snap['time'] * tscale:.4g} {tunits}"
    colour_label = f"{label} [{vunits}]" if vunits and vunits != "1" else label
    if d == 1:
        x = snap["positions"][:, 0]
        xscale, xunits = si_scale(float(np.ptp(x)), "m")
        fig, ax = plt.subplots(figsize=(7, 4))
        order = np.argsort(x)
        ax.plot(x[order] * xscale, values[order] * vscale, ".", ms=3)
        ax.set_xlabel(f"x [{xunits}]")
        ax.set_ylabel(colour_label)
    else:
        shown, xy, names = _section(snap)
        xy, v, dx = xy[shown], values[shown] * vscale, particle_spacing(snap)[shown]
        lscale, lunits = si_scale(float(np.max(np.ptp(xy, axis=0))), "m")
        xy, dx = xy * lscale, dx * lscale
        lo, hi = xy.min(axis=0) - dx.max(), xy.max(axis=0) + dx.max()
        width, height = hi - lo
        fig_h = 7.0
        fig, ax = plt.subplots(figsize=(min(12.0, max(3.5, fig_h * width / height + 1.5)), fig_h))
        discs = draw_discs(ax, xy, dx, v)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_xlabel(f"{names[0]} [{lunits}]")
        ax.set_ylabel(f"{names[1]} [{lunits}]")
        fig.colorbar(discs, ax=ax, label=colour_label, shrink=0.85)
        if d == 3:
            title += "\n(section through the mid-plane in y)"
    ax.set_title(title, fontsize=10)
    png = out if out is not None else run / f"{field.replace(':', '_')}_{snap['path'].stem}.png"
    try:
        _save_with_palette(fig, png, dpi)
    except OSError as exc:
        raise PostError(f"--out: cannot write {png}: {exc.strerror or exc}") from None
    finally:
        plt.close(fig)
    return png


def _save_with_palette(fig, png: Path, dpi: int) -> None:
    """Save as a 256-colour PNG: a third of the size of matplotlib's RGBA (the antialiased
    disc edges cost the bytes), with no difference to the eye."""
    from PIL import Image  # matplotlib's own dependency

    buffer = io.BytesIO()
    fig.savefig(buffer, dpi=dpi, bbox_inches="tight", format="png")
    buffer.seek(0)
    Image.open(buffer).convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(
        png, format="PNG", optimize=True)
