#!/usr/bin/env python3
"""Observables of a Taylor-bar run, read from its output folder (gsph_cli.analysis.taylor_bar).

Prints the final bar length and the width of the impact face (3D and rz: its radius), the
peak pressure history (every step, from history.csv), the total energy drift, steps, wall
time and particle-steps per second (from summary.json); draws the final pressure field to
a PNG if matplotlib is installed.

    python tools/taylor_bar.py out/taylor_bar_gsph [--png taylor.png]

A half or quarter model (decks/taylor_bar_copper_3d_quarter.toml) gives the whole bar's
length and face; its particle count and cost are those of the part, and the picture
mirrors the part to the whole section.
"""

import argparse
from pathlib import Path

import numpy as np

from gsph_cli.analysis.run_reader import RunReadError
from gsph_cli.analysis.taylor_bar import taylor_bar_observables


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
    try:
        obs = taylor_bar_observables(args.out_dir)
    except RunReadError as exc:
        raise SystemExit(f"error: {exc}") from None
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
