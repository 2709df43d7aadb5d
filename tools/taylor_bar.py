#!/usr/bin/env python3
"""Observables of a Taylor-bar run, read from its output folder.

Prints the final bar length and the width of the impact face (3D: its radius), as
gsph_cli/analysis/observables.py defines them,
the peak pressure history (every step, from history.csv), the total energy drift, steps, wall time and
particle-steps per second (from summary.json); draws the final pressure field to
a PNG if matplotlib is installed.

    python tools/taylor_bar.py out/taylor_bar_gsph [--png taylor.png]

The wall is taken as the plane through the origin normal to the bar axis: y in 2D,
z in 3D (as in decks/taylor_bar_*.toml). A half or quarter model (walls through the axis,
decks/taylor_bar_copper_3d_quarter.toml) gives the same length and face as the whole bar:
both are measured along the axis and radially from it, which the symmetry planes keep; its
particle count and cost are those of the part, and the picture mirrors the part to the
whole section.
"""

import argparse
import json
import tomllib
from pathlib import Path

import numpy as np

from gsph_cli.analysis.observables import bar_length, face_width, initial_face_width
from gsph_cli.output import read_snapshot


def observables(out_dir: Path) -> dict:
    snaps = sorted(out_dir.glob("snap_*.h5"))
    if not snaps:
        raise SystemExit(f"no snapshots in {out_dir}")
    first, last = read_snapshot(snaps[0]), read_snapshot(snaps[-1])
    deck = tomllib.loads(last["attrs"]["deck"])
    dim = deck["case"]["dimension"]
    spacing = deck["bodies"][0]["spacing"]
    up = dim - 1  # the bar axis: y in 2D, z in 3D
    x = last["positions"]
    rz = deck["case"].get("geometry") == "rz"
    radius = 0.5 if dim == 3 or rz else 1.0  # 3D and rz report the face radius
    history = out_dir / "history.csv"
    if history.exists():  # every step
        rows = np.genfromtxt(history, delimiter=",", names=True)
        peaks = list(zip(rows["time"], rows["max_pressure"]))
    else:
        peaks = [(read_snapshot(s)["time"], float(read_snapshot(s)["fields"]["pressure"].max())) for s in snaps]
    summary = json.loads((out_dir / "summary.json").read_text()) if (out_dir / "summary.json").exists() else {}
    return {
        "dimension": dim,
        "spacing": spacing,
        "time": last["time"],
        "length": bar_length(first, last, deck),
        "length0": bar_length(first, first, deck),
        "lift_off": float(x[:, up].min() - 0.5 * spacing),
        "face": radius * face_width(first, last, deck),
        "face0": radius * initial_face_width(first, last, deck),
        "face_kind": "width" if dim == 2 and not rz else "radius",
        "peaks": peaks,
        "summary": summary,
        "symmetry": symmetry_planes(deck),
        "positions": x,
        "pressure": last["fields"]["pressure"],
    }


def symmetry_planes(deck: dict) -> list[int]:
    """The axes a across which the model is mirrored: walls x_a = 0 (through the bar axis,
    normal to it), which make it a half (one plane) or a quarter (two) of the bar."""
    dim = deck["case"]["dimension"]
    planes = []
    for wall in deck.get("walls", []):
        normal, point = np.array(wall["normal"], dtype=float), np.array(wall["point"], dtype=float)
        normal /= np.linalg.norm(normal)
        a = int(np.argmax(np.abs(normal)))
        if a != dim - 1 and abs(abs(normal[a]) - 1.0) < 1e-12 and abs(point[a]) < 1e-12:
            planes.append(a)
    return sorted(set(planes))


def render(obs: dict, png: Path) -> bool:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no picture (pip install matplotlib)")
        return False
    x, p = obs["positions"], obs["pressure"]
    for a in obs["symmetry"]:  # the whole section from its part: the mirror images too
        x, p = np.concatenate([x, x * np.where(np.arange(x.shape[1]) == a, -1.0, 1.0)]), np.concatenate([p, p])
    fig, ax = plt.subplots(figsize=(5, 8))
    if obs["dimension"] == 2:
        sc = ax.scatter(x[:, 0] * 1e3, x[:, 1] * 1e3, c=p / 1e9, s=4, cmap="viridis")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
    else:  # a section through the axis
        slab = np.abs(x[:, 1]) < obs["spacing"]  # particles within a spacing of the y = 0 plane
        sc = ax.scatter(x[slab, 0] * 1e3, x[slab, 2] * 1e3, c=p[slab] / 1e9, s=4, cmap="viridis")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("z [mm]")
    ax.set_aspect("equal")
    ax.set_title(f"pressure at t = {obs['time'] * 1e6:.3g} us")
    fig.colorbar(sc, ax=ax, label="P [GPa]")
    fig.savefig(png, dpi=120, bbox_inches="tight")
    return True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--png", type=Path, default=None, help="picture of the final pressure (default: OUT/pressure.png)")
    args = ap.parse_args()
    obs = observables(args.out_dir)
    s = obs["summary"]
    print(f"run: {args.out_dir}  (t = {obs['time'] * 1e6:.4g} us)")
    if obs["symmetry"]:
        part = {1: "half", 2: "quarter"}.get(len(obs["symmetry"]), "part")
        planes = ", ".join("xyz"[a] + " = 0" for a in obs["symmetry"])
        print(f"  {part} model (symmetry walls {planes}): length and face are the whole bar's; "
              f"particles and cost the {part}'s")
    lift = f"; it has bounced {obs['lift_off'] * 1e3:.3f} mm off the wall" if obs["lift_off"] > 0 else ""
    print(f"  bar length       {obs['length'] * 1e3:8.3f} mm   (initially {obs['length0'] * 1e3:.3f} mm{lift})")
    print(f"  impact face {obs['face_kind']:6s} {obs['face'] * 1e3:8.3f} mm   (initially {obs['face0'] * 1e3:.3f} mm)")
    peak_t, peak_p = max(obs["peaks"], key=lambda tp: tp[1])
    marks = np.linspace(0.0, obs["time"], 11)
    times = np.array([t for t, _ in obs["peaks"]])
    history = " ".join(f"{obs['peaks'][int(np.argmin(np.abs(times - m)))][1] / 1e9:.2f}" for m in marks)
    print(f"  peak pressure    {peak_p / 1e9:8.3f} GPa  at t = {peak_t * 1e6:.3g} us")
    print(f"  max pressure at t = 0, t_end/10, ..., t_end [GPa]: {history}")
    if s:
        print(f"  energy drift     {s['conservation']['energy_relative']:.2e} (relative)")
        print(f"  steps {s['steps']}, stepping {s['wall_seconds']['stepping']:.1f} s, "
              f"{s['particle_steps_per_second']:.3g} particle-steps/s, {s['particles']} particles")
    png = args.png or args.out_dir / "pressure.png"
    if render(obs, png):
        print(f"  picture          {png}")


if __name__ == "__main__":
    main()
